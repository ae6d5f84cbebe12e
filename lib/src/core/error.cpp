#include "peptflow/core/error.hpp"

#include <fmt/format.h>

namespace peptflow {

std::string excerpt(std::string_view text, std::size_t max_chars) {
  std::string out;
  for (std::size_t k = 0; k < text.size(); ++k) {
    if (out.size() >= max_chars) return out + "...";
    const auto u = static_cast<unsigned char>(text[k]);
    if (u >= 0x20 && u < 0x7f)
      out += text[k];
    else
      out += fmt::format("\\x{:02x}", u);
  }
  return out;
}

InputError::InputError(std::string message, std::string path, Where where, std::uint64_t position,
                       std::string reason)
    : Error(std::move(message)),
      path_(std::move(path)),
      where_(where),
      position_(position),
      reason_(std::move(reason)) {}

InputError InputError::in_file(const std::string& path, const std::string& what) {
  return InputError(fmt::format("{}: {}", path, what), path, Where::file, 0, what);
}

InputError InputError::at_line(const std::string& path, std::uint64_t line,
                               const std::string& what) {
  return InputError(fmt::format("{}:{}: {}", path, line, what), path, Where::line, line, what);
}

InputError InputError::at_byte(const std::string& path, std::uint64_t offset,
                               const std::string& what) {
  return InputError(fmt::format("{}: byte {}: {}", path, offset, what), path, Where::byte, offset,
                    what);
}

IoError::IoError(const std::string& action, const std::string& path, const std::string& reason)
    : Error(fmt::format("cannot {} {}: {}", action, path, reason)), path_(path) {}

OptionError::OptionError(const std::string& option, const std::string& what)
    : Error(fmt::format("option '{}': {}", option, what)), option_(option), reason_(what) {}

}  // namespace peptflow
