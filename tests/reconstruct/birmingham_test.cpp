// Tests of the Birmingham method: against a long-double reference of pept's algorithm,
// against the known truth of generated scenes, and on the hard cases.
#include "peptflow/reconstruct/birmingham.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "peptflow/core/error.hpp"
#include "reconstruct/reference.hpp"
#include "reconstruct/scene.hpp"

using namespace peptflow;
using namespace peptflow::reconstruct;
using peptflow::test::Camera;
using peptflow::test::make_scene;
using peptflow::test::Point3;

namespace {

/// RMS 3-D distance of locations from the standard circle at their times.
struct Rms {
  double x = 0, y = 0, z = 0, r = 0;
};
Rms rms_vs_circle(const LocationBatch& loc) {
  Rms e;
  for (std::size_t i = 0; i < loc.size(); ++i) {
    const Point3 p = test::standard_circle(loc(i, LocationBatch::t));
    const double dx = loc(i, 1) - p.x, dy = loc(i, 2) - p.y, dz = loc(i, 3) - p.z;
    e.x += dx * dx;
    e.y += dy * dy;
    e.z += dz * dz;
  }
  const double n = static_cast<double>(loc.size());
  e.r = std::sqrt((e.x + e.y + e.z) / n);
  e.x = std::sqrt(e.x / n);
  e.y = std::sqrt(e.y / n);
  e.z = std::sqrt(e.z / n);
  return e;
}

/// Two lines through `p` with directions a and b (unit not required), 600 mm long.
void push_line(LorBatch& b, double t, Point3 p, Point3 d) {
  const double n = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  const double s = 300.0 / n;
  b.push_back({t, p.x - s * d.x, p.y - s * d.y, p.z - s * d.z, p.x + s * d.x, p.y + s * d.y,
               p.z + s * d.z});
}

}  // namespace

TEST_CASE("fast kernel matches the long-double reference of pept's algorithm", "[reconstruct]") {
  const Camera cam;
  for (double corrupt : {0.0, 0.2, 0.5, 0.9}) {
    const auto scene = make_scene(cam, test::standard_circle, 200 * 60, 20.0, corrupt, 11);
    for (double fopt : {0.05, 0.3, 0.5, 0.7, 1.0}) {
      for (std::size_t size :
           {std::size_t{3}, std::size_t{10}, std::size_t{200}, std::size_t{1000}}) {
        BirminghamOptions o;
        o.fopt = fopt;
        SampleWorkspace ws;
        std::size_t compared = 0;
        for (std::size_t s = 0; s + size <= scene.lors.size() && compared < 40; s += size) {
          const double* rows = scene.lors.data() + 7 * s;
          const SampleResult r = locate_sample(rows, size, o, ws);
          const auto ref = test::reference_birmingham(rows, size, fopt);
          const auto nfin = static_cast<std::size_t>(static_cast<double>(size) * fopt);
          if (nfin < 2) {
            CHECK_FALSE(r.valid);
            CHECK(r.reason == RejectReason::too_few_lines);
            continue;
          }
          INFO("corrupt " << corrupt << " fopt " << fopt << " size " << size << " start " << s);
          REQUIRE(ref.valid);
          REQUIRE(r.valid);
          CHECK(r.n_used == nfin);
          CHECK(r.n_used == ref.n_used);
          CHECK(std::abs(r.x - static_cast<double>(ref.x)) < 1e-6);
          CHECK(std::abs(r.y - static_cast<double>(ref.y)) < 1e-6);
          CHECK(std::abs(r.z - static_cast<double>(ref.z)) < 1e-6);
          CHECK(std::abs(r.error - static_cast<double>(ref.error)) < 1e-6);
          CHECK(std::abs(r.t - static_cast<double>(ref.t)) < 1e-9);
          ++compared;
        }
        if (static_cast<std::size_t>(static_cast<double>(size) * fopt) >= 2) CHECK(compared > 0);
      }
    }
  }
}

