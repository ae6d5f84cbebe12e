// peptflow/power/estimators.hpp - mill power from the Eulerian fields of each size class.
//
// Inputs: per size class k its binned grid (grid::bin_class, mill frame) and its mass M_k
// in the mill (kg); the mill speed Omega (rad/s); g. Cell mass m_ki = M_k f_ki. All
// positions in the mill frame (converted mm -> m), velocities in m/s; the shell turns with
// +Omega about +Z, so the charge's centre of mass is at X > 0 and every power is positive
// when the shell does work on the charge. docs/power.md derives each estimator.
//
//   cellwise (seed paper):  P = sum_{i in S} sum_k m_ki g X_i omega_ki
//       with X_i the cell's time-weighted mean X and omega_ki the class's time-weighted mean
//       angular velocity (X Vy - Y Vx)/r^2 in the cell. S = CellSet:
//         all      every cell;
//         rising   cells where the charge's mean vertical velocity Vy > rising_min_vy;
//         en_masse cells where the charge's mean angular velocity is within
//                  en_masse_tolerance * Omega of Omega (moving with the shell).
//       The region is decided on the whole charge (mass-weighted over classes) so every
//       class is summed over the same cells.
//   lever_arm:  P = Omega g sum_i sum_k m_ki X_i = Omega g M X_cm (exact in steady state:
//       the shell supplies the charge's mean gravity torque). Needs no velocities.
//   energy:     P = sum_{i in rising} m_i g Vy_i (rate of potential-energy gain of the rising
//       charge) + the net outflow of kinetic energy from the rising region through its
//       boundary faces (upwind mass flux x mean specific kinetic energy of the donor cell):
//       the kinetic energy the rising charge is given between toe and shoulder.
//
// Standard errors: every estimator is also evaluated on each time block's grids (region
// re-decided per block); stderr = sd(block values) / sqrt(B) (sd with B - 1), with B - 1
// degrees of freedom; fewer than 2 blocks: not determined. Totals are the sum over classes
// with standard errors combined in quadrature (Welch-Satterthwaite degrees of freedom).
// power/uncertainty.hpp makes the blocks long enough and adds the jackknife over tracers.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/grid/eulerian.hpp"

