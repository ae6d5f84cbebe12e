// Tests of compute_velocities: exactness, noise level, non-uniform times, gaps, options.
#include "peptflow/track/velocity.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <random>

#include "peptflow/core/error.hpp"

using namespace peptflow;
using namespace peptflow::track;

namespace {

/// One tracer at times `t` with position f(t) (noise-free), tracer id `id`.
template <class F>
LocationBatch trajectory(const std::vector<double>& t, F f, double id = 1.0) {
  LocationBatch b;
  b.add_extra("tracer");
  for (double ti : t) {
    const Eigen::Vector3d p = f(ti);
    b.push_back({ti, p.x(), p.y(), p.z(), 1.0, 100.0});
    b.extras()[0].values.back() = id;
  }
  return b;
}

std::vector<double> irregular_times(std::size_t n, double mean_dt, unsigned long seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.2, 1.8);
  std::vector<double> t(n);
  double now = 100.0;
  for (auto& x : t) {
    x = now;
    now += mean_dt * uni(rng);
  }
  return t;
}

Eigen::Vector3d vel(const LocationBatch& b, std::size_t i) {
  return {b.find_extra("vx")->values[i], b.find_extra("vy")->values[i],
          b.find_extra("vz")->values[i]};
}

}  // namespace

TEST_CASE("velocity: polynomial motion is exact on irregular times, ends included",
          "[track][velocity]") {
  const auto t = irregular_times(200, 1.5, 1);
  const Eigen::Vector3d p0(10, -20, 30), v0(0.3, -0.2, 0.1), a0(1e-3, 2e-3, -5e-4),
      j0(1e-6, -2e-6, 3e-6);
  for (int degree : {1, 2, 3}) {
    auto f = [&](double x) {
      Eigen::Vector3d p = p0 + v0 * x;
      if (degree >= 2) p += 0.5 * a0 * x * x;
      if (degree >= 3) p += j0 * x * x * x;
      return p;
    };
    auto df = [&](double x) {
      Eigen::Vector3d v = v0;
      if (degree >= 2) v += a0 * x;
      if (degree >= 3) v += 3.0 * j0 * x * x;
      return v;
    };
    VelocityOptions o;
    o.degree = degree;
    const auto r = compute_velocities(trajectory(t, f), o);
    REQUIRE(r.locations.size() == t.size());
    CHECK(r.summary.rows_with_velocity == t.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < t.size(); ++i)
      worst = std::max(worst, (vel(r.locations, i) - df(t[i])).norm());
    INFO("degree " << degree);
    CHECK(worst < 1e-9);
  }
}

TEST_CASE("velocity: noise gives the least-squares standard error", "[track][velocity]") {
  // Uniform spacing h, noise sigma per axis, degree 2, window 11: for an interior point the
  // linear coefficient of a centred symmetric fit has variance sigma^2 / (h^2 sum k^2),
  // sum k^2 = 2 (1 + 4 + 9 + 16 + 25) = 110 (the quadratic term is orthogonal to it).
  const double h = 1.0, sigma = 1.0;
  const std::size_t n = 20000;
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = h * static_cast<double>(i);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g(0.0, sigma);
  const Eigen::Vector3d v0(0.5, -0.25, 0.1);
  auto b = trajectory(t, [&](double x) { return Eigen::Vector3d(v0 * x); });
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t c = 1; c <= 3; ++c) b(i, c) += g(rng);
  const auto r = compute_velocities(b, VelocityOptions{});
  const double expected = sigma / (h * std::sqrt(110.0));
  double ss = 0.0, sum = 0.0;
  std::size_t m = 0;
  for (std::size_t i = 5; i + 5 < n; ++i) {
    const Eigen::Vector3d e = vel(r.locations, i) - v0;
    ss += e.squaredNorm();
    sum += e.x();
    ++m;
  }
  const double rms_axis = std::sqrt(ss / (3.0 * static_cast<double>(m)));
  std::printf("[figure] velocity noise: RMS error per axis %.5f mm/ms, theory %.5f mm/ms\n",
              rms_axis, expected);
  // Neighbouring estimates share points: about m / 11 independent ones per axis, so the
  // RMS is known to ~1/sqrt(2 * 3 m / 11) = 1%; 5% is a safe bound.
  CHECK(rms_axis == Approx(expected).epsilon(0.05));
  const double mean = sum / static_cast<double>(m);
  CHECK(std::abs(mean) < 4.0 * expected / std::sqrt(static_cast<double>(m) / 11.0));
}

