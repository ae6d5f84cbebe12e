// peptflow/power/measured.hpp - net mill power measured by the torque transducer and tachometer.
//
//   P_net(t) = 2 pi N(t) (T_loaded(t) - T_empty(t)) / 60     (W; N in rpm, T in N m)
//
// averaged over WHOLE revolutions only. Revolutions are counted by integrating the speed
// from the first torque sample, phi(t) = int N/60 dt; revolution k spans phi in [k, k+1);
// the partial revolution at the end is dropped. Between samples every signal is linear
// in time (trapezoidal rule), and revolution boundaries falling between samples split the
// interval at the interpolated boundary time, so a piecewise-linear log is averaged
// exactly. The average is a time average (the integral of P over the whole revolutions
// divided by their duration).
//
// Standard error: the whole revolutions are grouped into B blocks of about
// `revolutions_per_block` consecutive revolutions (B = floor(K / revolutions_per_block);
// if that is below 2, one revolution per block); stderr = sd(block means) / sqrt(B).
// Fluctuations within a revolution (lifters, charge surging) are correlated, so single
// samples would give a too-small error; whole-revolution blocks do not.
//
// Logs: read by io::read_torque_log / io::read_speed_log (io/time_series.hpp).
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "peptflow/io/time_series.hpp"

namespace peptflow::power {

/// The logs are read by io (io/time_series.hpp): one reader for every time-series log.
using io::read_speed_log;
using io::read_torque_log;
using io::TimeSeries;

/// A constant or a logged signal (on the loaded torque log's time base).
struct Signal {
  std::optional<double> constant;  ///< used when set
  TimeSeries log;                  ///< used otherwise; must cover the torque log's time span
  static Signal of(double c) {
    Signal s;
    s.constant = c;
    return s;
  }
  static Signal of(TimeSeries ts) {
    Signal s;
    s.log = std::move(ts);
    return s;
  }
  double at(double t) const { return constant ? *constant : log.at(t); }
};

struct MeasuredOptions {
  std::size_t revolutions_per_block = 10;  ///< >= 1
  /// Standard error of a constant T_empty (N m), added in quadrature (times 2 pi N / 60).
  double empty_torque_stderr_nm = 0.0;
  /// Throws OptionError naming "measured.revolutions_per_block" /
  /// "measured.empty_torque_stderr_nm".
  void validate() const;
};

struct MeasuredPower {
  double net_power_w = 0.0;           ///< time average over whole revolutions
  double stderr_w = 0.0;              ///< block standard error (and T_empty's, in quadrature)
  double mean_net_torque_nm = 0.0;    ///< time average of T_loaded - T_empty, same span
  double net_torque_stderr_nm = 0.0;  ///< block standard error of that torque
  double mean_speed_rpm = 0.0;        ///< time average of N, same span
  std::size_t revolutions = 0;        ///< whole revolutions averaged
  std::size_t blocks = 0;
  double t_begin_s = 0.0, t_end_s = 0.0;   ///< span of the whole revolutions
  double dropped_s = 0.0;                  ///< the partial revolution left out at the end
  std::vector<double> revolution_power_w;  ///< mean P of each whole revolution
  std::vector<double> block_power_w;
};

/// Net power from a loaded-mill torque log, the speed (rpm) and the empty-mill torque.
/// For an empty-mill run logged separately, call measured_power(empty_log, speed,
/// Signal::of(0.0)) first: its mean_net_torque_nm and net_torque_stderr_nm are the
/// whole-revolution T_empty and its standard error, to pass as a constant and as
/// MeasuredOptions::empty_torque_stderr_nm.
/// Throws Error if the logs hold no whole revolution, span more than 10^7 revolutions, sample
/// fewer than 2 points per revolution (a time column in ms read as s), or the speed/empty
/// logs do not cover the torque log.
MeasuredPower measured_power(const TimeSeries& loaded_torque_nm, const Signal& speed_rpm,
                             const Signal& empty_torque_nm, const MeasuredOptions& options = {});

}  // namespace peptflow::power
