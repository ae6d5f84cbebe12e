// peptflow/track/velocity.hpp - velocities from sliding local polynomial fits.
//
// For every location of every tracer, a polynomial of degree `degree` is fitted by least
// squares to the positions of the `window` nearest points of its trajectory against the
// REAL times (t_k - t_i) (no uniform spacing is assumed, unlike a textbook Savitzky-Golay
// filter); the velocity is the fit's linear coefficient at t_i. Times are centred on t_i
// and scaled to [-1, 1] before solving. At a trajectory's ends the window is shifted to
// stay inside it (never extrapolated past data), so end points use one-sided windows.
//
// Trajectories are split where consecutive times of a tracer differ by more than
// max_gap_ms: no window spans a gap. A piece with fewer than degree + 2 points has no
// velocity (a fit must have at least one residual degree of freedom): its rows are
// DROPPED from the output and counted in the summary. No NaN is ever written.
//
// Units: mm and ms in, velocity in mm/ms (= m/s).
#pragma once

#include <cstdint>
#include <string>

#include "peptflow/core/batch.hpp"

namespace peptflow::track {

struct VelocityOptions {
  /// Points per fit window (odd, >= 3, > degree + 1); used when window_ms == 0.
  int window = 11;
  /// If > 0: the window is the points within +-window_ms/2 of t_i (ms), shifted at the
  /// ends to keep that width; windows with fewer than degree + 2 points get no velocity.
  double window_ms = 0.0;
  /// With window_ms: a time window holding fewer than this many points (where the location
  /// rate is too low for window_ms) is widened to the min_points nearest points instead
  /// (counted in VelocitySummary::widened_rows). 0: no widening. Odd, >= degree + 2.
  int min_points = 0;
  /// Polynomial degree, 1..3.
  int degree = 2;
  /// Gaps longer than this split a trajectory (ms); > 0.
  double max_gap_ms = 50.0;
  /// Weight each point by 1 / error^2 (the location's error column) instead of equally.
  bool weight_by_error = false;

  /// Throws OptionError naming "window", "window_ms", "min_points", "degree" or "max_gap_ms".
  void validate() const;
};

struct VelocitySummary {
  std::uint64_t input_rows = 0;
  std::uint64_t rows_with_velocity = 0;
  std::uint64_t pieces = 0;                 ///< trajectory pieces after splitting at gaps
  std::uint64_t short_pieces = 0;           ///< pieces with fewer than degree + 2 points
  std::uint64_t dropped_short_rows = 0;     ///< their rows (no velocity, dropped)
  std::uint64_t dropped_singular_rows = 0;  ///< windows whose times cannot carry the fit
  std::uint64_t widened_rows = 0;           ///< time windows widened to min_points points
  double widened_span_ms = 0.0;             ///< sum of the widened windows' time spans (ms)
  std::string brief() const;
};

struct VelocityResult {
  /// Rows with a velocity, in input order, with extra columns vx, vy, vz (mm/ms) added
  /// (or overwritten) and all others kept.
  LocationBatch locations;
  VelocitySummary summary;
};

/// Computes velocities for `in`. Rows are grouped by the `tracer` column (all rows are
/// one tracer if there is none) and sorted by time within each tracer.
VelocityResult compute_velocities(const LocationBatch& in, const VelocityOptions& options);

}  // namespace peptflow::track