TEST_CASE("standard scene: precision as the physics predicts", "[reconstruct]") {
  // Blur sigma = 4 mm per endpoint: a line's position at mid-depth has sigma 4/sqrt(2) =
  // 2.83 mm per transverse axis; fopt*N = 100 lines average it to ~0.28 mm, and keeping
  // the closest lines makes it smaller, while the tilt of the lines couples the poorer
  // depth (z) error into x and y: within a factor 2 either way. Depth is worse: the
  // lines' angles to the face normal are small. pept reports 0.875 mm 3-D on this scene.
  const Camera cam;
  const auto scene = make_scene(cam, test::standard_circle, 200 * 500, 20.0, 0.2, 5);
  ReconstructSummary sum;
  const LocationBatch loc = birmingham(scene.lors, {}, &sum);
  REQUIRE(loc.size() == 500);
  CHECK(sum.samples == 500);
  CHECK(sum.rejected_total() == 0);
  const Rms e = rms_vs_circle(loc);
  const double transverse = 4.0 / std::sqrt(2.0) / std::sqrt(100.0);
  CHECK(e.x < 2.0 * transverse);
  CHECK(e.y < 2.0 * transverse);
  CHECK(e.x > 0.5 * transverse);  // not suspiciously good either
  CHECK(e.y > 0.5 * transverse);
  CHECK(e.z > e.x);
  CHECK(e.r > 0.5);
  CHECK(e.r < 1.2);
  for (std::size_t i = 0; i < loc.size(); ++i) {
    CHECK(loc(i, LocationBatch::n_used) == 100.0);
    CHECK(loc(i, LocationBatch::error) > 0.0);
    CHECK(loc(i, LocationBatch::error) < 10.0);
  }
}

TEST_CASE("robust method keeps its precision at 60% corrupt LoRs", "[reconstruct]") {
  const Camera cam;
  const auto clean = make_scene(cam, test::standard_circle, 200 * 300, 20.0, 0.2, 21);
  const auto dirty = make_scene(cam, test::standard_circle, 200 * 300, 20.0, 0.6, 22);
  BirminghamOptions classic, robust;
  robust.method = Method::robust;
  const Rms c20 = rms_vs_circle(birmingham(clean.lors, classic));
  const Rms c60 = rms_vs_circle(birmingham(dirty.lors, classic));
  const Rms r20 = rms_vs_circle(birmingham(clean.lors, robust));
  const Rms r60 = rms_vs_circle(birmingham(dirty.lors, robust));
  INFO("classic 20% " << c20.r << " 60% " << c60.r << "; robust 20% " << r20.r << " 60% " << r60.r);
  CHECK(c60.r > 1.5 * c20.r);   // the classic method does degrade
  CHECK(r60.r < 0.6 * c60.r);   // the robust one much less
  CHECK(r60.r < 1.3 * c20.r);   // near the clean-data classic value
  CHECK(r20.r < 1.05 * c20.r);  // and no worse on clean data
}

