#include "peptflow/sim/camera.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "generator.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/ecat_options.hpp"

namespace peptflow::sim {

namespace {

void require_finite(double v, const char* name) {
  if (!std::isfinite(v)) throw OptionError(name, fmt::format("must be finite, not {}", v));
}

void require_positive(double v, const char* name) {
  require_finite(v, name);
  if (!(v > 0.0)) throw OptionError(name, fmt::format("must be > 0, not {}", v));
}

void require_fraction(double v, const char* name) {
  require_finite(v, name);
  if (v < 0.0 || v > 1.0) throw OptionError(name, fmt::format("must be in [0, 1], not {}", v));
}

/// Solid angle of the rectangle [x0, x1] x [y0, y1] of a plane at distance d > 0, the
/// coordinates relative to the foot of the perpendicular from the point.
double rectangle_solid_angle(double x0, double x1, double y0, double y1, double d) {
  // Corner function: solid angle of [0, x] x [0, y] (signed), Van Oosterom & Strackee.
  auto corner = [d](double x, double y) {
    return std::atan(x * y / (d * std::sqrt(x * x + y * y + d * d)));
  };
  return corner(x1, y1) - corner(x0, y1) - corner(x1, y0) + corner(x0, y0);
}

}  // namespace

const char* to_string(RateModel model) noexcept {
  return model == RateModel::constant ? "constant" : "geometric";
}

const char* to_string(CameraGeometry geometry) noexcept {
  return geometry == CameraGeometry::ring ? "ring" : "faces";
}

CameraGeometry camera_geometry_from_string(const char* name, const char* option) {
  const std::string n = name;
  if (n == "faces") return CameraGeometry::faces;
  if (n == "ring") return CameraGeometry::ring;
  throw OptionError(option, fmt::format("unknown camera geometry '{}' (faces, ring)", n));
}

double hrpp_ring_radius_mm() noexcept {
  const io::EcatOptions e;
  return e.ring_radius_mm + e.depth_of_interaction_mm;
}

double hrpp_ring_length_mm() noexcept {
  const io::EcatOptions e;
  return e.ring_spacing_mm * e.rings;
}

double hrpp_ring_fov_radius_mm() noexcept {
  // Detectors tang - N/2 apart (mod N) span the chord at R |sin(pi tang / N)| from the axis.
  const io::EcatOptions e;
  return hrpp_ring_radius_mm() * std::sin(std::numbers::pi * (e.bins / 2) / e.detectors_per_ring);
}

RateModel rate_model_from_string(const char* name, const char* option) {
  const std::string n = name;
  if (n == "geometric") return RateModel::geometric;
  if (n == "constant") return RateModel::constant;
  throw OptionError(option, fmt::format("unknown rate model '{}' (geometric, constant)", n));
}

void CameraOptions::validate() const {
  if (geometry != CameraGeometry::faces && geometry != CameraGeometry::ring)
    throw OptionError("geometry", "unknown camera geometry");
  require_finite(blur_fwhm_mm, "blur_fwhm_mm");
  if (blur_fwhm_mm < 0.0)
    throw OptionError("blur_fwhm_mm", fmt::format("must be >= 0, not {}", blur_fwhm_mm));
  if (geometry == CameraGeometry::ring) {
    require_positive(ring_radius_mm, "ring_radius_mm");
    require_positive(ring_length_mm, "ring_length_mm");
    require_positive(ring_fov_radius_mm, "ring_fov_radius_mm");
    if (ring_fov_radius_mm > ring_radius_mm)
      throw OptionError("ring_fov_radius_mm", fmt::format("{} mm exceeds the ring's radius ({} mm)",
                                                          ring_fov_radius_mm, ring_radius_mm));
    if (blur_fwhm_mm >= ring_length_mm)
      throw OptionError("blur_fwhm_mm", fmt::format("{} mm is not smaller than the ring's length "
                                                    "({} mm)",
                                                    blur_fwhm_mm, ring_length_mm));
  } else {
    require_positive(separation_mm, "separation_mm");
    require_positive(face_width_mm, "face_width_mm");
    require_positive(face_height_mm, "face_height_mm");
    if (blur_fwhm_mm >= std::min(face_width_mm, face_height_mm))
      throw OptionError("blur_fwhm_mm", fmt::format("{} mm is not smaller than the faces ({} x {} "
                                                    "mm)",
                                                    blur_fwhm_mm, face_width_mm, face_height_mm));
  }
  require_positive(lor_rate_per_s, "lor_rate_per_s");
  if (rate_model != RateModel::geometric && rate_model != RateModel::constant)
    throw OptionError("rate_model", "unknown rate model");
  require_fraction(scatter_fraction, "scatter_fraction");
  require_fraction(random_fraction, "random_fraction");
  if (scatter_fraction + random_fraction > 1.0)
    throw OptionError("scatter_fraction",
                      fmt::format("scatter_fraction + random_fraction = {} exceeds 1",
                                  scatter_fraction + random_fraction));
  require_positive(scatter_max_angle_deg, "scatter_max_angle_deg");
  if (scatter_max_angle_deg > 180.0)
    throw OptionError("scatter_max_angle_deg",
                      fmt::format("must be at most 180, not {}", scatter_max_angle_deg));
  require_finite(positron_range_mm, "positron_range_mm");
  if (positron_range_mm < 0.0)
    throw OptionError("positron_range_mm", fmt::format("must be >= 0, not {}", positron_range_mm));
}

bool CameraOptions::in_field_of_view(const Eigen::Vector3d& p) const noexcept {
  if (geometry == CameraGeometry::ring)
    return p.x() * p.x() + p.y() * p.y() < ring_radius_mm * ring_radius_mm &&
           std::abs(p.z()) < 0.5 * ring_length_mm;
  // Open box: on its boundary the acceptance is 0 (only lines parallel to that side).
  return p.x() > 0.0 && p.x() < face_width_mm && p.y() > 0.0 && p.y() < face_height_mm &&
         p.z() > 0.0 && p.z() < separation_mm;
}

std::string CameraOptions::field_of_view_text() const {
  if (geometry == CameraGeometry::ring)
    return fmt::format("x^2 + y^2 < {}^2, |z| < {} mm (ring)", ring_radius_mm,
                       0.5 * ring_length_mm);
  return fmt::format("(0, {}) x (0, {}) x (0, {}) mm", face_width_mm, face_height_mm,
                     separation_mm);
}

double CameraOptions::acceptance(const Eigen::Vector3d& p) const noexcept {
  if (geometry == CameraGeometry::ring) return detail::ring_acceptance(*this, p);
  const double z = p.z(), s = separation_mm;
  if (!(z > 0.0 && z < s)) return 0.0;
  // A line through p hits face 1 at (x1, y1) iff it hits the plane of face 2 at
  // x2 = px + (px - x1) k, y2 = py + (py - y1) k, k = (s - z) / z: face 1 maps to a
  // rectangle of that plane, and the accepted lines are those through its intersection
  // with face 2.
  const double k = (s - z) / z;
  const double ax0 = std::max(0.0, p.x() - (face_width_mm - p.x()) * k);
  const double ax1 = std::min(face_width_mm, p.x() + p.x() * k);
  const double ay0 = std::max(0.0, p.y() - (face_height_mm - p.y()) * k);
  const double ay1 = std::min(face_height_mm, p.y() + p.y() * k);
  if (!(ax1 > ax0 && ay1 > ay0)) return 0.0;
  const double omega =
      rectangle_solid_angle(ax0 - p.x(), ax1 - p.x(), ay0 - p.y(), ay1 - p.y(), s - z);
  // The photon going towards face 2 must lie in solid angle omega; it is either photon,
  // so the probability is 2 omega / (4 pi).
  return omega / (2.0 * std::numbers::pi);
}

}  // namespace peptflow::sim
