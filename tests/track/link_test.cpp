// Tests of link_trajectories: stable ids across dropouts, spurious points, gaps, crossings.
#include "peptflow/track/link.hpp"

#include <catch2/catch.hpp>
#include <cstdio>
#include <random>

#include "peptflow/core/error.hpp"
#include "track/assignment.hpp"
#include "track/scenes.hpp"

using namespace peptflow;
using namespace peptflow::track;
using Eigen::Vector3d;
using peptflow::test::circle;
using peptflow::test::line;
using peptflow::test::make_scene;
using peptflow::test::SceneOptions;
using peptflow::test::score;

namespace {

void report(const char* name, const LinkResult& r, const peptflow::test::IdentityScore& s) {
  std::printf(
      "[figure] %s: %d tracers, %d identity switches, purity %.5f, RMS %.3f mm, "
      "%zu spurious rows kept; %s\n",
      name, r.summary.tracers, s.switches, s.purity, s.rms_mm, s.spurious_rows,
      r.summary.brief().c_str());
  // Every input row is accounted for: assigned, or dropped for one counted reason.
  CHECK(r.summary.assigned_rows + r.summary.dropped_noise_rows + r.summary.clutter_rows +
            r.summary.dropped_extra_rows ==
        r.summary.input_rows);
  CHECK(r.summary.assigned_rows == r.locations.size());
}

}  // namespace

TEST_CASE("assignment: Hungarian equals exhaustive search", "[track][link]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(0.0, 10.0);
  for (int n = 1; n <= 6; ++n)
    for (int rep = 0; rep < 30; ++rep) {
      std::vector<double> c(static_cast<std::size_t>(n * n));
      for (auto& x : c) x = uni(rng);
      const auto col = detail::solve_assignment(c, n);
      double got = 0.0;
      for (int i = 0; i < n; ++i) got += c[static_cast<std::size_t>(i * n + col[i])];
      std::vector<int> perm(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i) perm[i] = i;
      double best = 1e300;
      do {
        double s = 0.0;
        for (int i = 0; i < n; ++i) s += c[static_cast<std::size_t>(i * n + perm[i])];
        best = std::min(best, s);
      } while (std::next_permutation(perm.begin(), perm.end()));
      REQUIRE(got == Approx(best).epsilon(1e-12));
    }
}

TEST_CASE("assignment: dummies leave forbidden pairs unmatched", "[track][link]") {
  // 2 tracks x 3 points; track 1 may take only point 2; track 0 prefers point 0.
  const std::vector<double> c{0.1, 0.5, 1.0,  //
                              1.0, 1.0, 0.2};
  const auto m = detail::assign_with_dummies(c, 2, 3, 0.0, 1.0, 1.0);
  CHECK(m[0] == 0);
  CHECK(m[1] == 2);
  const auto none = detail::assign_with_dummies({1.0, 1.0}, 1, 2, 0.0, 1.0, 1.0);
  CHECK(none[0] == -1);
}

TEST_CASE("link: two well separated tracers on circles keep their ids", "[track][link]") {
  // Two tracers 42 rpm on 60 mm circles 200 mm apart, 1 mm noise, irregular times,
  // 5% dropouts, 0.05 spurious points per frame.
  SceneOptions so;
  so.dropout = 0.05;
  so.spurious = 0.05;
  so.seed = 11;
  const auto scene = make_scene(
      {circle({-100, 0, 0}, 60, test::kOmega42, 0.0), circle({100, 0, 0}, 60, test::kOmega42, 1.0)},
      so);
  for (int expected : {0, 2}) {
    LinkOptions lo;
    lo.expected_tracers = expected;
    const LinkResult r = link_trajectories(scene, lo);
    const auto s = score(r.locations);
    report(expected ? "circles, 2 known" : "circles, count unknown", r, s);
    CHECK(r.summary.tracers == 2);
    CHECK(s.switches == 0);
    CHECK(s.purity == 1.0);
    // Spurious points are scattered over a 300 mm box: they cannot form tracks.
    CHECK(s.spurious_rows <= 2);
    CHECK(s.true_rows + 2 >=
          static_cast<std::size_t>(std::count_if(scene.find_extra("truth")->values.begin(),
                                                 scene.find_extra("truth")->values.end(),
                                                 [](double g) { return g > 0; })));
    // Noise is 1 mm per axis: the 3-D RMS is sqrt(3) mm (the linker does not move points).
    CHECK(s.rms_mm == Approx(std::sqrt(3.0)).epsilon(0.05));
    // Each tracer is followed over the whole record.
    for (int id : {1, 2}) {
      const auto& tr = r.locations.find_extra("tracer")->values;
      double t0 = 1e300, t1 = -1e300;
      for (std::size_t i = 0; i < r.locations.size(); ++i)
        if (tr[i] == id) {
          t0 = std::min(t0, r.locations(i, LocationBatch::t));
          t1 = std::max(t1, r.locations(i, LocationBatch::t));
        }
      CHECK(t0 < 10.0);
      CHECK(t1 > so.duration_ms - 10.0);
    }
  }
}

