// Tests of the multi-tracer reconstruction (cutpoints + density clustering) against known
// truth: exact geometry for single pairs, and synthetic scenes of static tracers seen by a
// two-face camera (faces z = 0 and z = 600 mm, 600 x 500 mm) with Gaussian endpoint blur
// and random (corrupt) lines.
#include "peptflow/reconstruct/multi.hpp"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/reconstruct/cutpoints.hpp"
#include "test_util.hpp"

using namespace peptflow;
using namespace peptflow::reconstruct;
using Eigen::Vector3d;

namespace {

constexpr double kSep = 600.0, kFaceX = 600.0, kFaceY = 500.0;

/// LoRs of static tracers: each LoR is corrupt (uniform endpoints on both faces) with
/// probability `corrupt`, else from a tracer chosen uniformly, emitted isotropically and
/// kept when both photons hit the faces; endpoints blurred by N(0, sigma) on x and y (redrawn
/// when the blurred point leaves the face). Times: 0.05 ms apart (20,000 LoRs/s).
LorBatch scene(const std::vector<Vector3d>& tracers, std::size_t n, double sigma, double corrupt,
               std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> blur(0.0, sigma);
  std::uniform_int_distribution<std::size_t> pick(0, tracers.size() - 1);
  LorBatch b;
  b.reserve(n);
  // Extra column `origin`: 0 for a corrupt line, k + 1 for a line of tracer k (the truth).
  b.add_extra("origin");
  auto on_face = [](double x, double y) { return x >= 0 && x <= kFaceX && y >= 0 && y <= kFaceY; };
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 0.05 * static_cast<double>(i);
    if (uni(rng) < corrupt) {
      b.push_back({t, kFaceX * uni(rng), kFaceY * uni(rng), 0.0, kFaceX * uni(rng),
                   kFaceY * uni(rng), kSep});
      continue;
    }
    const std::size_t which = pick(rng);
    const Vector3d p = tracers[which];
    for (;;) {
      const double cz = 2 * uni(rng) - 1, ph = 2 * M_PI * uni(rng);
      const double sz = std::sqrt(1 - cz * cz);
      const Vector3d u(sz * std::cos(ph), sz * std::sin(ph), cz);
      if (std::abs(u.z()) < 1e-3) continue;
      const Vector3d a = p + u * ((0.0 - p.z()) / u.z());
      const Vector3d c = p + u * ((kSep - p.z()) / u.z());
      if (!on_face(a.x(), a.y()) || !on_face(c.x(), c.y())) continue;
      const double ax = a.x() + blur(rng), ay = a.y() + blur(rng);
      const double cx = c.x() + blur(rng), cy = c.y() + blur(rng);
      if (!on_face(ax, ay) || !on_face(cx, cy)) continue;
      b.push_back({t, ax, ay, 0.0, cx, cy, kSep}, static_cast<double>(which + 1));
      break;
    }
  }
  return b;
}

struct AxisStats {
  Vector3d bias = Vector3d::Zero();
  Vector3d rms = Vector3d::Zero();
  std::size_t n = 0;
};

/// Bias and RMS per axis of the rows nearest `truth` (within 20 mm).
AxisStats stats_near(const LocationBatch& loc, const Vector3d& truth) {
  AxisStats s;
  for (std::size_t i = 0; i < loc.size(); ++i) {
    const Vector3d d(loc(i, 1) - truth.x(), loc(i, 2) - truth.y(), loc(i, 3) - truth.z());
    if (d.norm() > 20.0) continue;
    s.bias += d;
    s.rms += d.cwiseProduct(d);
    ++s.n;
  }
  if (s.n) {
    s.bias /= static_cast<double>(s.n);
    s.rms = (s.rms / static_cast<double>(s.n)).cwiseSqrt();
  }
  return s;
}

