// Standard errors that cover: t quantiles, Welch-Satterthwaite, the jackknife over tracers,
// the memory of a class, and the coverage of the stated 95 % interval on correlated paths
// with known truth (tests/power/coverage_scene.hpp).
#include "peptflow/power/uncertainty.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>

#include "peptflow/core/error.hpp"
#include "power/coverage_scene.hpp"

using namespace peptflow;
using namespace peptflow::power;

TEST_CASE("uncertainty: Student-t quantiles", "[power][uncertainty]") {
  // Tabulated two-sided 95 % points.
  CHECK(t_quantile(0.95, 1) == Approx(12.7062).epsilon(1e-5));
  CHECK(t_quantile(0.95, 2) == Approx(4.30265).epsilon(1e-5));
  CHECK(t_quantile(0.95, 9) == Approx(2.26216).epsilon(1e-5));
  CHECK(t_quantile(0.95, 30) == Approx(2.04227).epsilon(1e-5));
  CHECK(t_quantile(0.95, std::numeric_limits<double>::infinity()) == Approx(1.95996).epsilon(1e-5));
  CHECK(t_quantile(0.6826894921, 1e9) == Approx(1.0).epsilon(1e-6));
  CHECK(t_quantile(0.95, 2.5) > t_quantile(0.95, 3));  // fractional dof in between
  CHECK(t_quantile(0.95, 2.5) < t_quantile(0.95, 2));
  CHECK_THROWS_AS(t_quantile(1.0, 3), OptionError);
  CHECK_THROWS_AS(t_quantile(0.95, 0), OptionError);
}

TEST_CASE("uncertainty: Welch-Satterthwaite and the t agreement test", "[power][uncertainty]") {
  const double inf = std::numeric_limits<double>::infinity();
  // Equal terms: nu = (2 s^2)^2 / (2 s^4 / d) = 2 d.
  const double se[2] = {1.0, 1.0}, d9[2] = {9.0, 9.0};
  CHECK(satterthwaite_dof(se, d9) == Approx(18.0));
  const double d_inf[2] = {9.0, inf};
  CHECK(satterthwaite_dof(se, d_inf) == Approx(36.0));  // (2)^2 / (1/9)
  // 3.5 W apart, combined se 1.414 W: with many dof t = 1.96 (2.77 W): no; with 2 dof each
  // nu = 4, t = 2.776 (3.93 W): yes; 4.5 W apart: no.
  CHECK(in_agreement_t(10.0, 1.0, 1e9, 12.5, 1.0, 1e9));
  CHECK_FALSE(in_agreement_t(10.0, 1.0, 1e9, 13.5, 1.0, 1e9));
  CHECK(in_agreement_t(10.0, 1.0, 2.0, 13.5, 1.0, 2.0));
  CHECK_FALSE(in_agreement_t(10.0, 1.0, 2.0, 14.5, 1.0, 2.0));
  CHECK_FALSE(in_agreement_t(10.0, 1.0, 0.0, 10.0, 1.0, 9.0));  // not determined: never agrees
  // The half-width the report prints for the difference: t_{0.975,4} sqrt(2) = 3.926 W.
  CHECK(agreement_interval95_w(1.0, 2.0, 1.0, 2.0) == Approx(2.776445 * std::sqrt(2.0)));
  CHECK(std::isnan(agreement_interval95_w(1.0, 0.0, 1.0, 9.0)));
  Estimate e;
  e.stderr_w = 0.5;
  e.dof = 9;
  e.determined = true;
  CHECK(interval95_w(e) == Approx(0.5 * 2.26216).epsilon(1e-5));
  e.determined = false;
  CHECK(std::isnan(interval95_w(e)));
}

TEST_CASE("uncertainty: the jackknife of a mean is sd / sqrt(n)", "[power][uncertainty]") {
  const std::vector<double> x{1.0, 4.0, 2.0, 7.0, 5.0};
  double mean = 0.0;
  for (double v : x) mean += v / 5.0;
  std::vector<double> loo;
  for (double v : x) loo.push_back((5.0 * mean - v) / 4.0);
  double ss = 0.0;
  for (double v : x) ss += (v - mean) * (v - mean);
  CHECK(jackknife_stderr(loo) == Approx(std::sqrt(ss / 4.0 / 5.0)).epsilon(1e-12));
}

