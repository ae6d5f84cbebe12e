// The proof on real recordings (issue 4): two 1 mm alumina tracers of the University of
// Birmingham's ADAC Forte camera, static and on a mount rotating at 42 rpm, through the
// whole chain: multi-tracer reconstruction -> tracking -> velocities -> circle fits.
#include <catch2/catch.hpp>
#include <cmath>

#include "peptflow/io/reader.hpp"
#include "peptflow/reconstruct/multi.hpp"
#include "peptflow/track/circle.hpp"
#include "peptflow/track/track.hpp"
#include "test_util.hpp"

using namespace peptflow;

namespace {

LocationBatch tracked(const char* file, std::size_t sample_size) {
  const LorBatch lors = io::read_all_lors({test::data_dir() / "birmingham" / file});
  reconstruct::MultiOptions mo;
  mo.sample_size = sample_size;
  mo.tracers = 2;
  const LocationBatch loc = reconstruct::multi_tracer(lors, mo);
  track::TrackOptions to;
  to.link.expected_tracers = 2;
  to.link.frame_ms = 1.0;  // the two clusters of one sample share (almost) one time
  return track::track(loc, to).trajectories;
}

/// Least-squares slope of column `c` against time and its standard error from the
/// residuals (locations of different samples use disjoint LoRs: independent errors).
std::pair<double, double> slope(const LocationBatch& b, std::size_t c) {
  const double n = static_cast<double>(b.size());
  double mt = 0, mv = 0;
  for (std::size_t i = 0; i < b.size(); ++i) mt += b(i, 0), mv += b(i, c);
  mt /= n, mv /= n;
  double stt = 0, stv = 0;
  for (std::size_t i = 0; i < b.size(); ++i)
    stt += (b(i, 0) - mt) * (b(i, 0) - mt), stv += (b(i, 0) - mt) * (b(i, c) - mv);
  const double k = stv / stt;
  double rss = 0;
  for (std::size_t i = 0; i < b.size(); ++i) rss += std::pow(b(i, c) - mv - k * (b(i, 0) - mt), 2);
  return {k, std::sqrt(rss / (n - 2) / stt)};
}

}  // namespace

TEST_CASE(
    "two tracers rotating at 42 rpm: both followed over the whole record on circles at 42 rpm",
    "[track][real]") {
  const LocationBatch all = tracked("sample_2p_42rpm.csv", 400);
  // 80,000 LoRs in 200 samples of 400, spanning 0 .. 1666 ms.
  track::CircleFit fits[2];
  for (int k = 1; k <= 2; ++k) {
    const LocationBatch t = track::select_tracer(all, k);
    INFO("tracer " << k);
    // Followed over the whole record: a location in nearly every sample (>= 95 %), from
    // the first sample (which ends near 8 ms) to the last (which starts near 1658 ms).
    CHECK(t.size() >= 190);
    CHECK(t(0, LocationBatch::t) < 10.0);
    CHECK(t(t.size() - 1, LocationBatch::t) > 1655.0);
    const track::CircleFit c = track::fit_circle(t);
    fits[k - 1] = c;
    // On a circle: in-plane residuals within the per-sample precision (~ sigma / sqrt(n):
    // 0.3-0.6 mm for ~150 true LoRs per tracer and sample), and no identity switch: a swap
    // with the other tracer (half a turn away) would break the phase line by ~pi.
    CHECK(c.rms_radial_mm < 1.0);
    CHECK(c.rms_phase_rad < 0.05);
    CHECK(c.radius_mm > 80.0);
    CHECK(c.radius_mm < 92.0);
    // 42 rpm as stated for the rig: a speed quoted to two significant figures means
    // 41.5-42.5 rpm. The sense is clockwise about the camera's z (towards the second face).
    CHECK(std::abs(c.normal.z()) > 0.99);
    CHECK(std::abs(c.rpm()) == Approx(42.0).margin(0.5));
    // The fit's own statistical precision is far finer than that tolerance.
    CHECK(c.rpm_se() < 0.05);
  }
  // One rigid mount: the same axis and the same angular speed for both, within their errors.
  CHECK((fits[0].centre.head<2>() - fits[1].centre.head<2>()).norm() < 1.0);
  const double se = std::hypot(fits[0].rpm_se(), fits[1].rpm_se());
  CHECK(std::abs(fits[0].rpm() - fits[1].rpm()) < 4 * se);
}

TEST_CASE("two static tracers: each at a stable position, speed consistent with zero",
          "[track][real]") {
  const LocationBatch all = tracked("sample_2p_static.csv", 200);
  for (int k = 1; k <= 2; ++k) {
    const LocationBatch t = track::select_tracer(all, k);
    INFO("tracer " << k);
    // 30,026 LoRs give 150 samples of 200; a tracer is found in nearly all of them.
    CHECK(t.size() >= 135);
    double mean[3] = {0, 0, 0};
    for (std::size_t i = 0; i < t.size(); ++i)
      for (int a = 0; a < 3; ++a) mean[a] += t(i, 1 + a) / static_cast<double>(t.size());
    double sd[3] = {0, 0, 0};
    for (std::size_t i = 0; i < t.size(); ++i)
      for (int a = 0; a < 3; ++a)
        sd[a] += std::pow(t(i, 1 + a) - mean[a], 2) / static_cast<double>(t.size());
    // Stable: the scatter of the locations is the reconstruction's precision (sub-mm in
    // x and y; worse along z, the axis normal to the faces), not a drift.
    CHECK(std::sqrt(sd[0]) < 1.0);
    CHECK(std::sqrt(sd[1]) < 1.0);
    CHECK(std::sqrt(sd[2]) < 2.5);
    // Speed consistent with zero: the drift of each coordinate over the record is within
    // four standard errors of zero, and below 1 mm over the 0.72 s (the tracer's size).
    for (std::size_t c : {LocationBatch::x, LocationBatch::y, LocationBatch::z}) {
      const auto [k_mm_per_ms, se] = slope(t, c);
      INFO("axis " << c << ": " << k_mm_per_ms << " +- " << se << " mm/ms");
      CHECK(std::abs(k_mm_per_ms) < 4 * se);
      CHECK(std::abs(k_mm_per_ms) * 720.0 < 1.0);
    }
  }
  // The two tracers are distinct: far apart compared with their scatter.
  const LocationBatch a = track::select_tracer(all, 1), b = track::select_tracer(all, 2);
  CHECK(std::hypot(a(0, 1) - b(0, 1), a(0, 2) - b(0, 2)) > 100.0);
}