/// The floor: per-axis RMS error of least-squares points fitted to only the true lines of
/// tracer `k` (origin == k + 1) in each sample of `n` lines, against `truth`.
Vector3d oracle_rms(const LorBatch& lors, std::size_t n, std::size_t k, const Vector3d& truth) {
  const auto& origin = lors.find_extra("origin")->values;
  Vector3d sum2 = Vector3d::Zero();
  std::size_t samples = 0;
  for (std::size_t s = 0; s + n <= lors.size(); s += n) {
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    Vector3d b = Vector3d::Zero();
    for (std::size_t i = s; i < s + n; ++i) {
      if (origin[i] != static_cast<double>(k + 1)) continue;
      const Vector3d p(lors(i, 1), lors(i, 2), lors(i, 3));
      const Vector3d u = (Vector3d(lors(i, 4), lors(i, 5), lors(i, 6)) - p).normalized();
      const Eigen::Matrix3d m = Eigen::Matrix3d::Identity() - u * u.transpose();
      a += m;
      b += m * p;
    }
    const Vector3d d = a.ldlt().solve(b) - truth;
    sum2 += d.cwiseProduct(d);
    ++samples;
  }
  return (sum2 / static_cast<double>(samples)).cwiseSqrt();
}

double mean_n_used(const LocationBatch& loc) {
  double s = 0;
  for (std::size_t i = 0; i < loc.size(); ++i) s += loc(i, 5);
  return loc.empty() ? 0 : s / static_cast<double>(loc.size());
}

bool all_finite(const LocationBatch& loc) {
  for (double v : loc.storage())
    if (!std::isfinite(v)) return false;
  return true;
}

// Expected precision. A LoR through a point at mid-depth, with both endpoints blurred by
// sigma on x and y, misses the point by sigma / sqrt(2) per transverse axis; a
// least-squares point of n such lines has per-axis sd sigma / sqrt(2 n) across the camera
// axis; along the camera axis (z) it is worse by the lines' small angular spread. The
// floor for one sample is the fit of only its true lines (oracle_rms); the method may
// lose a little to corrupt lines passing close to the tracer and to true lines it drops.
// Over >= 200 samples an RMS is known to ~5 % (1 / sqrt(2 x 200)), so "within 20 % of
// the floor" is a 4-sigma check that the Birmingham method (~1.6 x the floor on such
// scenes) fails.
double transverse_sd(double sigma, double n_used) { return sigma / std::sqrt(2.0 * n_used); }

}  // namespace

TEST_CASE("closest approach of two skew lines is exact", "[multi][cutpoints]") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int rep = 0; rep < 100; ++rep) {
    const Vector3d u = Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Vector3d v = Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Vector3d nrm = u.cross(v).normalized();
    const Vector3d p(100 * g(rng), 100 * g(rng), 100 * g(rng));
    const double gap = 5.0 * std::abs(g(rng));
    const Vector3d q = p + gap * nrm;  // closest points p (line a) and q (line b)
    const auto r = closest_approach(p - 70 * u, p + 130 * u, q + 40 * v, q - 90 * v);
    REQUIRE_FALSE(r.parallel);
    CHECK((r.midpoint - 0.5 * (p + q)).norm() < 1e-9);
    CHECK(r.distance == Approx(gap).margin(1e-9));
    CHECK(r.sin_angle == Approx(u.cross(v).norm()).margin(1e-12));
  }
}

TEST_CASE("parallel lines give a finite closest approach", "[multi][cutpoints]") {
  const auto r = closest_approach({0, 0, 0}, {0, 0, 600}, {3, 4, 0}, {3, 4, 600});
  CHECK(r.parallel);
  CHECK(r.distance == Approx(5.0));
  CHECK(r.midpoint.allFinite());
  CHECK(r.midpoint.x() == Approx(1.5));
  CHECK(r.midpoint.y() == Approx(2.0));
}

