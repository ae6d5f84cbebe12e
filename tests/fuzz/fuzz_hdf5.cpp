// libFuzzer target: the HDF5 readers (probe, then /lors or /locations streamed). The input
// bytes are written to a .h5 file and opened through libhdf5, as a user's file would be.
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/hdf5.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("table.h5");
  const auto& path = file.write(data, size);
  const std::size_t chunk = peptflow::fuzz::chunk_of(data, size);
  try {
    (void)peptflow::io::is_hdf5_file(path);
    const peptflow::io::SourceInfo info = peptflow::io::probe_hdf5(path);
    if (info.kind == peptflow::io::DataKind::lors) {
      auto reader = peptflow::io::open_hdf5_lors(path);
      peptflow::LorBatch batch;
      while (reader->next(batch, chunk)) {
      }
    } else {
      auto reader = peptflow::io::open_hdf5_locations(path);
      peptflow::LocationBatch batch;
      while (reader->next(batch, chunk)) {
      }
    }
  } catch (const peptflow::Error&) {
  }
  return 0;
}
