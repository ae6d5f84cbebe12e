// lib/src/io/word_blocks.hpp - a binary file read as 4-byte words through one fixed block
// (the binary list-mode readers: ECAT HR++, modular camera).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

namespace peptflow::io::detail {

class WordBlocks {
 public:
  /// Opens `path` and reads from byte `start`, `block_bytes` (a multiple of 4) at a time.
  /// Throws IoError if it cannot be opened or positioned.
  WordBlocks(const std::filesystem::path& path, std::uint64_t start,
             std::size_t block_bytes = std::size_t{1} << 20);
  ~WordBlocks();
  WordBlocks(const WordBlocks&) = delete;
  WordBlocks& operator=(const WordBlocks&) = delete;

  /// The 4 bytes of the next word, or nullptr at the end of the file. Throws IoError for
  /// a read error, InputError naming the byte for a partial word at the end.
  const unsigned char* next_word() {
    if (pos_ == end_ && !refill()) return nullptr;
    const unsigned char* p = &block_[pos_];
    pos_ += 4;
    return p;
  }
  /// Byte offset in the file of the word next_word() returned last.
  std::uint64_t offset() const noexcept { return offset_ + pos_ - 4; }
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  bool refill();

  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::vector<unsigned char> block_;
  std::uint64_t offset_ = 0;  // byte offset of block_[0] in the file
  std::size_t pos_ = 0, end_ = 0;
};

}  // namespace peptflow::io::detail
