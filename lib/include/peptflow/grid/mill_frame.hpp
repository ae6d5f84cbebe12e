// peptflow/grid/mill_frame.hpp - the mill frame: camera coordinates -> mill coordinates.
//
// The user describes the mill in camera coordinates (mm): a point on the axis, the axis
// direction, the upward vertical, the inner diameter and length, and the sense of rotation.
// The mill frame is right-handed and built so that everything downstream is the same for
// both senses of rotation:
//
//   Y = the upward vertical, orthogonalised against the axis (up - (up.a) a, normalised);
//   X = horizontal in the transverse plane, positive on the side where the charge RISES,
//       i.e. where the shell moves upwards;
//   Z = X x Y, along the axis; Z = 0 at `centre`.
//
// Derivation. Let a be the unit axis, s = +1 for Rotation::ccw (shell angular velocity
// +Omega a, right-hand rule) and s = -1 for Rotation::cw (-Omega a). The shell velocity at a
// point R e of the shell (e a unit vector perpendicular to a) is s Omega R (a x e); its
// upward component is s Omega R (a x e).Y = s Omega R e.(Y x a), largest for e = s (Y x a).
// Hence X = s (Y x a), and Z = X x Y = s (Y x a) x Y = s a. So Z is +axis for ccw and
// -axis for cw: in the mill frame the shell ALWAYS turns counter-clockwise about +Z (from
// +X towards +Y) with angular velocity +Omega, the shell at the bottom (Y = -R) moves towards
// +X, and the charge's centre of mass sits at X > 0.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "peptflow/core/batch.hpp"

namespace peptflow::grid {

/// Sense of the shell's rotation about the user's axis direction (right-hand rule).
enum class Rotation {
  ccw,  ///< shell angular velocity along +axis
  cw,   ///< shell angular velocity along -axis
};

/// "ccw" / "cw".
std::string_view to_string(Rotation r) noexcept;
/// Parses "ccw" or "cw" (also "counterclockwise", "clockwise"); throws OptionError
/// naming `option` otherwise.
Rotation rotation_from_string(std::string_view text, const std::string& option = "rotation");

/// The mill as the user describes it, in camera coordinates.
struct MillGeometry {
  Eigen::Vector3d centre{0.0, 0.0, 0.0};  ///< a point on the axis (mm, camera frame); Z = 0 here
  Eigen::Vector3d axis{0.0, 0.0, 1.0};    ///< axis direction (any length > 0)
  Eigen::Vector3d up{0.0, 1.0, 0.0};  ///< upward vertical (any length > 0, not parallel to axis)
  double diameter_mm = 0.0;           ///< inner shell diameter (mm), > 0
  double length_mm = 0.0;             ///< inner length along the axis (mm), > 0
  Rotation rotation = Rotation::ccw;

  /// Throws OptionError naming the member ("mill.axis", "mill.up", "mill.diameter_mm", ...)
  /// if a value is non-finite, zero, negative, or `up` is within 1e-6 rad of parallel to
  /// `axis`.
  void validate() const;
  double radius_mm() const noexcept { return 0.5 * diameter_mm; }
};

/// Camera -> mill transformation: p_mill = R (p_cam - centre), v_mill = R v_cam.
class MillFrame {
 public:
  /// Validates `geometry` and builds the frame (see the header comment for the axes).
  explicit MillFrame(const MillGeometry& geometry);

  const MillGeometry& geometry() const noexcept { return geometry_; }
  /// Rows are the mill axes X, Y, Z expressed in camera coordinates.
  const Eigen::Matrix3d& rotation() const noexcept { return rot_; }
  Eigen::Vector3d x_axis() const { return rot_.row(0).transpose(); }
  Eigen::Vector3d y_axis() const { return rot_.row(1).transpose(); }
  Eigen::Vector3d z_axis() const { return rot_.row(2).transpose(); }
  /// Tilt of the axis from the horizontal (rad, [0, pi/2)): asin(|a.u| / (|a| |u|)). Only
  /// gravity's component across the axis, g cos(tilt), turns the charge
  /// (power::PowerOptions::axis_tilt_rad).
  double axis_tilt_rad() const noexcept;

  /// A camera-frame position (mm) in mill coordinates (mm).
  Eigen::Vector3d to_mill(const Eigen::Vector3d& p_camera) const;
  /// A camera-frame velocity (any unit) in mill coordinates (same unit).
  Eigen::Vector3d velocity_to_mill(const Eigen::Vector3d& v_camera) const;
  /// Mill-frame position (mm) back to camera coordinates (mm).
  Eigen::Vector3d to_camera(const Eigen::Vector3d& p_mill) const;
  Eigen::Vector3d velocity_to_camera(const Eigen::Vector3d& v_mill) const;

  /// Transforms a whole batch in place: x, y, z and, if present, the extra columns
  /// vx, vy, vz (all three must be present, or none). `error`, `t` and the other columns
  /// are unchanged (the error is a distance, invariant under the rigid transformation).
  /// Throws Error if only some of vx, vy, vz exist.
  void to_mill(LocationBatch& batch) const;
  /// A transformed copy.
  LocationBatch transformed(const LocationBatch& batch) const;

 private:
  MillGeometry geometry_;
  Eigen::Matrix3d rot_;
};

}  // namespace peptflow::grid
