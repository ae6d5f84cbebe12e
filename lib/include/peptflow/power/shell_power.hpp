// peptflow/power/shell_power.hpp - a DEM run's shell power from its torque log.
#pragma once

#include <cstddef>

#include "peptflow/io/liggghts.hpp"

namespace peptflow::power {

/// Mean shell power over a time window, with a block-average standard error.
struct ShellPower {
  double power_W = 0.0;         ///< -mean(T) * omega
  double stderr_W = 0.0;        ///< standard error from block means (0 if fewer than 2 blocks)
  double mean_torque_Nm = 0.0;  ///< mean T over the rows used
  std::size_t rows = 0;         ///< rows with t_begin_s < t <= t_end_s
  std::size_t blocks = 0;       ///< complete blocks used for the standard error
};

/// Shell power from the charge's torque on the shell about the rotation axis, sign
/// convention P = -T * omega (omega in rad/s, positive about the same axis as T): the charge
/// resists the turning shell, so P > 0 for a mill doing work. Rows with
/// t_begin_s < t <= t_end_s are used; the standard error is that of the mean of consecutive
/// blocks of block_s seconds (blocks longer than the torque's correlation time give an honest
/// error). Throws OptionError for a bad window or block, Error if no row falls in the window.
ShellPower shell_power(const io::TorqueSeries& torque, double omega_rad_s, double t_begin_s,
                       double t_end_s, double block_s);

}  // namespace peptflow::power
