// A user's program: counts the LoRs of a recording through the installed library.
#include <cstdio>

#include "peptflow/io/reader.hpp"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  try {
    auto reader = peptflow::io::open_lors({argv[1]});
    peptflow::LorBatch batch;
    std::size_t rows = 0;
    while (reader->next(batch, 1 << 14)) rows += batch.size();
    std::printf("%zu %g\n", rows, reader->info().separation_mm.value_or(0));
  } catch (const peptflow::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
