// TEMPORARY placeholder, replaced by the ADAC reader/encoder.
#include "peptflow/io/adac.hpp"

#include "peptflow/core/error.hpp"

namespace peptflow::io {
std::vector<std::filesystem::path> adac_parts(const std::filesystem::path& first) { return {first}; }
std::unique_ptr<LorReader> open_adac(const std::vector<std::filesystem::path>& parts) {
  throw InputError::in_file(parts.front().string(), "ADAC reader not built yet");
}
std::vector<std::uint8_t> encode_adac(const LorBatch&, const AdacEncodeOptions&) {
  throw Error("ADAC encoder not built yet");
}
}  // namespace peptflow::io
