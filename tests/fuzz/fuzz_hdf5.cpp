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
    peptflow::fuzz::read_hdf5_to_end(path, chunk);
  } catch (const peptflow::Error&) {
  }
  return 0;
}