TEST_CASE("velocity: unbiased on non-uniform times where a uniform-spacing derivative is not",
          "[track][velocity]") {
  // The camera samples faster where it is more sensitive: the interval between locations
  // varies smoothly along the path, dt = h (1 + 0.6 sin(2 pi t / 200 ms)).
  const double h = 1.0;
  std::vector<double> t;
  for (double now = 0.0; now < 20000.0;
       now += h * (1.0 + 0.6 * std::sin(2.0 * std::numbers::pi * now / 200.0)))
    t.push_back(now);
  const std::size_t n = t.size();
  const double mean_dt = (t.back() - t.front()) / static_cast<double>(n - 1);
  const Eigen::Vector3d v0(0.4, 0.0, -0.2);
  const double sigma = 1.0;
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g(0.0, sigma);
  auto clean = trajectory(t, [&](double x) { return Eigen::Vector3d(v0 * x); });
  auto noisy = clean;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t c = 1; c <= 3; ++c) noisy(i, c) += g(rng);
  VelocityOptions o;  // window 11, degree 2
  const auto rc = compute_velocities(clean, o);
  const auto rn = compute_velocities(noisy, o);
  // The naive uniform Savitzky-Golay derivative (window 11, degree 2): sum_k k x_{i+k} /
  // (h_nominal * 110) with the nominal spacing h_nominal = the mean interval.
  auto naive = [&](const LocationBatch& b, std::size_t i) {
    double s = 0.0;
    for (int k = -5; k <= 5; ++k) s += k * b(i + static_cast<std::size_t>(k), LocationBatch::x);
    return s / (mean_dt * 110.0);
  };
  double worst_fit = 0.0, worst_naive = 0.0;
  double fit_sum = 0.0, naive_sum = 0.0;
  std::size_t m = 0;
  for (std::size_t i = 5; i + 5 < n; ++i) {
    worst_fit = std::max(worst_fit, std::abs(vel(rc.locations, i).x() - v0.x()));
    worst_naive = std::max(worst_naive, std::abs(naive(clean, i) - v0.x()));
    // Where sampling is sparse (local interval > 1.3 h), the naive estimate is too high.
    const double local = (t[i + 5] - t[i - 5]) / 10.0;
    if (local > 1.3 * mean_dt) {
      fit_sum += vel(rn.locations, i).x() - v0.x();
      naive_sum += naive(noisy, i) - v0.x();
      ++m;
    }
  }
  const double fit_bias = fit_sum / static_cast<double>(m),
               naive_bias = naive_sum / static_cast<double>(m);
  // Standard error of a mean over m correlated estimates (~m / 11 independent), each with
  // spread at most sigma / (0.4 h sqrt(110)) (the local spacing is at least 0.4 h).
  const double se = sigma / (0.4 * h * std::sqrt(110.0)) / std::sqrt(static_cast<double>(m) / 11.0);
  std::printf(
      "[figure] non-uniform times: max error fit %.2e, naive %.3f mm/ms (v = %.2f); "
      "bias in sparse parts: fit %.5f, naive %.4f mm/ms (SE %.5f)\n",
      worst_fit, worst_naive, v0.x(), fit_bias, naive_bias, se);
  CHECK(worst_fit < 1e-9);
  CHECK(worst_naive > 0.2 * v0.x());
  CHECK(std::abs(fit_bias) < 4.0 * se);
  CHECK(naive_bias > 10.0 * se);
}

TEST_CASE("velocity: gaps split trajectories, no window spans a gap", "[track][velocity]") {
  // Before the gap v1, after it v2 (and a jump in position): noise-free, degree 1, so
  // every point is exact only if no window mixes the two pieces.
  std::vector<double> t;
  for (double x = 0.0; x < 300.0; x += 2.0) t.push_back(x);
  for (double x = 400.0; x < 700.0; x += 2.0) t.push_back(x);
  const Eigen::Vector3d v1(0.2, 0, 0), v2(-0.3, 0.1, 0);
  auto f = [&](double x) {
    return x < 350.0 ? Eigen::Vector3d(v1 * x)
                     : Eigen::Vector3d(Eigen::Vector3d(50, 50, 0) + v2 * x);
  };
  const auto b = trajectory(t, f);
  VelocityOptions o;
  o.degree = 1;
  o.max_gap_ms = 50.0;
  const auto r = compute_velocities(b, o);
  CHECK(r.summary.pieces == 2);
  double worst = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i)
    worst = std::max(worst, (vel(r.locations, i) - (t[i] < 350.0 ? v1 : v2)).norm());
  CHECK(worst < 1e-9);
  o.max_gap_ms = 200.0;  // the gap is not split: points next to it are wrong
  const auto bad = compute_velocities(b, o);
  CHECK(bad.summary.pieces == 1);
  double worst_bad = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i)
    worst_bad = std::max(worst_bad, (vel(bad.locations, i) - (t[i] < 350.0 ? v1 : v2)).norm());
  CHECK(worst_bad > 0.1);
}

