// Tests of filter_locations, fit_circle and the whole chain track().
#include "peptflow/track/track.hpp"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "peptflow/core/error.hpp"
#include "peptflow/track/circle.hpp"
#include "peptflow/track/filter.hpp"
#include "track/scenes.hpp"

using namespace peptflow;
using namespace peptflow::track;
using Eigen::Vector3d;

TEST_CASE("filter: rows are dropped by the first failing reason and counted", "[track][filter]") {
  LocationBatch b;
  b.add_extra("tag");
  // t, x, y, z, error, n_used
  b.push_back({0, 0, 0, 0, 1.0, 100});             // kept
  b.push_back({1, 0, 0, 0, 9.0, 100});             // error
  b.push_back({2, 0, 0, 0, 1.0, 10});              // n_used
  b.push_back({3, 0, 0, 0, 9.0, 10});              // error first
  b.push_back({-5, 0, 0, 0, 1.0, 100});            // time
  b.push_back({4, 500, 0, 0, 1.0, 100});           // field of view
  b.push_back({5, std::nan(""), 0, 0, 1.0, 100});  // non-finite
  b.push_back({6, 10, -10, 20, 5.0, 50});          // kept (bounds inclusive)
  for (std::size_t i = 0; i < b.size(); ++i) b.extras()[0].values[i] = static_cast<double>(i);
  FilterOptions o;
  o.max_error_mm = 5.0;
  o.min_n_used = 50;
  o.t_min_ms = 0.0;
  o.fov_min = {-100, -100, -100};
  o.fov_max = {100, 100, 20};
  const FilterResult r = filter_locations(b, o);
  CHECK(r.summary.input_rows == 8);
  CHECK(r.summary.kept_rows == 2);
  CHECK(r.summary.dropped_error == 2);
  CHECK(r.summary.dropped_n_used == 1);
  CHECK(r.summary.dropped_time == 1);
  CHECK(r.summary.dropped_fov == 1);
  CHECK(r.summary.dropped_nonfinite == 1);
  REQUIRE(r.locations.size() == 2);
  CHECK(r.locations.find_extra("tag")->values == std::vector<double>{0.0, 7.0});
  CHECK(r.summary.brief() ==
        "kept 2 of 8 rows (dropped: non-finite 1, error 2, n_used 1, time 1, field of view 1)");

  auto option_of = [](FilterOptions f) -> std::string {
    try {
      f.validate();
    } catch (const OptionError& e) {
      return e.option();
    }
    return "";
  };
  FilterOptions bad;
  bad.max_error_mm = 0.0;
  CHECK(option_of(bad) == "max_error_mm");
  bad = FilterOptions{};
  bad.t_min_ms = 10;
  bad.t_max_ms = 5;
  CHECK(option_of(bad) == "t_min_ms");
  bad = FilterOptions{};
  bad.fov_min[2] = 1;
  bad.fov_max[2] = 0;
  CHECK(option_of(bad) == "fov_min");
  bad = FilterOptions{};
  bad.min_n_used = -1;
  CHECK(option_of(bad) == "min_n_used");
}

