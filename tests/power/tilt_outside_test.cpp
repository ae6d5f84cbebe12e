// Inclined mill axis (only g across the axis turns the charge) and mass outside the
// analysed volume (renormalised over the inside), against analytic answers.
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "grid/scenes.hpp"
#include "peptflow/grid/mill_frame.hpp"
#include "peptflow/power/estimators.hpp"

using namespace peptflow;
using namespace peptflow::power;
using peptflow::test::push;

namespace {

constexpr double kPi = std::numbers::pi;

grid::GridOptions polar() {
  grid::GridOptions o;
  o.radius_mm = 100.0;
  o.length_mm = 200.0;
  return o;
}

grid::BlockOptions blocks(std::size_t n) {
  grid::BlockOptions b;
  b.count = n;
  return b;
}

// Mill-frame rows of a tracer turning rigidly at omega (rad/s) on a circle of radius r (mm)
// about (xc, yc) mm, at axial position z(t) mm; 1 ms apart for `ms`.
template <class Z>
void circle(LocationBatch& b, double omega, double r, double xc, double yc, double ms, Z z) {
  const double w = omega * 1e-3;  // rad/ms
  for (double t = 0.0; t <= ms; t += 1.0)
    push(b, t, xc + r * std::cos(w * t), yc + r * std::sin(w * t), z(t), 0.0,
         -r * w * std::sin(w * t), r * w * std::cos(w * t), 0.0);
}

}  // namespace

TEST_CASE("power: an inclined axis turns the charge with g cos(tilt)", "[power][tilt]") {
  // The same charge path in the mill frame, seen by a camera whose frame holds the mill
  // axis tilted by 0, 20 or 45 degrees from the horizontal (up = +y of the camera).
  const double omega = 2.0 * kPi;  // 1 rev/s
  LocationBatch mill = test::empty_trajectories();
  circle(mill, omega, 40.0, 30.0, -20.0, 4000.0, [](double) { return 0.0; });
  double untilted_all = 0.0;
  for (double deg : {0.0, 20.0, 45.0}) {
    const double a = deg * kPi / 180.0;
    grid::MillGeometry geo;
    geo.axis = Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);  // tilted in the x-y plane
    geo.up = Eigen::Vector3d::UnitY();
    geo.diameter_mm = 200.0;
    geo.length_mm = 200.0;
    const grid::MillFrame frame(geo);
    CHECK(frame.axis_tilt_rad() == Approx(a).margin(1e-12));
    // Into the camera frame and back: what the pipeline sees.
    LocationBatch cam = mill;
    for (std::size_t i = 0; i < cam.size(); ++i) {
      const Eigen::Vector3d p = frame.to_camera(
          {cam(i, LocationBatch::x), cam(i, LocationBatch::y), cam(i, LocationBatch::z)});
      const Eigen::Vector3d v = frame.velocity_to_camera({cam.find_extra("vx")->values[i],
                                                          cam.find_extra("vy")->values[i],
                                                          cam.find_extra("vz")->values[i]});
      for (int c = 0; c < 3; ++c) cam(i, 1 + c) = p[c];
      cam.find_extra("vx")->values[i] = v.x();
      cam.find_extra("vy")->values[i] = v.y();
      cam.find_extra("vz")->values[i] = v.z();
    }
    const grid::BinnedClass g = grid::bin_class(frame.transformed(cam), polar(), blocks(4));
    PowerOptions po;
    po.mill_speed_rad_s = omega;
    po.axis_tilt_rad = frame.axis_tilt_rad();
    const SizeClass cls{"c", 3.0, &g};
    const PowerResult r = estimate_power(std::span<const SizeClass>(&cls, 1), po);
    // Whole revolutions of a circle about X = 30 mm: X_cm = 30 mm exactly (to the
    // end-point half weights).
    const double truth = omega * 9.81 * std::cos(a) * 3.0 * 0.030;
    CHECK(r[Estimator::lever_arm].value_w == Approx(truth).epsilon(1e-3));
    // The velocity-based estimators scale with g cos(tilt) too.
    if (deg == 0.0) untilted_all = r[Estimator::cellwise_all].value_w;
    CHECK(r[Estimator::cellwise_all].value_w == Approx(untilted_all * std::cos(a)).epsilon(1e-9));
  }
  PowerOptions bad;
  bad.mill_speed_rad_s = 1.0;
  bad.axis_tilt_rad = kPi / 2;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("power.axis_tilt_rad"));
}

TEST_CASE("power: mass outside the analysed volume is renormalised over the inside",
          "[power][outside]") {
  // Two revolutions inside, then one beyond the end wall (|Z| > L/2, e.g. location noise):
  // a third of the time is outside, the inside path is whole revolutions about X = 30 mm.
  const double omega = 2.0 * kPi;
  LocationBatch b = test::empty_trajectories();
  circle(b, omega, 40.0, 30.0, -20.0, 3000.0, [](double t) { return t <= 2000.0 ? 0.0 : 150.0; });
  const grid::BinnedClass g = grid::bin_class(b, polar(), blocks(1));
  CHECK(g.total.fraction_outside() == Approx(1.0 / 3.0).epsilon(1e-3));
  PowerOptions po;
  po.mill_speed_rad_s = omega;
  const SizeClass cls{"c", 3.0, &g};
  const PowerResult r = estimate_power(std::span<const SizeClass>(&cls, 1), po);
  const double truth = omega * 9.81 * 3.0 * 0.030;  // the whole mass M_k at X_cm = 30 mm
  CHECK(r[Estimator::lever_arm].value_w == Approx(truth).epsilon(2e-3));
  // The velocity-based estimators see the same inside mass: the inside path alone with
  // the class mass scaled by 2/3 of the time gives the same cell-wise power.
  LocationBatch in = test::empty_trajectories();
  circle(in, omega, 40.0, 30.0, -20.0, 2000.0, [](double) { return 0.0; });
  const grid::BinnedClass gi = grid::bin_class(in, polar(), blocks(1));
  const SizeClass ci{"c", 3.0, &gi};
  const PowerResult ri = estimate_power(std::span<const SizeClass>(&ci, 1), po);
  CHECK(r[Estimator::cellwise_all].value_w ==
        Approx(ri[Estimator::cellwise_all].value_w).epsilon(2e-3));
  CHECK(r.classes[0].fraction_outside == Approx(1.0 / 3.0).epsilon(1e-3));
  CHECK(inside_mass(g.total, 3.0) == Approx(4.5).epsilon(1e-3));
}