TEST_CASE("uncertainty: the jackknife over three tracers is sd / sqrt(3) of their lever arms",
          "[power][uncertainty]") {
  test::CoverageScene sc;
  sc.duration_s = 60.0;
  const LocationBatch b = test::coverage_paths(sc, 3, 11);
  const test::CoverageRun run = test::run_errors(b, sc, 10);
  const Estimate& p = run.power[Estimator::lever_arm];
  REQUIRE(p.source == ErrorSource::tracers);
  CHECK(p.dof == 2.0);
  // Each tracer's own lever arm (equal weighting: the class value is their mean).
  std::vector<double> per;
  for (int k = 0; k < 3; ++k) {
    LocationBatch one;
    one.add_extra("tracer");
    for (std::size_t i = 0; i < b.size(); ++i)
      if (b.find_extra("tracer")->values[i] == k) one.append(b, i, 1);
    per.push_back(test::run_errors(one, sc, 10).power[Estimator::lever_arm].value_w);
  }
  const double mean = (per[0] + per[1] + per[2]) / 3.0;
  CHECK(p.value_w == Approx(mean).epsilon(1e-9));
  double ss = 0.0;
  for (double v : per) ss += (v - mean) * (v - mean);
  CHECK(p.stderr_w == Approx(std::sqrt(ss / 2.0 / 3.0)).epsilon(1e-9));
  // The class grids must match the classes.
  PowerResult copy = run.power;
  CHECK_THROWS_AS(apply_tracer_jackknife(copy, {}, {}, PowerOptions{}), OptionError);
}

TEST_CASE("uncertainty: the memory of a class from its layer changes", "[power][uncertainty]") {
  // Layers kept with probability q per circulation: the layer-mean series is AR(1) with
  // coefficient q, integrated time (1 + q) / (1 - q) circulations of 1.3 s; windows of two
  // revolutions (2 s) are the floor. Tolerance: the estimate from 1500 s (~750 windows)
  // scatters by ~20 % between seeds.
  for (double q : {0.0, 0.5, 0.8}) {
    test::CoverageScene sc;
    sc.keep_layer = q;
    sc.duration_s = 1500.0;
    const LocationBatch b = test::coverage_paths(sc, 1, 7);
    const auto m = memory_time_ms(b, 2 * sc.revolution_ms(), 100.0);
    REQUIRE(m);
    const double expect = std::max((1 + q) / (1 - q) * sc.circulation_s * 1000.0, 2000.0);
    INFO("q " << q << " memory " << *m << " ms, expected " << expect);
    CHECK(*m > 0.65 * expect);
    CHECK(*m < 1.5 * expect);
  }
  // Too short to tell.
  test::CoverageScene sc;
  sc.duration_s = 5.0;
  CHECK_FALSE(memory_time_ms(test::coverage_paths(sc, 1, 1), 2 * sc.revolution_ms(), 100.0));
}

TEST_CASE("uncertainty: one block and one tracer is not determined, never 0 W",
          "[power][uncertainty]") {
  test::CoverageScene sc;
  sc.duration_s = 6.0;
  const LocationBatch b = test::coverage_paths(sc, 1, 3);
  const test::CoverageRun run = test::run_errors(b, sc, 10);
  CHECK(run.blocks == 1);
  const Estimate& p = run.power[Estimator::lever_arm];
  CHECK_FALSE(p.determined);
  CHECK(p.source == ErrorSource::none);
  CHECK(std::isnan(interval95_w(p)));
  REQUIRE(run.notes.size() == 1);
  CHECK(run.notes[0].find("not determined") != std::string::npos);
}

TEST_CASE("uncertainty: the 95 % interval covers the truth on correlated paths",
          "[power][uncertainty][coverage]") {
  // Four families of paths with known truth (coverage_scene.hpp): layers that persist for
  // several circulations (Markov, "DEM-like") or drift as AR(1), seen through one long-run
  // tracer (time blocks as long as the memory decide) or three tracers (the jackknife, 2
  // degrees of freedom). The stated interval is the one the report prints: t_{0.975,dof} se.
  // 120 runs each, 480 in all: the binomial sd of a 95 % coverage is sqrt(0.95 0.05 / 480) =
  // 1.0 %, so the band is 3 binomial sd (95 +- 3 %; wider only for fewer runs).
  int seeds = 120;
  if (const char* s = std::getenv("PEPTFLOW_COVERAGE_SEEDS")) seeds = std::atoi(s);
  const test::CoverageTable t = test::coverage_study(seeds);
  std::cout << t.text;
  const double runs = 4.0 * seeds;
  const double band = std::max(0.03, 3.0 * std::sqrt(0.95 * 0.05 / runs));
  INFO("coverage of the stated 95 % interval " << t.covered95 << " over " << runs << " runs");
  CHECK(std::abs(t.covered95 - 0.95) < band);
  // The naive errors this replaces (10 time blocks, 2 sigma) cover less on these paths.
  CHECK(t.naive < t.covered95 - 0.05);
}