TEST_CASE("velocity: short pieces get no velocity and are dropped and counted",
          "[track][velocity]") {
  auto a = trajectory(
      irregular_times(50, 2.0, 3), [](double x) { return Eigen::Vector3d(x, 0, 0); }, 1.0);
  const auto b = trajectory(
      {1000.0, 1001.0, 1002.0}, [](double x) { return Eigen::Vector3d(0, x, 0); }, 2.0);
  a.append(b);
  VelocityOptions o;  // degree 2: needs 4 points
  const auto r = compute_velocities(a, o);
  CHECK(r.summary.short_pieces == 1);
  CHECK(r.summary.dropped_short_rows == 3);
  CHECK(r.summary.rows_with_velocity == 50);
  for (double id : r.locations.find_extra("tracer")->values) CHECK(id == 1.0);
  for (std::size_t i = 0; i < r.locations.size(); ++i) CHECK(vel(r.locations, i).allFinite());
  // With degree 1 (3 points suffice) the short piece is kept: its velocity is (0, 1, 0).
  o.degree = 1;
  const auto r1 = compute_velocities(a, o);
  CHECK(r1.summary.rows_with_velocity == 53);
  CHECK(vel(r1.locations, 51).y() == Approx(1.0));
}

TEST_CASE("velocity: time windows and interleaved tracers", "[track][velocity]") {
  const auto t = irregular_times(300, 1.0, 5);
  const Eigen::Vector3d a0(2e-3, 0, 0);
  auto b = trajectory(
      t, [&](double x) { return Eigen::Vector3d(0.5 * a0 * x * x); }, 1.0);
  auto c = trajectory(
      t, [&](double x) { return Eigen::Vector3d(0, -0.1 * x, 0); }, 2.0);
  for (std::size_t i = 0; i < c.size(); ++i) c(i, LocationBatch::t) += 0.3;  // interleaved
  b.append(c);
  VelocityOptions o;
  o.window_ms = 15.0;
  const auto r = compute_velocities(b, o);
  CHECK(r.summary.rows_with_velocity == 600);
  double worst = 0.0;
  for (std::size_t i = 0; i < r.locations.size(); ++i) {
    const double ti = r.locations(i, LocationBatch::t);
    const bool one = r.locations.find_extra("tracer")->values[i] == 1.0;
    const Eigen::Vector3d truth = one ? Eigen::Vector3d(a0 * ti) : Eigen::Vector3d(0, -0.1, 0);
    worst = std::max(worst, (vel(r.locations, i) - truth).norm());
  }
  CHECK(worst < 1e-9);
}