TEST_CASE("lines through one point give that point exactly", "[multi]") {
  const LorBatch lors = scene({{312.5, 241.0, 287.0}}, 400, 0.0, 0.0, 11);
  for (Refine refine : {Refine::lors, Refine::cutpoints}) {
    MultiOptions o;
    o.refine = refine;
    o.threads = 1;
    o.max_partners = 0;  // all pairs
    MultiSummary s;
    const LocationBatch loc = multi_tracer(lors, o, &s);
    REQUIRE(loc.size() == 2);  // two samples of 200, one location each
    for (std::size_t i = 0; i < loc.size(); ++i) {
      // Lines: double precision; cutpoints: single-precision kernel on centred coordinates.
      const double tol = refine == Refine::lors ? 1e-6 : 1e-3;
      CHECK(loc(i, 1) == Approx(312.5).margin(tol));
      CHECK(loc(i, 2) == Approx(241.0).margin(tol));
      CHECK(loc(i, 3) == Approx(287.0).margin(tol));
      CHECK(loc(i, 4) < tol);
    }
    CHECK(s.samples == 2);
    CHECK(s.pairs == 2 * 200 * 199 / 2);
  }
  // Cyclic partners: each line with its next 10 (mod 200): 2000 pairs per sample.
  MultiOptions o;
  o.threads = 1;
  o.max_partners = 10;
  o.min_angle_deg = 0;  // every pair counts (none is parallel to 1e-5)
  MultiSummary s;
  const LocationBatch loc = multi_tracer(lors, o, &s);
  CHECK(s.pairs == 2 * 200 * 10);
  CHECK(s.cutpoints == 2 * 200 * 10);  // every pair of lines through one point crosses
  REQUIRE(loc.size() == 2);
  for (std::size_t i = 0; i < loc.size(); ++i) {
    CHECK(loc(i, 1) == Approx(312.5).margin(1e-6));
    CHECK(loc(i, 3) == Approx(287.0).margin(1e-6));
    CHECK(loc(i, 5) == 200);  // every line voted (2 x 10 cutpoints each)
  }
}

TEST_CASE("parallel and degenerate lines give no NaN", "[multi]") {
  LorBatch lors;
  for (int i = 0; i < 200; ++i) {  // all parallel to z: no cutpoint, no location
    const double x = 100 + i % 20, y = 100 + i / 20;
    lors.push_back({0.05 * i, x, y, 0, x, y, kSep});
  }
  for (int i = 0; i < 200; ++i)  // zero-length lines: left out and counted
    lors.push_back({10 + 0.05 * i, 10, 10, 0, 10, 10, 0});
  MultiOptions o;
  o.threads = 1;
  MultiSummary s;
  const LocationBatch loc = multi_tracer(lors, o, &s);
  CHECK(loc.empty());
  CHECK(s.samples == 2);
  CHECK(s.samples_without_cluster == 2);
  CHECK(s.cutpoints == 0);
  CHECK(s.zero_length_lors == 200);
  // A NaN in a sample: that sample is skipped and counted, the other one still works.
  LorBatch mixed = scene({{300, 250, 300}}, 400, 4.0, 0.0, 5);
  mixed(250, 3) = std::nan("");
  const LocationBatch loc2 = multi_tracer(mixed, o, &s);
  CHECK(s.samples_non_finite == 1);
  CHECK(loc2.size() == 1);
  CHECK(all_finite(loc2));
}

TEST_CASE("one static tracer: one cluster at the truth", "[multi]") {
  const Vector3d truth(300, 250, 300);
  const double sigma = 4.0;
  const LorBatch lors = scene({truth}, 200 * 300, sigma, 0.2, 21);
  MultiOptions o;
  o.threads = 1;
  MultiSummary s;
  const LocationBatch loc = multi_tracer(lors, o, &s);
  CHECK(s.samples == 300);
  CHECK(s.samples_by_locations[1] >= 297);  // one cluster in (nearly) every sample
  CHECK(loc.size() <= 303);
  const AxisStats st = stats_near(loc, truth);
  REQUIRE(st.n >= 297);
  const double sd = transverse_sd(sigma, mean_n_used(loc));
  const Vector3d floor = oracle_rms(lors, 200, 0, truth);
  INFO("rms " << st.rms.transpose() << " bias " << st.bias.transpose() << " sd " << sd << " oracle "
              << floor.transpose());
  CHECK(floor.x() == Approx(sd).epsilon(0.15));  // the generator is what we think it is
  CHECK(floor.y() == Approx(sd).epsilon(0.15));
  for (int c = 0; c < 3; ++c) CHECK(st.rms(c) < 1.2 * floor(c));
  for (int c = 0; c < 3; ++c) CHECK(std::abs(st.bias(c)) < 4 * floor(c) / std::sqrt(300.0));
  // n_used: the true lines (80 %) of the sample, nearly all of them.
  CHECK(mean_n_used(loc) > 0.7 * 200);
  CHECK(mean_n_used(loc) < 0.82 * 200);
  CHECK(all_finite(loc));
}