TEST_CASE("circle fit: angular speed within the standard error derived from the noise",
          "[track][circle]") {
  // A tracer at 42 rpm on a 60 mm circle in a tilted plane, 1 mm noise per axis, 3 s at
  // irregular ~2 ms intervals. The in-plane tangential noise is sigma, so the phase noise
  // is sigma / R per point and the slope's standard error sigma / (R sqrt(S_tt)).
  const Vector3d e1 = Vector3d(1, 0, 1).normalized(), e2 = Vector3d(0, 1, 0);
  const Vector3d centre(20, -30, 40);
  const double radius = 60.0, sigma = 1.0;
  test::SceneOptions so;
  so.seed = 4;
  auto scene = test::make_scene({test::circle(centre, radius, test::kOmega42, 0.5, e1, e2)}, so);
  const CircleFit fit = fit_circle(scene);
  double tm = 0.0, stt = 0.0;
  for (std::size_t i = 0; i < scene.size(); ++i) tm += scene(i, LocationBatch::t);
  tm /= static_cast<double>(scene.size());
  for (std::size_t i = 0; i < scene.size(); ++i)
    stt += (scene(i, LocationBatch::t) - tm) * (scene(i, LocationBatch::t) - tm);
  const double se_theory = sigma / radius / std::sqrt(stt);
  const Vector3d normal = e1.cross(e2);  // (-1, 0, 1) / sqrt(2)
  std::printf(
      "[figure] circle fit: %.4f rpm +- %.4f (truth 42, theory SE %.4f rpm), R %.3f mm, "
      "centre error %.3f mm\n",
      fit.rpm(), fit.rpm_se(), se_theory * 60000.0 / (2 * std::numbers::pi), fit.radius_mm,
      (fit.centre - centre).norm());
  // e1 x e2 = (-1, 0, 1)/sqrt2; ties in |component| go to the first maximal one (x), which
  // is negative, so the fit's normal is the opposite and the rotation appears negative.
  const double sign = fit.normal.dot(normal) > 0 ? 1.0 : -1.0;
  CHECK(std::abs(std::abs(fit.normal.dot(normal)) - 1.0) < 1e-3);
  CHECK(std::abs(sign * fit.omega_rad_per_ms - test::kOmega42) < 4.0 * se_theory);
  CHECK(fit.omega_se_rad_per_ms == Approx(se_theory).epsilon(0.15));
  // Radius and centre: n points, radial noise sigma: SE about sigma / sqrt(n).
  const double se_pos = sigma / std::sqrt(static_cast<double>(scene.size()));
  CHECK(std::abs(fit.radius_mm - radius) < 5.0 * se_pos);
  CHECK((fit.centre - centre).norm() < 8.0 * se_pos);
  CHECK(fit.rms_radial_mm == Approx(sigma).epsilon(0.1));
  CHECK(fit.rms_plane_mm == Approx(sigma).epsilon(0.1));

  LocationBatch few;
  for (int i = 0; i < 4; ++i) few.push_back({double(i), double(i), 0, 0, 1, 1});
  CHECK_THROWS_AS(fit_circle(few), OptionError);
  LocationBatch collinear;
  for (int i = 0; i < 10; ++i) collinear.push_back({double(i), double(i), 2.0 * i, 0, 1, 1});
  CHECK_THROWS_AS(fit_circle(collinear), OptionError);
}

TEST_CASE("track: two tracers at 42 rpm, whole chain", "[track]") {
  // Two tracers on 60 mm circles 200 mm apart in planes z = 0, rotating at 42 rpm,
  // 1 mm noise, dropouts, spurious points, some poor locations to filter.
  test::SceneOptions so;
  so.dropout = 0.05;
  so.spurious = 0.05;
  so.seed = 31;
  so.duration_ms = 6000.0;
  auto scene = test::make_scene({test::circle({-100, 0, 0}, 60, test::kOmega42, 0.0),
                                 test::circle({100, 0, 0}, 60, test::kOmega42, 2.0)},
                                so);
  for (std::size_t i = 0; i < scene.size(); i += 97) scene(i, LocationBatch::error) = 20.0;
  TrackOptions o;
  o.filter.max_error_mm = 5.0;
  o.link.expected_tracers = 2;
  const auto start = std::chrono::steady_clock::now();
  const TrackResult r = track::track(scene, o);
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(r.filter.dropped_error == (scene.size() + 96) / 97);
  CHECK(r.link.tracers == 2);
  const auto s = test::score(r.trajectories);
  CHECK(s.switches == 0);
  CHECK(s.spurious_rows <= 2);

  // Velocities against truth. Per axis the LS error for degree 2, window 11 at ~2 ms
  // spacing is about sigma / (h sqrt(110)) = 0.048 mm/ms; the degree-2 fit also has a
  // bias from the motion's third derivative, about R omega^3 (10 ms)^2 / 6 = 1e-4 mm/ms.
  const auto& tvx = r.trajectories.find_extra("tvx")->values;
  const auto& tvy = r.trajectories.find_extra("tvy")->values;
  const auto& vx = r.trajectories.find_extra("vx")->values;
  const auto& vy = r.trajectories.find_extra("vy")->values;
  const auto& truth = r.trajectories.find_extra("truth")->values;
  double ss = 0.0;
  std::size_t m = 0;
  for (std::size_t i = 0; i < r.trajectories.size(); ++i) {
    if (truth[i] == 0) continue;
    ss += (vx[i] - tvx[i]) * (vx[i] - tvx[i]) + (vy[i] - tvy[i]) * (vy[i] - tvy[i]);
    ++m;
  }
  const double rms_v = std::sqrt(ss / (2.0 * static_cast<double>(m)));
  const double speed = 60.0 * test::kOmega42;
  std::printf(
      "[figure] chain: %zu locations in %.4f s (%.3g locations/s); velocity RMS error "
      "per axis %.4f mm/ms (speed %.3f mm/ms)\n%s",
      scene.size(), secs, static_cast<double>(scene.size()) / secs, rms_v, speed,
      r.report().c_str());
  // Irregular spacing (0.5..1.5 x 2 ms) and one-sided windows at dropouts and the ends
  // raise it above the uniform figure; 2x is a generous bound, 0.5x rules out nonsense.
  CHECK(rms_v < 2.0 * 1.0 / (2.0 * std::sqrt(110.0)));
  CHECK(rms_v > 0.5 * 1.0 / (2.0 * std::sqrt(110.0)));

  // The angular speed of each tracer from its trajectory: 42 rpm within 4 standard errors.
  for (int id : {1, 2}) {
    const CircleFit fit = fit_circle(select_tracer(r.trajectories, id));
    std::printf("[figure] tracer %d: %.4f +- %.4f rpm, R %.3f mm, %zu points\n", id, fit.rpm(),
                fit.rpm_se(), fit.radius_mm, fit.points);
    CHECK(std::abs(fit.rpm() - 42.0) < 4.0 * fit.rpm_se());
    CHECK(fit.rpm_se() < 0.05);
  }
}

