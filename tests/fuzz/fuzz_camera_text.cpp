// libFuzzer target: the text readers of other cameras' programs, track/ctrack locations
// (`.a`) and GATE coincidences, each forced on the same input, and format detection.
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/gate.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/text.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("run.a");
  const auto& path = file.write(data, size);
  const std::size_t chunk = peptflow::fuzz::chunk_of(data, size);
  try {
    (void)peptflow::io::detect_format(path);
  } catch (const peptflow::Error&) {
  }
  try {
    auto reader = peptflow::io::open_track_text(path);
    peptflow::LocationBatch batch;
    while (reader->next(batch, chunk)) {
    }
    (void)reader->counters();
  } catch (const peptflow::Error&) {
  }
  try {
    auto reader = peptflow::io::open_gate(path, peptflow::io::gate_axes_from_string("-yzx"));
    peptflow::LorBatch batch;
    while (reader->next(batch, chunk)) {
    }
    (void)reader->counters();
  } catch (const peptflow::Error&) {
  }
  return 0;
}
