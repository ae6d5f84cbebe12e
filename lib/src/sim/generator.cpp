// The simulator's candidate generator: tracer motion, emission, and the two-face geometry
// (the ring's is in ring.cpp). Physics: camera.hpp.
#include "generator.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace peptflow::sim::detail {

std::vector<Motor> make_motors(const Scene& scene) {
  std::vector<Motor> motors;
  for (const auto& tr : scene.tracers) {
    Motor mo;
    if (const auto* st = std::get_if<StaticPoint>(&tr.motion)) {
      mo.kind = 0;
      mo.point = st->position;
    } else if (const auto* c = std::get_if<Circle>(&tr.motion)) {
      mo.kind = 1;
      mo.point = c->centre;
      circle_basis(*c, mo.e1, mo.e2);
      mo.radius = c->radius_mm;
      mo.omega = 2.0 * std::numbers::pi * c->rev_per_s / 1000.0;
      mo.phase = c->phase_rad;
    } else {
      mo.kind = 2;
      mo.trajectory = &std::get<Trajectory>(tr.motion);
    }
    motors.push_back(mo);
  }
  return motors;
}

Model make_model(const CameraOptions& cam, const Scene& scene, double candidates_per_slice) {
  Model m;
  m.ring = cam.geometry == CameraGeometry::ring;
  m.sep = cam.separation_mm;
  m.width = cam.face_width_mm;
  m.height = cam.face_height_mm;
  m.radius = cam.ring_radius_mm;
  m.half_length = 0.5 * cam.ring_length_mm;
  m.fov_radius = cam.ring_fov_radius_mm;
  m.sigma = cam.blur_sigma_mm();
  m.positron_range = cam.positron_range_mm;

  // Faces: every line that hits both faces has tan(theta) <= face diagonal / separation
  // about the z axis: directions are drawn uniformly in that cone (exact rejection
  // sampling of the isotropic distribution restricted to the cone), which wastes fewer
  // draws; a pair's line is in the cone with probability 1 - cone_cos. Ring: directions
  // are drawn on the whole sphere, so every emission is a candidate (cone_cos unused).
  m.cone_cos = m.ring ? -1.0 : m.sep / std::hypot(m.sep, std::hypot(m.width, m.height));
  const double sampled_fraction = m.ring ? 1.0 : 1.0 - m.cone_cos;

  // Reference state: all tracers at the centre. There the true + scattered rate is
  // (1 - random_fraction) R = emission rate x acceptance(centre).
  const double rate_per_ms = cam.lor_rate_per_s / 1000.0;
  m.random_rate = cam.random_fraction * rate_per_ms;
  const double hit_rate = (1.0 - cam.random_fraction) * rate_per_ms;
  m.emission_rate = hit_rate / cam.acceptance(cam.centre());
  m.candidate_rate = m.emission_rate * sampled_fraction + m.random_rate;
  m.random_share = m.random_rate / m.candidate_rate;
  m.scatter_given_hit =
      cam.random_fraction < 1.0 ? cam.scatter_fraction / (1.0 - cam.random_fraction) : 0.0;
  m.scatter_cos_min = std::cos(cam.scatter_max_angle_deg * std::numbers::pi / 180.0);
  if (cam.rate_model == RateModel::constant) {
    // Every candidate is a recorded LoR: randoms with probability random_fraction, the
    // others a tracer's LoR (scattered with the conditional probability above).
    m.constant_rate = true;
    m.candidate_rate = rate_per_ms;
    m.random_share = cam.random_fraction;
  }
  m.slice_ms = candidates_per_slice / m.candidate_rate;

  double total = 0.0;
  for (const auto& tr : scene.tracers) total += tr.activity;
  double running = 0.0;
  for (const auto& tr : scene.tracers) {
    running += tr.activity;
    m.cumulative_activity.push_back(running / total);
  }
  m.cumulative_activity.back() = 1.0;
  return m;
}

