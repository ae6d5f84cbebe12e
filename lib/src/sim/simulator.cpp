#include "peptflow/sim/simulator.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "peptflow/core/error.hpp"
#include "peptflow/core/parallel.hpp"
#include "peptflow/sim/random.hpp"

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
  if (threads == 0) throw OptionError("threads", "must be at least 1");
  // Each thread holds its own slices of LoRs: 100,000 threads exhaust memory and never start.
  if (threads > 4096)
    throw OptionError("threads", fmt::format("must be at most 4096, got {}", threads));
}

namespace {

/// Per tracer: what position(t) needs, precomputed.
struct Motor {
  int kind = 0;                             // 0 static, 1 circle, 2 trajectory
  Eigen::Vector3d point, e1, e2;            // static position / circle centre and basis
  double radius = 0, omega = 0, phase = 0;  // circle: mm, rad/ms, rad
  const Trajectory* trajectory = nullptr;
  std::size_t hint = 0;  // trajectory segment of the last call
  // Circle: cos and sin of the angle of the last call (valid within a slice), advanced by
  // a rotation through the small angle step instead of calling sin and cos again.
  bool trig_valid = false;
  double last_angle = 0, cos_a = 1, sin_a = 0;
};

/// One generated LoR.
struct Row {
  double v[7];
  double origin;
};

/// The constants of a simulation, shared read-only by all generators.
struct Model {
  double sep = 0, width = 0, height = 0, sigma = 0, positron_range = 0;
  double cone_cos = 0;           // sampling cone: cos(theta) >= cone_cos about the z axis
  double emission_rate = 0;      // pairs per ms, all directions
  double candidate_rate = 0;     // emissions in the cone + randoms, per ms
  double random_rate = 0;        // per ms
  double random_share = 0;       // random_rate / candidate_rate
  double scatter_given_hit = 0;  // P(scattered | the unscattered pair hits both faces)
  double scatter_cos_min = 0;
  double slice_ms = 0;
  bool constant_rate = false;               // RateModel::constant: redraw directions until both hit
  std::vector<double> cumulative_activity;  // normalised to end at 1
};

/// RateModel::constant: direction draws per LoR before giving up on a tracer that the
/// camera cannot see (acceptance 0); the event is then lost.
constexpr int kMaxDirectionDraws = 1'000'000;

/// Generates candidates with one Rng and its own trajectory hints (one per thread).
class Generator {
 public:
  Generator(const Model& m, std::vector<Motor> motors) : m_(m), motors_(std::move(motors)) {}
  Rng rng;

  /// Starts time slice `slice`: its own random stream, no state carried from before (so a
  /// slice gives the same rows whoever generates it).
  void begin_slice(std::uint64_t seed, std::uint64_t slice) {
    rng = Rng(seed, slice);
    for (auto& mo : motors_) mo.trig_valid = false;
  }

