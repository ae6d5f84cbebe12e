// peptflow/power/classical.hpp - classical mill-power models evaluated on the measured charge.
//
// Beside the measurement, the report shows what the textbook models give for the same mill
// and the charge the fields measured (docs/power.md, "Classical models", has the equations
// and their sources):
//   - Hogg-Fuerstenau / Arbiter-Harris lever arm: the whole charge as a circular segment of
//     the measured filling J, its symmetry axis turned to the measured charge angle (the
//     middle of the toe-shoulder contact arc): P = Omega g M d_c(J) cos(theta_m);
//   - Morrell's C model (net power, dry charge): the rising annulus between the inner
//     surface r_i and the shell, from the measured toe and shoulder angles, with a velocity
//     that falls linearly from the shell to the inner surface, plus the kinetic energy given
//     to it;
//   - Bond's formula (Rowland's form): kW per tonne of balls of an industrial ball mill from
//     diameter, filling and fraction of critical speed.
// Angles are mill-frame angles theta = atan2(Y, X) (rad; the shell turns counter-clockwise,
// X > 0 where the charge rises): the toe below and anticlockwise-before the shoulder.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace peptflow::power {

/// The mill and the measured charge.
struct ClassicalInputs {
  double mill_diameter_m = 0.0;          ///< inner diameter D (m), > 0
  double mill_length_m = 0.0;            ///< inner length L (m), > 0
  double speed_rad_s = 0.0;              ///< Omega (rad/s), > 0
  double charge_mass_kg = 0.0;           ///< M (kg), > 0
  double bulk_density_kg_m3 = 0.0;       ///< rho_c of the charge at rest (kg/m^3), > 0
  double fraction_of_critical = 0.0;     ///< N / N_c, > 0
  std::optional<double> shoulder_theta;  ///< measured shoulder angle (rad)
  std::optional<double> toe_theta;       ///< measured toe angle (rad)
  double free_flight_fraction = 0.0;     ///< share of the charge in flight (Morrell's 1 - beta)
  double g = 9.81;
  /// Throws OptionError naming the member.
  void validate() const;
  /// Filling degree J = M / (rho_c pi R^2 L).
  double filling() const noexcept;
};

/// One model's prediction. `power_w` is unset when the model needs a descriptor that the
/// fields did not give (then `missing` says which).
struct ClassicalModel {
  std::string name;      ///< "hogg_fuerstenau", "morrell_c", "bond"
  std::string label;     ///< for tables
  std::string equation;  ///< one line, plain text
  std::string source;    ///< the reference
  std::optional<double> power_w;
  std::string missing;
};

/// Half-angle a (rad) of the circular segment that fills the fraction J of a circle:
/// J = (a - sin a cos a) / pi. J in (0, 1).
double segment_half_angle(double filling);

/// Distance (m) of the centroid of that segment from the centre of a circle of radius R:
/// 2 R sin^3 a / (3 (a - sin a cos a)).
double segment_centroid_m(double radius_m, double filling);

/// The three models, in the order above. Throws OptionError for invalid inputs.
std::vector<ClassicalModel> classical_models(const ClassicalInputs& in);

}  // namespace peptflow::power
