// tests/test_util.hpp - helpers shared by the tests.
#pragma once

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"

namespace peptflow::test {

/// data-samples/ of the source tree.
inline std::filesystem::path data_dir() { return PEPTFLOW_DATA_DIR; }

/// A fresh empty directory under the build tree for one test.
inline std::filesystem::path fresh_dir(const std::string& name) {
  std::filesystem::path dir = std::filesystem::path(PEPTFLOW_TEST_TMP) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes `text` to `path` (binary, exact bytes).
inline void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// A reader over an in-memory batch, handing out at most max_rows rows per call.
template <class Batch>
class MemoryReader final : public io::BatchReader<Batch> {
 public:
  explicit MemoryReader(const Batch& all) : all_(all) {}
  const io::SourceInfo& info() const noexcept override { return info_; }
  bool next(Batch& out, std::size_t max_rows) override {
    out.clear();
    const std::size_t n = std::min(max_rows, all_.size() - pos_);
    if (n == 0) return false;
    out.append(all_, pos_, n);
    pos_ += n;
    return true;
  }

 private:
  const Batch& all_;
  std::size_t pos_ = 0;
  io::SourceInfo info_;
};

/// The option an OptionError thrown by f() names, or "(no error)" when f() throws none.
template <class F>
std::string option_error_name(F&& f) {
  try {
    f();
  } catch (const OptionError& e) {
    return e.option();
  }
  return "(no error)";
}

}  // namespace peptflow::test