  Eigen::Vector3d tracer_position(std::size_t k, double t) {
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

  double blur(double value, double upper) {
    if (m_.sigma == 0.0) return value;
    // Truncated to the face [0, upper]: redraw outside (the face's crystals are all there is).
    for (;;) {
      const double b = value + m_.sigma * rng.normal();
      if (b >= 0.0 && b <= upper) return b;
    }
  }

  /// Scatters the photon leaving `from` along unit `direction` towards face 2 (or 1);
  /// true with its hit on that face's rectangle, false if it misses (caller redraws).
  bool scatter_photon(const Eigen::Vector3d& from, const Eigen::Vector3d& direction, bool to_face2,
                      Eigen::Vector3d& hit) {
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
    const Eigen::Vector3d d = c * direction + s * (cp * e1 + sp * e2);
    const double plane = to_face2 ? m_.sep : 0.0;
    if (to_face2 ? !(d.z() > 0.0) : !(d.z() < 0.0)) return false;  // away from its face
    hit = from + ((plane - from.z()) / d.z()) * d;
    hit.z() = plane;
    return hit.x() >= 0.0 && hit.x() <= m_.width && hit.y() >= 0.0 && hit.y() <= m_.height;
  }

  /// One candidate emission at time t: true if it gives a recorded LoR (in `row`).
  bool candidate(double t, Row& row) {
    Rng& g = rng;
    row.v[0] = t;
    if (g.uniform() < m_.random_share) {
      // Random coincidence: two unrelated photons, uniform on the two faces.
      row.v[1] = m_.width * g.uniform();
      row.v[2] = m_.height * g.uniform();
      row.v[3] = 0.0;
      row.v[4] = m_.width * g.uniform();
      row.v[5] = m_.height * g.uniform();
      row.v[6] = m_.sep;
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
    const double up = m_.sep - p.z(), down = p.z();
    // Line direction uniform in the cone cos(theta) >= cone_cos about +z (the photon to
    // face 2 goes along +d, its partner to face 1 along -d). Geometric rate model: one
    // draw, a miss is a lost emission; constant model: redraw until both photons hit.
    double c, tx, ty, x1, y1, x2, y2;
    for (int draw = 0;; ++draw) {
      if (draw == kMaxDirectionDraws) return false;
      c = m_.cone_cos + (1.0 - m_.cone_cos) * g.uniform();
      const double tan_theta = std::sqrt(std::max(0.0, 1.0 - c * c)) / c;
      double cp, sp;
      g.unit_circle(cp, sp);
      if (!(up > 0.0 && down > 0.0)) return false;
      tx = tan_theta * cp;  // dx/dz
      ty = tan_theta * sp;  // dy/dz
      x2 = p.x() + up * tx;
      y2 = p.y() + up * ty;
      x1 = p.x() - down * tx;
      y1 = p.y() - down * ty;
      if (x2 >= 0.0 && x2 <= m_.width && y2 >= 0.0 && y2 <= m_.height && x1 >= 0.0 &&
          x1 <= m_.width && y1 >= 0.0 && y1 <= m_.height)
        break;
      if (!m_.constant_rate) return false;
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
        ok = scatter_photon(at, dir, second, hit);
      }
      if (!ok) return candidate(t, row);  // practically never: draw a new emission
      (second ? h2 : h1) = hit;
      row.origin = -static_cast<double>(k + 1);
    }
    row.v[1] = blur(h1.x(), m_.width);
    row.v[2] = blur(h1.y(), m_.height);
    row.v[3] = 0.0;
    row.v[4] = blur(h2.x(), m_.width);
    row.v[5] = blur(h2.y(), m_.height);
    row.v[6] = m_.sep;
    return true;
  }

 private:
  const Model& m_;
  std::vector<Motor> motors_;
};

/// All LoRs of one time slice (threaded mode).
struct SliceRows {
  std::vector<double> core;  // 7 per row
  std::vector<double> origin;
  std::vector<std::uint32_t> tried;  // candidates of the slice up to and including row
  std::uint32_t candidates = 0;      // in the whole slice
  double slice_start = 0;
};

}  // namespace

struct Simulator::Impl {
  Scene scene;
  SimulationOptions options;
  SimulationSummary summary;
  Model model;
  std::vector<Motor> motors;
  std::unique_ptr<Generator> gen;  // streaming (single-thread) state
  std::uint64_t slice = 0;
  double slice_end = 0;
  double t = 0;
  std::uint64_t misses_in_a_row = 0;
  bool done = false;
  // Threaded mode: the slices of the current round (buffers reused from round to round,
  // so their memory is allocated once), the one being handed out and the row in it.
  std::vector<SliceRows> round;
  std::unique_ptr<ThreadPool> pool;                    // started at the first round
  std::vector<std::unique_ptr<Generator>> generators;  // one a worker, made on first use
  std::size_t ready = 0;
  std::size_t ready_row = 0;
  std::uint64_t next_slice = 0;

  void start_slice(std::uint64_t s) {
    slice = s;
    gen->begin_slice(options.seed, s);
    t = static_cast<double>(s) * model.slice_ms;
    slice_end = static_cast<double>(s + 1) * model.slice_ms;
  }

  void count(double origin) {
    if (origin > 0.0)
      ++summary.true_lors;
    else if (origin < 0.0)
      ++summary.scattered_lors;
    else
      ++summary.random_lors;
  }

  void generate_slice(Generator& g, std::uint64_t s, SliceRows& out) const {
    out.core.clear();
    out.origin.clear();
    out.tried.clear();
    g.begin_slice(options.seed, s);
    out.slice_start = static_cast<double>(s) * model.slice_ms;
    const double end = static_cast<double>(s + 1) * model.slice_ms;
    const double inv_rate = 1.0 / model.candidate_rate;
    double time = out.slice_start;
    Row row;
    std::uint32_t tried = 0;
    for (;;) {
      time += g.rng.exponential() * inv_rate;
      if (time >= end) break;
      ++tried;
      if (!g.candidate(time, row)) continue;
      out.core.insert(out.core.end(), row.v, row.v + 7);
      out.origin.push_back(row.origin);
      out.tried.push_back(tried);
    }
    out.candidates = tried;
  }