TEST_CASE("robust: the data-dependent tuning constant beats tukey_c alone", "[reconstruct]") {
  // A line's residual is 2-D; there Tukey's 4.685 is 92.9 % efficient for a Gaussian blur
  // and 6.0 97.4 %, so with few corrupt lines near the tracer choosing 6.0 lowers the mean
  // squared error by up to 1 - 0.929 / 0.974 = 4.6 % (and no choice can lower it below
  // 0.929 of tukey_c's: least squares over the true lines is the bound). The same samples
  // are located both ways, so the per-sample differences of squared errors are paired:
  // their mean must exceed 4 of its standard errors. At 60 % corrupt lines the choice must
  // not cost more than 3 standard errors.
  const Camera cam;
  for (double corrupt : {0.2, 0.6}) {
    const auto scene = make_scene(cam, test::standard_circle, 200 * 2000, 20.0, corrupt, 31);
    BirminghamOptions o;
    o.method = Method::robust;
    const LocationBatch now = birmingham(scene.lors, o);
    o.tukey_c_efficient = 0.0;
    const LocationBatch old = birmingham(scene.lors, o);
    REQUIRE(now.size() == old.size());
    REQUIRE(now.size() == 2000);
    double sum = 0, sum2 = 0, mse_old = 0;
    for (std::size_t i = 0; i < now.size(); ++i) {
      // Sample i both ways (its time, the mean of the lines used, differs a little).
      REQUIRE(std::abs(now(i, 0) - old(i, 0)) < 1.0);
      auto e2 = [&](const LocationBatch& b) {
        const Point3 p = test::standard_circle(b(i, 0));
        return std::pow(b(i, 1) - p.x, 2) + std::pow(b(i, 2) - p.y, 2) + std::pow(b(i, 3) - p.z, 2);
      };
      const double d = e2(old) - e2(now);
      sum += d;
      sum2 += d * d;
      mse_old += e2(old);
    }
    const double n = static_cast<double>(now.size());
    const double mean = sum / n, se = std::sqrt((sum2 / n - mean * mean) / n);
    mse_old /= n;
    INFO("corrupt " << corrupt << ": MSE old " << mse_old << " mm^2, gain " << mean << " +- " << se
                    << " (" << 100 * mean / mse_old << " %)");
    if (corrupt < 0.5) {
      CHECK(mean > 4 * se);
      CHECK(mean < (1 - 0.929) * mse_old + 3 * se);
    } else {
      CHECK(mean > -3 * se);
    }
  }
}

TEST_CASE("identical results for every thread count", "[reconstruct]") {
  const auto scene = make_scene(Camera{}, test::standard_circle, 50000, 20.0, 0.2, 3);
  BirminghamOptions o;
  o.sample_size = 150;
  o.overlap = 50;
  o.threads = 1;
  const LocationBatch one = birmingham(scene.lors, o);
  REQUIRE(one.size() == (50000 - 150) / 100 + 1);
  for (std::size_t t : {2, 3, 7}) {
    o.threads = t;
    CHECK(birmingham(scene.lors, o) == one);
  }
  o.method = Method::robust;
  o.threads = 1;
  const LocationBatch r1 = birmingham(scene.lors, o);
  o.threads = 3;
  CHECK(birmingham(scene.lors, o) == r1);
}

TEST_CASE("all-parallel and near-parallel lines are rejected, not a garbage point",
          "[reconstruct]") {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 5.0);
  SECTION("exactly parallel") {
    LorBatch b;
    for (int i = 0; i < 200; ++i) push_line(b, i, Point3{g(rng), g(rng), 300}, Point3{0, 0, 1});
    const auto r = locate_sample(b, 0, 200, {});
    CHECK_FALSE(r.valid);
    CHECK((r.reason == RejectReason::near_parallel || r.reason == RejectReason::ill_conditioned));
  }
  SECTION("tilted parallel") {
    LorBatch b;
    for (int i = 0; i < 200; ++i)
      push_line(b, i, Point3{g(rng), g(rng), 300}, Point3{0.3, -0.2, 1});
    const auto r = locate_sample(b, 0, 200, {});
    CHECK_FALSE(r.valid);
  }
  SECTION("angular spread of 1e-5 rad") {
    std::normal_distribution<double> a(0.0, 1e-5);
    LorBatch b;
    for (int i = 0; i < 200; ++i)
      push_line(b, i, Point3{g(rng), g(rng), 300}, Point3{a(rng), a(rng), 1});
    const auto r = locate_sample(b, 0, 200, {});
    CHECK_FALSE(r.valid);
    CHECK(r.reason == RejectReason::near_parallel);
  }
  SECTION("angular spread of 0.1 rad is fine") {
    std::normal_distribution<double> a(0.0, 0.1), small(0.0, 0.5);
    LorBatch b;
    for (int i = 0; i < 200; ++i)
      push_line(b, i, Point3{10 + small(rng), -5 + small(rng), 300 + small(rng)},
                Point3{a(rng), a(rng), 1});
    const auto r = locate_sample(b, 0, 200, {});
    REQUIRE(r.valid);
    CHECK(std::abs(r.x - 10) < 0.5);
    CHECK(std::abs(r.y + 5) < 0.5);
  }
  SECTION("one LoR repeated") {
    LorBatch b;
    for (int i = 0; i < 200; ++i) push_line(b, i, Point3{1, 2, 300}, Point3{0.2, 0.1, 1});
    const auto r = locate_sample(b, 0, 200, {});
    CHECK_FALSE(r.valid);
  }
}