TEST_CASE("two static tracers 50 mm apart: two clusters", "[multi]") {
  const Vector3d a(280, 250, 300), b(330, 250, 300);
  const double sigma = 4.0;
  const LorBatch lors = scene({a, b}, 400 * 200, sigma, 0.2, 31);
  MultiOptions o;
  o.threads = 1;
  o.sample_size = 400;
  o.tracers = 2;
  MultiSummary s;
  const LocationBatch loc = multi_tracer(lors, o, &s);
  CHECK(s.samples == 200);
  CHECK(s.samples_by_locations[2] >= 196);
  for (const Vector3d& truth : {a, b}) {
    const AxisStats st = stats_near(loc, truth);
    CHECK(st.n >= 196);
    const Vector3d floor = oracle_rms(lors, 400, truth == a ? 0 : 1, truth);
    INFO("truth " << truth.transpose() << " rms " << st.rms.transpose() << " oracle "
                  << floor.transpose());
    for (int c = 0; c < 3; ++c) CHECK(st.rms(c) < 1.2 * floor(c));
  }
  // Rows are sorted by time within each sample, cluster column present.
  REQUIRE(loc.find_extra("cluster") != nullptr);
  for (std::size_t i = 1; i < loc.size(); ++i) CHECK(loc(i, 0) >= loc(i - 1, 0) - 10.0);
}

TEST_CASE("55 % corrupt lines: still at the truth", "[multi]") {
  const Vector3d truth(250, 220, 330);
  const double sigma = 4.0;
  const LorBatch lors = scene({truth}, 300 * 200, sigma, 0.55, 41);
  MultiOptions o;
  o.threads = 1;
  o.sample_size = 300;
  MultiSummary s;
  const LocationBatch loc = multi_tracer(lors, o, &s);
  const AxisStats st = stats_near(loc, truth);
  CHECK(st.n >= 196);
  const Vector3d floor = oracle_rms(lors, 300, 0, truth);
  INFO("rms " << st.rms.transpose() << " bias " << st.bias.transpose() << " oracle "
              << floor.transpose());
  for (int c = 0; c < 3; ++c) CHECK(st.rms(c) < 1.25 * floor(c));
  // Nearly all the true lines are used, few corrupt ones: n_used ~ 45 % of 300.
  CHECK(mean_n_used(loc) == Approx(0.45 * 300).epsilon(0.12));
}

TEST_CASE("results identical for 1, 2 and 3 threads", "[multi]") {
  const LorBatch lors = scene({{280, 250, 300}, {330, 250, 300}}, 400 * 40 + 17, 4.0, 0.3, 51);
  MultiOptions o;
  o.sample_size = 400;
  o.overlap = 100;
  o.threads = 1;
  const LocationBatch one = multi_tracer(lors, o);
  o.threads = 2;
  const LocationBatch two = multi_tracer(lors, o);
  o.threads = 3;
  const LocationBatch three = multi_tracer(lors, o);
  REQUIRE(one.size() > 80);
  CHECK(one == two);
  CHECK(one == three);
}

namespace {

using MemoryReader = test::MemoryReader<LorBatch>;

class MemoryWriter final : public io::LocationWriter {
 public:
  void write(const LocationBatch& b) override { rows.append(b); }
  void set_attribute(const std::string&, const std::string&) override {}
  void commit() override {}
  LocationBatch rows;
};

}  // namespace

TEST_CASE("streaming equals in-memory for any chunk size", "[multi]") {
  const LorBatch lors = scene({{300, 250, 300}, {250, 200, 320}}, 9000, 4.0, 0.2, 61);
  for (bool windows : {false, true}) {
    MultiOptions o;
    o.threads = 2;
    if (windows) {
      o.time_window_ms = 17.0;  // 340 LoRs at 20,000 LoRs/s
      o.time_overlap_ms = 5.0;
    } else {
      o.sample_size = 300;
      o.overlap = 50;
    }
    const LocationBatch ref = multi_tracer(lors, o);
    REQUIRE(ref.size() > 20);
    for (std::size_t chunk : {std::size_t{1} << 16, std::size_t{1000}, std::size_t{333}}) {
      o.chunk_rows = chunk;
      MemoryReader reader(lors);
      MemoryWriter writer;
      const MultiSummary s = multi_tracer_stream(reader, writer, o);
      CHECK(s.locations == ref.size());
      CHECK(writer.rows == ref);
    }
  }
}