  /// Generates the next threads x kSlicesPerThread slices in parallel into `round`.
  void fill_round() {
    constexpr std::uint64_t kSlicesPerThread = 8;
    const unsigned n = options.threads;
    if (!pool) {
      pool = std::make_unique<ThreadPool>(n);
      generators.resize(pool->size());
    }
    round.resize(n * kSlicesPerThread);
    // A slice's rows depend only on (seed, slice number), so which worker (and which of its
    // generators) makes it does not matter.
    pool->run(round.size(), [&](std::size_t i, std::size_t w) {
      if (!generators[w]) generators[w] = std::make_unique<Generator>(model, motors);
      generate_slice(*generators[w], next_slice + i, round[i]);
    });
    next_slice += n * kSlicesPerThread;
    ready = 0;
    ready_row = 0;
  }

  bool next_threaded(LorBatch& out, std::size_t want) {
    std::vector<double>& core = out.storage();
    std::vector<double>& origin = out.extras()[0].values;
    const bool timed = options.duration_ms.has_value();
    const double end = timed ? *options.duration_ms : 0.0;
    std::size_t made = 0;
    while (made < want) {
      if (ready == round.size()) {
        if (timed && static_cast<double>(next_slice) * model.slice_ms >= end) {
          done = true;
          break;
        }
        fill_round();
      }
      SliceRows& s = round[ready];
      const std::size_t rows = s.origin.size();
      if (ready_row == 0 && rows == 0) {
        summary.candidates += s.candidates;
        if (!timed && (misses_in_a_row += s.candidates) >= kMaxMissesInARow) throw_no_lor();
        summary.time_ms = s.slice_start + model.slice_ms;
        ++ready;
        continue;
      }
      if (ready_row < rows) {
        // Hand out a block of rows: up to the count wanted, and before the time limit.
        std::size_t take = std::min(want - made, rows - ready_row);
        if (timed && s.core[(ready_row + take - 1) * 7] >= end) {
          std::size_t k = 0;
          while (k < take && s.core[(ready_row + k) * 7] < end) ++k;
          take = k;
          done = true;
        }
        if (take > 0) {
          misses_in_a_row = 0;
          const auto first = static_cast<std::ptrdiff_t>(ready_row);
          const auto last = static_cast<std::ptrdiff_t>(ready_row + take);
          core.insert(core.end(), s.core.begin() + first * 7, s.core.begin() + last * 7);
          origin.insert(origin.end(), s.origin.begin() + first, s.origin.begin() + last);
          for (std::size_t r = ready_row; r < ready_row + take; ++r) count(s.origin[r]);
          summary.candidates +=
              s.tried[ready_row + take - 1] - (ready_row ? s.tried[ready_row - 1] : 0);
          summary.time_ms = s.core[(ready_row + take - 1) * 7];
          ready_row += take;
          made += take;
        }
        if (done) break;
      }
      if (ready_row == rows) {
        // The slice's trailing candidates that gave no LoR.
        const std::uint32_t tail = s.candidates - (rows ? s.tried[rows - 1] : 0);
        summary.candidates += tail;
        if (!timed && (misses_in_a_row += tail) >= kMaxMissesInARow) throw_no_lor();
        summary.time_ms = s.slice_start + model.slice_ms;
        ++ready;
        ready_row = 0;
      }
    }
    if (timed && done) summary.time_ms = end;
    return made > 0;
  }

  [[noreturn]] void throw_no_lor() const {
    throw Error(
        fmt::format("simulate: {} emissions in a row gave no LoR before t = {} ms: the "
                    "tracers are outside the field of view and there are no randoms",
                    misses_in_a_row, summary.time_ms));
  }