TEST_CASE("coordinates offset by 10^6 mm give the same point", "[reconstruct]") {
  const Camera cam;
  const auto plain = make_scene(cam, test::standard_circle, 200 * 20, 20.0, 0.2, 8);
  const auto shifted =
      make_scene(cam, test::standard_circle, 200 * 20, 20.0, 0.2, 8, Point3{1e6, -1e6, 1e6});
  SampleWorkspace ws;
  for (std::size_t s = 0; s < 20; ++s) {
    const auto a = locate_sample(plain.lors.data() + 7 * 200 * s, 200, {}, ws);
    const auto b = locate_sample(shifted.lors.data() + 7 * 200 * s, 200, {}, ws);
    REQUIRE(a.valid);
    REQUIRE(b.valid);
    // The inputs themselves are rounded to ~1.2e-10 mm at 10^6 mm.
    CHECK(std::abs((b.x - 1e6) - a.x) < 1e-6);
    CHECK(std::abs((b.y + 1e6) - a.y) < 1e-6);
    CHECK(std::abs((b.z - 1e6) - a.z) < 1e-6);
    CHECK(std::abs(b.error - a.error) < 1e-6);
    CHECK(b.n_used == a.n_used);
  }
}

TEST_CASE("tracer at the edge of the field of view", "[reconstruct]") {
  const Camera cam;
  const Point3 truth{290.0, -240.0, 30.0};
  const auto scene = make_scene(
      cam, [&](double) { return truth; }, 200 * 50, 20.0, 0.2, 9);
  const LocationBatch loc = birmingham(scene.lors);
  REQUIRE(loc.size() == 50);
  double e2 = 0;
  for (std::size_t i = 0; i < loc.size(); ++i) {
    const double dx = loc(i, 1) - truth.x, dy = loc(i, 2) - truth.y, dz = loc(i, 3) - truth.z;
    e2 += dx * dx + dy * dy + dz * dz;
  }
  // At the corner only steep lines reach both faces: worse than the centre, still mm-level.
  // At the corner (10 mm from two edges, 30 mm from face 1) the LoRs that reach both
  // faces lean one way only, within tan = [-0.33, 0.02] rad of the normal: transverse
  // precision stays near the centre's, depth degrades by ~1/(spread of tan) ~ 10x.
  // The estimate must stay unbiased: mean error within 4 standard errors.
  for (int a = 1; a <= 3; ++a) {
    const double tv = a == 1 ? truth.x : a == 2 ? truth.y : truth.z;
    double s1 = 0, s2 = 0;
    for (std::size_t i = 0; i < loc.size(); ++i) {
      s1 += loc(i, a) - tv;
      s2 += (loc(i, a) - tv) * (loc(i, a) - tv);
    }
    const double rms = std::sqrt(s2 / 50), mean = s1 / 50;
    INFO("axis " << a << " rms " << rms << " mean " << mean);
    CHECK(rms < (a == 3 ? 8.0 : 1.5));
    CHECK(std::abs(mean) < 4.0 * rms / std::sqrt(50.0));
  }
}

