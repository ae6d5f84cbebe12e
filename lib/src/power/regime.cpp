// Operating regime helpers; formulas in regime.hpp.
#include "peptflow/power/regime.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "peptflow/core/error.hpp"

namespace peptflow::power {

namespace {
void positive(double v, const char* name) {
  if (!std::isfinite(v) || v <= 0.0) throw OptionError(name, fmt::format("must be > 0, got {}", v));
}
}  // namespace

std::string_view to_string(MotionRegime r) noexcept {
  switch (r) {
    case MotionRegime::slumping:
      return "slumping";
    case MotionRegime::rolling:
      return "rolling";
    case MotionRegime::cascading:
      return "cascading";
    case MotionRegime::cataracting:
      return "cataracting";
    case MotionRegime::centrifuging:
      return "centrifuging";
  }
  return "?";
}

double critical_speed_rpm(double D, double d, double g) {
  positive(D, "mill.diameter_m");
  positive(g, "g");
  if (!std::isfinite(d) || d < 0.0 || d >= D)
    throw OptionError("ball_diameter_m", fmt::format("must be in [0, mill diameter), got {}", d));
  return 60.0 / (2.0 * std::numbers::pi) * std::sqrt(2.0 * g / (D - d));
}

double froude_number(double rpm, double D, double g) {
  positive(D, "mill.diameter_m");
  positive(g, "g");
  if (!std::isfinite(rpm) || rpm < 0.0)
    throw OptionError("speed_rpm", fmt::format("must be >= 0, got {}", rpm));
  const double w = rpm * 2.0 * std::numbers::pi / 60.0;
  return w * w * 0.5 * D / g;
}

double filling_degree(double mass, double rho, double D, double L) {
  positive(mass, "charge_mass_kg");
  positive(rho, "bulk_density_kg_m3");
  positive(D, "mill.diameter_m");
  positive(L, "mill.length_m");
  return mass / rho / (std::numbers::pi * 0.25 * D * D * L);
}

std::vector<MotionRegime> mellmann_regimes(double fr, double f) {
  std::vector<MotionRegime> out;
  if (fr > 1e-5 && fr < 1e-3 && f < 0.1) out.push_back(MotionRegime::slumping);
  if (fr > 1e-4 && fr < 1e-2 && f > 0.1) out.push_back(MotionRegime::rolling);
  if (fr > 1e-3 && fr < 1e-1) out.push_back(MotionRegime::cascading);
  if (fr >= 0.1 && fr < 1.0 && f > 0.2) out.push_back(MotionRegime::cataracting);
  if (fr >= 1.0) out.push_back(MotionRegime::centrifuging);
  return out;
}

OperatingRegime operating_regime(double rpm, double D, double L, double mass, double rho, double d,
                                 double g) {
  OperatingRegime r;
  r.critical_speed_rpm = critical_speed_rpm(D, d, g);
  r.froude = froude_number(rpm, D, g);
  r.fraction_of_critical = rpm / r.critical_speed_rpm;
  r.filling = filling_degree(mass, rho, D, L);
  r.regimes = mellmann_regimes(r.froude, r.filling);
  return r;
}

}  // namespace peptflow::power
