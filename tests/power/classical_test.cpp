// Classical mill-power models against hand calculations (values worked out separately from the
// published equations, docs/power.md "Classical models").
#include "peptflow/power/classical.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "peptflow/core/error.hpp"

using namespace peptflow;
using namespace peptflow::power;

namespace {
constexpr double kPi = std::numbers::pi;

ClassicalInputs lab() {
  ClassicalInputs in;
  in.mill_diameter_m = 0.3;
  in.mill_length_m = 0.1;
  in.speed_rad_s = 5.0;
  in.bulk_density_kg_m3 = 1500.0;
  in.charge_mass_kg = 0.3 * 1500.0 * kPi * 0.15 * 0.15 * 0.1;  // J = 0.3: 3.18086 kg
  in.fraction_of_critical = 0.7;
  in.shoulder_theta = 40.0 * kPi / 180.0;
  in.toe_theta = -120.0 * kPi / 180.0;
  return in;
}
}  // namespace

TEST_CASE("classical: circular segments", "[power][classical]") {
  // Half full: a = pi/2, centroid 4R/(3 pi).
  CHECK(segment_half_angle(0.5) == Approx(kPi / 2).epsilon(1e-12));
  CHECK(segment_centroid_m(0.15, 0.5) == Approx(4 * 0.15 / (3 * kPi)).epsilon(1e-12));
  // Nearly empty: a thin (parabolic) cap of height h = R(1 - cos a) has its centroid 2h/5 above
  // its chord, R - 0.6 h from the centre.
  const double a = segment_half_angle(1e-4);
  CHECK(segment_centroid_m(1.0, 1e-4) == Approx(1.0 - 0.6 * (1 - std::cos(a))).epsilon(1e-6));
  CHECK_THROWS_AS(segment_half_angle(1.0), OptionError);
}

TEST_CASE("classical: the three models on a laboratory mill", "[power][classical]") {
  ClassicalInputs in = lab();
  CHECK(in.filling() == Approx(0.3).epsilon(1e-12));
  const auto m = classical_models(in);
  REQUIRE(m.size() == 3);
  // Hogg-Fuerstenau: J = 0.3 -> a = 1.24539 rad (bisection of (a - sin a cos a)/pi = 0.3),
  // d_c = 2R sin^3 a / (3(a - sin a cos a)) = 0.090260 m; the arc from -120 to 40 deg has its
  // middle at -40 deg: P = 5 * 9.81 * 3.18086 * d_c * cos 40 deg.
  const double dc = segment_centroid_m(0.15, 0.3);
  CHECK(dc == Approx(0.090260).epsilon(1e-4));
  CHECK(m[0].name == "hogg_fuerstenau");
  REQUIRE(m[0].power_w);
  CHECK(*m[0].power_w ==
        Approx(5.0 * 9.81 * 3.18086 * dc * std::cos(40 * kPi / 180)).epsilon(1e-5));
  // Morrell: z = 0.7^0.4532 = 0.85074, r_i = 0.15 sqrt(1 - 2 pi 0.3 / 2.7925) = 0.085513 m;
  // lift term 7.8487 W, kinetic term 0.6106 W (worked by hand from the published equation).
  CHECK(m[1].name == "morrell_c");
  REQUIRE(m[1].power_w);
  CHECK(*m[1].power_w == Approx(7.8487 + 0.6106).epsilon(2e-4));
  // The lift term is below the rigid-rotation lever arm of the same annulus (10.17 W): the
  // charge's speed falls from the shell to the inner surface.
  CHECK(*m[1].power_w < 10.17);
  // Bond: 4.879 * 0.3^0.3 * (3.2 - 0.9) * 0.7 * (1 - 0.1/2^2) = 5.3370 kW/t x 3.18086e-3 t.
  CHECK(m[2].name == "bond");
  REQUIRE(m[2].power_w);
  CHECK(*m[2].power_w == Approx(5.3370 * 3.18086).epsilon(1e-4));
  // Toe given as +240 deg: the same arc.
  in.toe_theta = 240.0 * kPi / 180.0;
  CHECK(*classical_models(in)[0].power_w == Approx(*m[0].power_w).epsilon(1e-12));
  // Without descriptors only Bond is evaluated, and the others say why.
  in.shoulder_theta.reset();
  const auto n = classical_models(in);
  CHECK_FALSE(n[0].power_w);
  CHECK_FALSE(n[1].power_w);
  CHECK(n[0].missing.find("toe") != std::string::npos);
  CHECK(n[2].power_w);
  // Free flight shrinks the rising annulus (beta = 0.8: r_i larger) and Morrell's power.
  ClassicalInputs f = lab();
  f.free_flight_fraction = 0.2;
  CHECK(*classical_models(f)[1].power_w < *m[1].power_w);
  f.charge_mass_kg = 0.0;
  CHECK_THROWS_AS(classical_models(f), OptionError);
}
