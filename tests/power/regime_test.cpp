// Operating regime: critical speed, Froude number, filling degree, Mellmann regimes.
#include "peptflow/power/regime.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "peptflow/core/error.hpp"

using namespace peptflow;
using namespace peptflow::power;

TEST_CASE("regime: critical speed, both forms agree", "[power][regime]") {
  // 42.3 / sqrt(D - d) and (60 / 2 pi) sqrt(g / R) for d = 0.
  CHECK(critical_speed_rpm(0.5) == Approx(42.3 / std::sqrt(0.5)).epsilon(1e-3));
  CHECK(critical_speed_rpm(0.5) ==
        Approx(60 / (2 * std::numbers::pi) * std::sqrt(9.81 / 0.25)).epsilon(1e-12));
  CHECK(critical_speed_rpm(0.5, 0.02) == Approx(42.3 / std::sqrt(0.48)).epsilon(1e-3));
  // At the critical speed (d = 0) the Froude number is 1.
  CHECK(froude_number(critical_speed_rpm(0.3), 0.3) == Approx(1.0).epsilon(1e-12));
  CHECK(froude_number(0.5 * critical_speed_rpm(0.3), 0.3) == Approx(0.25).epsilon(1e-12));
  CHECK_THROWS_AS(critical_speed_rpm(0.3, 0.3), OptionError);
  CHECK_THROWS_AS(critical_speed_rpm(-1.0), OptionError);
}

TEST_CASE("regime: filling degree and Mellmann subtypes", "[power][regime]") {
  // A 0.3 m x 0.3 m mill is 21.2 L; 10 kg at 1500 kg/m^3 is 6.67 L: f = 0.314.
  const double f = filling_degree(10.0, 1500.0, 0.3, 0.3);
  CHECK(f == Approx(10.0 / 1500.0 / (std::numbers::pi * 0.0225 * 0.3)).epsilon(1e-12));
  using R = MotionRegime;
  CHECK(mellmann_regimes(0.5, 0.3) == std::vector<R>{R::cataracting});
  CHECK(mellmann_regimes(0.5, 0.15) == std::vector<R>{});  // cataracting needs f > 0.2
  CHECK(mellmann_regimes(5e-3, 0.3) == std::vector<R>{R::rolling, R::cascading});
  CHECK(mellmann_regimes(5e-2, 0.3) == std::vector<R>{R::cascading});
  CHECK(mellmann_regimes(5e-4, 0.05) == std::vector<R>{R::slumping});
  CHECK(mellmann_regimes(2.0, 0.3) == std::vector<R>{R::centrifuging});
  CHECK(mellmann_regimes(1e-6, 0.3).empty());
  const OperatingRegime op = operating_regime(40.0, 0.3, 0.3, 10.0, 1500.0);
  CHECK(op.fraction_of_critical == Approx(40.0 / critical_speed_rpm(0.3)));
  CHECK(op.froude == Approx(op.fraction_of_critical * op.fraction_of_critical).epsilon(1e-12));
  CHECK(op.regimes == std::vector<R>{R::cataracting});  // Fr = 0.27, f = 0.31
  CHECK(to_string(R::cascading) == "cascading");
}
