// peptflow/power/regime.hpp - operating regime of a tumbling mill.
//
// Critical speed: the speed at which a ball of diameter d touching the shell of inner
// diameter D would centrifuge, i.e. where Omega^2 (D - d)/2 = g:
//
//   N_c = (60 / 2 pi) sqrt(2 g / (D - d))   [rpm, D and d in m]
//       = 42.3 / sqrt(D - d)                 (g = 9.81 m/s^2)
//
// With d = 0 this is (60 / 2 pi) sqrt(g / R). Froude number Fr = Omega^2 R / g (R = D/2),
// so Fr = (N / N_c)^2 when d = 0. Filling degree f = (M / rho_bulk) / (pi R^2 L).
//
// Mellmann (2001) regimes, as tabulated in the seed paper (Froude ranges overlap, so a
// state can fit several subtypes; the filling degree and wall friction decide):
//   slumping     1e-5 < Fr < 1e-3, f < 0.1
//   rolling      1e-4 < Fr < 1e-2, f > 0.1
//   cascading    1e-3 < Fr < 1e-1
//   cataracting  0.1  < Fr < 1,    f > 0.2
//   centrifuging Fr >= 1
// The slipping subtypes (sliding, surging: Fr < 1e-4) need the wall friction coefficient
// against its critical value, which the fields do not give; they are not returned.
#pragma once

#include <string_view>
#include <vector>

namespace peptflow::power {

enum class MotionRegime { slumping, rolling, cascading, cataracting, centrifuging };
std::string_view to_string(MotionRegime r) noexcept;

/// N_c in rpm; D = inner diameter (m) > d = ball diameter (m) >= 0; g in m/s^2.
double critical_speed_rpm(double mill_diameter_m, double ball_diameter_m = 0.0, double g = 9.81);
/// Fr = Omega^2 R / g with Omega from `speed_rpm`, R = D / 2 (m).
double froude_number(double speed_rpm, double mill_diameter_m, double g = 9.81);
/// f = (mass / bulk density) / (pi R^2 L); mass kg, density kg/m^3, lengths m.
double filling_degree(double charge_mass_kg, double bulk_density_kg_m3, double mill_diameter_m,
                      double mill_length_m);

/// Every Mellmann subtype whose Froude range (and filling condition) the state fits,
/// from slowest to fastest. Empty if none does (e.g. Fr < 1e-5: slipping or at rest).
std::vector<MotionRegime> mellmann_regimes(double froude, double filling);

struct OperatingRegime {
  double critical_speed_rpm = 0.0;
  double fraction_of_critical = 0.0;  ///< N / N_c
  double froude = 0.0;
  double filling = 0.0;
  std::vector<MotionRegime> regimes;
};

/// All of the above. Throws OptionError naming the bad argument ("mill.diameter_m", ...).
OperatingRegime operating_regime(double speed_rpm, double mill_diameter_m, double mill_length_m,
                                 double charge_mass_kg, double bulk_density_kg_m3,
                                 double ball_diameter_m = 0.0, double g = 9.81);

}  // namespace peptflow::power