TEST_CASE("time windows: LoRs of each window, decreasing times rejected", "[multi]") {
  const Vector3d truth(300, 250, 300);
  const LorBatch lors = scene({truth}, 200 * 50, 4.0, 0.2, 71);
  MultiOptions o;
  o.threads = 1;
  o.time_window_ms = 10.0;  // 200 LoRs at 0.05 ms spacing
  MultiSummary s;
  const LocationBatch loc = multi_tracer(lors, o, &s);
  CHECK(s.samples == 50);
  CHECK(stats_near(loc, truth).n >= 49);
  // A window above max_sample_lors uses that many lines, evenly spaced, and is counted.
  o.time_window_ms = 50.0;  // 1000 LoRs per window
  o.max_sample_lors = 300;  // stride 4: 250 lines used
  MultiSummary sw;
  const LocationBatch wide = multi_tracer(lors, o, &sw);
  CHECK(sw.samples == 10);
  CHECK(sw.samples_subsampled == 10);
  CHECK(sw.pairs == 10 * 250 * 20);  // 250 lines, 20 partners each (the default)
  CHECK(stats_near(wide, truth).n == 10);
  o.time_window_ms = 10.0;
  o.max_sample_lors = 2000;
  LorBatch bad = lors;
  bad(100, 0) = 1.0;  // earlier than row 99 (4.95 ms)
  CHECK_THROWS_AS(multi_tracer(bad, o), InputError);
}

TEST_CASE("invalid options name the option", "[multi]") {
  auto fails_on = [](const char* name, auto change) {
    MultiOptions o;
    change(o);
    try {
      o.validate();
      FAIL("no error for " << name);
    } catch (const OptionError& e) {
      CHECK(e.option() == name);
    }
  };
  fails_on("sample_size", [](MultiOptions& o) { o.sample_size = 1; });
  fails_on("sample_size", [](MultiOptions& o) { o.sample_size = 5000; });
  fails_on("overlap", [](MultiOptions& o) { o.overlap = 200; });
  fails_on("time_window_ms", [](MultiOptions& o) { o.time_window_ms = -1; });
  fails_on("time_overlap_ms", [](MultiOptions& o) {
    o.time_window_ms = 5;
    o.time_overlap_ms = 5;
  });
  fails_on("max_distance_mm", [](MultiOptions& o) { o.max_distance_mm = 0; });
  fails_on("max_distance_mm", [](MultiOptions& o) { o.max_distance_mm = std::nan(""); });
  fails_on("min_angle_deg", [](MultiOptions& o) { o.min_angle_deg = 90; });
  fails_on("fov", [](MultiOptions& o) {
    o.fov_set = true;
    o.fov_max = {600, 500, 0};
  });
  fails_on("cell_mm", [](MultiOptions& o) { o.cell_mm = -2; });
  fails_on("min_cell_points", [](MultiOptions& o) { o.min_cell_points = 0; });
  fails_on("cell_fraction", [](MultiOptions& o) { o.cell_fraction = 1.5; });
  fails_on("cluster_fraction", [](MultiOptions& o) { o.cluster_fraction = -0.1; });
  fails_on("split_levels", [](MultiOptions& o) { o.split_levels = {0.2, 0.1}; });
  fails_on("split_levels", [](MultiOptions& o) { o.split_levels = {0.0}; });
  fails_on("vote_fraction", [](MultiOptions& o) { o.vote_fraction = 2; });
  fails_on("clip_factor", [](MultiOptions& o) { o.clip_factor = 0; });
  fails_on("min_used", [](MultiOptions& o) { o.min_used = 1; });
  fails_on("merge_distance_mm", [](MultiOptions& o) { o.merge_distance_mm = -1; });
  fails_on("merge_shared_fraction", [](MultiOptions& o) { o.merge_shared_fraction = 1.5; });
  fails_on("used_fraction", [](MultiOptions& o) { o.used_fraction = -0.5; });
  fails_on("chunk_rows", [](MultiOptions& o) { o.chunk_rows = 0; });
  MultiOptions ok;
  CHECK_NOTHROW(ok.validate());
  CHECK(refine_from_string("cutpoints") == Refine::cutpoints);
  CHECK_THROWS_AS(refine_from_string("hdbscan"), OptionError);
  // multi_tracer validates too.
  MultiOptions bad;
  bad.cell_mm = 0;
  CHECK_THROWS_AS(multi_tracer(LorBatch{}, bad), OptionError);
}

