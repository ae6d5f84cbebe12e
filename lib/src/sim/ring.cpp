// The ring camera of the simulator (CameraGeometry::ring): emission, scatter, randoms,
// blur and the acceptance. Frame and physics: camera.hpp.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "generator.hpp"

namespace peptflow::sim::detail {

bool Generator::ring_forward(const Eigen::Vector3d& from, const Eigen::Vector3d& d,
                             Eigen::Vector3d& hit) const noexcept {
  // |from_xy + s d_xy| = R for the root s > 0 (from is inside: c < 0).
  const double a = d.x() * d.x() + d.y() * d.y();
  const double c = from.x() * from.x() + from.y() * from.y() - m_.radius * m_.radius;
  if (!(a > 1e-300) || !(c < 0.0)) return false;
  const double b = from.x() * d.x() + from.y() * d.y();
  const double s = (-b + std::sqrt(b * b - a * c)) / a;
  hit = from + s * d;
  return std::abs(hit.z()) <= m_.half_length;
}

bool Generator::in_fan(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const noexcept {
  // Distance of the line's transverse projection from the axis: |a x b| / |b - a| (2-D).
  const double cross = a.x() * b.y() - a.y() * b.x();
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  const double len2 = dx * dx + dy * dy;
  return len2 > 0.0 && cross * cross <= m_.fov_radius * m_.fov_radius * len2;
}

Eigen::Vector3d Generator::ring_blur(const Eigen::Vector3d& hit) {
  if (m_.sigma == 0.0) return hit;
  // Along the tangent, then back onto the cylinder along the radius.
  const double e = m_.sigma * rng.normal() / m_.radius;
  const double x = hit.x() - e * hit.y(), y = hit.y() + e * hit.x();
  const double scale = m_.radius / std::hypot(x, y);
  // Along z, truncated to the ring (its crystals are all there is).
  double z;
  do {
    z = hit.z() + m_.sigma * rng.normal();
  } while (!(std::abs(z) <= m_.half_length));
  return {x * scale, y * scale, z};
}

void Generator::ring_random(Row& row) {
  // Two unrelated photons, uniform on the cylinder, until their line is in the fan.
  Eigen::Vector3d a, b;
  do {
    double c, s;
    rng.unit_circle(c, s);
    a = {m_.radius * c, m_.radius * s, m_.half_length * (2.0 * rng.uniform() - 1.0)};
    rng.unit_circle(c, s);
    b = {m_.radius * c, m_.radius * s, m_.half_length * (2.0 * rng.uniform() - 1.0)};
  } while (!in_fan(a, b));
  for (int i = 0; i < 3; ++i) row.v[1 + i] = a[i], row.v[4 + i] = b[i];
}

Outcome Generator::ring_pair(const Eigen::Vector3d& p, std::size_t k, Row& row) {
  Rng& g = rng;
  // Line direction uniform on the sphere: the photon along +d gives endpoint 2, its
  // partner along -d endpoint 1. Geometric rate model: one draw, a miss is a lost
  // emission; constant model: redraw until both photons hit and the line is in the fan.
  Eigen::Vector3d d, h1, h2;
  for (int draw = 0;; ++draw) {
    if (draw == kMaxDirectionDraws) return Outcome::lost;
    const double uz = 2.0 * g.uniform() - 1.0;
    const double ur = std::sqrt(std::max(0.0, 1.0 - uz * uz));
    double cp, sp;
    g.unit_circle(cp, sp);
    d = {ur * cp, ur * sp, uz};
    if (ring_forward(p, d, h2) && ring_forward(p, -d, h1) && in_fan(h1, h2)) break;
    if (!m_.constant_rate) return Outcome::lost;
  }
  row.origin = static_cast<double>(k + 1);
  if (m_.scatter_given_hit > 0.0 && g.uniform() < m_.scatter_given_hit) {
    // One photon (either, with probability 1/2) scatters once on its way to the ring, at
    // a point uniform along its path; the new line must still be in the fan.
    const bool second = g.uniform() < 0.5;
    const Eigen::Vector3d& target = second ? h2 : h1;
    const Eigen::Vector3d& other = second ? h1 : h2;
    const Eigen::Vector3d dir = second ? d : Eigen::Vector3d(-d);
    Eigen::Vector3d hit;
    bool ok = false;
    for (int attempt = 0; attempt < 1000 && !ok; ++attempt) {
      const Eigen::Vector3d at = p + g.uniform() * (target - p);
      ok = ring_forward(at, deflect(dir), hit) && in_fan(other, hit);
    }
    if (!ok) return Outcome::retry;  // practically never
    (second ? h2 : h1) = hit;
    row.origin = -static_cast<double>(k + 1);
  }
  h1 = ring_blur(h1);
  h2 = ring_blur(h2);
  for (int i = 0; i < 3; ++i) row.v[1 + i] = h1[i], row.v[4 + i] = h2[i];
  return Outcome::recorded;
}

double ring_acceptance(const CameraOptions& cam, const Eigen::Vector3d& p) noexcept {
  if (!cam.in_field_of_view(p)) return 0.0;
  const double r = cam.ring_radius_mm, h = 0.5 * cam.ring_length_mm, f = cam.ring_fov_radius_mm;
  const double c = p.x() * p.x() + p.y() * p.y() - r * r;  // < 0 inside
  // Over the transverse direction e = (cos phi, sin phi) (midpoint rule, periodic): the
  // photon along e reaches the cylinder after a transverse distance a+, its partner a-;
  // with t = dz / |d_xy| both stay within |z| <= h for t in [t_lo, t_hi], i.e. for
  // u_z = t / sqrt(1 + t^2) in an interval of probability (u(t_hi) - u(t_lo)) / 2.
  constexpr int kSteps = 2048;
  auto u = [](double t) { return t / std::sqrt(1.0 + t * t); };
  double sum = 0.0;
  for (int i = 0; i < kSteps; ++i) {
    const double phi = 2.0 * std::numbers::pi * (i + 0.5) / kSteps;
    const double ex = std::cos(phi), ey = std::sin(phi);
    if (std::abs(p.x() * ey - p.y() * ex) > f) continue;  // outside the fan
    const double b = p.x() * ex + p.y() * ey;
    const double q = std::sqrt(b * b - c);
    const double a_plus = q - b, a_minus = q + b;
    const double t_hi = std::min((h - p.z()) / a_plus, (h + p.z()) / a_minus);
    const double t_lo = std::max(-(h + p.z()) / a_plus, -(h - p.z()) / a_minus);
    if (t_hi > t_lo) sum += 0.5 * (u(t_hi) - u(t_lo));
  }
  return sum / kSteps;
}

}  // namespace peptflow::sim::detail
