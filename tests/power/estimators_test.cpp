// Power estimators against analytic answers: a rigid segment, several classes, kinetic
// energy fluxes on a ring, and block standard errors under AR(1) correlated noise.
#include "peptflow/power/estimators.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "grid/scenes.hpp"
#include "peptflow/core/error.hpp"

using namespace peptflow;
using namespace peptflow::power;
using grid::BinnedClass;
using grid::BlockOptions;
using grid::GridOptions;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kG = 9.81;

GridOptions polar(std::size_t ntheta = 36) {
  GridOptions o;
  o.radius_mm = 100.0;
  o.length_mm = 200.0;
  o.nr = 10;
  o.ntheta = ntheta;  // multiple of 4: X = 0 and Y = 0 lie on sector edges
  return o;
}

BlockOptions nblocks(std::size_t n) {
  BlockOptions b;
  b.count = n;
  return b;
}

PowerOptions at_speed(double omega) {
  PowerOptions o;
  o.mill_speed_rad_s = omega;
  o.g = kG;
  return o;
}

}  // namespace

TEST_CASE("power: rigid segment turning with the shell", "[power][estimators]") {
  const double Omega = 2 * kPi, M = 5.0;  // 60 rpm, 5 kg
  const test::Segment seg;
  test::SceneTruth truth;
  const LocationBatch b = test::rigid_segment(seg, Omega, 2.5, 24, 1, &truth);
  const BinnedClass bc = grid::bin_class(b, polar(), nblocks(5));
  const SizeClass cls{"beads", M, &bc};
  const PowerResult r = estimate_power(std::span(&cls, 1), at_speed(Omega));
  REQUIRE(r.has_velocity);
  REQUIRE(r.classes.size() == 1);

  // Lever arm: Omega g M X_cm. Exact for the scene's own centroid, and the scene is the
  // analytic segment to within its 2.5 mm lattice (0.3%).
  const double lever_scene = Omega * kG * M * truth.x_mean * 1e-3;
  const double lever_analytic = Omega * kG * M * seg.x_cm() * 1e-3;
  CHECK(r[Estimator::lever_arm].value_w == Approx(lever_scene).epsilon(1e-9));
  CHECK(r[Estimator::lever_arm].value_w == Approx(lever_analytic).epsilon(3e-3));
  CHECK(r[Estimator::lever_arm].value_w ==
        Approx(rpm_to_rad_s(60.0) * kG * M * seg.x_cm() * 1e-3).epsilon(3e-3));
  // Every cell turns at Omega: cell-wise over all cells = over the en-masse cells = lever arm.
  CHECK(r[Estimator::cellwise_all].value_w == Approx(lever_scene).epsilon(1e-9));
  CHECK(r[Estimator::cellwise_en_masse].value_w == Approx(lever_scene).epsilon(1e-9));
  // Rising cells (Vy = Omega X > 0): only the X > 0 part; larger, since the descending
  // part (X < 0) would have subtracted.
  const double rising_scene = Omega * kG * M * truth.x_pos_mean * 1e-3;
  CHECK(r[Estimator::cellwise_rising].value_w == Approx(rising_scene).epsilon(1e-9));
  CHECK(r[Estimator::cellwise_rising].value_w > 1.2 * lever_scene);
  // Energy route, potential part = sum_rising m g Vy = Omega g sum_rising m X: the same.
  CHECK(r.energy_terms.potential_w == Approx(rising_scene).epsilon(1e-9));
  CHECK(r[Estimator::energy].value_w == Approx(r.energy_terms.total()));
  // One class: totals are the class values.
  CHECK(r[Estimator::lever_arm].value_w == r.classes[0][Estimator::lever_arm].value_w);
  CHECK(r.blocks == 5);
  CHECK(r.classes[0][Estimator::lever_arm].block_values_w.size() == 5);
}

