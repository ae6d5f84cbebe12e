// A DEM run's shell power from its torque log (power/shell_power.hpp).
#include "peptflow/power/shell_power.hpp"

#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/power/estimators.hpp"

namespace peptflow::power {

ShellPower shell_power(const io::TorqueSeries& torque, double omega_rad_s, double t_begin_s,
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
  r.stderr_W = std::abs(omega_rad_s) * block_stderr(means);
  return r;
}

}  // namespace peptflow::power