  bool next_streaming(LorBatch& out, std::size_t want) {
    std::vector<double>& core = out.storage();
    std::vector<double>& origin = out.extras()[0].values;
    const double inv_rate = 1.0 / model.candidate_rate;
    const bool timed = options.duration_ms.has_value();
    const double end = timed ? *options.duration_ms : 0.0;
    Row row;
    std::size_t made = 0;
    while (made < want) {
      t += gen->rng.exponential() * inv_rate;
      if (t >= slice_end) {
        start_slice(slice + 1);
        continue;
      }
      if (timed && t >= end) {
        done = true;
        break;
      }
      ++summary.candidates;
      if (!gen->candidate(t, row)) {
        if (!timed && ++misses_in_a_row >= kMaxMissesInARow) {
          summary.time_ms = t;
          throw_no_lor();
        }
        continue;
      }
      misses_in_a_row = 0;
      core.insert(core.end(), row.v, row.v + 7);
      origin.push_back(row.origin);
      count(row.origin);
      ++made;
    }
    summary.time_ms = timed && done ? end : t;
    return made > 0;
  }
};

Simulator::Simulator(Scene scene, SimulationOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.scene = std::move(scene);
  s.options = std::move(options);
  s.options.validate();
  s.scene.validate(s.options.camera);
  const CameraOptions& cam = s.options.camera;
  Model& m = s.model;
  m.sep = cam.separation_mm;
  m.width = cam.face_width_mm;
  m.height = cam.face_height_mm;
  m.sigma = cam.blur_sigma_mm();
  m.positron_range = cam.positron_range_mm;

  // Every line that hits both faces has tan(theta) <= face diagonal / separation about
  // the z axis: directions are drawn uniformly in that cone (exact rejection sampling of
  // the isotropic distribution restricted to the cone), which wastes fewer draws.
  m.cone_cos = m.sep / std::hypot(m.sep, std::hypot(m.width, m.height));

  // Reference state: all tracers at the centre. There the true + scattered rate is
  // (1 - random_fraction) R = emission rate x acceptance(centre).
  const double rate_per_ms = cam.lor_rate_per_s / 1000.0;
  m.random_rate = cam.random_fraction * rate_per_ms;
  const double hit_rate = (1.0 - cam.random_fraction) * rate_per_ms;
  m.emission_rate = hit_rate / cam.acceptance(cam.centre());
  // A back-to-back pair's line is in the cone with probability 1 - cone_cos.
  m.candidate_rate = m.emission_rate * (1.0 - m.cone_cos) + m.random_rate;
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
  m.slice_ms = kCandidatesPerSlice / m.candidate_rate;

  double total = 0.0;
  for (const auto& tr : s.scene.tracers) total += tr.activity;
  double running = 0.0;
  for (const auto& tr : s.scene.tracers) {
    running += tr.activity;
    m.cumulative_activity.push_back(running / total);
  }
  m.cumulative_activity.back() = 1.0;

  for (const auto& tr : s.scene.tracers) {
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
    s.motors.push_back(mo);
  }
  s.gen = std::make_unique<Generator>(s.model, s.motors);
  s.start_slice(0);
}

Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

const SimulationSummary& Simulator::summary() const noexcept { return impl_->summary; }
const Scene& Simulator::scene() const noexcept { return impl_->scene; }
const SimulationOptions& Simulator::options() const noexcept { return impl_->options; }
double Simulator::emission_rate_per_ms() const noexcept { return impl_->model.emission_rate; }
double Simulator::random_rate_per_ms() const noexcept { return impl_->model.random_rate; }

double Simulator::expected_rate_per_ms(const std::vector<Eigen::Vector3d>& positions) const {
  const Impl& s = *impl_;
  if (positions.size() != s.scene.tracers.size())
    throw OptionError("positions", fmt::format("need one position per tracer ({}), got {}",
                                               s.scene.tracers.size(), positions.size()));
  if (s.model.constant_rate) return s.model.candidate_rate;
  double rate = s.model.random_rate, previous = 0.0;
  for (std::size_t k = 0; k < positions.size(); ++k) {
    const double share = s.model.cumulative_activity[k] - previous;
    previous = s.model.cumulative_activity[k];
    rate += s.model.emission_rate * share * s.options.camera.acceptance(positions[k]);
  }
  return rate;
}

bool Simulator::next(LorBatch& out, std::size_t max_rows) {
  if (max_rows == 0) throw OptionError("max_rows", "must be at least 1");
  Impl& s = *impl_;
  out.clear();
  if (out.extras().size() != 1 || out.extras()[0].name != kOriginColumn) {
    out.extras().clear();
    out.add_extra(kOriginColumn);
  }
  std::size_t want = max_rows;
  if (s.options.max_lors) {
    const std::uint64_t left = *s.options.max_lors - s.summary.lors();
    if (left < want) want = static_cast<std::size_t>(left);
  }
  if (s.done || want == 0) {
    s.done = true;
    return false;
  }
  out.reserve(std::min<std::size_t>(want, 1 << 16));
  const bool any = s.options.threads > 1 ? s.next_threaded(out, want) : s.next_streaming(out, want);
  if (s.options.max_lors && s.summary.lors() >= *s.options.max_lors) s.done = true;
  return any;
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