TEST_CASE("two or three LoRs per sample", "[reconstruct]") {
  BirminghamOptions o;
  o.fopt = 1.0;
  LorBatch b;
  // Two skew lines: x-axis line at z = 299, y-axis-ish line at z = 301 through (5, 0).
  b.push_back({1.0, -300, 0, 299, 300, 0, 299});
  b.push_back({3.0, 5, -300, 301, 5, 300, 301});
  const auto r = locate_sample(b, 0, 2, o);
  REQUIRE(r.valid);
  // The least-squares point of two skew lines is the midpoint of their common normal.
  CHECK(r.x == Approx(5.0).margin(1e-9));
  CHECK(r.y == Approx(0.0).margin(1e-9));
  CHECK(r.z == Approx(300.0).margin(1e-9));
  CHECK(r.error == Approx(1.0).margin(1e-9));
  CHECK(r.t == Approx(2.0));
  CHECK(r.n_used == 2);
  o.fopt = 0.5;  // floor(2 * 0.5) = 1 line: no point
  const auto r1 = locate_sample(b, 0, 2, o);
  CHECK_FALSE(r1.valid);
  CHECK(r1.reason == RejectReason::too_few_lines);
  b.push_back({5.0, 0, 0, 0, 10, 0, 600});
  o.fopt = 0.5;  // floor(3 * 0.5) = 1
  CHECK(locate_sample(b, 0, 3, o).reason == RejectReason::too_few_lines);
  o.fopt = 0.7;  // floor(2.1) = 2
  const auto r2 = locate_sample(b, 0, 3, o);
  REQUIRE(r2.valid);
  CHECK(r2.n_used == 2);
}

TEST_CASE("duplicated LoRs", "[reconstruct]") {
  const auto scene = make_scene(Camera{}, test::standard_circle, 100, 20.0, 0.2, 12);
  LorBatch doubled;
  for (std::size_t i = 0; i < scene.lors.size(); ++i) {
    doubled.append(scene.lors, i, 1);
    doubled.append(scene.lors, i, 1);
  }
  BirminghamOptions o;
  o.fopt = 1.0;  // duplicating every line leaves the least-squares point unchanged
  const auto a = locate_sample(scene.lors, 0, 100, o);
  const auto b = locate_sample(doubled, 0, 200, o);
  REQUIRE(a.valid);
  REQUIRE(b.valid);
  CHECK(std::abs(a.x - b.x) < 1e-9);
  CHECK(std::abs(a.y - b.y) < 1e-9);
  CHECK(std::abs(a.z - b.z) < 1e-9);
  o.fopt = 0.5;  // and trimming agrees with the reference
  const auto c = locate_sample(doubled, 0, 200, o);
  const auto ref = test::reference_birmingham(doubled.data(), 200, 0.5);
  REQUIRE(c.valid);
  CHECK(std::abs(c.x - static_cast<double>(ref.x)) < 1e-6);
  CHECK(std::abs(c.z - static_cast<double>(ref.z)) < 1e-6);
}

TEST_CASE("robust: every line eight times gives the same point (a median among ties)",
          "[reconstruct]") {
  // With fopt 1 the classic set is every line either way, and the lower median of the
  // eight-fold distances is the original's: the scale, the Tukey weights (eight times each)
  // and so the point are the same. What differs is the order of rounding in the sums, which
  // can change the IRLS stopping step by one: the tolerance is that step (1e-4 mm).
  const auto scene = make_scene(Camera{}, test::standard_circle, 100, 20.0, 0.2, 14);
  LorBatch eightfold;
  for (std::size_t i = 0; i < scene.lors.size(); ++i)
    for (int k = 0; k < 8; ++k) eightfold.append(scene.lors, i, 1);
  BirminghamOptions o;
  o.method = Method::robust;
  o.fopt = 1.0;
  const auto a = locate_sample(scene.lors, 0, 100, o);
  const auto b = locate_sample(eightfold, 0, 800, o);
  REQUIRE(a.valid);
  REQUIRE(b.valid);
  const double tol = o.robust_tolerance_mm;
  CHECK(std::abs(a.x - b.x) < tol);
  CHECK(std::abs(a.y - b.y) < tol);
  CHECK(std::abs(a.z - b.z) < tol);
  CHECK(std::abs(a.error - b.error) < tol);
  CHECK(b.n_used == 8 * a.n_used);
}

