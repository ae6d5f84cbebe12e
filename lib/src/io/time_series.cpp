// Time-series logs (torque, speed) of a mill's instruments (io/time_series.hpp).
#include "peptflow/io/time_series.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <numbers>

#include "peptflow/core/error.hpp"
#include "peptflow/io/liggghts.hpp"
#include "text_source.hpp"

namespace peptflow::io {

namespace {

using detail::TextSource;

std::string_view trim(std::string_view s) {
  while (!s.empty() &&
         (s.front() == ' ' || s.front() == '"' || s.front() == '\'' || s.front() == '\t'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '"' || s.back() == '\'' || s.back() == '\t'))
    s.remove_suffix(1);
  return s;
}

/// Reads a two-signal log: time and one value column, found by any of the given names.
TimeSeries read_log(const std::filesystem::path& path,
                    std::initializer_list<std::string_view> value_names,
                    std::string_view value_label, bool non_negative) {
  TextSource src(path);
  const std::string& p = src.path();
  std::string_view line;
  while (src.next_line(line) && detail::is_blank(line)) {
  }
  if (detail::is_blank(line)) throw InputError::in_file(p, "empty file: no header row");
  while (!line.empty() && (line.front() == '#' || line.front() == ' ' || line.front() == '\t'))
    line.remove_prefix(1);
  const char delim = line.find(',') != std::string_view::npos   ? ','
                     : line.find(';') != std::string_view::npos ? ';'
                                                                : ' ';
  constexpr std::size_t kMax = 64;
  std::array<std::string_view, kMax> f;
  const std::size_t nh = detail::split_fields(line, delim, f.data(), f.size());
  if (nh > kMax)
    throw InputError::at_line(p, src.line_number(), fmt::format("more than {} columns", kMax));
  std::optional<std::size_t> it, iv;
  for (std::size_t k = 0; k < nh; ++k) {
    const std::string_view name = trim(f[k]);
    double dummy;
    if (detail::parse_double(name, dummy))
      throw InputError::at_line(
          p, src.line_number(),
          fmt::format("the first row must be a header naming the columns (time_s, {}); "
                      "column {} is '{}'",
                      value_label, k + 1, excerpt(name)));
    for (std::string_view n : {"time_s", "t_s", "time", "t"})
      if (name == n) it = k;
    for (std::string_view n : value_names)
      if (name == n) iv = k;
  }
  if (!it) throw InputError::at_line(p, src.line_number(), "no time column (time_s) in the header");
  if (!iv)
    throw InputError::at_line(p, src.line_number(),
                              fmt::format("no {} column in the header", value_label));
  TimeSeries ts;
  ts.source = p;
  while (src.next_line(line)) {
    if (detail::is_blank(line)) continue;
    const std::size_t nf = detail::split_fields(line, delim, f.data(), f.size());
    const std::uint64_t ln = src.line_number();
    if (nf != nh)
      throw InputError::at_line(p, ln, fmt::format("{} fields, the header has {}", nf, nh));
    double t = 0.0, v = 0.0;
    const std::string_view ft = trim(f[*it]), fv = trim(f[*iv]);
    if (!detail::parse_double(ft, t) || !std::isfinite(t))
      detail::bad_number(p, ln, "time_s", ft, detail::parse_double(ft, t));
    if (!detail::parse_double(fv, v) || !std::isfinite(v))
      detail::bad_number(p, ln, value_label, fv, detail::parse_double(fv, v));
    if (!ts.t_s.empty() && !(t > ts.t_s.back()))
      throw InputError::at_line(
          p, ln, fmt::format("time must increase: {} s after {} s", t, ts.t_s.back()));
    if (non_negative && v < 0.0)
      throw InputError::at_line(p, ln, fmt::format("{} must be >= 0, got {}", value_label, v));
    ts.t_s.push_back(t);
    ts.value.push_back(v);
  }
  if (ts.t_s.size() < 2) throw InputError::in_file(p, "fewer than two samples");
  return ts;
}

}  // namespace

double TimeSeries::at(double t) const {
  if (t_s.empty() || t < t_s.front() || t > t_s.back())
    throw Error(fmt::format("{}: no sample covers t = {} s (the log spans {} to {} s)",
                            source.empty() ? std::string("log") : source, t,
                            t_s.empty() ? 0.0 : t_s.front(), t_s.empty() ? 0.0 : t_s.back()));
  const auto hi = std::upper_bound(t_s.begin(), t_s.end(), t);
  if (hi == t_s.end()) return value.back();
  const std::size_t j = static_cast<std::size_t>(hi - t_s.begin());
  const double u = (t - t_s[j - 1]) / (t_s[j] - t_s[j - 1]);
  return value[j - 1] + u * (value[j] - value[j - 1]);
}

TimeSeries read_torque_log(const std::filesystem::path& path) {
  return read_log(path, {"torque_Nm", "torque_nm", "torque"}, "torque_Nm", false);
}

TimeSeries read_speed_log(const std::filesystem::path& path) {
  return read_log(path, {"speed_rpm", "rpm", "speed"}, "speed_rpm", true);
}

bool is_liggghts_log(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char c = 0;
  while (in.get(c))
    if (c != ' ' && c != '\t' && c != '\r' && c != '\n') return c == '#';
  return false;
}

TimeSeries read_drive_torque_log(const std::filesystem::path& path,
                                 const TorqueReadOptions& liggghts) {
  if (!is_liggghts_log(path)) return read_torque_log(path);
  if (!(liggghts.dt_s > 0.0))
    throw OptionError("dt_s",
                      path.string() + " is a LIGGGHTS fix ave/time log: give its time step (s)");
  const TorqueSeries dem = read_torque_log(path, liggghts);
  TimeSeries ts;
  ts.source = path.string();
  ts.t_s = dem.time_s;
  ts.value.reserve(dem.torque_Nm.size());
  for (double v : dem.torque_Nm) ts.value.push_back(-v);
  return ts;
}

}  // namespace peptflow::io