TEST_CASE("tracers limit, field of view and unequal activities", "[multi]") {
  const Vector3d a(280, 250, 300), b(330, 250, 300);
  const LorBatch lors = scene({a, b}, 400 * 50, 4.0, 0.2, 81);
  MultiOptions o;
  o.threads = 1;
  o.sample_size = 400;
  SECTION("tracers = 1 keeps the cluster with most cutpoints, counts the other") {
    o.tracers = 1;
    MultiSummary s;
    const LocationBatch loc = multi_tracer(lors, o, &s);
    CHECK(loc.size() == 50);
    CHECK(s.samples_by_locations[1] == 50);
    CHECK(s.clusters_dropped >= 48);
    CHECK(stats_near(loc, a).n + stats_near(loc, b).n == 50);
  }
  SECTION("a field of view without tracer b finds only a") {
    o.fov_set = true;
    o.fov_min = {200, 150, 200};
    o.fov_max = {305, 350, 400};  // b at x = 330 is outside
    const LocationBatch loc = multi_tracer(lors, o);
    CHECK(stats_near(loc, a).n >= 49);
    CHECK(stats_near(loc, b).n == 0);
    CHECK(loc.size() <= 51);
  }
  SECTION("merge distance above the separation makes one tracer of two") {
    o.merge_distance_mm = 60;
    MultiSummary s;
    const LocationBatch loc = multi_tracer(lors, o, &s);
    CHECK(s.samples_by_locations[1] >= 49);
    CHECK(s.clusters_merged >= 49);
  }
}

TEST_CASE("a tracer with a third of the other's activity is found", "[multi]") {
  // Tracer b emits 1/4 of the true lines: its cutpoints are ~1/9 of a's (pairs grow as
  // the square), above cluster_fraction 0.05.
  const Vector3d a(280, 250, 300), b(340, 250, 300);
  const LorBatch lors = scene({a, a, a, b}, 500 * 60, 4.0, 0.2, 91);
  MultiOptions o;
  o.threads = 1;
  o.sample_size = 500;
  MultiSummary s;
  const LocationBatch loc = multi_tracer(lors, o, &s);
  CHECK(s.samples_by_locations[2] >= 57);
  CHECK(stats_near(loc, a).n >= 59);
  CHECK(stats_near(loc, b).n >= 57);
  // Weaker tracer: ~100 true lines per sample, so sd ~ sigma / sqrt(2 * 100) per axis.
  const AxisStats sb = stats_near(loc, b);
  const Vector3d floor = oracle_rms(lors, 500, 3, b);
  INFO("b rms " << sb.rms.transpose() << " oracle " << floor.transpose());
  for (int c = 0; c < 3; ++c) CHECK(sb.rms(c) < 1.3 * floor(c));
}

TEST_CASE("two tracers 40 mm apart along the camera axis: two clusters", "[multi]") {
  // Cutpoint clouds are long along z (the lines' small angles), so these two touch at the
  // base density level and are separated by the density levels (split_levels).
  const Vector3d a(300, 250, 280), b(300, 250, 320);
  const LorBatch lors = scene({a, b}, 400 * 100, 4.0, 0.2, 101);
  MultiOptions o;
  o.threads = 1;
  o.sample_size = 400;
  MultiSummary s;
  const LocationBatch loc = multi_tracer(lors, o, &s);
  CHECK(s.samples_by_locations[2] >= 97);
  for (const Vector3d& truth : {a, b}) {
    const AxisStats st = stats_near(loc, truth);
    CHECK(st.n >= 97);
    const Vector3d floor = oracle_rms(lors, 400, truth == a ? 0 : 1, truth);
    INFO("truth " << truth.transpose() << " rms " << st.rms.transpose() << " oracle "
                  << floor.transpose());
    // Lines of the other tracer that pass near this one vote for it too (the clouds
    // overlap): a looser bound than for separate clouds, still well under Birmingham's.
    CHECK(st.rms.x() < 1.5 * floor.x());
    CHECK(st.rms.y() < 1.5 * floor.y());
    CHECK(st.rms.z() < 2.5 * floor.z());
  }
  // Without density levels they are one cluster: the levels are what separates them.
  o.split_levels.clear();
  MultiSummary s1;
  multi_tracer(lors, o, &s1);
  CHECK(s1.samples_by_locations[2] < 50);
}

