// libFuzzer target: the Birmingham text LoR reader (probe, then stream every row).
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/text.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("lors.txt");
  const auto& path = file.write(data, size);
  try {
    (void)peptflow::io::probe_birmingham(path);
    auto reader = peptflow::io::open_birmingham(path);
    peptflow::LorBatch batch;
    const std::size_t chunk = peptflow::fuzz::chunk_of(data, size);
    while (reader->next(batch, chunk)) {
    }
    (void)reader->counters();
  } catch (const peptflow::Error&) {
  }
  return 0;
}
