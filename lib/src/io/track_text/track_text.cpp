// Location text files of the Birmingham `track` program and of PEPT Cape Town's `ctrack`
// (`*.a`): a header in the style of the Birmingham LoR text (`Separation=`, may be empty;
// `f(opt) :  0.460`; `Fixed slices:  500 events/slice,  1 locations/slice`), then one
// location per line written with `%10.1f%10.1f%10.1f%10.1f%10.1f%10.1f%10.2f%5d`:
// t (ms), x, y, z (mm), error (mm), two columns that are 0 in every public file, n_used.
// Fields can touch when a value fills its width, so a row that does not split into eight
// blank-separated numbers is cut by the precision of the C format instead (layout in
// docs/formats.md). A short last row (the program was stopped) is counted and dropped.
#include "track_text.hpp"

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <limits>

#include "../text_source.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/text.hpp"

namespace peptflow::io {

namespace {

using detail::TextSource;

constexpr std::size_t kFields = 8;
constexpr std::string_view kNames[kFields] = {"t", "x", "y", "z", "error", "c6", "c7", "n_used"};
/// Digits after the decimal point of each field in the C format of the writers.
constexpr int kDecimals[kFields] = {1, 1, 1, 1, 1, 1, 2, 0};

bool is_digit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

/// Cuts `line` into the eight fields of `%10.1f x6 %10.2f %5d` by the number of decimals of
/// each, so that fields written without a blank between them are still found.
bool scan_by_precision(std::string_view line, std::string_view* f) {
  std::size_t p = 0;
  for (std::size_t k = 0; k < kFields; ++k) {
    while (p < line.size() && (line[p] == ' ' || line[p] == '\t')) ++p;
    const std::size_t begin = p;
    if (p < line.size() && (line[p] == '-' || line[p] == '+')) ++p;
    const std::size_t digits = p;
    while (p < line.size() && is_digit(line[p])) ++p;
    if (p == digits) return false;
    if (kDecimals[k] > 0) {
      if (p >= line.size() || line[p] != '.') return false;
      ++p;
      for (int d = 0; d < kDecimals[k]; ++d, ++p)
        if (p >= line.size() || !is_digit(line[p])) return false;
    }
    f[k] = line.substr(begin, p - begin);
  }
  return detail::is_blank(line.substr(p));
}

/// Splits a row into its eight fields; returns the number of fields found (8 on success).
std::size_t split_row(std::string_view line, std::string_view* f) {
  std::string_view g[kFields + 1];
  const std::size_t n = detail::split_fields(line, ' ', g, kFields + 1);
  if (n == kFields) {
    double v;
    bool numbers = true;
    for (std::size_t k = 0; k < kFields && numbers; ++k) numbers = detail::parse_double(g[k], v);
    if (numbers) {
      for (std::size_t k = 0; k < kFields; ++k) f[k] = g[k];
      return kFields;
    }
  }
  if (scan_by_precision(line, f)) return kFields;
  return n;
}

bool looks_like_row(std::string_view line) {
  std::string_view f[kFields];
  if (split_row(line, f) != kFields) return false;
  double v;
  for (std::size_t k = 0; k < kFields; ++k)
    if (!detail::parse_double(f[k], v)) return false;
  return true;
}

/// Keeps the provenance of a header line (f(opt), LoRs per sample, separation).
void header_line(std::string_view line, SourceInfo& info) {
  auto number_after = [&](std::string_view key, std::string& out) {
    const auto pos = line.find(key);
    if (pos == std::string_view::npos) return false;
    std::string_view rest = line.substr(pos + key.size());
    while (!rest.empty() && (rest.front() == ' ' || rest.front() == ':' || rest.front() == '\t'))
      rest.remove_prefix(1);
    std::size_t n = 0;
    while (n < rest.size() && (is_digit(rest[n]) || rest[n] == '.' || rest[n] == '-')) ++n;
    double v;
    if (n == 0 || !detail::parse_double(rest.substr(0, n), v) || !std::isfinite(v)) return false;
    out = std::string(rest.substr(0, n));
    return true;
  };
  std::string v;
  if (number_after("f(opt)", v)) info.attributes["fopt"] = v;
  if (line.find("slices") != std::string_view::npos) {
    std::string_view l = line.substr(line.find("slices") + 6);
    while (!l.empty() && (l.front() == ':' || l.front() == ' ')) l.remove_prefix(1);
    std::size_t n = 0;
    while (n < l.size() && is_digit(l[n])) ++n;
    if (n > 0 && l.substr(n).find("events") != std::string_view::npos)
      info.attributes["lors_per_sample"] = std::string(l.substr(0, n));
    const auto slash = line.find("locations/slice");
    if (slash != std::string_view::npos) {
      std::size_t e = slash;
      while (e > 0 && line[e - 1] == ' ') --e;
      std::size_t b = e;
      while (b > 0 && is_digit(line[b - 1])) --b;
      if (b < e) info.attributes["locations_per_sample"] = std::string(line.substr(b, e - b));
    }
  }
  if (number_after("eparation=", v)) {
    double s;
    if (detail::parse_double(v, s) && s > 0) info.separation_mm = s;
  }
}

/// Reads the header; the first data row is left in `first_row`.
void read_header(TextSource& src, SourceInfo& info, std::string_view& first_row) {
  info.format = Format::track;
  info.kind = DataKind::locations;
  info.paths = {src.path()};
  info.columns.assign(LocationBatch::column_names.begin(), LocationBatch::column_names.end());
  std::string_view line;
  while (src.next_line(line)) {
    if (looks_like_row(line)) {
      first_row = line;
      return;
    }
    header_line(line, info);
    info.header_text.append(line).push_back('\n');
  }
  throw InputError::in_file(src.path(),
                            "no location rows (t x y z error c6 c7 n_used) after the header");
}

class TrackTextReader final : public detail::TextTableReader<LocationBatch> {
 public:
  explicit TrackTextReader(const std::filesystem::path& path) : TextTableReader(path) {
    std::string_view first;
    read_header(src_, info_, first);
    rows_.put_back(first);
  }

