// libFuzzer target: the ADAC Forte list-mode reader (header probe, clock calibration pass,
// then every LoR decoded).
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/adac.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("run.da01");
  const auto& path = file.write(data, size);
  const std::size_t chunk = peptflow::fuzz::chunk_of(data, size);
  try {
    (void)peptflow::io::probe_adac({path});
    auto reader = peptflow::io::open_adac({path});
    peptflow::LorBatch batch;
    while (reader->next(batch, chunk)) {
    }
    (void)reader->counters();
  } catch (const peptflow::Error&) {
  }
  return 0;
}
