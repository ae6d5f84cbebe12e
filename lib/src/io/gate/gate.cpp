// GATE ASCII coincidences (see peptflow/io/gate.hpp and docs/formats-gate.md).
#include "peptflow/io/gate.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <vector>

#include "../text_source.hpp"
#include "peptflow/core/error.hpp"

namespace peptflow::io {

namespace {

using detail::TextSource;

/// Columns of the masked form (time and global position of each single).
constexpr std::size_t kMasked = 8;
/// Fewest columns of the full form: 17 per single with no volume id at all.
constexpr std::size_t kFullMin = 34;
/// Most columns accepted (GATE's systems have at most a handful of volume-id levels).
constexpr std::size_t kMaxColumns = 128;
constexpr double kMsPerS = 1000.0;
constexpr std::string_view kNames[7] = {"t1", "x1", "y1", "z1", "x2", "y2", "z2"};
/// The extra column of every row: t2 - t1 in ms.
constexpr std::string_view kTofColumn = "tof_dt";

bool width_is_gate(std::size_t n) { return n == kMasked || (n >= kFullMin && n % 2 == 0); }

/// Where a single's time and position are in a row of `n` columns (0-based, half `h`).
struct Columns {
  std::size_t t[2], x[2];
};
Columns columns_of(std::size_t n) {
  if (n == kMasked) return {{0, 4}, {1, 5}};
  const std::size_t half = n / 2;
  return {{6, half + 6}, {8, half + 8}};
}

class GateReader final : public detail::TextTableReader<LorBatch> {
 public:
  GateReader(const std::filesystem::path& path, const GateAxes& axes)
      : TextTableReader(path), axes_(axes), fields_(kMaxColumns + 1) {
    std::string_view line;
    while (src_.next_line(line) && detail::is_blank(line)) {
    }
    if (detail::is_blank(line))
      throw InputError::in_file(src_.path(), "no GATE coincidence rows (the file is blank)");
    width_ = detail::split_fields(line, ' ', fields_.data(), fields_.size());
    if (!width_is_gate(width_))
      throw InputError::at_line(
          src_.path(), src_.line_number(),
          fmt::format("{} columns: GATE coincidences have 8 (the mask t x y z per single) or "
                      "the full form (an even number, at least {})",
                      width_, kFullMin));
    cols_ = columns_of(width_);
    info_.format = Format::gate;
    info_.kind = DataKind::lors;
    info_.paths = {path};
    info_.columns.assign(LorBatch::column_names.begin(), LorBatch::column_names.end());
    info_.columns.emplace_back(kTofColumn);
    info_.attributes["gate_columns"] = std::to_string(width_);
    info_.attributes["gate_axes"] = to_string(axes_);
    rows_.put_back(line);
  }

 private:
  bool parse_row(std::string_view line, LorBatch& out) override {
    const std::size_t n = detail::split_fields(line, ' ', fields_.data(), fields_.size());
    const std::uint64_t no = src_.line_number();
    if (n != width_) {
      if (rows_.truncated_last_row(n, width_, counters_)) return false;
      throw InputError::at_line(src_.path(), no,
                                fmt::format("{} columns, but the first row has {}", n, width_));
    }
    double v[7];  // t1, then the two positions in GATE axes
    double t2 = 0;
    const std::size_t where[7] = {cols_.t[0], cols_.x[0],     cols_.x[0] + 1, cols_.x[0] + 2,
                                  cols_.x[1], cols_.x[1] + 1, cols_.x[1] + 2};
    for (int k = 0; k < 7; ++k)
      if (!detail::parse_double(fields_[where[k]], v[k]))
        detail::bad_number(src_.path(), no, kNames[k], fields_[where[k]], false);
    if (!detail::parse_double(fields_[cols_.t[1]], t2) || !std::isfinite(t2))
      detail::bad_number(src_.path(), no, "t2", fields_[cols_.t[1]], false);
    // The singles' time difference, before t1 becomes ms (both in s, so it is exact to the
    // digits written: 24 of them in GATE's ASCII output).
    const double tof_dt = (t2 - v[0]) * kMsPerS;
    if (!std::isfinite(tof_dt))  // finite times whose difference in ms overflows
      throw InputError::at_line(src_.path(), no,
                                fmt::format("t2 - t1 = {} - {} s is beyond the range of a "
                                            "double in ms",
                                            t2, v[0]));
    v[0] *= kMsPerS;
    detail::check_row(src_.path(), no, v, kNames, 7, last_time_);
    std::array<double, 7> row{};
    row[0] = v[0];
    for (int k = 0; k < 3; ++k) {
      row[1 + k] = axes_.sign[k] * v[1 + axes_.axis[k]];
      row[4 + k] = axes_.sign[k] * v[4 + axes_.axis[k]];
    }
    // GATE's second single can come before the first by a few ns (the pair is not ordered
    // by time); the first single's time is the row's time, the difference is its tof_dt
    // (t2 - t1, what time-of-flight reconstruction reads: reconstruct/tof.hpp).
    if (out.empty() && (out.extras().size() != 1 || out.extras()[0].name != kTofColumn)) {
      out.extras().clear();  // a batch reused from another reader
      out.add_extra(std::string(kTofColumn));
    }
    out.push_back(row, tof_dt);
    return true;
  }

  GateAxes axes_;
  std::vector<std::string_view> fields_;
  std::size_t width_ = 0;
  Columns cols_{};
};

}  // namespace

GateAxes gate_axes_from_string(std::string_view text, std::string_view option) {
  GateAxes a;
  bool seen[3] = {false, false, false};
  std::size_t k = 0;
  auto bad = [&](const std::string& why) {
    return OptionError(std::string(option),
                       fmt::format("'{}': {} (expected three of x, y, z, each once, optionally "
                                   "signed, camera x first: e.g. xyz, yzx, -yzx)",
                                   text, why));
  };
  for (std::size_t p = 0; p < text.size(); ++p) {
    double sign = 1;
    if (text[p] == '+' || text[p] == '-') {
      sign = text[p] == '-' ? -1 : 1;
      if (++p >= text.size()) throw bad("a sign without an axis");
    }
    const char c = text[p];
    if (c < 'x' || c > 'z') throw bad(fmt::format("'{}' is not an axis", c));
    const int axis = c - 'x';
    if (seen[axis]) throw bad(fmt::format("{} is given twice", c));
    if (k >= 3) throw bad("more than three axes");
    seen[axis] = true;
    a.axis[k] = axis;
    a.sign[k] = sign;
    ++k;
  }
  if (k != 3) throw bad("fewer than three axes");
  return a;
}

std::string to_string(const GateAxes& axes) {
  std::string s;
  for (int k = 0; k < 3; ++k) {
    if (axes.sign[k] < 0) s += '-';
    s += static_cast<char>('x' + axes.axis[k]);
  }
  return s;
}

std::unique_ptr<LorReader> open_gate(const std::filesystem::path& path, const GateAxes& axes) {
  return std::make_unique<GateReader>(path, axes);
}

SourceInfo probe_gate(const std::filesystem::path& path, const GateAxes& axes) {
  return GateReader(path, axes).info();
}

bool looks_like_gate_row(std::string_view first_line) {
  if (first_line.find(',') != std::string_view::npos) return false;
  std::string_view f[kMaxColumns + 1];
  const std::size_t n = detail::split_fields(first_line, ' ', f, kMaxColumns + 1);
  if (n > kMaxColumns || !width_is_gate(n)) return false;
  double v;
  for (std::size_t k = 0; k < n; ++k)
    if (!detail::parse_double(f[k], v)) return false;
  return true;
}

}  // namespace peptflow::io