Eigen::Vector3d Generator::tracer_position(std::size_t k, double t) {
  Motor& mo = motors_[k];
  if (mo.kind == 0) return mo.point;
  if (mo.kind == 1) {
    const double a = mo.omega * t + mo.phase;
    const double da = a - mo.last_angle;
    if (mo.trig_valid && std::abs(da) < 0.01) {
      // Rotate by da: Taylor series to da^8 (error < 1e-22 for |da| < 0.01); the
      // rounding drift over a slice (a few thousand steps) stays below 1e-12.
      const double d2 = da * da;
      const double s = da * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
      const double c = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
      const double ca = mo.cos_a * c - mo.sin_a * s;
      mo.sin_a = mo.sin_a * c + mo.cos_a * s;
      mo.cos_a = ca;
    } else {
      mo.cos_a = std::cos(a);
      mo.sin_a = std::sin(a);
      mo.trig_valid = true;
    }
    mo.last_angle = a;
    return mo.point + mo.radius * (mo.cos_a * mo.e1 + mo.sin_a * mo.e2);
  }
  const Trajectory& tr = *mo.trajectory;
  const auto& times = tr.times_ms;
  if (times.size() == 1 || t <= times.front()) return tr.positions.front();
  if (t >= times.back()) return tr.positions.back();
  std::size_t h = std::min(mo.hint, times.size() - 2);
  if (!(times[h] <= t && t < times[h + 1])) {
    if (h + 2 < times.size() && times[h + 1] <= t && t < times[h + 2]) {
      ++h;
    } else {
      auto it = std::upper_bound(times.begin(), times.end(), t);
      h = static_cast<std::size_t>(it - times.begin()) - 1;
    }
  }
  mo.hint = h;
  const double w = (t - times[h]) / (times[h + 1] - times[h]);
  return tr.positions[h] + w * (tr.positions[h + 1] - tr.positions[h]);
}

double Generator::blur(double value, double upper) {
  if (m_.sigma == 0.0) return value;
  // Truncated to the face [0, upper]: redraw outside (the face's crystals are all there is).
  for (;;) {
    const double b = value + m_.sigma * rng.normal();
    if (b >= 0.0 && b <= upper) return b;
  }
}

