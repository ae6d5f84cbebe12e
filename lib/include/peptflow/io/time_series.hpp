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

struct TorqueReadOptions;  // io/liggghts.hpp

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

/// True if `path` starts (after blanks) with a '#' comment: a LIGGGHTS `fix ave/time` log
/// (as scripts/dem writes torque.txt), not a CSV with a header row.
bool is_liggghts_log(const std::filesystem::path& path);

/// The one entry point for a mill's torque log of either kind, as the torque the drive
/// supplies (N m): a CSV (time_s, torque_Nm) as it is; a LIGGGHTS `fix ave/time` log
/// (io/liggghts.hpp) read with `liggghts` and negated, since its column is the charge's
/// torque on the shell (P = -T omega). A LIGGGHTS log needs liggghts.dt_s > 0 (OptionError
/// "dt_s" naming the file otherwise); a CSV ignores `liggghts`.
TimeSeries read_drive_torque_log(const std::filesystem::path& path,
                                 const TorqueReadOptions& liggghts);

}  // namespace peptflow::io