TEST_CASE("zero-length LoRs are dropped and counted", "[reconstruct]") {
  const auto scene = make_scene(Camera{}, test::standard_circle, 190, 20.0, 0.2, 13);
  LorBatch with_zero;
  for (std::size_t i = 0; i < 190; ++i) {
    with_zero.append(scene.lors, i, 1);
    if (i % 19 == 0) with_zero.push_back({scene.lors(i, 0), 1, 2, 3, 1, 2, 3});
  }
  REQUIRE(with_zero.size() == 200);
  const auto a = locate_sample(scene.lors, 0, 190, {});
  const auto b = locate_sample(with_zero, 0, 200, {});
  REQUIRE(b.valid);
  CHECK(b.zero_length == 10);
  CHECK(b.n_used == a.n_used);
  CHECK(std::abs(a.x - b.x) < 1e-9);
  CHECK(std::abs(a.z - b.z) < 1e-9);
  LorBatch all_zero;
  for (int i = 0; i < 50; ++i) all_zero.push_back({double(i), 4, 4, 4, 4, 4, 4});
  const auto c = locate_sample(all_zero, 0, 50, {});
  CHECK_FALSE(c.valid);
  CHECK(c.reason == RejectReason::too_few_lines);
  CHECK(c.zero_length == 50);
  ReconstructSummary sum;
  BirminghamOptions o;
  o.sample_size = 50;
  birmingham(all_zero, o, &sum);
  CHECK(sum.zero_length_lors == 50);
  CHECK(sum.rejected_for(RejectReason::too_few_lines) == 1);
}

TEST_CASE("non-finite input skips the sample, never a NaN location", "[reconstruct]") {
  auto scene = make_scene(Camera{}, test::standard_circle, 1000, 20.0, 0.2, 14);
  scene.lors(250, 3) = std::numeric_limits<double>::quiet_NaN();  // sample 1
  scene.lors(777, 5) = std::numeric_limits<double>::infinity();   // sample 3
  ReconstructSummary sum;
  const LocationBatch loc = birmingham(scene.lors, {}, &sum);
  CHECK(loc.size() == 3);
  CHECK(sum.samples == 5);
  CHECK(sum.rejected_for(RejectReason::non_finite_input) == 2);
  for (double v : loc.storage()) CHECK(std::isfinite(v));
}

TEST_CASE("90% corrupt LoRs: finite, counted, robust no worse", "[reconstruct]") {
  const auto scene = make_scene(Camera{}, test::standard_circle, 200 * 100, 20.0, 0.9, 15);
  ReconstructSummary sum;
  const LocationBatch loc = birmingham(scene.lors, {}, &sum);
  CHECK(sum.samples == 100);
  CHECK(loc.size() + sum.rejected_total() == 100);
  for (double v : loc.storage()) CHECK(std::isfinite(v));
  BirminghamOptions o;
  o.method = Method::robust;
  o.fopt = 0.05;  // 10 of the ~20 true lines
  const LocationBatch rob = birmingham(scene.lors, o);
  for (double v : rob.storage()) CHECK(std::isfinite(v));
  CHECK(rms_vs_circle(rob).r < rms_vs_circle(loc).r);
}

