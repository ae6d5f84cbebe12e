#include "word_blocks.hpp"

#include <cerrno>
#include <cstring>

#include "peptflow/core/error.hpp"

namespace peptflow::io::detail {

WordBlocks::WordBlocks(const std::filesystem::path& path, std::uint64_t start,
                       std::size_t block_bytes)
    : path_(path), block_(block_bytes), offset_(start) {
  file_ = std::fopen(path_.string().c_str(), "rb");
  if (!file_) throw IoError("open", path_.string(), std::strerror(errno));
  if (start > 0 && std::fseek(file_, static_cast<long>(start), SEEK_SET) != 0) {
    const int err = errno;
    std::fclose(file_);
    throw IoError("read", path_.string(), std::strerror(err));
  }
}

WordBlocks::~WordBlocks() { std::fclose(file_); }

bool WordBlocks::refill() {
  offset_ += end_;
  pos_ = end_ = 0;
  const std::size_t n = std::fread(block_.data(), 1, block_.size(), file_);
  if (n == 0) {
    if (std::ferror(file_)) throw IoError("read", path_.string(), std::strerror(errno));
    return false;
  }
  if (n % 4 != 0)
    throw InputError::at_byte(path_.string(), offset_ + n - n % 4,
                              "a partial word at the end (words are 4 bytes)");
  end_ = n;
  return true;
}

}  // namespace peptflow::io::detail