TEST_CASE("power: several classes with different masses add up", "[power][estimators]") {
  const double Omega = 3.0;  // 48 samples per arc keep the sampling step under max_gap_ms
  test::Segment s1, s2;
  s2.d = 10.0;
  s2.beta = 0.3;
  test::SceneTruth t1, t2;
  const BinnedClass g1 =
      grid::bin_class(test::rigid_segment(s1, Omega, 4.0, 48, 1, &t1), polar(), nblocks(4));
  const BinnedClass g2 =
      grid::bin_class(test::rigid_segment(s2, Omega, 4.0, 48, 1, &t2), polar(), nblocks(4));
  const std::vector<SizeClass> classes{{"coarse", 3.0, &g1}, {"fine", 7.0, &g2}};
  const PowerResult r = estimate_power(classes, at_speed(Omega));
  const double p1 = Omega * kG * 3.0 * t1.x_mean * 1e-3, p2 = Omega * kG * 7.0 * t2.x_mean * 1e-3;
  CHECK(r.classes[0][Estimator::lever_arm].value_w == Approx(p1).epsilon(1e-9));
  CHECK(r.classes[1][Estimator::lever_arm].value_w == Approx(p2).epsilon(1e-9));
  CHECK(r[Estimator::lever_arm].value_w == Approx(p1 + p2).epsilon(1e-9));
  for (Estimator e : kEstimators) {
    const Estimate& a = r.classes[0][e];
    const Estimate& b = r.classes[1][e];
    CHECK(r[e].value_w == Approx(a.value_w + b.value_w).epsilon(1e-12));
    CHECK(r[e].stderr_w == Approx(std::hypot(a.stderr_w, b.stderr_w)).epsilon(1e-12));
  }
  // Doubling a class's mass doubles its power and nothing else.
  const std::vector<SizeClass> heavier{{"coarse", 6.0, &g1}, {"fine", 7.0, &g2}};
  const PowerResult h = estimate_power(heavier, at_speed(Omega));
  CHECK(h[Estimator::lever_arm].value_w == Approx(2 * p1 + p2).epsilon(1e-9));
  // Mismatched block counts are refused.
  const BinnedClass g3 =
      grid::bin_class(test::rigid_segment(s2, Omega, 8.0, 48, 1), polar(), nblocks(3));
  const std::vector<SizeClass> bad{{"coarse", 3.0, &g1}, {"odd", 1.0, &g3}};
  CHECK_THROWS_AS(estimate_power(bad, at_speed(Omega)), Error);
  const std::vector<SizeClass> no_mass{{"coarse", 0.0, &g1}};
  CHECK_THROWS_AS(estimate_power(no_mass, at_speed(Omega)), OptionError);
}

TEST_CASE("power: energy route on a ring: potential and kinetic energy fluxes",
          "[power][estimators]") {
  // One class on the circle r = 45 mm (the middle of ring 4), moving counter-clockwise at
  // v1 on the lower half (Y < 0) and v2 on the upper half. The rising region is X > 0.
  // Mass flux round the ring: M / T_lap. It rises 2r: P_pot = g (M / T) 2r. It enters the
  // region at v1 and leaves at v2: kinetic outflow (M / T)(v2^2 - v1^2) / 2.
  const double r = 45.0, M = 2.0;
  for (auto [v1, v2] : {std::pair{0.5, 1.5}, std::pair{0.8, 0.8}}) {
    const double T = kPi * r / v1 + kPi * r / v2;  // ms (mm / (m/s) = ms)
    LocationBatch b = test::empty_trajectories();
    const double dt = 0.01;
    double ang = -kPi + 1e-9, t = 0.0;
    while (t <= 10 * T + 0.5 * dt) {
      const double v = std::sin(ang) < 0.0 ? v1 : v2;
      const double x = r * std::cos(ang), y = r * std::sin(ang);
      test::push(b, t, x, y, 0.0, 0.0, -v * std::sin(ang), v * std::cos(ang), 0.0);
      ang += v * dt / r;
      t += dt;
    }
    const BinnedClass bc = grid::bin_class(b, polar(72), nblocks(5));
    const double Omega = 10.0;  // only used for the en-masse set here
    const SizeClass cls{"ring", M, &bc};
    const PowerResult res = estimate_power(std::span(&cls, 1), at_speed(Omega));
    const double mdot = M / (T * 1e-3);  // kg/s
    const double pot = kG * mdot * 2 * r * 1e-3;
    const double kin = mdot * 0.5 * (v2 * v2 - v1 * v1);
    // Tolerance: a 5-degree donor cell is crossed in >= 2.6 ms, and its time is resolved to
    // one 0.01 ms sample per crossing (<= 0.4%).
    CHECK(res.energy_terms.potential_w == Approx(pot).epsilon(2e-3));
    if (v1 != v2)
      CHECK(res.energy_terms.kinetic_w == Approx(kin).epsilon(5e-3));
    else
      CHECK(std::abs(res.energy_terms.kinetic_w) < 1e-6 * pot);  // uniform speed: none gained
  }
}

