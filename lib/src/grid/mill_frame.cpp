// Mill frame construction; see mill_frame.hpp for the derivation of the signs.
#include "peptflow/grid/mill_frame.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>

#include "peptflow/core/error.hpp"

namespace peptflow::grid {

std::string_view to_string(Rotation r) noexcept { return r == Rotation::ccw ? "ccw" : "cw"; }

Rotation rotation_from_string(std::string_view text, const std::string& option) {
  if (text == "ccw" || text == "counterclockwise" || text == "anticlockwise") return Rotation::ccw;
  if (text == "cw" || text == "clockwise") return Rotation::cw;
  throw OptionError(option, fmt::format("'{}' is not a rotation sense (ccw or cw)", text));
}

namespace {
constexpr double kMaxMillDiameterMm = 20'000.0, kMaxMillLengthMm = 30'000.0;
constexpr double kMaxMillMm = 1e6;  // 1 km: no camera frame places a mill further away

void check_vector(const Eigen::Vector3d& v, const char* name) {
  if (!v.allFinite()) throw OptionError(name, "has a non-finite component");
  // |v| must be a finite, non-zero double: components of 1e300 overflow it (the frame
  // would silently become zero and every power 0 W), components of 1e-300 underflow it.
  const double n = v.norm();
  if (n == 0.0) throw OptionError(name, "is the zero vector (or its components underflow)");
  if (!std::isfinite(n))
    throw OptionError(name, fmt::format("is too long to normalise ({}, {}, {}): give a direction "
                                        "with components of order 1",
                                        v.x(), v.y(), v.z()));
}
}  // namespace

void MillGeometry::validate() const {
  if (!centre.allFinite()) throw OptionError("mill.centre", "has a non-finite component");
  if (centre.cwiseAbs().maxCoeff() > kMaxMillMm)
    throw OptionError("mill.centre",
                      fmt::format("({}, {}, {}) mm is more than {} km from the camera's origin",
                                  centre.x(), centre.y(), centre.z(), kMaxMillMm / 1e6));
  check_vector(axis, "mill.axis");
  check_vector(up, "mill.up");
  const double c = std::abs(axis.normalized().dot(up.normalized()));
  // sin(angle) < 1e-6: the vertical has no usable component across the axis.
  if (std::sqrt(std::max(0.0, 1.0 - c * c)) < 1e-6)
    throw OptionError("mill.up", "is parallel to the mill axis; give the upward vertical");
  if (!std::isfinite(diameter_mm) || diameter_mm <= 0.0)
    throw OptionError("mill.diameter_mm", fmt::format("must be > 0 mm, got {}", diameter_mm));
  if (!std::isfinite(length_mm) || length_mm <= 0.0)
    throw OptionError("mill.length_mm", fmt::format("must be > 0 mm, got {}", length_mm));
  // The largest tumbling mills built are some 12 m across and 15 m long: a larger value is
  // a unit error (m read as mm would be far smaller; um as mm this large).
  if (diameter_mm > kMaxMillDiameterMm)
    throw OptionError("mill.diameter_mm",
                      fmt::format("{} mm is larger than any mill ({} m at most): is it in mm?",
                                  diameter_mm, kMaxMillDiameterMm / 1000));
  if (length_mm > kMaxMillLengthMm)
    throw OptionError("mill.length_mm",
                      fmt::format("{} mm is longer than any mill ({} m at most): is it in mm?",
                                  length_mm, kMaxMillLengthMm / 1000));
}

MillFrame::MillFrame(const MillGeometry& geometry) : geometry_(geometry) {
  geometry_.validate();
  const Eigen::Vector3d a = geometry_.axis.normalized();
  // Gram-Schmidt: keep only the part of `up` across the axis (a tilted mill's vertical).
  const Eigen::Vector3d y = (geometry_.up - geometry_.up.dot(a) * a).normalized();
  const double s = geometry_.rotation == Rotation::ccw ? 1.0 : -1.0;
  const Eigen::Vector3d x = s * y.cross(a);  // the side where the shell moves upwards
  const Eigen::Vector3d z = x.cross(y);      // = s a
  rot_.row(0) = x.transpose();
  rot_.row(1) = y.transpose();
  rot_.row(2) = z.transpose();
}

Eigen::Vector3d MillFrame::to_mill(const Eigen::Vector3d& p) const {
  return rot_ * (p - geometry_.centre);
}
Eigen::Vector3d MillFrame::velocity_to_mill(const Eigen::Vector3d& v) const { return rot_ * v; }
Eigen::Vector3d MillFrame::to_camera(const Eigen::Vector3d& p) const {
  return rot_.transpose() * p + geometry_.centre;
}
Eigen::Vector3d MillFrame::velocity_to_camera(const Eigen::Vector3d& v) const {
  return rot_.transpose() * v;
}

double MillFrame::axis_tilt_rad() const noexcept {
  const Eigen::Vector3d a = geometry_.axis.normalized(), u = geometry_.up.normalized();
  // atan2 of the along-axis and across-axis parts of up: accurate at every tilt.
  return std::atan2(std::abs(a.dot(u)), (u - a.dot(u) * a).norm());
}

void MillFrame::to_mill(LocationBatch& batch) const {
  ExtraColumn* vx = batch.find_extra("vx");
  ExtraColumn* vy = batch.find_extra("vy");
  ExtraColumn* vz = batch.find_extra("vz");
  const int nv = (vx ? 1 : 0) + (vy ? 1 : 0) + (vz ? 1 : 0);
  if (nv != 0 && nv != 3)
    throw Error("mill frame: a location batch has only some of the velocity columns vx, vy, vz");
  const std::size_t n = batch.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(batch(i, LocationBatch::x), batch(i, LocationBatch::y),
                            batch(i, LocationBatch::z));
    const Eigen::Vector3d q = to_mill(p);
    batch(i, LocationBatch::x) = q.x();
    batch(i, LocationBatch::y) = q.y();
    batch(i, LocationBatch::z) = q.z();
    if (nv == 3) {
      const Eigen::Vector3d v(vx->values[i], vy->values[i], vz->values[i]);
      const Eigen::Vector3d w = rot_ * v;
      vx->values[i] = w.x();
      vy->values[i] = w.y();
      vz->values[i] = w.z();
    }
  }
}

LocationBatch MillFrame::transformed(const LocationBatch& batch) const {
  LocationBatch out = batch;
  to_mill(out);
  return out;
}

}  // namespace peptflow::grid
