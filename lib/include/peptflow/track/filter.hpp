// peptflow/track/filter.hpp - drop locations by error, LoR count, time and field of view.
//
// The first stage of tracking: locations whose reconstruction is poor (large error, few
// LoRs used) or that lie outside the time range or the field of view are removed before
// linking, and each removal is counted by its reason.
//
// Units: times in ms, lengths in mm (camera frame).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include "peptflow/core/batch.hpp"

namespace peptflow::track {

/// What filter_locations keeps. Every bound defaults to "no limit".
struct FilterOptions {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  /// Largest accepted location error (mm, the reconstruction's RMS LoR distance); > 0.
  double max_error_mm = kInf;
  /// Smallest accepted number of LoRs used (n_used column); >= 0.
  double min_n_used = 0.0;
  /// Accepted time range [t_min_ms, t_max_ms] (ms); t_min_ms <= t_max_ms.
  double t_min_ms = -kInf;
  double t_max_ms = kInf;
  /// Field-of-view box (mm, camera frame), inclusive: fov_min[k] <= x_k <= fov_max[k].
  std::array<double, 3> fov_min{-kInf, -kInf, -kInf};
  std::array<double, 3> fov_max{kInf, kInf, kInf};

  /// Throws OptionError naming the offending option (max_error_mm, min_n_used, t_min_ms,
  /// fov_min, ...) for NaN, non-positive error limit or empty ranges.
  void validate() const;
};

/// Rows removed by filter_locations, by the first reason that applied (checked in the
/// order non-finite, error, n_used, time, field of view).
struct FilterSummary {
  std::uint64_t input_rows = 0;
  std::uint64_t kept_rows = 0;
  std::uint64_t dropped_nonfinite = 0;  ///< NaN/Inf in a core column
  std::uint64_t dropped_error = 0;      ///< error > max_error_mm
  std::uint64_t dropped_n_used = 0;     ///< n_used < min_n_used
  std::uint64_t dropped_time = 0;       ///< t outside [t_min_ms, t_max_ms]
  std::uint64_t dropped_fov = 0;        ///< outside the field-of-view box
  /// One line, e.g. "kept 9 of 10 rows (dropped: error 1)".
  std::string brief() const;
};

struct FilterResult {
  LocationBatch locations;  ///< the kept rows, in input order, with all extra columns
  FilterSummary summary;
};

/// Keeps the rows of `in` that pass every bound of `options` (validated first).
FilterResult filter_locations(const LocationBatch& in, const FilterOptions& options);

}  // namespace peptflow::track
