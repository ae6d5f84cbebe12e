// One noisy tracer with gaps stays one trajectory (issue: a real single-tracer recording
// was split into 47 ids, and with a known count a third of it was dropped).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "peptflow/track/circle.hpp"
#include "peptflow/track/link.hpp"
#include "peptflow/track/track.hpp"

using namespace peptflow;
using namespace peptflow::track;

namespace {

// Shaped like the recording of the issue: one tracer on a circle of 57 mm diameter at
// 4.37 rpm, 25,154 locations 15-31 ms apart (mean 23 ms), 343 gaps of 50-210 ms, location
// noise 9 mm (3-D RMS, 5.2 mm per axis).
LocationBatch slow_noisy_circle(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(15.0, 31.0), gap(50.0, 210.0);
  std::normal_distribution<double> noise(0.0, 9.0 / std::sqrt(3.0));
  const std::size_t n = 25154;
  std::set<std::size_t> gaps;
  std::uniform_int_distribution<std::size_t> pick(1, n - 1);
  while (gaps.size() < 343) gaps.insert(pick(rng));
  const double r = 28.5, omega = 2.0 * M_PI * 4.37 / 60000.0;  // mm, rad/ms
  LocationBatch b;
  double t = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    t += gaps.count(i) ? gap(rng) : step(rng);
    const double x = r * std::cos(omega * t) + noise(rng), y = r * std::sin(omega * t) + noise(rng);
    b.push_back({t, x, y, noise(rng), 9.0, 100.0});
  }
  return b;
}

}  // namespace

TEST_CASE("link: a slow tracer with 9 mm noise and 343 gaps is one trajectory", "[track][link]") {
  const LocationBatch raw = slow_noisy_circle(11);
  const CircleFit truth_fit = fit_circle(raw);
  REQUIRE(truth_fit.rpm() == Approx(4.37).margin(4.0 * truth_fit.rpm_se()));

  LinkOptions lo;  // defaults: max_gap_ms 50, relink 1000 ms, max_jump 10 mm
  const LinkResult free = link_trajectories(raw, lo);
  std::printf("[figure] one slow noisy tracer, count unknown: %s\n", free.summary.brief().c_str());
  CHECK(free.summary.tracers == 1);
  // Only isolated noise segments (fewer than 5 locations between two gaps, off the bridge by
  // more than max_jump_mm) may be lost: 9 mm noise puts ~25 % of them beyond 10 mm.
  CHECK(free.summary.assigned_rows >= raw.size() - raw.size() / 1000);

  lo.expected_tracers = 1;
  const LinkResult one = link_trajectories(raw, lo);
  CHECK(one.summary.tracers == 1);
  CHECK(one.summary.dropped_extra_rows == 0);
  CHECK(one.summary.assigned_rows == free.summary.assigned_rows);
  // A noise allowance of about three location errors (as documented) keeps every row.
  lo.max_jump_mm = 30.0;
  const LinkResult wide = link_trajectories(raw, lo);
  CHECK(wide.summary.tracers == 1);
  CHECK(wide.summary.assigned_rows == raw.size());

  // The rotation rate after tracking is the raw locations' (within the fit's error; it
  // was 2.7 instead of 4.37 rpm when a third of the rows were dropped).
  TrackOptions to;
  to.link.expected_tracers = 1;
  const TrackResult tr = peptflow::track::track(raw, to);
  REQUIRE(tr.link.tracers == 1);
  const CircleFit tracked = fit_circle(select_tracer(tr.trajectories, 1));
  std::printf("[figure] rpm raw %.4f +- %.4f, tracked %.4f +- %.4f (%zu of %zu rows)\n",
              truth_fit.rpm(), truth_fit.rpm_se(), tracked.rpm(), tracked.rpm_se(),
              tr.trajectories.size(), raw.size());
  CHECK(std::abs(tracked.rpm() - truth_fit.rpm()) < 2.0 * truth_fit.rpm_se());
  CHECK(std::abs(tracked.rpm()) == Approx(4.37).margin(4.0 * tracked.rpm_se()));
}
