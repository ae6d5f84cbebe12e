// tests/track/scenes.hpp - synthetic multi-tracer location streams with known truth.
//
// Each scene samples K tracers at irregular frame times; every location carries its truth
// as extra columns (truth: 1-based tracer, 0 = spurious; tx, ty, tz: true position in mm;
// tvx, tvy, tvz: true velocity in mm/ms), which the tracking stages carry along.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <vector>

#include "peptflow/core/batch.hpp"

namespace peptflow::test {

/// A tracer's true motion: position and velocity at time t (ms).
struct Motion {
  std::function<Eigen::Vector3d(double)> pos;
  std::function<Eigen::Vector3d(double)> vel;
};

/// Uniform circular motion in the plane spanned by unit vectors e1, e2 (right-handed
/// about e1 x e2), omega in rad/ms.
inline Motion circle(Eigen::Vector3d centre, double radius, double omega, double phase,
                     Eigen::Vector3d e1 = Eigen::Vector3d::UnitX(),
                     Eigen::Vector3d e2 = Eigen::Vector3d::UnitY()) {
  Motion m;
  m.pos = [=](double t) {
    const double a = phase + omega * t;
    return Eigen::Vector3d(centre + radius * (std::cos(a) * e1 + std::sin(a) * e2));
  };
  m.vel = [=](double t) {
    const double a = phase + omega * t;
    return Eigen::Vector3d(radius * omega * (-std::sin(a) * e1 + std::cos(a) * e2));
  };
  return m;
}

/// Straight line at constant velocity v (mm/ms) through p0 at t = 0.
inline Motion line(Eigen::Vector3d p0, Eigen::Vector3d v) {
  return {[=](double t) { return Eigen::Vector3d(p0 + v * t); }, [=](double) { return v; }};
}

/// 42 rpm in rad/ms.
inline constexpr double kOmega42 = 42.0 * 2.0 * std::numbers::pi / 60000.0;

struct SceneOptions {
  double duration_ms = 3000.0;
  double mean_dt_ms = 2.0;       ///< mean frame interval; intervals uniform in [0.5, 1.5] x
  double time_jitter_ms = 0.05;  ///< spread of the tracers' times within a frame
  double noise_mm = 1.0;         ///< Gaussian, per axis
  double dropout = 0.0;          ///< probability that a tracer's location is missing
  double spurious = 0.0;         ///< expected spurious locations per frame
  Eigen::Vector3d box_min{-150, -150, -150}, box_max{150, 150, 150};  ///< spurious points
  double merge_below_mm = 0.0;  ///< tracers closer than this give one (mean) location
  unsigned long seed = 1;
};

/// Locations of the tracers `motions` (truth ids 1..K) under `o`.
inline LocationBatch make_scene(const std::vector<Motion>& motions, const SceneOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  LocationBatch b;
  const std::size_t truth = b.add_extra("truth"), tx = b.add_extra("tx"), ty = b.add_extra("ty"),
                    tz = b.add_extra("tz"), tvx = b.add_extra("tvx"), tvy = b.add_extra("tvy"),
                    tvz = b.add_extra("tvz");
  auto push = [&](double t, const Eigen::Vector3d& x, double id, const Eigen::Vector3d& p,
                  const Eigen::Vector3d& v) {
    b.push_back({t, x.x(), x.y(), x.z(), o.noise_mm, 100.0});
    const std::size_t r = b.size() - 1;
    b.extras()[truth].values[r] = id;
    b.extras()[tx].values[r] = p.x();
    b.extras()[ty].values[r] = p.y();
    b.extras()[tz].values[r] = p.z();
    b.extras()[tvx].values[r] = v.x();
    b.extras()[tvy].values[r] = v.y();
    b.extras()[tvz].values[r] = v.z();
  };
  auto noise = [&]() -> Eigen::Vector3d {
    const double a = gauss(rng), b2 = gauss(rng), c = gauss(rng);  // fixed order
    return Eigen::Vector3d(a, b2, c) * o.noise_mm;
  };
  double t = 0.0;
  while (t < o.duration_ms) {
    struct Loc {
      double t;
      Eigen::Vector3d p, v;
      double id;
    };
    std::vector<Loc> locs;
    for (std::size_t k = 0; k < motions.size(); ++k) {
      const double tk = t + o.time_jitter_ms * uni(rng);
      if (uni(rng) < o.dropout) continue;
      locs.push_back({tk, motions[k].pos(tk), motions[k].vel(tk), static_cast<double>(k + 1)});
    }
    // Tracers closer than merge_below_mm are seen as one cluster: one location, truth 0
    // is not right either, so it keeps the first tracer's truth id and the mean position.
    if (o.merge_below_mm > 0.0 && locs.size() == 2 &&
        (locs[0].p - locs[1].p).norm() < o.merge_below_mm) {
      locs[0].p = 0.5 * (locs[0].p + locs[1].p);
      locs.pop_back();
    }
    const int n_spur = std::poisson_distribution<int>(o.spurious)(rng);
    for (int s = 0; s < n_spur; ++s) {
      Eigen::Vector3d x = Eigen::Vector3d::Zero();
      for (int a = 0; a < 3; ++a) x[a] = o.box_min[a] + (o.box_max[a] - o.box_min[a]) * uni(rng);
      locs.push_back({t + o.time_jitter_ms * uni(rng), x, Eigen::Vector3d::Zero(), 0.0});
    }
    std::sort(locs.begin(), locs.end(), [](const Loc& a, const Loc& c) { return a.t < c.t; });
    for (const auto& l : locs)
      push(l.t, l.id > 0 ? Eigen::Vector3d(l.p + noise()) : l.p, l.id, l.p, l.v);
    t += o.mean_dt_ms * (0.5 + uni(rng));
  }
  return b;
}

/// Identity scores of a linked batch (rows carry `tracer` and `truth`).
struct IdentityScore {
  int switches = 0;           ///< changes of output id along each truth tracer's rows
  double purity = 0.0;        ///< fraction of true rows whose id is its truth's main id
  std::size_t true_rows = 0;  ///< rows with truth > 0 in the output
  std::size_t spurious_rows = 0;
  double rms_mm = 0.0;         ///< 3-D RMS distance from the true position (true rows)
  std::map<int, int> main_id;  ///< truth -> the output id holding most of its rows
};

inline IdentityScore score(const LocationBatch& b) {
  IdentityScore s;
  const auto& tracer = b.find_extra("tracer")->values;
  const auto& truth = b.find_extra("truth")->values;
  const auto& tx = b.find_extra("tx")->values;
  const auto& ty = b.find_extra("ty")->values;
  const auto& tz = b.find_extra("tz")->values;
  std::map<int, int> last;
  std::map<int, std::map<int, int>> counts;
  double ss = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {  // rows are in time order
    const int g = static_cast<int>(truth[i]);
    if (g == 0) {
      ++s.spurious_rows;
      continue;
    }
    ++s.true_rows;
    const int id = static_cast<int>(tracer[i]);
    auto it = last.find(g);
    if (it != last.end() && it->second != id) ++s.switches;
    last[g] = id;
    ++counts[g][id];
    const double dx = b(i, LocationBatch::x) - tx[i], dy = b(i, LocationBatch::y) - ty[i],
                 dz = b(i, LocationBatch::z) - tz[i];
    ss += dx * dx + dy * dy + dz * dz;
  }
  std::size_t in_main = 0;
  for (const auto& [g, c] : counts) {
    int best = 0, best_n = -1;
    for (const auto& [id, n] : c)
      if (n > best_n) {
        best = id;
        best_n = n;
      }
    s.main_id[g] = best;
    in_main += static_cast<std::size_t>(best_n);
  }
  s.purity = s.true_rows ? static_cast<double>(in_main) / static_cast<double>(s.true_rows) : 0.0;
  s.rms_mm = s.true_rows ? std::sqrt(ss / static_cast<double>(s.true_rows)) : 0.0;
  return s;
}

/// Number of distinct values of the `tracer` column.
inline std::size_t tracer_count(const LocationBatch& b) {
  std::set<double> ids(b.find_extra("tracer")->values.begin(),
                       b.find_extra("tracer")->values.end());
  return ids.size();
}

}  // namespace peptflow::test
