// Classical mill-power models on the measured charge; see classical.hpp and docs/power.md.
#include "peptflow/power/classical.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "peptflow/core/error.hpp"

namespace peptflow::power {
namespace {

constexpr double kPi = std::numbers::pi;

void positive(double v, const char* name) {
  if (!std::isfinite(v) || v <= 0.0)
    throw OptionError(std::string("classical.") + name, fmt::format("must be > 0, got {}", v));
}

}  // namespace

void ClassicalInputs::validate() const {
  positive(mill_diameter_m, "mill_diameter_m");
  positive(mill_length_m, "mill_length_m");
  positive(speed_rad_s, "speed_rad_s");
  positive(charge_mass_kg, "charge_mass_kg");
  positive(bulk_density_kg_m3, "bulk_density_kg_m3");
  positive(fraction_of_critical, "fraction_of_critical");
  positive(g, "g");
  if (!(free_flight_fraction >= 0.0 && free_flight_fraction < 1.0))
    throw OptionError("classical.free_flight_fraction",
                      fmt::format("must be in [0, 1), got {}", free_flight_fraction));
  const double j = filling();
  if (!(j > 0.0 && j < 1.0))
    throw OptionError("classical.filling",
                      fmt::format("the charge fills {} of the mill; must be in (0, 1)", j));
}

double ClassicalInputs::filling() const noexcept {
  const double r = 0.5 * mill_diameter_m;
  return charge_mass_kg / (bulk_density_kg_m3 * kPi * r * r * mill_length_m);
}

double segment_half_angle(double j) {
  if (!(j > 0.0 && j < 1.0))
    throw OptionError("filling", fmt::format("must be in (0, 1), got {}", j));
  // (a - sin a cos a) / pi rises monotonically from 0 (a = 0) to 1 (a = pi): bisection.
  double lo = 0.0, hi = kPi;
  for (int i = 0; i < 200; ++i) {
    const double a = 0.5 * (lo + hi);
    ((a - std::sin(a) * std::cos(a)) / kPi < j ? lo : hi) = a;
  }
  return 0.5 * (lo + hi);
}

double segment_centroid_m(double radius_m, double j) {
  const double a = segment_half_angle(j);
  const double s = std::sin(a);
  return 2.0 * radius_m * s * s * s / (3.0 * (a - s * std::cos(a)));
}

std::vector<ClassicalModel> classical_models(const ClassicalInputs& in) {
  in.validate();
  const double R = 0.5 * in.mill_diameter_m, L = in.mill_length_m, W = in.speed_rad_s;
  const double J = in.filling();
  const bool angles = in.shoulder_theta && in.toe_theta;
  // The toe before the shoulder, anticlockwise through the bottom: contact arc in (0, 2 pi).
  double arc = 0.0, mid = 0.0;
  if (angles) {
    double toe = *in.toe_theta;
    while (toe >= *in.shoulder_theta) toe -= 2 * kPi;
    while (*in.shoulder_theta - toe > 2 * kPi) toe += 2 * kPi;
    arc = *in.shoulder_theta - toe;
    mid = 0.5 * (*in.shoulder_theta + toe);
  }
  std::vector<ClassicalModel> out;

  ClassicalModel hf;
  hf.name = "hogg_fuerstenau";
  hf.label = "Hogg\u2013Fuerstenau / Arbiter\u2013Harris lever arm";
  hf.equation =
      "P = \u03a9 g M d_c(J) cos \u03b8_m, d_c = 2R sin\u00b3a / (3(a \u2212 sin a cos a)), "
      "J = (a \u2212 sin a cos a)/\u03c0, \u03b8_m = middle of the toe\u2013shoulder arc";
  hf.source = "Hogg and Fuerstenau (1972); Arbiter and Harris (1982)";
  if (angles)
    hf.power_w = W * in.g * in.charge_mass_kg * segment_centroid_m(R, J) * std::cos(mid);
  else
    hf.missing = "needs the measured toe and shoulder (charge angle)";
  out.push_back(hf);

  ClassicalModel mc;
  mc.name = "morrell_c";
  mc.label = "Morrell's C model (net, dry charge)";
  mc.equation =
      "P = \u03c0 g L N r_m / (3(r_m \u2212 z r_i)) [2r_m\u00b3 \u2212 3z r_m\u00b2 r_i + "
      "r_i\u00b3(3z \u2212 2)] \u03c1_c (sin \u03b8_S \u2212 sin \u03b8_T) + L \u03c1_c "
      "[\u03c0 N r_m/(r_m \u2212 z r_i)]\u00b3 [(r_m \u2212 z r_i)\u2074 \u2212 r_i\u2074(z "
      "\u2212 1)\u2074], z = (1 \u2212 J)^0.4532, r_i = r_m (1 \u2212 2\u03c0\u03b2J/arc)^0.5";
  mc.source = "Morrell (1996), Trans. Inst. Min. Metall. C 105, C43\u2013C62";
  if (angles) {
    const double N = W / (2 * kPi);  // rev/s
    const double beta = 1.0 - in.free_flight_fraction;
    const double z = std::pow(1.0 - J, 0.4532);
    const double inner = 1.0 - 2 * kPi * beta * J / arc;
    if (inner <= 0.0) {
      mc.missing =
          fmt::format("the measured contact arc ({:.0f} deg) is too short for the filling {:.3f}",
                      arc * 180 / kPi, J);
    } else {
      const double ri = R * std::sqrt(inner);
      const double d = R - z * ri;
      const double lift = kPi * in.g * L * N * R / (3.0 * d) *
                          (2 * R * R * R - 3 * z * R * R * ri + ri * ri * ri * (3 * z - 2)) *
                          in.bulk_density_kg_m3 *
                          (std::sin(*in.shoulder_theta) - std::sin(*in.toe_theta));
      const double kin = L * in.bulk_density_kg_m3 * std::pow(kPi * N * R / d, 3) *
                         (std::pow(d, 4) - std::pow(ri, 4) * std::pow(z - 1.0, 4));
      mc.power_w = lift + kin;
    }
  } else {
    mc.missing = "needs the measured toe and shoulder angles";
  }
  out.push_back(mc);

  ClassicalModel bond;
  bond.name = "bond";
  bond.label = "Bond's formula (Rowland's form)";
  bond.equation =
      "P = M [t] \u00d7 4.879 D^0.3 (3.2 \u2212 3J) C_s (1 \u2212 0.1 / 2^(9 \u2212 10 C_s)) kW/t "
      "(D in m, C_s = fraction of critical speed)";
  bond.source =
      "Bond (1961), Brit. Chem. Eng. 6; Rowland and Kjos (1980), Mineral Processing Plant "
      "Design, SME";
  const double cs = in.fraction_of_critical;
  const double kw_per_t = 4.879 * std::pow(in.mill_diameter_m, 0.3) * (3.2 - 3.0 * J) * cs *
                          (1.0 - 0.1 / std::pow(2.0, 9.0 - 10.0 * cs));
  bond.power_w = kw_per_t * 1e3 * in.charge_mass_kg * 1e-3;  // kW/t x t -> W
  out.push_back(bond);
  return out;
}

}  // namespace peptflow::power
