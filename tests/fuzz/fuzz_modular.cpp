// libFuzzer target: the Birmingham modular camera reader (probe, then every word), and
// the geometry-file parser on the same bytes.
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/modular.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("run.modular");
  const auto& path = file.write(data, size);
  const std::size_t chunk = peptflow::fuzz::chunk_of(data, size);
  try {
    (void)peptflow::io::read_modular_geometry(path);
  } catch (const peptflow::Error&) {
  }
  try {
    (void)peptflow::io::probe_modular(path);
    peptflow::io::ModularOptions o;
    o.tick_ms = 0.001;
    o.buckets = peptflow::io::modular_pept_geometry();
    if (size % 2 == 1) o.buckets.resize(4);  // buckets without geometry
    auto reader = peptflow::io::open_modular(path, o);
    peptflow::LorBatch batch;
    while (reader->next(batch, chunk)) {
    }
    (void)reader->counters();
  } catch (const peptflow::Error&) {
  }
  return 0;
}