TEST_CASE("link: straight-line crossing keeps ids with constant-velocity prediction",
          "[track][link]") {
  // Two tracers at 0.5 m/s on lines crossing at 40 degrees at t = 500 ms, in the same plane
  // (their distance passes through 0), sampled every ~2 ms with 1 mm noise.
  const double speed = 0.5, half = 20.0 * std::numbers::pi / 180.0;
  const Vector3d v1(speed * std::cos(half), speed * std::sin(half), 0.0);
  const Vector3d v2(speed * std::cos(half), -speed * std::sin(half), 0.0);
  SceneOptions so;
  so.duration_ms = 1000.0;
  so.seed = 5;
  const auto scene = make_scene({line(-500.0 * v1, v1), line(-500.0 * v2, v2)}, so);
  LinkOptions lo;
  const LinkResult r = link_trajectories(scene, lo);
  const auto s = score(r.locations);
  report("straight crossing 40 deg, constant velocity", r, s);
  CHECK(r.summary.tracers == 2);
  CHECK(s.switches == 0);
  CHECK(s.main_id.at(1) != s.main_id.at(2));

  // The same crossing with constant-position prediction: after the crossing each track
  // takes the nearer location, which is a coin toss; here it swaps the tracers.
  lo.prediction = PredictionModel::constant_position;
  const LinkResult rp = link_trajectories(scene, lo);
  report("straight crossing 40 deg, constant position", rp, score(rp.locations));
  CHECK(score(rp.locations).purity < s.purity);
}

TEST_CASE("link: straight crossings over 20 noise realisations", "[track][link]") {
  // The same 40-degree crossing (closest approach 0 mm, 1 mm noise): inside the crossing
  // the tracks coast on velocities fitted to 20 clean points, so a swap needs a velocity
  // error of ~0.2 mm/ms, about 4 standard errors. A single point given to the wrong
  // tracer counts 2 switches; allow two such blips in 20 runs.
  const double speed = 0.5, half = 20.0 * std::numbers::pi / 180.0;
  const Vector3d v1(speed * std::cos(half), speed * std::sin(half), 0.0);
  const Vector3d v2(speed * std::cos(half), -speed * std::sin(half), 0.0);
  int switches = 0;
  double worst_purity = 1.0;
  std::size_t dropped = 0, total = 0;
  for (unsigned long seed = 1001; seed <= 1020; ++seed) {
    SceneOptions so;
    so.duration_ms = 1000.0;
    so.seed = seed;
    const auto scene = make_scene({line(-500.0 * v1, v1), line(-500.0 * v2, v2)}, so);
    const LinkResult r = link_trajectories(scene, LinkOptions{});
    const auto s = score(r.locations);
    CHECK(r.summary.tracers == 2);
    switches += s.switches;
    worst_purity = std::min(worst_purity, s.purity);
    total += scene.size();
    dropped += scene.size() - s.true_rows;
  }
  std::printf(
      "[figure] 20 straight 40-degree crossings: %d identity switches in total, worst "
      "purity %.5f, %.2f%% of locations left unassigned (inside crossings)\n",
      switches, worst_purity, 100.0 * static_cast<double>(dropped) / static_cast<double>(total));
  CHECK(switches <= 4);
  CHECK(worst_purity > 0.99);
}

TEST_CASE("link: crossing where the two tracers merge into one location", "[track][link]") {
  // Below 4 mm apart the reconstruction sees one cluster: one location at the mean for a
  // few frames; one track loses its tracer, coasts on its prediction and is re-joined.
  const double speed = 0.5, half = 15.0 * std::numbers::pi / 180.0;
  const Vector3d v1(speed * std::cos(half), speed * std::sin(half), 0.0);
  const Vector3d v2(speed * std::cos(half), -speed * std::sin(half), 0.0);
  SceneOptions so;
  so.duration_ms = 1000.0;
  so.merge_below_mm = 4.0;
  so.seed = 9;
  const auto scene = make_scene({line(-500.0 * v1, v1), line(-500.0 * v2, v2)}, so);
  LinkOptions lo;
  lo.expected_tracers = 2;
  const LinkResult r = link_trajectories(scene, lo);
  const auto s = score(r.locations);
  report("merging crossing 30 deg", r, s);
  CHECK(r.summary.tracers == 2);
  CHECK(s.main_id.at(1) != s.main_id.at(2));
  // The merged locations carry tracer 1's truth but sit between the two: whichever track
  // takes them, at most a handful of switches happen around the merge.
  CHECK(s.switches <= 4);
}

