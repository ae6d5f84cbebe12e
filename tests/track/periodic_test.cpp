// Periodic DEM boundaries: a path wrapped into a 15 mm slice, unwrapped before tracking.
#include "peptflow/track/periodic.hpp"

#include <catch2/catch.hpp>
#include <cmath>

#include "peptflow/core/error.hpp"
#include "peptflow/track/track.hpp"

using namespace peptflow;

TEST_CASE("periodic: a wrapped axial coordinate is unwrapped, then tracked without jumps",
          "[track][periodic]") {
  // A bead turning on a 60 mm circle at 1 rev/s and drifting along the axis (y) at
  // 0.02 mm/ms, wrapped into a periodic slice 0 <= y < 15 mm; positions every 5 ms.
  const double period = 15.0, vy = 0.02, w = 2.0 * M_PI / 1000.0;
  std::vector<Eigen::Vector3d> path;
  for (int k = 0; k <= 2000; ++k) {
    const double t = 5.0 * k;
    double y = std::fmod(3.0 + vy * t, period);
    path.emplace_back(60.0 * std::cos(w * t), y, 60.0 * std::sin(w * t));
  }
  std::vector<Eigen::Vector3d> un = path;
  const std::size_t jumps = track::unwrap_periodic(un, 1, period);
  // 0.02 mm/ms x 10 s = 200 mm of drift: 13 crossings of the 15 mm slice.
  CHECK(jumps == 13);
  for (std::size_t k = 0; k < un.size(); ++k) {
    CHECK(un[k].y() == Approx(3.0 + vy * 5.0 * static_cast<double>(k)).margin(1e-9));
    CHECK(un[k].x() == path[k].x());
  }
  // Tracked: the wrapped path's velocity windows span the jumps (axial speed of a period
  // per window), the unwrapped one's give the drift speed everywhere.
  auto tracked_vy_error = [&](const std::vector<Eigen::Vector3d>& p) {
    LocationBatch b;
    for (std::size_t k = 0; k < p.size(); ++k)
      b.push_back({5.0 * static_cast<double>(k), p[k].x(), p[k].y(), p[k].z(), 1.0, 100.0});
    const track::TrackResult r = track::track(b, track::TrackOptions{});
    double worst = 0.0;
    for (double v : r.trajectories.find_extra("vy")->values)
      worst = std::max(worst, std::abs(v - vy));
    return std::make_pair(worst, r.link.tracers);
  };
  const auto [err_wrapped, ids_wrapped] = tracked_vy_error(path);
  const auto [err_unwrapped, ids_unwrapped] = tracked_vy_error(un);
  CHECK(err_wrapped > 0.1);  // mm/ms: several times the drift speed
  CHECK(err_unwrapped < 1e-9);
  CHECK(ids_unwrapped == 1);
  (void)ids_wrapped;

  // Wrapped back into the slice for binning: the original coordinates.
  LocationBatch back;
  for (std::size_t k = 0; k < un.size(); ++k)
    back.push_back({5.0 * static_cast<double>(k), un[k].x(), un[k].y(), un[k].z(), 1.0, 100.0});
  track::wrap_periodic(back, 1, 0.0, period);
  for (std::size_t k = 0; k < un.size(); ++k)
    CHECK(back(k, LocationBatch::y) == Approx(path[k].y()).margin(1e-9));
  CHECK_THROWS_AS(track::unwrap_periodic(un, 3, period), OptionError);
  CHECK_THROWS_AS(track::unwrap_periodic(un, 1, 0.0), OptionError);
}
