// libFuzzer target: the CSV/TSV reader, as LoRs and as locations (whichever the header
// says; the other kind must be refused with an InputError, not misread).
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/text.hpp"

namespace {
template <class Batch, class Open>
void drain(Open open, const std::filesystem::path& path, std::size_t chunk) {
  try {
    auto reader = open(path);
    Batch batch;
    while (reader->next(batch, chunk)) {
    }
  } catch (const peptflow::Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("table.csv");
  const auto& path = file.write(data, size);
  const std::size_t chunk = peptflow::fuzz::chunk_of(data, size);
  try {
    (void)peptflow::io::probe_csv(path);
  } catch (const peptflow::Error&) {
  }
  drain<peptflow::LorBatch>(&peptflow::io::open_csv_lors, path, chunk);
  drain<peptflow::LocationBatch>(&peptflow::io::open_csv_locations, path, chunk);
  return 0;
}