TEST_CASE("link: 3 and 4 tracers with crossings on shared circles", "[track][link]") {
  // Pairs of tracers counter-rotating on the same circle meet head-on twice a turn; the
  // circles of different pairs are 150 mm apart. 42 rpm on a 60 mm circle is 0.26 m/s.
  for (int k : {3, 4}) {
    std::vector<test::Motion> m;
    const double w = test::kOmega42 * 1.5;
    m.push_back(circle({-75, 0, 0}, 60, w, 0.0));
    m.push_back(circle({-75, 0, 0}, 60, -w, 0.3));
    m.push_back(circle({75, 0, 0}, 60, w, 2.0));
    if (k == 4) m.push_back(circle({75, 0, 0}, 60, -w, 1.0));
    SceneOptions so;
    so.dropout = 0.03;
    so.spurious = 0.02;
    so.seed = 100 + static_cast<unsigned long>(k);
    const auto scene = make_scene(m, so);
    LinkOptions lo;
    lo.expected_tracers = k;
    const LinkResult r = link_trajectories(scene, lo);
    const auto s = score(r.locations);
    report(k == 3 ? "3 tracers, head-on crossings" : "4 tracers, head-on crossings", r, s);
    CHECK(r.summary.tracers == k);
    // 3 s at 63 rpm: about 6 head-on meetings per pair (the first, for 3 tracers, 25 ms
    // after the start, before the tracks have velocities); a point given to the wrong
    // tracer counts 2 switches; the bulk of every tracer's rows keep one id.
    CHECK(s.switches <= 4);
    CHECK(s.purity > 0.99);
    std::set<int> mains;
    for (const auto& [g, id] : s.main_id) mains.insert(id);
    CHECK(mains.size() == static_cast<std::size_t>(k));
  }
}

TEST_CASE("link: a gap ends a track; re-linking joins it again", "[track][link]") {
  SceneOptions so;
  so.duration_ms = 1000.0;
  so.seed = 3;
  auto scene = make_scene({line({-100, 0, 0}, {0.2, 0, 0})}, so);
  // Remove 200 ms (longer than max_gap_ms = 50).
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < scene.size(); ++i)
    if (scene(i, LocationBatch::t) < 400.0 || scene(i, LocationBatch::t) > 600.0) keep.push_back(i);
  LocationBatch gapped;
  for (const auto& e : scene.extras()) gapped.add_extra(e.name);
  for (std::size_t i : keep) gapped.append(scene, i, 1);

  LinkOptions lo;
  const LinkResult joined = link_trajectories(gapped, lo);
  CHECK(joined.summary.segments == 2);
  CHECK(joined.summary.relinks == 1);
  CHECK(joined.summary.tracers == 1);

  lo.relink_max_gap_ms = 0.0;  // no re-linking: two ids
  const LinkResult split = link_trajectories(gapped, lo);
  CHECK(split.summary.tracers == 2);
  CHECK(split.summary.relinks == 0);

  lo.relink_max_gap_ms = 100.0;  // the gap is longer than what re-linking may bridge
  CHECK(link_trajectories(gapped, lo).summary.tracers == 2);
  lo.expected_tracers = 1;  // but a known count merges the chains
  const LinkResult merged = link_trajectories(gapped, lo);
  CHECK(merged.summary.tracers == 1);
  CHECK(merged.summary.merges == 1);
}

TEST_CASE("link: frames group same-sample locations of a multi-tracer reconstruction",
          "[track][link]") {
  // Tracers 8 mm apart, moving together; times within a sample spread over 0.4 ms.
  SceneOptions so;
  so.duration_ms = 500.0;
  so.time_jitter_ms = 0.4;
  so.seed = 21;
  const auto scene = make_scene({line({0, 0, 0}, {0.3, 0, 0}), line({0, 8, 0}, {0.3, 0, 0})}, so);
  LinkOptions lo;
  lo.frame_ms = 0.5;
  lo.max_jump_mm = 5.0;
  lo.crossing_mm = 3.0;  // the tracers stay 8 mm apart: not a crossing
  const LinkResult r = link_trajectories(scene, lo);
  const auto s = score(r.locations);
  report("parallel tracers 8 mm apart, frame_ms 0.5", r, s);
  CHECK(r.summary.tracers == 2);
  CHECK(s.switches == 0);
}

