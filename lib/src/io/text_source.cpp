#include "text_source.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "peptflow/core/error.hpp"

namespace peptflow::io::detail {

TextSource::TextSource(const std::filesystem::path& path, std::size_t block_bytes)
    : path_(path.string()), full_size_(block_bytes + kMaxLineBytes + 1) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError("read", path_, "it is a directory");
  // A file smaller than one block is read whole into a buffer of its size (small logs and
  // configuration files need not cost 5 MiB each); refill() grows the buffer to the full
  // size if the file turns out longer (it grew since).
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  buf_.resize(!ec && size < block_bytes ? static_cast<std::size_t>(size) + 1 : full_size_);
  file_ = std::fopen(path_.c_str(), "rb");
  if (!file_) throw IoError("open", path_, std::strerror(errno));
}

TextSource::~TextSource() {
  if (file_) std::fclose(file_);
}

bool TextSource::refill() {
  if (eof_) return false;
  // Move the unread tail to the front, then fill the rest of the buffer.
  const std::size_t tail = end_ - begin_;
  if (tail && begin_) std::memmove(buf_.data(), buf_.data() + begin_, tail);
  begin_ = 0;
  end_ = tail;
  if (end_ == buf_.size() && buf_.size() < full_size_) buf_.resize(full_size_);
  const std::size_t room = buf_.size() - end_;
  const std::size_t got = std::fread(buf_.data() + end_, 1, room, file_);
  if (got < room) {
    if (std::ferror(file_)) throw IoError("read", path_, std::strerror(errno));
    eof_ = true;
  }
  end_ += got;
  return got > 0;
}

bool TextSource::next_line(std::string_view& line) {
  while (true) {
    const char* start = buf_.data() + begin_;
    const std::size_t avail = end_ - begin_;
    const void* nl = std::memchr(start, '\n', avail);
    if (nl || (eof_ && avail > 0)) {
      std::size_t len = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - start) : avail;
      begin_ += nl ? len + 1 : len;
      terminated_ = nl != nullptr;
      ++line_no_;
      if (len > kMaxLineBytes)
        throw InputError::at_line(path_, line_no_,
                                  fmt::format("line longer than {} bytes", kMaxLineBytes));
      if (len && start[len - 1] == '\r') --len;
      if (line_no_ == 1) {
        const std::string_view first(start, len);
        if (const std::string why = utf16_reason(first); !why.empty())
          throw InputError::at_line(path_, line_no_, why);
        if (first.substr(0, 3) == "\xEF\xBB\xBF") {  // a UTF-8 byte-order mark: not data
          start += 3;
          len -= 3;
        }
      }
      if (std::memchr(start, '\0', len))
        throw InputError::at_line(path_, line_no_, "NUL byte in a text file (binary garbage?)");
      line = std::string_view(start, len);
      return true;
    }
    if (avail > kMaxLineBytes)
      throw InputError::at_line(path_, line_no_ + 1,
                                fmt::format("line longer than {} bytes", kMaxLineBytes));
    if (!refill() && end_ == begin_) return false;
  }
}

bool TextSource::rest_is_blank() {
  std::string_view line;
  while (next_line(line))
    if (!is_blank(line)) return false;
  return true;
}

std::string utf16_reason(std::string_view head) {
  const std::string_view bom_le("\xFF\xFE", 2), bom_be("\xFE\xFF", 2);
  bool utf16 = head.substr(0, 2) == bom_le || head.substr(0, 2) == bom_be;
  if (!utf16 && head.size() >= 8) {
    // No mark: ASCII text in UTF-16 has a NUL in every other byte and none elsewhere.
    std::size_t nul[2] = {0, 0};
    const std::size_t n = std::min<std::size_t>(head.size() & ~std::size_t{1}, 512);
    for (std::size_t k = 0; k < n; ++k) nul[k % 2] += head[k] == '\0';
    utf16 = (nul[0] == n / 2 && nul[1] == 0) || (nul[1] == n / 2 && nul[0] == 0);
  }
  return utf16 ? "UTF-16 text: peptflow reads ASCII/UTF-8 text (convert it, e.g. "
                 "iconv -f UTF-16 -t UTF-8)"
               : "";
}

