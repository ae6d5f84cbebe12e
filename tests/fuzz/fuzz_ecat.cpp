// libFuzzer target: the Siemens ECAT HR++ list-mode reader (probe, then every record).
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/ecat.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("run_1.lm");
  const auto& path = file.write(data, size);
  const std::size_t chunk = peptflow::fuzz::chunk_of(data, size);
  try {
    (void)peptflow::io::probe_ecat({path});
    peptflow::io::EcatOptions o;
    o.keep_randoms = size % 2 == 1;
    auto reader = peptflow::io::open_ecat({path}, o);
    peptflow::LorBatch batch;
    while (reader->next(batch, chunk)) {
    }
    (void)reader->counters();
  } catch (const peptflow::Error&) {
  }
  return 0;
}
