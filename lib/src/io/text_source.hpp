// text_source.hpp (private) - a buffered line source for the text readers, and field parsing.
//
// Reads a file in fixed-size blocks and hands out one line at a time as a string_view
// into its buffer, so memory stays bounded whatever the file size. Knows the 1-based line
// number of the line it last returned, for error messages. Rejects lines longer than
// kMaxLineBytes and NUL bytes (binary garbage) with an InputError naming the line.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/io/format.hpp"
#include "peptflow/io/reader.hpp"

namespace peptflow::io::detail {

class TextSource {
 public:
  /// Longest line accepted; a longer one is corrupt input, not something to buffer.
  static constexpr std::size_t kMaxLineBytes = 1 << 20;

  /// Opens `path`; throws IoError if it cannot.
  explicit TextSource(const std::filesystem::path& path, std::size_t block_bytes = 1 << 22);
  ~TextSource();
  TextSource(const TextSource&) = delete;
  TextSource& operator=(const TextSource&) = delete;

  /// The next line without its line terminator ("\n" or "\r\n"); false at end of file.
  /// The view is valid until the next call.
  bool next_line(std::string_view& line);

  /// Reads the rest of the file; true if every remaining line is blank. Used to tell a
  /// truncated last row (a recording cut short) from a malformed row in the middle.
  bool rest_is_blank();

  /// False if the line last returned ended at the end of the file without a line break:
  /// a recording cut short ends so, possibly inside its last number.
  bool line_terminated() const noexcept { return terminated_; }

  /// Line number (1-based) of the line last returned.
  std::uint64_t line_number() const noexcept { return line_no_; }
  const std::string& path() const noexcept { return path_; }

 private:
  bool refill();
  std::string path_;
  std::FILE* file_ = nullptr;
  std::size_t full_size_;  // block + longest line + 1: the most the buffer ever holds
  std::vector<char> buf_;
  std::size_t begin_ = 0, end_ = 0;  // unread bytes are buf_[begin_, end_)
  bool eof_ = false;
  bool terminated_ = true;
  std::uint64_t line_no_ = 0;
};

/// If `head` (the first bytes of a file) is UTF-16 text (a UTF-16 byte-order mark, or
/// every other byte NUL in ASCII text), a message saying so; "" otherwise.
std::string utf16_reason(std::string_view head);

/// True if `line` holds only blanks.
bool is_blank(std::string_view line) noexcept;

/// Splits `line` into fields at any of `delims`; runs of blanks count as one separator
/// when `delims` is whitespace. Leading/trailing blanks around fields are trimmed.
/// Returns the number of fields (at most `max_fields` are stored in `fields`; the count
/// keeps going so that too many fields can be reported).
std::size_t split_fields(std::string_view line, char delim, std::string_view* fields,
                         std::size_t max_fields) noexcept;

/// Parses a decimal floating-point field exactly (round-trip). Returns false if the field is
/// not entirely a number. Does NOT check finiteness (callers report NaN/Inf themselves).
bool parse_double(std::string_view field, double& value) noexcept;

/// Throws InputError at `line` of `path`: "column NAME: 'TEXT' is not a number" or
/// "column NAME: non-finite value TEXT".
[[noreturn]] void bad_number(const std::string& path, std::uint64_t line, std::string_view column,
                             std::string_view text, bool parsed);

/// Checks a row's values are finite and its time does not run backwards;
/// throws InputError at `line` otherwise. `last_time` is updated.
void check_row(const std::string& path, std::uint64_t line, const double* values,
               const std::string_view* names, std::size_t count, double& last_time);

/// The rows of a fixed-layout text table (Birmingham LoRs, track/ctrack locations, GATE
/// coincidences) after its header: the first row, met while reading the header, handed
/// back, then every non-blank line. The one row loop of those readers.
class RowLines {
 public:
  explicit RowLines(TextSource& src) noexcept : src_(src) {}
  /// `line` (valid until the source's next read) becomes the next row.
  void put_back(std::string_view line) noexcept {
    pending_ = line;
    has_pending_ = true;
  }
  /// The next non-blank line; false at the end of the file.
  bool next(std::string_view& line) {
    if (has_pending_) {
      has_pending_ = false;
      line = pending_;
      if (!is_blank(line)) return true;
    }
    while (src_.next_line(line))
      if (!is_blank(line)) return true;
    return false;
  }
  /// A row of `found` fields where `expected` are needed: true if it is a short last row
  /// (a recording cut short), then counted as "rows: truncated last row dropped"; false
  /// if it is an error the caller reports.
  bool truncated_last_row(std::size_t found, std::size_t expected, ReadCounters& counters) {
    if (found >= expected || !src_.rest_is_blank()) return false;
    counters["rows: truncated last row dropped"] += 1;
    return true;
  }

 private:
  TextSource& src_;
  std::string_view pending_;
  bool has_pending_ = false;
};

/// The skeleton of a fixed-layout text reader: next() hands every row of `rows_` to
/// parse_row() until `max_rows` are in the batch or parse_row() returns false (a truncated
/// last row). The constructor of the derived class reads the header and put_back()s the
/// first row.
template <class Batch>
class TextTableReader : public BatchReader<Batch> {
 public:
  const SourceInfo& info() const noexcept override { return info_; }
  ReadCounters counters() const override { return counters_; }
  bool next(Batch& out, std::size_t max_rows) override {
    out.clear();
    if (max_rows == 0) max_rows = 1;
    out.reserve(max_rows);
    std::string_view line;
    while (out.size() < max_rows && rows_.next(line))
      if (!parse_row(line, out)) break;
    return !out.empty();
  }

 protected:
  explicit TextTableReader(const std::filesystem::path& path) : src_(path), rows_(src_) {}
  /// Parses one row into `out`; false if it was a truncated last row (dropped, counted).
  virtual bool parse_row(std::string_view line, Batch& out) = 0;

  TextSource src_;
  RowLines rows_;
  SourceInfo info_;
  ReadCounters counters_;
  double last_time_ = -std::numeric_limits<double>::infinity();
};

/// What a text reader's `read_header(TextSource&, SourceInfo&, std::string_view& first)`
/// says of `path`, from its first 64 KiB block (probe_* of the text readers).
template <class ReadHeader>
SourceInfo probe_text_header(const std::filesystem::path& path, ReadHeader read_header) {
  TextSource src(path, 1 << 16);
  SourceInfo info;
  std::string_view first;
  read_header(src, info, first);
  return info;
}

}  // namespace peptflow::io::detail
