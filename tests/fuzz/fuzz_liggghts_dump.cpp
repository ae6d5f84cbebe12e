// libFuzzer target: the LIGGGHTS/LAMMPS `dump custom` reader, by rows and by steps.
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/liggghts.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("dump.mill");
  const auto& path = file.write(data, size);
  peptflow::io::DumpReadOptions options;
  options.dt_s = 1e-5;  // the tiny case's time step
  try {
    peptflow::io::LiggghtsDumpReader reader({path}, options);
    peptflow::LocationBatch batch;
    while (reader.next(batch, peptflow::fuzz::chunk_of(data, size))) {
    }
  } catch (const peptflow::Error&) {
  }
  try {
    peptflow::io::LiggghtsDumpReader reader({path}, options);
    peptflow::LocationBatch batch;
    peptflow::io::DumpStep step;
    while (reader.next_step(batch, step)) {
    }
    (void)reader.counters();
  } catch (const peptflow::Error&) {
  }
  return 0;
}
