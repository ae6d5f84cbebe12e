// The Birmingham text LoR format: a free-text header with "Separation= S" (mm), then
// rows "t x1 y1 x2 y2" (ms, mm), blank or tab separated. Face 1 is the plane z = 0,
// face 2 the plane z = S; the reader fills z1 = 0, z2 = S.
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "peptflow/core/error.hpp"
#include "peptflow/io/text.hpp"
#include "text_source.hpp"

namespace peptflow::io {

namespace {

using detail::TextSource;

/// Largest detector separation accepted (mm): anything larger is a corrupt header.
constexpr double kMaxSeparationMm = 10000.0;
/// Smallest (mm): no PEPT camera has its faces 1 cm apart; a value below is almost surely in
/// metres or cm (600 mm written 0.6), which would squash every LoR flat.
constexpr double kMinSeparationMm = 10.0;
constexpr std::string_view kNames[5] = {"t", "x1", "y1", "x2", "y2"};

/// Parses `line` as a data row; false if it is not five numbers (used to find the
/// first data row when a header lacks the blank line that usually closes it).
bool looks_like_row(std::string_view line) {
  std::string_view f[6];
  if (detail::split_fields(line, ' ', f, 6) != 5) return false;
  double v;
  for (int k = 0; k < 5; ++k)
    if (!detail::parse_double(f[k], v)) return false;
  return true;
}

/// Reads the header from `src`, filling `info`. Returns true if the line in `first_row`
/// (already read) is the first data row, false if data start at the next line.
bool read_header(TextSource& src, SourceInfo& info, std::string_view& first_row) {
  info.format = Format::birmingham;
  info.kind = DataKind::lors;
  info.paths = {src.path()};
  info.columns.assign(LorBatch::column_names.begin(), LorBatch::column_names.end());
  std::string_view line;
  bool have_separation = false;
  std::uint64_t separation_line = 0;
  while (src.next_line(line)) {
    if (have_separation && detail::is_blank(line)) return false;
    if (looks_like_row(line)) {
      if (!have_separation)
        throw InputError::at_line(src.path(), src.line_number(),
                                  "LoR rows start before any 'Separation=' line in the header");
      first_row = line;
      return true;
    }
    const auto pos = line.find("eparation=");
    if (pos != std::string_view::npos && pos > 0 &&
        (line[pos - 1] == 'S' || line[pos - 1] == 's')) {
      if (have_separation)
        throw InputError::at_line(
            src.path(), src.line_number(),
            fmt::format("a second 'Separation=' line (the first is line {}): which one holds?",
                        separation_line));
      separation_line = src.line_number();
      std::string_view f[2];
      std::string_view rest = line.substr(pos + 10);
      double s = 0;
      if (detail::split_fields(rest, ' ', f, 2) < 1 || !detail::parse_double(f[0], s))
        throw InputError::at_line(
            src.path(), src.line_number(),
            fmt::format("cannot read the separation from '{}'", excerpt(line)));
      if (!std::isfinite(s) || s <= 0 || s > kMaxSeparationMm)
        throw InputError::at_line(
            src.path(), src.line_number(),
            fmt::format("separation {} mm is not in (0, {}] mm", s, kMaxSeparationMm));
      if (s < kMinSeparationMm)
        throw InputError::at_line(
            src.path(), src.line_number(),
            fmt::format("separation {} mm is below {} mm: is it in metres or cm? "
                        "(the format wants mm)",
                        s, kMinSeparationMm));
      info.separation_mm = s;
      have_separation = true;
    }
    info.header_text.append(line).push_back('\n');
  }
  if (!have_separation)
    throw InputError::in_file(src.path(), "not a Birmingham LoR file: no 'Separation=' line");
  throw InputError::in_file(src.path(), "the header is not followed by any LoR rows");
}

class BirminghamReader final : public detail::TextTableReader<LorBatch> {
 public:
  explicit BirminghamReader(const std::filesystem::path& path) : TextTableReader(path) {
    std::string_view first;
    if (read_header(src_, info_, first)) rows_.put_back(first);
    separation_ = *info_.separation_mm;
  }

  bool next(LorBatch& out, std::size_t max_rows) override {
    const bool got = TextTableReader::next(out, max_rows);
    if (!got && !any_rows_)
      throw InputError::in_file(info_.paths.front().string(),
                                "the header is not followed by any LoR rows");
    return got;
  }

 private:
  bool parse_row(std::string_view line, LorBatch& out) override {
    std::string_view f[6];
    const std::size_t n = detail::split_fields(line, ' ', f, 6);
    const std::uint64_t no = src_.line_number();
    if (n != 5) {
      // A short final row is a recording cut short (one of the real samples ends so):
      // drop it and say so. Anywhere else a wrong field count is an error.
      if (rows_.truncated_last_row(n, 5, counters_)) return false;
      throw InputError::at_line(src_.path(), no,
                                fmt::format("expected 5 fields (t x1 y1 x2 y2), found {}", n));
    }
    if (!src_.line_terminated()) {
      // The file ends inside this row (no line break after it): it may be cut inside its
      // last number ("203" of "203.4"), so it is not data either.
      counters_["rows: truncated last row dropped"] += 1;
      return false;
    }
    double v[5];
    for (int k = 0; k < 5; ++k) {
      if (!detail::parse_double(f[k], v[k]))
        detail::bad_number(src_.path(), no, kNames[k], f[k], false);
    }
    detail::check_row(src_.path(), no, v, kNames, 5, last_time_);
    out.push_back({v[0], v[1], v[2], 0.0, v[3], v[4], separation_});
    any_rows_ = true;
    return true;
  }

  double separation_ = 0;
  bool any_rows_ = false;
};

}  // namespace

std::unique_ptr<LorReader> open_birmingham(const std::filesystem::path& path) {
  return std::make_unique<BirminghamReader>(path);
}

SourceInfo probe_birmingham(const std::filesystem::path& path) {
  return detail::probe_text_header(path, read_header);
}

}  // namespace peptflow::io