namespace peptflow::power {

/// rpm -> rad/s.
constexpr double rpm_to_rad_s(double rpm) noexcept { return rpm * 0.10471975511965977; }

enum class CellSet { all, rising, en_masse };
std::string_view to_string(CellSet s) noexcept;

enum class Estimator { cellwise_all, cellwise_rising, cellwise_en_masse, lever_arm, energy };
inline constexpr std::array<Estimator, 5> kEstimators{
    Estimator::cellwise_all, Estimator::cellwise_rising, Estimator::cellwise_en_masse,
    Estimator::lever_arm, Estimator::energy};
/// "cellwise_all", "cellwise_rising", "cellwise_en_masse", "lever_arm", "energy".
std::string_view to_string(Estimator e) noexcept;

struct PowerOptions {
  double mill_speed_rad_s = 0.0;  ///< Omega (rad/s), > 0; see rpm_to_rad_s
  double g = 9.81;                ///< gravity (m/s^2), > 0
  /// Tilt of the mill axis from the horizontal (rad), in [0, pi/2): only gravity's
  /// component across the axis, g cos(tilt), turns the charge (grid::MillFrame::axis_tilt_rad).
  double axis_tilt_rad = 0.0;
  double en_masse_tolerance = 0.15;  ///< en masse: |omega_i - Omega| <= tol * Omega, in (0, 1]
  double rising_min_vy = 0.0;        ///< rising: charge mean Vy > this (m/s), >= 0
  /// Throws OptionError naming "power.mill_speed_rad_s", "power.g", ...
  void validate() const;
  /// Gravity across the axis, g cos(axis_tilt_rad) (m/s^2): the g of every estimator.
  double g_across_axis() const noexcept;
};

/// One size class: its name, mass in the mill, and binned grids (not owned; must outlive
/// the call).
struct SizeClass {
  std::string name;
  double mass_kg = 0.0;
  const grid::BinnedClass* grid = nullptr;
};

/// Where a standard error comes from (power/uncertainty.hpp).
enum class ErrorSource {
  blocks,   ///< time blocks: sd(block values)/sqrt(B), B - 1 degrees of freedom
  tracers,  ///< jackknife over physical tracers (or groups of them), n - 1 degrees of freedom
  none,     ///< not determined: fewer than 2 blocks and fewer than 3 tracers
};
/// "blocks", "tracers", "none".
std::string_view to_string(ErrorSource s) noexcept;

/// A power and its standard error (W).
struct Estimate {
  double value_w = 0.0;
  double stderr_w = 0.0;               ///< meaningful only if `determined`
  std::vector<double> block_values_w;  ///< per block (empty for combined totals)
  /// Degrees of freedom of stderr_w (for t quantiles; infinity when exact, fractional for
  /// sums by Welch-Satterthwaite).
  double dof = 0.0;
  /// False when nothing gives an error (one block, fewer than 3 tracers): report "not
  /// determined", never 0 W.
  bool determined = false;
  ErrorSource source = ErrorSource::none;
};

/// The two parts of the energy estimator (W).
struct EnergyTerms {
  double potential_w = 0.0;
  double kinetic_w = 0.0;
  double total() const noexcept { return potential_w + kinetic_w; }
};

struct ClassPower {
  std::string name;
  double mass_kg = 0.0;
  std::array<Estimate, 5> estimates;  ///< indexed like kEstimators
  EnergyTerms energy_terms;           ///< from the whole-time-line grid
  /// Time fraction of the class outside the grid (renormalised over the inside).
  double fraction_outside = 0.0;
  const Estimate& operator[](Estimator e) const noexcept {
    return estimates[static_cast<std::size_t>(e)];
  }
};

struct PowerResult {
  std::vector<ClassPower> classes;
  std::array<Estimate, 5> total;  ///< sum over classes; stderr in quadrature
  EnergyTerms energy_terms;       ///< summed over classes
  std::size_t blocks = 0;
  /// False if some class has no velocities: then only lever_arm is computed and the
  /// velocity-based estimators are left at 0 (callers must not report them).
  bool has_velocity = true;
  const Estimate& operator[](Estimator e) const noexcept {
    return total[static_cast<std::size_t>(e)];
  }
};

/// Cells of `set`, decided on `charge` (a grid whose means are the charge's, e.g.
/// grid::charge_grid). Throws Error if a velocity-based set is asked of a grid without
/// velocities.
std::vector<char> cell_set(const grid::ClassGrid& charge, CellSet set, const PowerOptions& options);

// Mass outside the analysed volume. A class's time outside the grid (r > R, |Z| > L/2:
// location noise beyond the shell or the end walls) is not lost mass: every estimator
// renormalises the class mass over the inside, m_ki = M_k f_ki / (1 - fraction_outside_k),
// so sum_i m_ki = M_k. The outside fraction is reported per class (ClassPower).

/// M_k / (1 - g.fraction_outside()): the class mass spread over the grid's inside (kg).
double inside_mass(const grid::ClassGrid& g, double mass_kg) noexcept;

/// Power of one cell: m f_i g X_i omega_i (W), with m the class mass spread over the cells
/// (kg), g the gravity across the axis (m/s^2), X_i in m; 0 for an empty cell. The one place
/// the cell-power formula is written: the estimator sums it, the cell tables show it.
double cell_power_w(const grid::CellField& cell, double mass_kg, double gravity) noexcept;

/// Cell-wise power of one class grid over the cells where `mask` is non-zero (W).
double cellwise_power(const grid::ClassGrid& g, double mass_kg, std::span<const char> mask,
                      const PowerOptions& options);
/// Lever-arm power of one class grid: Omega g M_k sum_i f_ki X_i (W).
double lever_arm_power(const grid::ClassGrid& g, double mass_kg, const PowerOptions& options);
/// Energy power of one class grid over the rising cells `rising` (W).
EnergyTerms energy_power(const grid::ClassGrid& g, double mass_kg, std::span<const char> rising,
                         const PowerOptions& options);

/// Every estimator for every class, with block standard errors. All classes must have the
/// same grid layout and the same number of blocks (block b of each class forms the
/// charge of block b). Throws OptionError for bad options or masses, Error otherwise.
PowerResult estimate_power(std::span<const SizeClass> classes, const PowerOptions& options);

/// Sets r.total's standard errors from the classes' (values are left alone): quadrature,
/// Welch-Satterthwaite degrees of freedom; determined only if every class's error is.
void combine_totals(PowerResult& r);

/// sd(values) / sqrt(n), sd with n - 1; 0 for fewer than 2 values (callers mark such an
/// error as not determined).
double block_stderr(std::span<const double> values) noexcept;

/// |p1 - p2| < 2 sqrt(se1^2 + se2^2) (large-sample form; power/uncertainty.hpp has the t form
/// that the chain uses).
bool in_agreement(double p1_w, double se1_w, double p2_w, double se2_w) noexcept;

}  // namespace peptflow::power