 private:
  bool parse_row(std::string_view line, LocationBatch& out) override {
    std::string_view f[kFields];
    const std::size_t n = split_row(line, f);
    const std::uint64_t no = src_.line_number();
    if (n != kFields) {
      if (rows_.truncated_last_row(n, kFields, counters_)) return false;
      throw InputError::at_line(
          src_.path(), no,
          fmt::format("expected 8 fields (t x y z error c6 c7 n_used), found {}{}", n,
                      n == 5 ? " (5 is a Birmingham LoR row: use --format birmingham)" : ""));
    }
    double v[kFields];
    for (std::size_t k = 0; k < kFields; ++k)
      if (!detail::parse_double(f[k], v[k]))
        detail::bad_number(src_.path(), no, kNames[k], f[k], false);
    detail::check_row(src_.path(), no, v, kNames, kFields, last_time_);
    if (v[7] < 0 || v[7] != std::floor(v[7]))
      throw InputError::at_line(src_.path(), no,
                                fmt::format("column n_used: {} is not a count", f[7]));
    // Columns 6 and 7 are 0 in every public file; their meaning is unknown, so they are not
    // delivered, but a file where they are not 0 says so in the counters.
    if (v[5] != 0.0 || v[6] != 0.0) counters_["rows: columns 6-7 not zero (not read)"] += 1;
    out.push_back({v[0], v[1], v[2], v[3], v[4], v[7]});
    return true;
  }
};

}  // namespace

std::unique_ptr<LocationReader> open_track_text(const std::filesystem::path& path) {
  return std::make_unique<TrackTextReader>(path);
}

SourceInfo probe_track_text(const std::filesystem::path& path) {
  return detail::probe_text_header(path, read_header);
}

namespace detail {

std::optional<Format> classify_separation_text(std::string_view head) {
  // The first line of numbers after the header tells LoR rows (5 or 7 columns) from
  // location rows (8 columns).
  std::size_t pos = 0;
  bool last_line_complete = true;
  while (pos < head.size()) {
    std::size_t end = head.find('\n', pos);
    last_line_complete = end != std::string_view::npos;
    if (!last_line_complete) end = head.size();
    std::string_view line = head.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    if (!last_line_complete) break;  // cut by the probe's buffer: not evidence
    if (looks_like_row(line)) return Format::track;
    std::string_view f[8];
    const std::size_t n = split_fields(line, ' ', f, 8);
    if (n == 5 || n == 7) {
      double v;
      bool numbers = true;
      for (std::size_t k = 0; k < n && numbers; ++k) numbers = parse_double(f[k], v);
      if (numbers) return Format::birmingham;
    }
  }
  return std::nullopt;
}

}  // namespace detail

}  // namespace peptflow::io