TEST_CASE("link: deterministic, any input order", "[track][link]") {
  SceneOptions so;
  so.duration_ms = 600.0;
  so.spurious = 0.1;
  so.dropout = 0.1;
  so.seed = 77;
  const auto scene = make_scene(
      {circle({0, 0, 0}, 60, test::kOmega42, 0.0), circle({0, 0, 30}, 60, -test::kOmega42, 0.0)},
      so);
  LinkOptions lo;
  const LinkResult a = link_trajectories(scene, lo);
  const LinkResult b = link_trajectories(scene, lo);
  CHECK(a.locations == b.locations);
  // Reversed input rows: the linker sorts by time (stable), same result.
  LocationBatch rev;
  for (const auto& e : scene.extras()) rev.add_extra(e.name);
  for (std::size_t i = scene.size(); i-- > 0;) rev.append(scene, i, 1);
  const LinkResult c = link_trajectories(rev, lo);
  CHECK(c.summary.tracers == a.summary.tracers);
  CHECK(c.summary.assigned_rows == a.summary.assigned_rows);
}

TEST_CASE("link: options are validated by name", "[track][link]") {
  auto fails_on = [](LinkOptions o, const char* name) {
    try {
      o.validate();
    } catch (const OptionError& e) {
      return e.option() == name;
    }
    return false;
  };
  LinkOptions o;
  CHECK_NOTHROW(o.validate());
  auto bad = o;
  bad.max_gap_ms = 0.0;
  CHECK(fails_on(bad, "max_gap_ms"));
  bad = o;
  bad.max_speed_mm_per_ms = -1.0;
  CHECK(fails_on(bad, "max_speed_mm_per_ms"));
  bad = o;
  bad.max_jump_mm = std::nan("");
  CHECK(fails_on(bad, "max_jump_mm"));
  bad = o;
  bad.frame_ms = 60.0;
  CHECK(fails_on(bad, "frame_ms"));
  bad = o;
  bad.expected_tracers = -1;
  CHECK(fails_on(bad, "expected_tracers"));
  bad = o;
  bad.prediction_points = 1;
  CHECK(fails_on(bad, "prediction_points"));
  bad = o;
  bad.min_segment_points = 0;
  CHECK(fails_on(bad, "min_segment_points"));
  CHECK(prediction_model_from_string("velocity") == PredictionModel::constant_velocity);
  CHECK_THROWS_AS(prediction_model_from_string("kalman"), OptionError);
}

TEST_CASE("link: second clusters next to a tracer are clutter, not tracers", "[track][link]") {
  // A multi-tracer reconstruction may split one tracer's cutpoints into two clusters: here
  // 10% of the locations come with a twin 3-8 mm away (0.01 ms later, truth 0). With
  // frame_ms covering the twin, the tracer's track takes the better one and the other is
  // clutter: it must neither start a shadow track nor freeze the tracer as a "crossing".
  SceneOptions so;
  so.dropout = 0.05;
  so.seed = 1;
  const auto scene = make_scene(
      {circle({-100, 0, 0}, 60, test::kOmega42, 0.0), circle({100, 0, 0}, 60, test::kOmega42, 1.0)},
      so);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  LocationBatch in;
  for (const auto& e : scene.extras()) in.add_extra(e.name);
  std::size_t twins = 0;
  for (std::size_t i = 0; i < scene.size(); ++i) {
    in.append(scene, i, 1);
    if (u(rng) < 0.1) {
      in.append(scene, i, 1);
      const std::size_t r = in.size() - 1;
      Vector3d d(g(rng), g(rng), g(rng));
      d = d.normalized() * (3.0 + 5.0 * u(rng));
      for (int c = 0; c < 3; ++c) in(r, static_cast<std::size_t>(1 + c)) += d[c];
      in(r, LocationBatch::t) += 0.01;
      in.find_extra("truth")->values[r] = 0.0;
      ++twins;
    }
  }
  LinkOptions lo;
  lo.frame_ms = 0.1;
  const LinkResult r = link_trajectories(in, lo);
  const auto s = score(r.locations);
  report("twin clusters 3-8 mm, 10%, frame_ms 0.1", r, s);
  CHECK(r.summary.tracers == 2);
  CHECK(s.switches == 0);
  CHECK(r.summary.crossing_cuts == 0);
  // The track keeps the twin where it is nearer the prediction than the tracer's own
  // location: with 1 mm noise and a 3-8 mm offset that is rare.
  CHECK(s.spurious_rows < twins / 20);
  CHECK(r.summary.clutter_rows > twins * 8 / 10);
}