TEST_CASE("velocity: a time window the location rate cannot fill is widened to min_points",
          "[track][velocity]") {
  // A tracer on a 140 mm circle at 54.5 rpm (omega = 5.709 rad/s = 5.709e-3 rad/ms), sampled
  // every 27 ms (37 locations/s, as virtual PEPT of the DEM sample) for its first 2 s and
  // every 2 ms after. The default window of the chain, 1/20 revolution = 55 ms, holds only 2-3
  // of the sparse locations.
  const double w = 5.709e-3, R = 140.0;
  std::vector<double> t;
  for (double x = 0.0; x < 2000.0; x += 27.0) t.push_back(x);
  for (double x = 2001.0; x < 3000.0; x += 2.0) t.push_back(x);
  const auto b = trajectory(
      t, [&](double x) { return Eigen::Vector3d(R * std::cos(w * x), R * std::sin(w * x), 0.0); });
  const std::size_t sparse = 75;  // locations before 2000 ms
  // Mean speed / (omega R) over the sparse and the dense rows away from the ends and the
  // switch (where windows are one-sided or mixed).
  auto ratios = [&](const VelocityResult& r) {
    double s0 = 0.0, s1 = 0.0;
    std::size_t n0 = 0, n1 = 0;
    for (std::size_t i = 0; i < r.locations.size(); ++i) {
      const double v = vel(r.locations, i).norm() / (w * R);
      const double ti = r.locations(i, LocationBatch::t);
      if (ti > 300.0 && ti < 1700.0) {
        s0 += v;
        ++n0;
      } else if (ti > 2300.0 && ti < 2700.0) {
        s1 += v;
        ++n1;
      }
    }
    return std::pair(n0 ? s0 / static_cast<double>(n0) : 0.0, s1 / static_cast<double>(n1));
  };
  VelocityOptions o;
  o.window_ms = 55.0;
  const auto dropped = compute_velocities(b, o);  // no widening: the sparse rows get nothing
  CHECK(dropped.summary.dropped_singular_rows >= sparse - 2);
  CHECK(dropped.summary.widened_rows == 0);
  o.min_points = 5;
  const auto widened = compute_velocities(b, o);
  CHECK(widened.summary.rows_with_velocity == t.size());
  // The sparse rows, and the dense ones next to the switch, are widened; the dense are not.
  CHECK(widened.summary.widened_rows >= sparse - 1);
  CHECK(widened.summary.widened_rows <= sparse + 2);
  const double mean_span =
      widened.summary.widened_span_ms / static_cast<double>(widened.summary.widened_rows);
  CHECK(mean_span == Approx(4 * 27.0).margin(2.0));
  // A quadratic fit over n points at spacing h reads the speed low by about
  // (omega h)^2 / 6 * sum k^4 / sum k^2 (less the next order, + (omega h)^4 / 120 * sum k^6 /
  // sum k^2): 1.3 % for 5 points, 6.9 % for 11 points; over the 55 ms time window of the
  // dense part, 0.25 %.
  const auto [sparse5, dense5] = ratios(widened);
  CHECK(sparse5 == Approx(1.0 - 0.0134).margin(0.003));
  CHECK(dense5 == Approx(1.0 - 0.0025).margin(0.001));
  VelocityOptions points;  // the old default: 11 points everywhere
  const auto [sparse11, dense11] = ratios(compute_velocities(b, points));
  CHECK(sparse11 == Approx(1.0 - 0.069).margin(0.003));
  CHECK(dense11 > 0.999);
  o.min_points = 4;
  CHECK_THROWS_AS(o.validate(), OptionError);
  o.min_points = 3;  // fewer than degree + 2
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("'min_points'"));
}

TEST_CASE("velocity: weighting by error tames a bad location", "[track][velocity]") {
  std::vector<double> t;
  for (int i = 0; i < 41; ++i) t.push_back(i * 1.0);
  auto b = trajectory(t, [](double x) { return Eigen::Vector3d(0.2 * x, 0, 0); });
  b(20, LocationBatch::x) += 30.0;      // a bad location ...
  b(20, LocationBatch::error) = 100.0;  // ... that says so
  VelocityOptions o;
  o.degree = 1;
  const auto plain = compute_velocities(b, o);
  o.weight_by_error = true;
  const auto weighted = compute_velocities(b, o);
  // At row 17 the outlier is 3 steps ahead: unweighted it pulls the slope by
  // 30 * 3 / 110 = 0.82 mm/ms; weighted by 1e-4 relative, by < 1e-3.
  CHECK(std::abs(vel(plain.locations, 17).x() - 0.2) > 0.5);
  CHECK(std::abs(vel(weighted.locations, 17).x() - 0.2) < 1e-3);
  b(3, LocationBatch::error) = 0.0;
  CHECK_THROWS_AS(compute_velocities(b, o), OptionError);
}

TEST_CASE("velocity: options are validated by name", "[track][velocity]") {
  auto option_of = [](VelocityOptions o) -> std::string {
    try {
      o.validate();
    } catch (const OptionError& e) {
      return e.option();
    }
    return "";
  };
  VelocityOptions o;
  CHECK(option_of(o).empty());
  auto bad = o;
  bad.degree = 0;
  CHECK(option_of(bad) == "degree");
  bad.degree = 4;
  CHECK(option_of(bad) == "degree");
  bad = o;
  bad.window = 10;
  CHECK(option_of(bad) == "window");
  bad.window = 1;
  CHECK(option_of(bad) == "window");
  bad = o;
  bad.degree = 3;
  bad.window = 3;  // 3 points, 4 coefficients
  CHECK(option_of(bad) == "window");
  bad = o;
  bad.window_ms = -1.0;
  CHECK(option_of(bad) == "window_ms");
  bad = o;
  bad.max_gap_ms = 0.0;
  CHECK(option_of(bad) == "max_gap_ms");
  // The error message names the option too.
  bad = o;
  bad.degree = 5;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("'degree'"));
}
