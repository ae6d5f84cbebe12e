// tests/power/coverage_scene.hpp - correlated tracer paths with a known lever-arm power, and
// the coverage study of the standard errors (power/uncertainty.hpp) on them.
//
// A tracer circulates about (30, -30) mm on an ellipse of semi-axes 30 x 25 mm whose centre
// is shifted along X by its layer: X = x_layer + 30 cos(phi), Y = -30 + 25 sin(phi), phi
// uniform in time over a circulation of 1.3 s (the mill turns at 1 rev/s). The layer is kept
// for a whole circulation, then kept again with probability keep_layer or drawn anew
// (x_layer = 10 + 40 u, u uniform: the "DEM-like" memory of a bead that keeps to its layer for
// several circulations), or it drifts as an AR(1) series per circulation (x_layer = 30 + 12 z,
// z of unit variance and coefficient ar_phi). Either way E[X] = 30 mm, so the lever-arm
// power's truth is Omega g M 30 mm. Samples every 15-25 ms, 1 mm position noise.
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/power/estimators.hpp"
#include "peptflow/power/uncertainty.hpp"

namespace peptflow::test {

struct CoverageScene {
  double omega = 2 * std::numbers::pi;  // rad/s: 1 rev/s
  double circulation_s = 1.3;
  double duration_s = 400.0;
  double keep_layer = 0.8;  // Markov layers
  bool ar1 = false;         // AR(1) layers instead
  double ar_phi = 0.8;
  double mass_kg = 1.0;
  double g = 9.81;
  double revolution_ms() const { return 2000.0 * std::numbers::pi / omega; }
  double truth_w() const { return omega * g * mass_kg * 30.0e-3; }
};

/// `tracers` independent tracers (ids 0..n-1) of scene `sc`, seeded.
inline LocationBatch coverage_paths(const CoverageScene& sc, int tracers, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  LocationBatch b;
  b.add_extra("tracer");
  const double T = sc.duration_s * 1000.0, C = sc.circulation_s * 1000.0;
  for (int k = 0; k < tracers; ++k) {
    double z = normal(rng);
    auto draw = [&](double previous) {
      if (sc.ar1) {
        z = sc.ar_phi * z + std::sqrt(1 - sc.ar_phi * sc.ar_phi) * normal(rng);
        return 30.0 + 12.0 * z;
      }
      return uni(rng) < sc.keep_layer ? previous : 10.0 + 40.0 * uni(rng);
    };
    double layer = sc.ar1 ? 30.0 + 12.0 * z : 10.0 + 40.0 * uni(rng);
    double phase = uni(rng);  // of the first circulation, in turns
    double next_change = (1.0 - phase) * C;
    for (double t = 0.0; t <= T; t += 15.0 + 10.0 * uni(rng)) {
      while (t >= next_change) {
        layer = draw(layer);
        next_change += C;
      }
      const double phi = 2 * std::numbers::pi * (1.0 - (next_change - t) / C);
      const std::size_t i = b.size();
      b.push_back({t, layer + 30.0 * std::cos(phi) + normal(rng),
                   -30.0 + 25.0 * std::sin(phi) + normal(rng), 0.0, 1.0, 100.0});
      b.find_extra("tracer")->values[i] = k;
    }
  }
  return b;
}

struct CoverageRun {
  power::PowerResult power;
  std::size_t blocks = 0;
  std::vector<std::string> notes;
  double naive_w = 0.0, naive_se_w = 0.0;  // 10 time blocks, no memory, no tracers
};

/// The chain's error procedure on one class: memory-length blocks, time-block errors, the
/// jackknife over tracers; and the naive 10-block error for comparison.
inline CoverageRun run_errors(const LocationBatch& b, const CoverageScene& sc,
                              std::size_t requested_blocks) {
  grid::GridOptions go;
  go.radius_mm = 100.0;
  go.length_mm = 200.0;
  go.max_gap_ms = 100.0;
  grid::BlockOptions req;
  req.count = requested_blocks;
  const LocationBatch* classes[] = {&b};
  const power::ErrorBlocks plan = power::plan_error_blocks(
      classes, req, 0.0, sc.duration_s * 1000.0, sc.revolution_ms(), go.max_gap_ms);
  const grid::BinnedClass bc = grid::bin_class(b, go, plan.blocks);
  power::PowerOptions po;
  po.mill_speed_rad_s = sc.omega;
  po.g = sc.g;
  const power::SizeClass cls{"beads", sc.mass_kg, &bc};
  CoverageRun run;
  run.power = power::estimate_power(std::span(&cls, 1), po);
  run.blocks = bc.blocks.size();
  const std::vector<std::vector<grid::ClassGrid>> groups{power::tracer_group_grids(b, go)};
  const grid::ClassGrid* total = &bc.total;
  run.notes = power::apply_tracer_jackknife(run.power, groups,
                                            std::span<const grid::ClassGrid* const>(&total, 1), po);
  grid::BlockOptions ten = req;
  ten.count = 10;
  ten.t_begin_ms = 0.0;
  ten.t_end_ms = sc.duration_s * 1000.0;
  const grid::BinnedClass naive = grid::bin_class(b, go, ten);
  const power::SizeClass ncls{"beads", sc.mass_kg, &naive};
  const power::PowerResult np = power::estimate_power(std::span(&ncls, 1), po);
  run.naive_w = np[power::Estimator::lever_arm].value_w;
  run.naive_se_w = np[power::Estimator::lever_arm].stderr_w;
  return run;
}

struct CoverageTable {
  double covered95 = 0.0;  // all families: the stated 95 % interval (t quantile)
  double covered2s = 0.0;  // all families: +-2 sigma
  double naive = 0.0;      // all families: 10 blocks, +-2 sigma
  std::string text;
};

/// Coverage of the truth by the lever arm's stated intervals over four families of `seeds`
/// runs each; `text` is a table (markdown).
inline CoverageTable coverage_study(int seeds) {
  struct Family {
    const char* name;
    bool ar1;
    int tracers;
    double duration_s;
  };
  const Family families[] = {{"Markov layers (DEM-like), 1 tracer, 400 s", false, 1, 400.0},
                             {"Markov layers (DEM-like), 3 tracers, 120 s", false, 3, 120.0},
                             {"AR(1) layers, 1 tracer, 400 s", true, 1, 400.0},
                             {"AR(1) layers, 3 tracers, 120 s", true, 3, 120.0}};
  CoverageTable out;
  std::ostringstream s;
  s << "| paths | runs | 95 % interval covers | +-2 sigma covers | naive (10 blocks, 2 sigma) "
       "| mean dof | mean blocks |\n|---|---:|---:|---:|---:|---:|---:|\n";
  int all = 0, c95 = 0, c2 = 0, cn = 0;
  std::uint64_t seed = 1;
  for (const Family& f : families) {
    CoverageScene sc;
    sc.ar1 = f.ar1;
    sc.duration_s = f.duration_s;
    int n = 0, a = 0, b2 = 0, nv = 0;
    double dof = 0.0, blocks = 0.0;
    for (int i = 0; i < seeds; ++i) {
      const CoverageRun run = run_errors(coverage_paths(sc, f.tracers, seed++), sc, 10);
      const power::Estimate& p = run.power[power::Estimator::lever_arm];
      const double err = std::abs(p.value_w - sc.truth_w());
      ++n;
      if (p.determined && err <= power::interval95_w(p)) ++a;
      if (p.determined && err <= 2.0 * p.stderr_w) ++b2;
      if (std::abs(run.naive_w - sc.truth_w()) <= 2.0 * run.naive_se_w) ++nv;
      dof += p.dof;
      blocks += static_cast<double>(run.blocks);
    }
    s << fmt::format("| {} | {} | {:.1f} % | {:.1f} % | {:.1f} % | {:.1f} | {:.1f} |\n", f.name, n,
                     100.0 * a / n, 100.0 * b2 / n, 100.0 * nv / n, dof / n, blocks / n);
    all += n;
    c95 += a;
    c2 += b2;
    cn += nv;
  }
  out.covered95 = static_cast<double>(c95) / all;
  out.covered2s = static_cast<double>(c2) / all;
  out.naive = static_cast<double>(cn) / all;
  s << fmt::format("| all | {} | {:.1f} % | {:.1f} % | {:.1f} % | | |\n", all,
                   100.0 * out.covered95, 100.0 * out.covered2s, 100.0 * out.naive);
  out.text = s.str();
  return out;
}

}  // namespace peptflow::test
