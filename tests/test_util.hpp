// tests/test_util.hpp - helpers shared by the tests.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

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

}  // namespace peptflow::test
