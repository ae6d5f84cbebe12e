// tests/fuzz/fuzz_util.hpp - shared by the libFuzzer targets.
//
// Most readers open files, so a target writes the input bytes to a scratch file (one per
// process: libFuzzer's -jobs/-workers run several processes side by side) and opens it.
// A target drains a reader with small chunks, so that chunk boundaries fall inside the
// input too. Only peptflow::Error is an accepted outcome of bad input: any other
// exception escaping (std::out_of_range, std::bad_alloc, ...) reaches libFuzzer as a crash.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "peptflow/io/hdf5.hpp"

namespace peptflow::fuzz {

/// A scratch file `DIR/peptflow-fuzz-PID-NAME` holding the last input; `name` should end
/// in the extension the reader expects. DIR is $TMPDIR or /tmp.
class ScratchFile {
 public:
  explicit ScratchFile(const std::string& name) {
    const char* dir = std::getenv("TMPDIR");
    path_ = std::filesystem::path(dir && *dir ? dir : "/tmp") /
            ("peptflow-fuzz-" + std::to_string(::getpid()) + "-" + name);
  }
  ~ScratchFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  /// Replaces the file's contents with `size` bytes at `data`.
  const std::filesystem::path& write(const std::uint8_t* data, std::size_t size) {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (!f) std::abort();  // the fuzzing machine itself is broken
    if (size && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
    return path_;
  }
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
};

/// A chunk size from the input's first byte (1..64 rows), so the fuzzer explores chunking.
inline std::size_t chunk_of(const std::uint8_t* data, std::size_t size) {
  return size ? 1 + (data[0] & 63u) : 1;
}

/// Probes the HDF5 file at `path` and streams its /lors or /locations to the end in chunks
/// of `chunk` rows, as `peptflow info` would. Throws what the readers throw.
inline void read_hdf5_to_end(const std::filesystem::path& path, std::size_t chunk) {
  const io::SourceInfo info = io::probe_hdf5(path);
  if (info.kind == io::DataKind::lors) {
    auto reader = io::open_hdf5_lors(path);
    LorBatch batch;
    while (reader->next(batch, chunk)) {
    }
  } else {
    auto reader = io::open_hdf5_locations(path);
    LocationBatch batch;
    while (reader->next(batch, chunk)) {
    }
  }
}

}  // namespace peptflow::fuzz
