// peptflow/reconstruct/cutpoints.hpp - the closest approach of two lines of response.
//
// A cutpoint is the midpoint of the shortest segment joining two lines: where two LoRs of
// one tracer "cross". This header has the exact (double) geometry for one pair; the
// multi-tracer reconstruction (multi.hpp) runs a vectorised single-precision version of
// the same formulas over all pairs of a sample, on coordinates centred on the sample.
//
// Units: mm, camera frame.
#pragma once

#include <Eigen/Core>

namespace peptflow::reconstruct {

/// The closest approach of two lines.
struct ClosestApproach {
  Eigen::Vector3d midpoint;  ///< midpoint of the shortest segment between the lines (mm)
  double distance = 0.0;     ///< length of that segment: the lines' distance (mm)
  double sin_angle = 0.0;    ///< |sin| of the angle between the lines, in [0, 1]
  bool parallel = false;     ///< true when sin_angle is below 1e-9: every point of the
                             ///< common band is as close; midpoint is then the midpoint of
                             ///< a1 and its foot on line b (finite, but arbitrary along it)
};

/// Closest approach of the line through a1, a2 and the line through b1, b2 (mm). Both
/// pairs of points must be distinct and finite (the caller checks: LoRs shorter than
/// MultiOptions::min_lor_length_mm are left out); the result is then always finite.
ClosestApproach closest_approach(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                                 const Eigen::Vector3d& b1, const Eigen::Vector3d& b2) noexcept;

}  // namespace peptflow::reconstruct
