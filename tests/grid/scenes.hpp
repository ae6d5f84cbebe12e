// tests/grid/scenes.hpp - synthetic mill-frame charges with known answers, for grid and power
// tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "peptflow/core/batch.hpp"

namespace peptflow::test {

/// Appends one row (t ms, X Y Z mm, tracer id, V m/s) to a location batch with tracer/vx/vy/vz.
inline void push(LocationBatch& b, double t, double x, double y, double z, double tracer, double vx,
                 double vy, double vz) {
  b.push_back({t, x, y, z, 0.0, 0.0});
  const std::size_t i = b.size() - 1;
  b.find_extra("tracer")->values[i] = tracer;
  b.find_extra("vx")->values[i] = vx;
  b.find_extra("vy")->values[i] = vy;
  b.find_extra("vz")->values[i] = vz;
}

inline LocationBatch empty_trajectories() {
  LocationBatch b;
  for (const char* n : {"tracer", "vx", "vy", "vz"}) b.add_extra(n);
  return b;
}

/// A circular segment of the mill's cross-section, {|p| <= R, p.n >= d} with
/// n = (sin beta, -cos beta): the charge lies low, tilted towards +X by beta.
struct Segment {
  double R = 100.0;   // mm
  double d = -20.0;   // mm, chord distance from the axis along n (negative: more than half full)
  double beta = 0.6;  // rad
  double half_angle() const { return std::acos(std::clamp(d / R, -1.0, 1.0)); }
  /// Analytic X of the segment's centroid: 4 R sin^3(a) / (3 (2a - sin 2a)) along n.
  double x_cm() const {
    const double a = half_angle();
    return 4.0 * R * std::pow(std::sin(a), 3) / (3.0 * (2.0 * a - std::sin(2.0 * a))) *
           std::sin(beta);
  }
};

/// Discrete truth of a generated scene: the average over tracers of their time-weighted
/// mean X (all samples, and samples with X > 0 counted as X, others as 0), in mm.
struct SceneTruth {
  double x_mean = 0.0;
  double x_pos_mean = 0.0;
  std::size_t tracers = 0;
};

/// Rigid rotation at omega (rad/s, about +Z) of the charge in `seg`: one tracer per
/// lattice point (spacing h mm) inside the segment, moving along its own arc of the
/// segment and jumping back to the arc's start when it reaches the chord, for `laps`
/// traversals of `per_arc` equally spaced samples (constant time step), plus one closing
/// sample at the first sample's phase so that, with the grid's half-interval weights,
/// every phase of the arc gets exactly the same time. Z = 0.
inline LocationBatch rigid_segment(const Segment& seg, double omega, double h, int per_arc,
                                   int laps, SceneTruth* truth = nullptr) {
  LocationBatch b = empty_trajectories();
  const double psi = std::atan2(-std::cos(seg.beta), std::sin(seg.beta));
  int id = 0;
  double sx = 0.0, sxp = 0.0;
  for (double x0 = -seg.R + 0.5 * h; x0 < seg.R; x0 += h)
    for (double y0 = -seg.R + 0.5 * h; y0 < seg.R; y0 += h) {
      const double rho = std::hypot(x0, y0);
      if (rho > seg.R || x0 * std::sin(seg.beta) - y0 * std::cos(seg.beta) < seg.d) continue;
      const double gamma = std::acos(std::clamp(seg.d / rho, -1.0, 1.0));
      const double T = 2.0 * gamma / omega * 1e3;  // ms per traversal
      const double dt = T / per_arc;
      double sw = 0.0, swx = 0.0, swxp = 0.0;
      const int n = per_arc * laps + 1;
      for (int k = 0; k < n; ++k) {
        const double t = (k + 0.5) * dt;
        const double ang = psi - gamma + omega * ((k % per_arc) + 0.5) * dt * 1e-3;
        const double x = rho * std::cos(ang), y = rho * std::sin(ang);
        // v = omega z x p; mm * rad/s = mm/s -> 1e-3 m/s.
        push(b, t, x, y, 0.0, id, -omega * y * 1e-3, omega * x * 1e-3, 0.0);
        const double w = (k == 0 || k == n - 1) ? 0.5 * dt : dt;  // the grid's time weights
        sw += w;
        swx += w * x;
        swxp += w * std::max(x, 0.0);
      }
      sx += swx / sw;
      sxp += swxp / sw;
      ++id;
    }
  if (truth) {
    truth->tracers = static_cast<std::size_t>(id);
    truth->x_mean = sx / id;
    truth->x_pos_mean = sxp / id;
  }
  return b;
}

}  // namespace peptflow::test