Eigen::Vector3d Generator::deflect(const Eigen::Vector3d& direction) {
  // Polar angle: Klein-Nishina at 511 keV (E / m c^2 = 1), truncated to theta_max; drawn
  // by rejection from uniform cos(theta) (uniform in solid angle) under the bound at
  // theta = 0 (dsigma/dOmega ~ P^2 (P + 1/P - sin^2), P = E'/E = 1 / (2 - cos), max 2).
  double c;
  for (;;) {
    c = m_.scatter_cos_min + (1.0 - m_.scatter_cos_min) * rng.uniform();
    const double p = 1.0 / (2.0 - c);
    const double kn = p * p * (p + 1.0 / p - (1.0 - c * c));
    if (2.0 * rng.uniform() < kn) break;
  }
  const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
  double cp, sp;
  rng.unit_circle(cp, sp);
  const Eigen::Vector3d ref =
      std::abs(direction.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (ref - ref.dot(direction) * direction).normalized();
  const Eigen::Vector3d e2 = direction.cross(e1);
  return c * direction + s * (cp * e1 + sp * e2);
}

bool Generator::faces_scatter(const Eigen::Vector3d& from, const Eigen::Vector3d& direction,
                              bool to_face2, Eigen::Vector3d& hit) {
  const Eigen::Vector3d d = deflect(direction);
  const double plane = to_face2 ? m_.sep : 0.0;
  if (to_face2 ? !(d.z() > 0.0) : !(d.z() < 0.0)) return false;  // away from its face
  hit = from + ((plane - from.z()) / d.z()) * d;
  hit.z() = plane;
  return hit.x() >= 0.0 && hit.x() <= m_.width && hit.y() >= 0.0 && hit.y() <= m_.height;
}

void Generator::faces_random(Row& row) {
  // Two unrelated photons, uniform on the two faces.
  Rng& g = rng;
  row.v[1] = m_.width * g.uniform();
  row.v[2] = m_.height * g.uniform();
  row.v[3] = 0.0;
  row.v[4] = m_.width * g.uniform();
  row.v[5] = m_.height * g.uniform();
  row.v[6] = m_.sep;
}

Outcome Generator::faces_pair(const Eigen::Vector3d& p, std::size_t k, Row& row) {
  Rng& g = rng;
  const double up = m_.sep - p.z(), down = p.z();
  // Line direction uniform in the cone cos(theta) >= cone_cos about +z (the photon to
  // face 2 goes along +d, its partner to face 1 along -d). Geometric rate model: one
  // draw, a miss is a lost emission; constant model: redraw until both photons hit.
  double c, tx, ty, x1, y1, x2, y2;
  for (int draw = 0;; ++draw) {
    if (draw == kMaxDirectionDraws) return Outcome::lost;
    c = m_.cone_cos + (1.0 - m_.cone_cos) * g.uniform();
    const double tan_theta = std::sqrt(std::max(0.0, 1.0 - c * c)) / c;
    double cp, sp;
    g.unit_circle(cp, sp);
    if (!(up > 0.0 && down > 0.0)) return Outcome::lost;
    tx = tan_theta * cp;  // dx/dz
    ty = tan_theta * sp;  // dy/dz
    x2 = p.x() + up * tx;
    y2 = p.y() + up * ty;
    x1 = p.x() - down * tx;
    y1 = p.y() - down * ty;
    if (x2 >= 0.0 && x2 <= m_.width && y2 >= 0.0 && y2 <= m_.height && x1 >= 0.0 &&
        x1 <= m_.width && y1 >= 0.0 && y1 <= m_.height)
      break;
    if (!m_.constant_rate) return Outcome::lost;
  }

  Eigen::Vector3d h1(x1, y1, 0.0), h2(x2, y2, m_.sep);
  row.origin = static_cast<double>(k + 1);
  if (m_.scatter_given_hit > 0.0 && g.uniform() < m_.scatter_given_hit) {
    // One photon (either, with probability 1/2) scatters once on its way to its face,
    // at a point uniform along its path.
    const bool second = g.uniform() < 0.5;
    const Eigen::Vector3d d = Eigen::Vector3d(tx * c, ty * c, c).normalized();
    const Eigen::Vector3d& target = second ? h2 : h1;
    const Eigen::Vector3d dir = second ? d : Eigen::Vector3d(-d);
    Eigen::Vector3d hit;
    bool ok = false;
    for (int attempt = 0; attempt < 1000 && !ok; ++attempt) {
      const Eigen::Vector3d at = p + g.uniform() * (target - p);
      ok = faces_scatter(at, dir, second, hit);
    }
    if (!ok) return Outcome::retry;  // practically never
    (second ? h2 : h1) = hit;
    row.origin = -static_cast<double>(k + 1);
  }
  row.v[1] = blur(h1.x(), m_.width);
  row.v[2] = blur(h1.y(), m_.height);
  row.v[3] = 0.0;
  row.v[4] = blur(h2.x(), m_.width);
  row.v[5] = blur(h2.y(), m_.height);
  row.v[6] = m_.sep;
  return Outcome::recorded;
}

bool Generator::candidate(double t, Row& row) {
  Rng& g = rng;
  row.v[0] = t;
  for (;;) {
    if (g.uniform() < m_.random_share) {
      m_.ring ? ring_random(row) : faces_random(row);
      row.origin = 0.0;
      return true;
    }
    std::size_t k = 0;
    if (motors_.size() > 1) {
      const double u = g.uniform();
      while (k + 1 < motors_.size() && u >= m_.cumulative_activity[k]) ++k;
    }
    Eigen::Vector3d p = tracer_position(k, t);
    if (m_.positron_range > 0.0) {
      // Isotropic displacement, length exponential with mean positron_range.
      const double r = m_.positron_range * g.exponential();
      const double uz = 2.0 * g.uniform() - 1.0;
      const double ur = std::sqrt(std::max(0.0, 1.0 - uz * uz));
      double cp, sp;
      g.unit_circle(cp, sp);
      p += r * Eigen::Vector3d(ur * cp, ur * sp, uz);
    }
    const Outcome o = m_.ring ? ring_pair(p, k, row) : faces_pair(p, k, row);
    // retry: a scattered photon found no way to the detectors in 1000 tries (practically
    // never): a new emission at the same time.
    if (o != Outcome::retry) return o == Outcome::recorded;
  }
}

}  // namespace peptflow::sim::detail