bool is_blank(std::string_view line) noexcept {
  for (char c : line)
    if (c != ' ' && c != '\t' && c != '\r' && c != '\f' && c != '\v') return false;
  return true;
}

namespace {
inline bool blank(char c) noexcept { return c == ' ' || c == '\t' || c == '\r'; }
}  // namespace

std::size_t split_fields(std::string_view line, char delim, std::string_view* fields,
                         std::size_t max_fields) noexcept {
  std::size_t n = 0;
  const char* p = line.data();
  const char* end = p + line.size();
  if (delim == ' ') {
    // Whitespace-separated: runs of blanks (spaces or tabs) separate fields.
    while (true) {
      while (p < end && blank(*p)) ++p;
      if (p == end) break;
      const char* s = p;
      while (p < end && !blank(*p)) ++p;
      if (n < max_fields) fields[n] = std::string_view(s, static_cast<std::size_t>(p - s));
      ++n;
    }
    return n;
  }
  while (true) {
    const char* s = p;
    while (p < end && *p != delim) ++p;
    const char* e = p;
    while (s < e && blank(*s)) ++s;
    while (e > s && blank(e[-1])) --e;
    if (n < max_fields) fields[n] = std::string_view(s, static_cast<std::size_t>(e - s));
    ++n;
    if (p == end) break;
    ++p;  // skip the delimiter
  }
  return n;
}

bool parse_double(std::string_view field, double& value) noexcept {
  const char* b = field.data();
  const char* e = b + field.size();
  if (b != e && *b == '+') {
    ++b;  // from_chars rejects a leading '+'; "+-1" must stay an error
    if (b != e && (*b == '-' || *b == '+')) return false;
  }
  if (b == e) return false;
  const auto r = std::from_chars(b, e, value);
  if (r.ptr != e) return false;
  if (r.ec == std::errc()) return true;
  if (r.ec != std::errc::result_out_of_range) return false;
  // Out of range: a magnitude below the smallest double (1e-400) is zero, as strtod rounds
  // it; one above the largest (1e400) stays an error (bad_number names it).
  char buf[64];
  if (field.size() >= sizeof buf) return false;
  std::memcpy(buf, field.data(), field.size());
  buf[field.size()] = '\0';
  const double x = std::strtod(buf, nullptr);
  if (std::isinf(x)) return false;
  value = x;
  return true;
}

namespace {
/// True if `text` has the syntax of a number but a magnitude beyond the largest double.
bool overflows(std::string_view text) {
  double v = 0;
  const char* b = text.data();
  const char* e = b + text.size();
  if (b != e && *b == '+') ++b;
  const auto r = std::from_chars(b, e, v);
  return r.ptr == e && r.ec == std::errc::result_out_of_range;
}
}  // namespace

void bad_number(const std::string& path, std::uint64_t line, std::string_view column,
                std::string_view text, bool parsed) {
  const std::string shown = excerpt(text);
  if (parsed)
    throw InputError::at_line(path, line,
                              fmt::format("column {}: non-finite value '{}'", column, shown));
  if (overflows(text))
    throw InputError::at_line(
        path, line,
        fmt::format("column {}: '{}' is beyond the range of a double (1.8e308)", column, shown));
  throw InputError::at_line(path, line,
                            fmt::format("column {}: '{}' is not a number", column, shown));
}

void check_row(const std::string& path, std::uint64_t line, const double* values,
               const std::string_view* names, std::size_t count, double& last_time) {
  for (std::size_t k = 0; k < count; ++k)
    if (!std::isfinite(values[k]))
      throw InputError::at_line(path, line,
                                fmt::format("column {}: non-finite value {}", names[k], values[k]));
  if (values[0] < last_time)
    throw InputError::at_line(
        path, line, fmt::format("time runs backwards: {} ms after {} ms", values[0], last_time));
  last_time = values[0];
}

}  // namespace peptflow::io::detail