TEST_CASE("real recordings: two static tracers, two rotating, one in a fluidised bed",
          "[multi][real]") {
  const auto dir = test::data_dir() / "birmingham";
  MultiOptions o;
  o.threads = 2;
  SECTION("two static tracers: two stable locations in (nearly) every sample") {
    const LorBatch lors = io::read_all_lors({dir / "sample_2p_static.csv"});
    o.sample_size = 400;
    MultiSummary s;
    const LocationBatch loc = multi_tracer(lors, o, &s);
    REQUIRE(s.samples == lors.size() / 400);
    // Every sample but one gives both tracers. In that one (651.8-661.8 ms) only 5 and 6
    // of its 400 LoRs pass within 10 mm of the two tracers (checked by hand): the
    // recording is garbage there, and no location is the right answer.
    CHECK(s.samples_by_locations[2] == s.samples - 1);
    CHECK(s.samples_without_cluster == 1);
    // The two positions: the locations of the first sample with two; every location must
    // be near one of them. Spread expected per axis: the RMS line distance (error, about
    // sqrt(2) x the per-axis line scatter) / sqrt(2 n_used) across the camera axis,
    // ~0.3 mm here; along it (z) ~3 x worse (as in the synthetic scenes). Tolerance: 2 x
    // that (75 samples give an sd to ~10 %; real blur is not exactly Gaussian).
    Vector3d c[2] = {Vector3d(loc(0, 1), loc(0, 2), loc(0, 3)),
                     Vector3d(loc(1, 1), loc(1, 2), loc(1, 3))};
    REQUIRE((c[0] - c[1]).norm() > 50.0);
    for (const Vector3d& centre : {c[0], c[1]}) {
      const AxisStats st = stats_near(loc, centre);
      CHECK(st.n >= s.samples - 3);
      // stats_near's RMS is about the first location: recompute about the mean.
      Vector3d sd = (st.rms.cwiseProduct(st.rms) - st.bias.cwiseProduct(st.bias)).cwiseSqrt();
      double err = 0, used = 0;
      for (std::size_t i = 0; i < loc.size(); ++i)
        if ((Vector3d(loc(i, 1), loc(i, 2), loc(i, 3)) - centre).norm() < 20) {
          err += loc(i, 4);
          used += loc(i, 5);
        }
      err /= static_cast<double>(st.n);
      used /= static_cast<double>(st.n);
      const double expected = err / std::sqrt(2.0 * used);
      INFO("centre " << centre.transpose() << " sd " << sd.transpose() << " expected " << expected);
      CHECK(sd.x() < 2 * expected);
      CHECK(sd.y() < 2 * expected);
      CHECK(sd.z() < 2 * 3 * expected);
    }
  }
  SECTION("two tracers rotating at 42 rpm: two locations per sample") {
    const LorBatch lors = io::read_all_lors({dir / "sample_2p_42rpm.csv"});
    o.sample_size = 400;
    MultiSummary s;
    multi_tracer(lors, o, &s);
    CHECK(s.samples_by_locations[2] >= s.samples * 99 / 100);
  }
  SECTION("one tracer in a fluidised bed: one location per sample") {
    const LorBatch lors = io::read_all_lors({dir / "sample_1p_fluidised_bed.csv"});
    MultiSummary s;
    multi_tracer(lors, o, &s);
    CHECK(s.samples_by_locations[1] >= s.samples * 98 / 100);
  }
}
