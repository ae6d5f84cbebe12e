// peptflow/io/time_series.hpp - time-series logs of a mill's instruments: torque and speed.
//
// Logs: CSV (comma, semicolon or blank separated) with a header row naming the columns:
// time `time_s` (also `t_s`, `time`, `t`), torque `torque_Nm` (also `torque_nm`,
// `torque`), speed `speed_rpm` (also `rpm`, `speed`). Other columns are ignored. Times
// must increase strictly; every value must be a finite number. Errors name the file and
// line.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace peptflow::io {

/// A sampled signal: times (s) and values (N m or rpm).
struct TimeSeries {
  std::vector<double> t_s;
  std::vector<double> value;
  std::string source;  ///< file it came from (for messages), may be empty
  /// Linear interpolation at `t` (s); throws Error if t is outside [t_s.front(), t_s.back()].
  double at(double t) const;
};

/// Reads a torque log (time_s, torque_Nm). Throws IoError / InputError (file and line).
TimeSeries read_torque_log(const std::filesystem::path& path);
/// Reads a speed log (time_s, speed_rpm). Speeds must be >= 0.
TimeSeries read_speed_log(const std::filesystem::path& path);

}  // namespace peptflow::io