TEST_CASE("power: block standard errors cover the truth under AR(1) noise; iid errors do not",
          "[power][estimators][stderr]") {
  // A tracer jittering about X0 = 30 mm with AR(1) noise of correlation time 100 samples
  // (1 ms each): lever-arm power Omega g M X_mean, truth Omega g M X0. 10 blocks of 2 s are
  // far longer than the 0.1 s correlation time, so z = (P - truth) / se is ~ t with 9
  // degrees of freedom: P(|z| < 2) = 0.92. The iid standard error ignores the correlation
  // and is too small by sqrt((1 + phi) / (1 - phi)) = 14, so it covers ~11% of the time.
  const double X0 = 30.0, sigma = 5.0, phi = 0.99, Omega = 2.0, M = 1.0;
  const int n = 20000, seeds = 200;
  const double truth = Omega * kG * M * X0 * 1e-3;
  int cover_block = 0, cover_iid = 0;
  double sum_z2 = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
    std::normal_distribution<double> normal(0.0, 1.0);
    LocationBatch b;
    b.add_extra("tracer");
    double e = sigma * normal(rng), sx = 0.0, sxx = 0.0;
    for (int k = 0; k < n; ++k) {
      e = phi * e + sigma * std::sqrt(1 - phi * phi) * normal(rng);
      b.push_back({static_cast<double>(k), X0 + e, -40.0, 0.0, 0.0, 0.0});
      sx += X0 + e;
      sxx += (X0 + e) * (X0 + e);
    }
    const BinnedClass bc = grid::bin_class(b, polar(), nblocks(10));
    const SizeClass cls{"tracer", M, &bc};
    const PowerResult r = estimate_power(std::span(&cls, 1), at_speed(Omega));
    CHECK_FALSE(r.has_velocity);
    const Estimate& p = r[Estimator::lever_arm];
    const double z = (p.value_w - truth) / p.stderr_w;
    sum_z2 += z * z;
    if (std::abs(z) < 2.0) ++cover_block;
    const double mean = sx / n, sd = std::sqrt(sxx / n - mean * mean);
    const double se_iid = Omega * kG * M * sd * 1e-3 / std::sqrt(static_cast<double>(n));
    if (std::abs(p.value_w - truth) < 2.0 * se_iid) ++cover_iid;
  }
  const double cov_block = static_cast<double>(cover_block) / seeds;
  const double cov_iid = static_cast<double>(cover_iid) / seeds;
  // Loose bounds: binomial sd of a coverage over 200 seeds is ~2%.
  CHECK(cov_block > 0.85);
  CHECK(cov_block < 0.99);
  CHECK(cov_iid < 0.30);
  // Var(t_9) = 9/7 = 1.29.
  CHECK(sum_z2 / seeds > 0.8);
  CHECK(sum_z2 / seeds < 2.0);
}

TEST_CASE("power: helpers and options", "[power][estimators]") {
  CHECK(rpm_to_rad_s(60.0) == Approx(2 * kPi));
  const std::vector<double> v{1.0, 2.0, 3.0, 4.0};
  CHECK(block_stderr(v) == Approx(std::sqrt(5.0 / 3.0 / 4.0)));
  CHECK(block_stderr(std::vector<double>{1.0}) == 0.0);
  CHECK(in_agreement(10.0, 1.0, 12.0, 1.0));        // 2 < 2 sqrt(2)
  CHECK_FALSE(in_agreement(10.0, 1.0, 13.0, 1.0));  // 3 > 2.83
  PowerOptions o;
  CHECK_THROWS_AS(o.validate(), OptionError);  // no speed
  o.mill_speed_rad_s = 1.0;
  CHECK_NOTHROW(o.validate());
  o.en_masse_tolerance = 0.0;
  try {
    o.validate();
    FAIL("no error");
  } catch (const OptionError& e) {
    CHECK(e.option() == "power.en_masse_tolerance");
  }
  CHECK(to_string(Estimator::cellwise_en_masse) == "cellwise_en_masse");
}

TEST_CASE("power: cell sets select the documented cells", "[power][estimators]") {
  // Three tracers, each held in one cell for 0.5, 0.3, 0.2 s (by_time weighting) with a
  // prescribed velocity: A rises with the shell (X = +50 mm, omega = Omega), B descends with
  // the shell near the toe (X = -30 mm, omega = Omega), C cascades (X = +20 mm, omega = -2 Omega).
  const double Omega = 4.0, M = 10.0;
  LocationBatch b = test::empty_trajectories();
  struct Cell {
    double x, y, omega, seconds;
  };
  const Cell cells[] = {
      {50.0, -40.0, Omega, 0.5}, {-30.0, -60.0, Omega, 0.3}, {20.0, 10.0, -2 * Omega, 0.2}};
  double t0 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const Cell& c = cells[k];
    // v = omega z x p (m/s): Vy = omega X.
    const double vx = -c.omega * c.y * 1e-3, vy = c.omega * c.x * 1e-3;
    for (int s = 0; s <= static_cast<int>(c.seconds * 1000); ++s)
      test::push(b, t0 + s, c.x, c.y, 0.0, k, vx, vy, 0.0);
    t0 += 10000.0;
  }
  GridOptions o = polar();
  o.weighting = grid::TracerWeighting::by_time;
  const BinnedClass bc = grid::bin_class(b, o, nblocks(1));
  const SizeClass cls{"mix", M, &bc};
  const PowerResult r = estimate_power(std::span(&cls, 1), at_speed(Omega));
  auto term = [&](const Cell& c) { return M * c.seconds * kG * c.x * 1e-3 * c.omega; };
  CHECK(r[Estimator::cellwise_all].value_w ==
        Approx(term(cells[0]) + term(cells[1]) + term(cells[2])));
  CHECK(r[Estimator::cellwise_rising].value_w == Approx(term(cells[0])));
  CHECK(r[Estimator::cellwise_en_masse].value_w == Approx(term(cells[0]) + term(cells[1])));
  CHECK(r[Estimator::lever_arm].value_w ==
        Approx(Omega * kG * M * (0.5 * 0.050 - 0.3 * 0.030 + 0.2 * 0.020)));
  // Rising cells: only A has Vy > 0; potential term M f g Vy.
  CHECK(r.energy_terms.potential_w == Approx(M * 0.5 * kG * Omega * 0.050));
}
