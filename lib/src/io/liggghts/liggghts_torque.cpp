// Torque log of LIGGGHTS `fix ave/time` (scalar mode) and the shell power from it.
#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "io/text_source.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/liggghts.hpp"

namespace peptflow::io {

void TorqueReadOptions::validate() const {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s))
    throw OptionError("dt_s", fmt::format("must be the simulation time step > 0 s, got {}", dt_s));
  if (column.empty()) throw OptionError("column", "must name a column of the log");
}

TorqueSeries read_torque_log(const std::filesystem::path& path, const TorqueReadOptions& options) {
  options.validate();
  detail::TextSource src(path);
  constexpr std::size_t kMax = 256;
  std::array<std::string_view, kMax + 1> f;
  std::vector<std::string> names;
  std::size_t want = 0;  // field index of the column
  TorqueSeries out;
  out.column = options.column;
  std::uint64_t names_line = 0;
  std::int64_t last_step = std::numeric_limits<std::int64_t>::min();
  std::string_view line;
  while (src.next_line(line)) {
    if (detail::is_blank(line)) continue;
    std::size_t p = line.find_first_not_of(" \t");
    if (line[p] == '#') {
      if (!out.time_s.empty())
        throw InputError::at_line(src.path(), src.line_number(),
                                  "comment line after the data rows");
      // The last comment line before the data names the columns.
      const std::size_t n = detail::split_fields(line.substr(p + 1), ' ', f.data(), f.size());
      names.assign(f.begin(), f.begin() + static_cast<std::ptrdiff_t>(std::min(n, kMax)));
      names_line = src.line_number();
      continue;
    }
    if (out.time_s.empty()) {
      if (names.empty())
        throw InputError::at_line(
            src.path(), src.line_number(),
            "no '# TimeStep ...' comment line names the columns before the data");
      want = names.size();
      for (std::size_t j = 1; j < names.size(); ++j)
        if (names[j] == options.column) want = j;
      if (want == names.size()) {
        std::string all;
        for (const auto& n : names) all += (all.empty() ? "" : " ") + n;
        throw InputError::at_line(src.path(), names_line,
                                  fmt::format("no column '{}' (columns: {})", options.column, all));
      }
    }
    const std::size_t n = detail::split_fields(line, ' ', f.data(), names.size() + 1);
    if (n != names.size())
      throw InputError::at_line(src.path(), src.line_number(),
                                fmt::format("expected {} fields, found {}", names.size(), n));
    std::int64_t step = 0;
    auto [q, ec] = std::from_chars(f[0].data(), f[0].data() + f[0].size(), step);
    if (ec != std::errc() || q != f[0].data() + f[0].size())
      throw InputError::at_line(src.path(), src.line_number(),
                                fmt::format("timestep '{}' is not an integer", f[0].substr(0, 40)));
    if (step < last_step)
      throw InputError::at_line(
          src.path(), src.line_number(),
          fmt::format("timestep {} after {}: timesteps run backwards", step, last_step));
    last_step = step;
    double v = 0.0;
    const bool ok = detail::parse_double(f[want], v);
    if (!ok || !std::isfinite(v))
      detail::bad_number(src.path(), src.line_number(), names[want], f[want], ok);
    out.time_s.push_back(static_cast<double>(step - options.step_origin) * options.dt_s);
    out.torque_Nm.push_back(v);
  }
  if (out.time_s.empty()) throw InputError::in_file(src.path(), "holds no data rows");
  return out;
}

ShellPower shell_power(const TorqueSeries& torque, double omega_rad_s, double t_begin_s,
                       double t_end_s, double block_s) {
  if (!std::isfinite(omega_rad_s)) throw OptionError("omega_rad_s", "must be finite");
  if (!(t_end_s > t_begin_s))
    throw OptionError("t_end_s", fmt::format("window ({}, {}] s is empty", t_begin_s, t_end_s));
  if (!(block_s > 0.0) || !std::isfinite(block_s))
    throw OptionError("block_s", fmt::format("must be > 0 s, got {}", block_s));
  ShellPower r;
  double sum = 0.0;
  // Block b covers (t_begin + b * block, t_begin + (b + 1) * block]; only complete blocks count.
  const auto nblocks =
      static_cast<std::size_t>(std::floor((t_end_s - t_begin_s) / block_s * (1 + 1e-12)));
  std::vector<double> bsum(nblocks, 0.0);
  std::vector<std::size_t> bcount(nblocks, 0);
  for (std::size_t i = 0; i < torque.time_s.size(); ++i) {
    const double t = torque.time_s[i];
    if (!(t > t_begin_s && t <= t_end_s)) continue;
    sum += torque.torque_Nm[i];
    ++r.rows;
    const double u = (t - t_begin_s) / block_s;
    auto b = static_cast<std::size_t>(std::ceil(u - 1e-9));
    if (b > 0) --b;
    if (b < nblocks) {
      bsum[b] += torque.torque_Nm[i];
      ++bcount[b];
    }
  }
  if (r.rows == 0)
    throw Error(fmt::format("shell_power: no torque row in ({}, {}] s", t_begin_s, t_end_s));
  r.mean_torque_Nm = sum / static_cast<double>(r.rows);
  r.power_W = -r.mean_torque_Nm * omega_rad_s;
  std::vector<double> means;
  for (std::size_t b = 0; b < nblocks; ++b)
    if (bcount[b] > 0) means.push_back(bsum[b] / static_cast<double>(bcount[b]));
  r.blocks = means.size();
  if (r.blocks >= 2) {
    double m = 0.0;
    for (double x : means) m += x;
    m /= static_cast<double>(means.size());
    double ss = 0.0;
    for (double x : means) ss += (x - m) * (x - m);
    const double sd = std::sqrt(ss / static_cast<double>(means.size() - 1));
    r.stderr_W = std::abs(omega_rad_s) * sd / std::sqrt(static_cast<double>(means.size()));
  }
  return r;
}

}  // namespace peptflow::io
