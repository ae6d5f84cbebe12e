// peptflow/track/circle.hpp - fit a circle and an angular speed to a trajectory.
//
// For tracers on circular paths (a rotating test rig, a calibration turntable): the plane
// of best fit (least squares, through the centroid), the circle in that plane (algebraic
// fit refined by Gauss-Newton on the geometric distances), and the angular speed from a
// least-squares line through the unwrapped phase against time, with its standard error
// from the phase residuals (which assumes independent location errors).
//
// Units: mm and ms in; angular speed in rad/ms (and rpm for convenience).
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "peptflow/core/batch.hpp"

namespace peptflow::track {

struct CircleFit {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< mm, camera frame
  /// Unit normal of the circle's plane, oriented so that its largest |component| is
  /// positive; the rotation sense is right-handed about it.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double radius_mm = 0.0;
  double rms_radial_mm = 0.0;     ///< RMS in-plane distance from the circle
  double rms_plane_mm = 0.0;      ///< RMS distance from the plane
  double omega_rad_per_ms = 0.0;  ///< signed, right-handed about `normal`
  double omega_se_rad_per_ms = 0.0;
  double rms_phase_rad = 0.0;  ///< RMS residual of the phase line
  std::size_t points = 0;
  /// Angular speed in revolutions per minute (signed) and its standard error.
  double rpm() const noexcept;
  double rpm_se() const noexcept;
};

/// Fits a circle to the points (t, x, y, z) of `trajectory` (one tracer, any order; rows
/// are sorted by time for the phase). Consecutive points must be less than half a turn
/// apart for the phase to unwrap. Throws OptionError("trajectory") for fewer than 5 points
/// or degenerate (collinear) data.
CircleFit fit_circle(const LocationBatch& trajectory);

/// The rows of `in` whose `tracer` column equals `tracer` (all rows if there is no such
/// column and tracer == 1).
LocationBatch select_tracer(const LocationBatch& in, int tracer);

}  // namespace peptflow::track