TEST_CASE("time windows", "[reconstruct]") {
  // One LoR every 0.1 ms from t = 0.05 (all through one point): 10-ms windows hold 100.
  LorBatch b;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  for (int i = 0; i < 1000; ++i)
    push_line(b, 0.05 + 0.1 * i, Point3{1, 2, 300}, Point3{u(rng), u(rng), 1});
  BirminghamOptions o;
  o.time_window_ms = 10.0;
  o.fopt = 1.0;
  ReconstructSummary sum;
  LocationBatch loc = birmingham(b, o, &sum);
  REQUIRE(loc.size() == 10);
  for (std::size_t i = 0; i < loc.size(); ++i) {
    CHECK(loc(i, LocationBatch::n_used) == Approx(100).margin(1));
    CHECK(loc(i, 1) == Approx(1.0).margin(1e-6));
    CHECK(loc(i, 3) == Approx(300.0).margin(1e-6));
  }
  o.time_overlap_ms = 5.0;  // windows every 5 ms: 0, 5, ..., 95 (the last ones shorter)
  loc = birmingham(b, o, &sum);
  CHECK(loc.size() == 20);
  // A gap of 1000 ms: empty windows are skipped, not samples.
  LorBatch gap = b;
  for (int i = 0; i < 100; ++i)
    push_line(gap, 2000.0 + 0.1 * i, Point3{1, 2, 300}, Point3{u(rng), u(rng), 1});
  // Windows start at 0.05 + 10 k: the LoR at t = 2000 is alone in [1990.05, 2000.05).
  o.time_overlap_ms = 0.0;
  loc = birmingham(gap, o, &sum);
  CHECK(loc.size() == 11);
  CHECK(sum.samples == 12);
  CHECK(sum.rejected_for(RejectReason::too_few_lines) == 1);
  // Decreasing time is an error naming the LoR.
  LorBatch bad = b;
  bad(500, 0) = 1.0;
  CHECK_THROWS_AS(birmingham(bad, o), InputError);
}

TEST_CASE("options are validated, naming the option", "[reconstruct]") {
  auto bad = [](auto set, const char* name) {
    BirminghamOptions o;
    set(o);
    try {
      o.validate();
      FAIL("no error for " << name);
    } catch (const OptionError& e) {
      CHECK(e.option() == name);
    }
  };
  bad([](auto& o) { o.sample_size = 1; }, "sample_size");
  bad([](auto& o) { o.overlap = 200; }, "overlap");
  bad([](auto& o) { o.fopt = 0.0; }, "fopt");
  bad([](auto& o) { o.fopt = 1.5; }, "fopt");
  bad([](auto& o) { o.fopt = std::nan(""); }, "fopt");
  bad([](auto& o) { o.time_window_ms = -1; }, "time_window_ms");
  bad(
      [](auto& o) {
        o.time_window_ms = 5;
        o.time_overlap_ms = 5;
      },
      "time_overlap_ms");
  bad([](auto& o) { o.min_used = 1; }, "min_used");
  bad([](auto& o) { o.min_eigen_ratio = 0; }, "min_eigen_ratio");
  bad([](auto& o) { o.drop_factor = 0; }, "drop_factor");
  bad([](auto& o) { o.tukey_c = -1; }, "tukey_c");
  bad([](auto& o) { o.chunk_rows = 0; }, "chunk_rows");
  BirminghamOptions{}.validate();
  CHECK(method_from_string("robust") == Method::robust);
  CHECK(to_string(Method::birmingham) == "birmingham");
  CHECK_THROWS_AS(method_from_string("magic"), OptionError);
  CHECK(to_string(RejectReason::near_parallel) == "near_parallel");
}

TEST_CASE("summary brief names the counts", "[reconstruct]") {
  ReconstructSummary s;
  s.lors_read = 1000;
  s.samples = 5;
  s.locations = 3;
  s.rejected[static_cast<std::size_t>(RejectReason::non_finite_input)] = 2;
  const std::string b = s.brief();
  CHECK(b.find("1000 LoRs") != std::string::npos);
  CHECK(b.find("3 locations") != std::string::npos);
  CHECK(b.find("2 non_finite_input") != std::string::npos);
}