TEST_CASE("track: empty and tiny inputs give empty results, never NaN", "[track]") {
  const TrackResult empty = track::track(LocationBatch{}, TrackOptions{});
  CHECK(empty.trajectories.size() == 0);
  CHECK(empty.link.tracers == 0);
  LocationBatch few;
  few.add_extra("tracer");  // an existing tracer column is replaced by the linker's ids
  for (int i = 0; i < 3; ++i) few.push_back({double(i), double(i), 0, 0, 1, 100}, 7.0);
  const TrackResult r = track::track(few, TrackOptions{});
  // 3 locations are fewer than min_segment_points (5): noise, dropped and counted.
  CHECK(r.trajectories.size() == 0);
  CHECK(r.link.dropped_noise_rows == 3);
  LinkOptions lo;
  lo.min_segment_points = 1;
  const LinkResult l = link_trajectories(few, lo);
  REQUIRE(l.locations.size() == 3);
  for (double id : l.locations.find_extra("tracer")->values) CHECK(id == 1.0);
}

TEST_CASE("track options table: flags, keys, checks and provenance", "[track][options]") {
  const auto& table = track::track_option_table();
  track::TrackOptions o;
  // The flags the CLI has always had, and the older [track] keys as aliases.
  CHECK(table.find("max_error_mm")->flag() == "--max-error");
  CHECK(table.find("expected_tracers")->flag() == "--tracers");
  CHECK(table.find("tracers")->name == "expected_tracers");
  CHECK(table.find("max_speed")->name == "max_speed_mm_per_ms");
  CHECK(table.find("velocity_window")->name == "window");
  CHECK(table.find("velocity_window_ms")->name == "window_ms");
  // max_gap_ms is linking's and the velocity fits' gap at once.
  table.set(o, "max_gap_ms", "80");
  CHECK(o.link.max_gap_ms == 80.0);
  CHECK(o.velocity.max_gap_ms == 80.0);
  table.set(o, "tracers", "3");
  CHECK(o.link.expected_tracers == 3);
  table.set(o, "weight_by_error", "true");
  CHECK(o.velocity.weight_by_error);
  CHECK(table.find("weight_by_error")->cli_switch);
  // Checks name the option: the table's at parse time, the stage's in validate().
  auto reason = [&](const char* key, const char* value) {
    track::TrackOptions t;
    try {
      table.set(t, key, value);
      t.validate();
    } catch (const OptionError& e) {
      return e.option() + ": " + e.reason();
    }
    return std::string("accepted");
  };
  CHECK(reason("tracers", "-1") == "expected_tracers: expected a whole number >= 0, got '-1'");
  CHECK(reason("max_speed", "0") == "max_speed_mm_per_ms: must be > 0, got '0'");
  CHECK(reason("window", "10") == "window: must be odd and >= 3, got 10");
  CHECK(reason("tracers", "5000").find("more tracers than PEPT resolves") != std::string::npos);
  CHECK(reason("degree", "3") == "accepted");
  // Provenance: every entry, in table order, with the values set.
  const std::string p = o.to_string();
  CHECK(p.rfind("max_error_mm=inf min_n_used=0 t_min_ms=-inf t_max_ms=inf max_gap_ms=80 ", 0) == 0);
  CHECK(p.find(" expected_tracers=3 ") != std::string::npos);
  CHECK(p.find(" weight_by_error=true") != std::string::npos);
}
