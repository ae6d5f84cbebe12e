// Charge descriptors on flows whose shoulder, toe and equilibrium surface are known.
#include "peptflow/grid/descriptors.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "grid/scenes.hpp"
#include "peptflow/core/error.hpp"

using namespace peptflow;
using namespace peptflow::grid;

namespace {
constexpr double kPi = std::numbers::pi;
GridOptions polar() {
  GridOptions o;
  o.radius_mm = 100.0;
  o.length_mm = 100.0;
  o.nr = 10;
  o.ntheta = 36;
  return o;
}
double angle_diff(double a, double b) { return std::remainder(a - b, 2 * kPi); }
}  // namespace

TEST_CASE("descriptors: shoulder and toe of a rigid segment are where its chord meets the shell",
          "[grid][descriptors]") {
  const test::Segment seg;  // R 100, chord at d = -20 along n, tilt 0.6 rad
  const LocationBatch b = test::rigid_segment(seg, 2 * kPi, 4.0, 30, 1);
  const ClassGrid g = bin_class(b, polar()).total;
  const ChargeDescriptors d = describe_charge(g);
  const double psi = std::atan2(-std::cos(seg.beta), std::sin(seg.beta));
  const double a = seg.half_angle();
  REQUIRE(d.has_contact_arc);
  const double sector = 2 * kPi / 36;  // resolution: one sector
  CHECK(std::abs(angle_diff(d.shoulder_theta, psi + a)) <= sector);
  CHECK(std::abs(angle_diff(d.toe_theta, psi - a)) <= sector);
  CHECK(d.shoulder_y_mm > 0.0);  // shoulder up on the rising side
  CHECK(d.shoulder_x_mm > 0.0);
  CHECK(d.toe_x_mm < 0.0);
  // Rigid rotation: no sign change of the tangential velocity, so no equilibrium surface.
  CHECK(d.equilibrium_surface.empty());
  CHECK_FALSE(d.centre_of_circulation.has_value());
  // Head: the top of the charge is the shoulder end of the chord, Y = R sin(psi + a).
  CHECK(d.head_y_mm == Approx(seg.R * std::sin(psi + a)).margin(10.0));
}

TEST_CASE("descriptors: equilibrium surface of a counter-rotating core", "[grid][descriptors]") {
  // Tracers on full circles: omega = +2 pi rad/s outside r_e = 60 mm, -2 pi inside;
  // (j + 1) tracers on ring j so the occupancy density is uniform.
  LocationBatch b = test::empty_trajectories();
  const double re = 60.0;
  int id = 0;
  for (int j = 0; j < 20; ++j) {
    const double rho = (j + 0.5) * 5.0;
    const double w = (rho > re ? 1.0 : -1.0) * 2 * kPi * 1e-3;  // rad/ms
    for (int k = 0; k <= j; ++k, ++id) {
      const double phase = 2 * kPi * k / (j + 1);
      for (int s = 0; s <= 400; ++s) {
        const double t = s * 2.5, ang = phase + w * t;
        const double x = rho * std::cos(ang), y = rho * std::sin(ang);
        test::push(b, t, x, y, 0.0, id, -w * y, w * x, 0.0);
      }
    }
  }
  const ClassGrid g = bin_class(b, polar()).total;
  const ChargeDescriptors d = describe_charge(g);
  CHECK(d.equilibrium_surface.size() == 36);
  for (const EquilibriumPoint& p : d.equilibrium_surface) CHECK(p.r_mm == Approx(re).margin(5.0));
  REQUIRE(d.centre_of_circulation.has_value());
  CHECK(d.centre_of_circulation->r_mm == Approx(re).margin(5.0));
  CHECK_FALSE(d.has_contact_arc);  // the whole shell is covered
}

TEST_CASE("descriptors: options and grid kinds are checked", "[grid][descriptors]") {
  GridOptions o = polar();
  o.kind = GridKind::cartesian;
  CHECK_THROWS_AS(describe_charge(ClassGrid(o)), OptionError);
  DescriptorOptions bad;
  bad.contact_fraction = 0.0;
  CHECK_THROWS_AS(bad.validate(), OptionError);
  CHECK_THROWS_AS(describe_charge(ClassGrid(polar())), Error);  // nothing in it
}
