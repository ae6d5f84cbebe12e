#include "peptflow/sim/simulator.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "peptflow/core/error.hpp"

namespace peptflow::sim {

namespace {

/// Candidate emissions per time slice (on average). Fixes the slice length from the
/// options; any value gives a valid stream, this one keeps reseeding costs negligible.
constexpr double kCandidatesPerSlice = 4096.0;
/// Without a time limit, this many emissions in a row without a LoR is an error.
constexpr std::uint64_t kMaxMissesInARow = 100'000'000;

}  // namespace

void SimulationOptions::validate() const {
  camera.validate();
  if (duration_ms && (!std::isfinite(*duration_ms) || !(*duration_ms > 0.0)))
    throw OptionError("duration_ms", fmt::format("must be > 0, not {}", *duration_ms));
  if (max_lors && *max_lors == 0) throw OptionError("max_lors", "must be at least 1");
}

Simulator::Simulator(Scene scene, SimulationOptions options)
    : scene_(std::move(scene)), options_(std::move(options)) {
  options_.validate();
  scene_.validate(options_.camera);
  const CameraOptions& cam = options_.camera;
  sep_ = cam.separation_mm;
  width_ = cam.face_width_mm;
  height_ = cam.face_height_mm;
  sigma_ = cam.blur_sigma_mm();

  // Every line that hits both faces has tan(theta) <= face diagonal / separation about
  // the z axis: directions are drawn uniformly in that cone (exact rejection sampling of
  // the isotropic distribution restricted to the cone), which wastes fewer draws.
  const double diagonal = std::hypot(width_, height_);
  cone_cos_ = sep_ / std::hypot(sep_, diagonal);

  // Reference state: all tracers at the centre. There the true + scattered rate is
  // (1 - random_fraction) R = emission rate x acceptance(centre).
  const double rate_per_ms = cam.lor_rate_per_s / 1000.0;
  random_rate_ = cam.random_fraction * rate_per_ms;
  const double hit_rate = (1.0 - cam.random_fraction) * rate_per_ms;
  emission_rate_ = hit_rate / cam.acceptance(cam.centre());
  // A back-to-back pair's line is in the cone with probability 1 - cone_cos_.
  candidate_rate_ = emission_rate_ * (1.0 - cone_cos_) + random_rate_;
  random_share_ = random_rate_ / candidate_rate_;
  scatter_given_hit_ = cam.random_fraction < 1.0 ? cam.scatter_fraction / (1.0 - cam.random_fraction) : 0.0;
  scatter_cos_min_ = std::cos(cam.scatter_max_angle_deg * std::numbers::pi / 180.0);
  slice_ms_ = kCandidatesPerSlice / candidate_rate_;

  double total = 0.0;
  for (const auto& tr : scene_.tracers) total += tr.activity;
  double running = 0.0;
  for (const auto& tr : scene_.tracers) {
    running += tr.activity;
    cumulative_activity_.push_back(running / total);
  }
  cumulative_activity_.back() = 1.0;

  for (const auto& tr : scene_.tracers) {
    Motor m;
    if (const auto* s = std::get_if<StaticPoint>(&tr.motion)) {
      m.kind = 0;
      m.point = s->position;
    } else if (const auto* c = std::get_if<Circle>(&tr.motion)) {
      m.kind = 1;
      m.point = c->centre;
      circle_basis(*c, m.e1, m.e2);
      m.radius = c->radius_mm;
      m.omega = 2.0 * std::numbers::pi * c->rev_per_s / 1000.0;
      m.phase = c->phase_rad;
    } else {
      m.kind = 2;
      m.trajectory = &std::get<Trajectory>(tr.motion);
    }
    motors_.push_back(m);
  }
  start_slice(0);
}

void Simulator::start_slice(std::uint64_t slice) {
  slice_ = slice;
  rng_ = Rng(options_.seed, slice);
  t_ = static_cast<double>(slice) * slice_ms_;
  slice_end_ = static_cast<double>(slice + 1) * slice_ms_;
}

double Simulator::expected_rate_per_ms(const std::vector<Eigen::Vector3d>& positions) const {
  if (positions.size() != scene_.tracers.size())
    throw OptionError("positions", fmt::format("need one position per tracer ({}), got {}",
                                               scene_.tracers.size(), positions.size()));
  double rate = random_rate_, previous = 0.0;
  for (std::size_t k = 0; k < positions.size(); ++k) {
    const double share = cumulative_activity_[k] - previous;
    previous = cumulative_activity_[k];
    rate += emission_rate_ * share * options_.camera.acceptance(positions[k]);
  }
  return rate;
}

Eigen::Vector3d Simulator::tracer_position(std::size_t k, double t) {
  Motor& m = motors_[k];
  if (m.kind == 0) return m.point;
  if (m.kind == 1) {
    const double a = m.omega * t + m.phase;
    return m.point + m.radius * (std::cos(a) * m.e1 + std::sin(a) * m.e2);
  }
  const Trajectory& tr = *m.trajectory;
  const auto& times = tr.times_ms;
  if (times.size() == 1 || t <= times.front()) return tr.positions.front();
  if (t >= times.back()) return tr.positions.back();
  std::size_t h = std::min(m.hint, times.size() - 2);
  if (!(times[h] <= t && t < times[h + 1])) {
    if (h + 2 < times.size() && times[h + 1] <= t && t < times[h + 2]) {
      ++h;
    } else {
      auto it = std::upper_bound(times.begin(), times.end(), t);
      h = static_cast<std::size_t>(it - times.begin()) - 1;
    }
  }
  m.hint = h;
  const double w = (t - times[h]) / (times[h + 1] - times[h]);
  return tr.positions[h] + w * (tr.positions[h + 1] - tr.positions[h]);
}

double Simulator::blur(double value, double upper) {
  if (sigma_ == 0.0) return value;
  // Truncated to the face [0, upper]: redraw outside (the face's crystals are all there is).
  for (;;) {
    const double b = value + sigma_ * rng_.normal();
    if (b >= 0.0 && b <= upper) return b;
  }
}

bool Simulator::scatter_photon(const Eigen::Vector3d& from, const Eigen::Vector3d& direction,
                               bool to_face2, Eigen::Vector3d& hit) {
  // `from` is the scatter point, `direction` the photon's unit direction before it.
  // Polar angle: Klein-Nishina at 511 keV (E / m c^2 = 1), truncated to theta_max; drawn by
  // rejection from uniform cos(theta) (uniform in solid angle) with the bound at theta = 0.
  double c;
  for (;;) {
    c = scatter_cos_min_ + (1.0 - scatter_cos_min_) * rng_.uniform();
    const double p = 1.0 / (2.0 - c);  // E' / E
    const double kn = p * p * (p + 1.0 / p - (1.0 - c * c));
    if (2.0 * rng_.uniform() < kn) break;
  }
  const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
  double cp, sp;
  rng_.unit_circle(cp, sp);
  const Eigen::Vector3d ref =
      std::abs(direction.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (ref - ref.dot(direction) * direction).normalized();
  const Eigen::Vector3d e2 = direction.cross(e1);
  const Eigen::Vector3d d = c * direction + s * (cp * e1 + sp * e2);
  const double plane = to_face2 ? sep_ : 0.0;
  if (to_face2 ? !(d.z() > 0.0) : !(d.z() < 0.0)) return false;  // away from its face
  const double lambda = (plane - from.z()) / d.z();
  hit = from + lambda * d;
  hit.z() = plane;
  return hit.x() >= 0.0 && hit.x() <= width_ && hit.y() >= 0.0 && hit.y() <= height_;
}

bool Simulator::candidate(double t, Row& row) {
  Rng& g = rng_;
  row.v[0] = t;
  if (g.uniform() < random_share_) {
    // Random coincidence: two unrelated photons, uniform on the two faces.
    row.v[1] = width_ * g.uniform();
    row.v[2] = height_ * g.uniform();
    row.v[3] = 0.0;
    row.v[4] = width_ * g.uniform();
    row.v[5] = height_ * g.uniform();
    row.v[6] = sep_;
    row.origin = 0.0;
    return true;
  }
  std::size_t k = 0;
  if (motors_.size() > 1) {
    const double u = g.uniform();
    while (k + 1 < motors_.size() && u >= cumulative_activity_[k]) ++k;
  }
  Eigen::Vector3d p = tracer_position(k, t);
  if (options_.camera.positron_range_mm > 0.0) {
    const double r = options_.camera.positron_range_mm * g.exponential();
    const double uz = 2.0 * g.uniform() - 1.0;
    const double ur = std::sqrt(std::max(0.0, 1.0 - uz * uz));
    double cp, sp;
    g.unit_circle(cp, sp);
    p += r * Eigen::Vector3d(ur * cp, ur * sp, uz);
  }
  // Line direction uniform in the cone cos(theta) >= cone_cos_ about +z (the photon to
  // face 2 goes along +d, its partner to face 1 along -d).
  const double c = cone_cos_ + (1.0 - cone_cos_) * g.uniform();
  const double tan_theta = std::sqrt(std::max(0.0, 1.0 - c * c)) / c;
  double cp, sp;
  g.unit_circle(cp, sp);
  const double tx = tan_theta * cp, ty = tan_theta * sp;  // dx/dz, dy/dz
  const double up = sep_ - p.z(), down = p.z();
  if (!(up > 0.0 && down > 0.0)) return false;
  const double x2 = p.x() + up * tx, y2 = p.y() + up * ty;
  if (!(x2 >= 0.0 && x2 <= width_ && y2 >= 0.0 && y2 <= height_)) return false;
  const double x1 = p.x() - down * tx, y1 = p.y() - down * ty;
  if (!(x1 >= 0.0 && x1 <= width_ && y1 >= 0.0 && y1 <= height_)) return false;

  Eigen::Vector3d h1(x1, y1, 0.0), h2(x2, y2, sep_);
  row.origin = static_cast<double>(k + 1);
  if (scatter_given_hit_ > 0.0 && g.uniform() < scatter_given_hit_) {
    // One photon (either, with probability 1/2) scatters once on its way to its face.
    const bool second = g.uniform() < 0.5;
    const Eigen::Vector3d d = Eigen::Vector3d(tx * c, ty * c, c).normalized();
    const Eigen::Vector3d& target = second ? h2 : h1;
    const Eigen::Vector3d dir = second ? d : Eigen::Vector3d(-d);
    Eigen::Vector3d hit;
    bool ok = false;
    for (int attempt = 0; attempt < 1000 && !ok; ++attempt) {
      const Eigen::Vector3d at = p + g.uniform() * (target - p);
      ok = scatter_photon(at, dir, second, hit);
    }
    if (!ok) return candidate(t, row);  // practically never: draw a new emission
    (second ? h2 : h1) = hit;
    row.origin = -static_cast<double>(k + 1);
  }
  row.v[1] = blur(h1.x(), width_);
  row.v[2] = blur(h1.y(), height_);
  row.v[3] = 0.0;
  row.v[4] = blur(h2.x(), width_);
  row.v[5] = blur(h2.y(), height_);
  row.v[6] = sep_;
  return true;
}

bool Simulator::next(LorBatch& out, std::size_t max_rows) {
  if (max_rows == 0) throw OptionError("max_rows", "must be at least 1");
  out.clear();
  if (out.extras().size() != 1 || out.extras()[0].name != kOriginColumn) {
    out.extras().clear();
    out.add_extra(kOriginColumn);
  }
  std::size_t want = max_rows;
  if (options_.max_lors) {
    const std::uint64_t left = *options_.max_lors - summary_.lors();
    if (left < want) want = static_cast<std::size_t>(left);
  }
  if (done_ || want == 0) {
    done_ = true;
    return false;
  }
  out.reserve(std::min<std::size_t>(want, 1 << 16));
  std::vector<double>& core = out.storage();
  std::vector<double>& origin = out.extras()[0].values;
  const double inv_rate = 1.0 / candidate_rate_;
  const bool timed = options_.duration_ms.has_value();
  const double end = timed ? *options_.duration_ms : 0.0;
  Row row;
  std::size_t made = 0;
  while (made < want) {
    t_ += rng_.exponential() * inv_rate;
    if (t_ >= slice_end_) {
      start_slice(slice_ + 1);
      continue;
    }
    if (timed && t_ >= end) {
      done_ = true;
      break;
    }
    ++summary_.candidates;
    if (!candidate(t_, row)) {
      if (!timed && ++misses_in_a_row_ >= kMaxMissesInARow)
        throw Error(fmt::format("simulate: {} emissions in a row gave no LoR at t = {} ms: the "
                                "tracers are outside the field of view and there are no randoms",
                                misses_in_a_row_, t_));
      continue;
    }
    misses_in_a_row_ = 0;
    core.insert(core.end(), row.v, row.v + 7);
    origin.push_back(row.origin);
    if (row.origin > 0.0)
      ++summary_.true_lors;
    else if (row.origin < 0.0)
      ++summary_.scattered_lors;
    else
      ++summary_.random_lors;
    ++made;
  }
  summary_.time_ms = t_;
  if (timed && done_) summary_.time_ms = end;
  if (options_.max_lors && summary_.lors() >= *options_.max_lors) done_ = true;
  return made > 0;
}

void TruthOptions::validate() const {
  if (!std::isfinite(interval_ms) || !(interval_ms > 0.0))
    throw OptionError("interval_ms", fmt::format("must be > 0, not {}", interval_ms));
  if (!std::isfinite(end_ms) || end_ms < 0.0)
    throw OptionError("end_ms", fmt::format("must be >= 0, not {}", end_ms));
}

TruthStream::TruthStream(Scene scene, TruthOptions options)
    : scene_(std::move(scene)), options_(options) {
  options_.validate();
  if (scene_.tracers.empty()) throw OptionError("tracers", "the scene has no tracer");
}

bool TruthStream::next(LocationBatch& out, std::size_t max_rows) {
  if (max_rows == 0) throw OptionError("max_rows", "must be at least 1");
  out.clear();
  if (out.extra_names() != std::vector<std::string>{"tracer", "vx", "vy", "vz"}) {
    out.extras().clear();
    for (const char* name : {"tracer", "vx", "vy", "vz"}) out.add_extra(name);
  }
  auto& extras = out.extras();
  while (out.size() < max_rows) {
    const double t = static_cast<double>(step_) * options_.interval_ms;
    if (t > options_.end_ms) break;
    const TracerState s = state_at(scene_.tracers[tracer_].motion, t);
    out.push_back({t, s.position.x(), s.position.y(), s.position.z(), 0.0, 0.0});
    const std::size_t r = out.size() - 1;
    extras[0].values[r] = static_cast<double>(tracer_ + 1);
    extras[1].values[r] = s.velocity.x();
    extras[2].values[r] = s.velocity.y();
    extras[3].values[r] = s.velocity.z();
    if (++tracer_ == scene_.tracers.size()) {
      tracer_ = 0;
      ++step_;
    }
  }
  return !out.empty();
}

LocationBatch sample_truth(const Scene& scene, const TruthOptions& options) {
  TruthStream stream(scene, options);
  LocationBatch all, chunk;
  while (stream.next(chunk, 1 << 16)) all.append(chunk);
  return all;
}

}  // namespace peptflow::sim
