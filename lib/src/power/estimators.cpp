// Power estimators from Eulerian fields; definitions in estimators.hpp and docs/power.md.
#include "peptflow/power/estimators.hpp"

#include <fmt/format.h>

#include <cmath>

#include "peptflow/core/error.hpp"
#include "peptflow/power/uncertainty.hpp"

namespace peptflow::power {

std::string_view to_string(CellSet s) noexcept {
  switch (s) {
    case CellSet::all:
      return "all";
    case CellSet::rising:
      return "rising";
    case CellSet::en_masse:
      return "en_masse";
  }
  return "?";
}

std::string_view to_string(ErrorSource s) noexcept {
  switch (s) {
    case ErrorSource::blocks:
      return "blocks";
    case ErrorSource::tracers:
      return "tracers";
    case ErrorSource::none:
      return "none";
  }
  return "?";
}

std::string_view to_string(Estimator e) noexcept {
  switch (e) {
    case Estimator::cellwise_all:
      return "cellwise_all";
    case Estimator::cellwise_rising:
      return "cellwise_rising";
    case Estimator::cellwise_en_masse:
      return "cellwise_en_masse";
    case Estimator::lever_arm:
      return "lever_arm";
    case Estimator::energy:
      return "energy";
  }
  return "?";
}

void PowerOptions::validate() const {
  if (!std::isfinite(mill_speed_rad_s) || mill_speed_rad_s <= 0.0)
    throw OptionError("power.mill_speed_rad_s",
                      fmt::format("must be > 0 rad/s, got {}", mill_speed_rad_s));
  if (!std::isfinite(g) || g <= 0.0)
    throw OptionError("power.g", fmt::format("must be > 0 m/s^2, got {}", g));
  if (!std::isfinite(axis_tilt_rad) || axis_tilt_rad < 0.0 || axis_tilt_rad >= 1.5707963267948966)
    throw OptionError("power.axis_tilt_rad",
                      fmt::format("must be in [0, pi/2) rad, got {}", axis_tilt_rad));
  if (!(en_masse_tolerance > 0.0 && en_masse_tolerance <= 1.0))
    throw OptionError("power.en_masse_tolerance",
                      fmt::format("must be in (0, 1], got {}", en_masse_tolerance));
  if (!std::isfinite(rising_min_vy) || rising_min_vy < 0.0)
    throw OptionError("power.rising_min_vy",
                      fmt::format("must be >= 0 m/s, got {}", rising_min_vy));
}

std::vector<char> cell_set(const grid::ClassGrid& charge, CellSet set, const PowerOptions& o) {
  o.validate();
  const std::size_t n = charge.cell_count();
  std::vector<char> mask(n, 0);
  if (set != CellSet::all && !charge.has_velocity())
    throw Error(fmt::format("the '{}' cell set needs velocities (vx, vy, vz)", to_string(set)));
  for (std::size_t i = 0; i < n; ++i) {
    const grid::CellField f = charge.field(i);
    if (!f.occupied) continue;
    switch (set) {
      case CellSet::all:
        mask[i] = 1;
        break;
      case CellSet::rising:
        mask[i] = f.vy > o.rising_min_vy;
        break;
      case CellSet::en_masse:
        mask[i] =
            std::abs(f.omega - o.mill_speed_rad_s) <= o.en_masse_tolerance * o.mill_speed_rad_s;
        break;
    }
  }
  return mask;
}

double PowerOptions::g_across_axis() const noexcept { return g * std::cos(axis_tilt_rad); }

double inside_mass(const grid::ClassGrid& g, double mass_kg) noexcept {
  const double inside = 1.0 - g.fraction_outside();
  return inside > 0.0 ? mass_kg / inside : mass_kg;
}

namespace {
void check_class(const grid::ClassGrid& g, double mass_kg, std::size_t mask_size) {
  if (!std::isfinite(mass_kg) || mass_kg <= 0.0)
    throw OptionError("class.mass_kg", fmt::format("must be > 0 kg, got {}", mass_kg));
  if (mask_size != g.cell_count()) throw Error("power: cell mask and grid differ in size");
}
}  // namespace

double cell_power_w(const grid::CellField& f, double mass_kg, double gravity) noexcept {
  if (!f.occupied) return 0.0;
  // tau_i = m_i g X_i (N m), times the cell's mean angular velocity (rad/s).
  return mass_kg * f.f * gravity * (f.x_mm * 1e-3) * f.omega;
}

double cellwise_power(const grid::ClassGrid& g, double mass_kg, std::span<const char> mask,
                      const PowerOptions& o) {
  o.validate();
  check_class(g, mass_kg, mask.size());
  if (!g.has_velocity()) throw Error("cell-wise power needs velocities (vx, vy, vz)");
  const double m = inside_mass(g, mass_kg), gx = o.g_across_axis();
  double p = 0.0;
  for (std::size_t i = 0; i < g.cell_count(); ++i) {
    if (!mask[i]) continue;
    p += cell_power_w(g.field(i), m, gx);
  }
  return p;
}

double lever_arm_power(const grid::ClassGrid& g, double mass_kg, const PowerOptions& o) {
  o.validate();
  check_class(g, mass_kg, g.cell_count());
  double moment = 0.0;  // sum f_i X_i (m)
  for (std::size_t i = 0; i < g.cell_count(); ++i) {
    const grid::CellField f = g.field(i);
    if (f.occupied) moment += f.f * f.x_mm * 1e-3;
  }
  return o.mill_speed_rad_s * o.g_across_axis() * inside_mass(g, mass_kg) * moment;
}

EnergyTerms energy_power(const grid::ClassGrid& g, double mass_kg, std::span<const char> rising,
                         const PowerOptions& o) {
  o.validate();
  check_class(g, mass_kg, rising.size());
  if (!g.has_velocity()) throw Error("energy power needs velocities (vx, vy, vz)");
  const std::size_t n = g.cell_count();
  std::vector<grid::CellField> f(n);
  for (std::size_t i = 0; i < n; ++i) f[i] = g.field(i);
  EnergyTerms e;
  const double m = inside_mass(g, mass_kg), gx = o.g_across_axis();
  for (std::size_t i = 0; i < n; ++i)
    if (rising[i] && f[i].occupied) e.potential_w += m * f[i].f * gx * f[i].vy;
  // Net kinetic-energy outflow of the rising region through the faces on its boundary.
  for (const grid::CellFace& face : g.faces()) {
    const bool ra = rising[face.a] != 0, rb = rising[face.b] != 0;
    if (ra == rb) continue;
    const grid::CellField& a = f[face.a];
    const grid::CellField& b = f[face.b];
    if (!a.occupied && !b.occupied) continue;
    // Normal velocity: on polar faces the cell's mean Vt or Vr (exact for flow along
    // circles, where the mean Cartesian vector of a sector is shortened and turned).
    auto normal = [&](const grid::CellField& c) {
      switch (face.kind) {
        case grid::CellFace::Kind::tangential:
          return c.vt;
        case grid::CellFace::Kind::radial:
          return c.vr;
        default:
          return c.vx * face.nx + c.vy * face.ny;
      }
    };
    const double vna = normal(a), vnb = normal(b);
    const double vn = a.occupied && b.occupied ? 0.5 * (vna + vnb) : (a.occupied ? vna : vnb);
    const std::size_t donor = vn > 0.0 ? face.a : face.b;
    const grid::CellField& d = f[donor];
    if (!d.occupied) continue;
    const double area_m2 = g.geometry(donor).area_mm2 * 1e-6;
    const double rho = m * d.f / area_m2;                  // kg/m^2 (integrated over the length)
    const double mdot = rho * vn * face.length_mm * 1e-3;  // kg/s, a -> b
    const grid::CellSums& s = g.sums()[donor];
    const double ke = s.ke / s.w;                  // J/kg, mean |V|^2/2
    e.kinetic_w += (ra ? 1.0 : -1.0) * mdot * ke;  // + when leaving the rising region
  }
  return e;
}

double block_stderr(std::span<const double> v) noexcept {
  const std::size_t n = v.size();
  if (n < 2) return 0.0;
  double mean = 0.0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(n);
  double ss = 0.0;
  for (double x : v) ss += (x - mean) * (x - mean);
  return std::sqrt(ss / static_cast<double>(n - 1) / static_cast<double>(n));
}

bool in_agreement(double p1, double se1, double p2, double se2) noexcept {
  return std::abs(p1 - p2) < 2.0 * std::sqrt(se1 * se1 + se2 * se2);
}

namespace {

struct Values {
  std::array<double, 5> p{};
  EnergyTerms energy;
};

/// All estimators for all classes on one set of grids (the whole time line or one block).
std::vector<Values> evaluate(std::span<const grid::ClassGrid* const> grids,
                             std::span<const double> masses, const PowerOptions& o) {
  const bool velocity = [&] {
    for (const auto* g : grids)
      if (!g->has_velocity()) return false;
    return true;
  }();
  const grid::ClassGrid charge = grid::charge_grid(grids, masses);
  std::vector<char> all, rising, en_masse;
  all = cell_set(charge, CellSet::all, o);
  if (velocity) {
    rising = cell_set(charge, CellSet::rising, o);
    en_masse = cell_set(charge, CellSet::en_masse, o);
  }
  std::vector<Values> out(grids.size());
  for (std::size_t k = 0; k < grids.size(); ++k) {
    Values& v = out[k];
    const grid::ClassGrid& g = *grids[k];
    v.p[static_cast<std::size_t>(Estimator::lever_arm)] = lever_arm_power(g, masses[k], o);
    if (!velocity)
      continue;  // velocity-based estimators stay 0; reported as unavailable by callers
    v.p[static_cast<std::size_t>(Estimator::cellwise_all)] = cellwise_power(g, masses[k], all, o);
    v.p[static_cast<std::size_t>(Estimator::cellwise_rising)] =
        cellwise_power(g, masses[k], rising, o);
    v.p[static_cast<std::size_t>(Estimator::cellwise_en_masse)] =
        cellwise_power(g, masses[k], en_masse, o);
    v.energy = energy_power(g, masses[k], rising, o);
    v.p[static_cast<std::size_t>(Estimator::energy)] = v.energy.total();
  }
  return out;
}

}  // namespace

void combine_totals(PowerResult& r) {
  for (std::size_t e = 0; e < kEstimators.size(); ++e) {
    Estimate& t = r.total[e];
    std::vector<double> se, dof;
    bool determined = !r.classes.empty();
    bool tracers = false;
    for (const ClassPower& c : r.classes) {
      const Estimate& ce = c.estimates[e];
      determined = determined && ce.determined;
      tracers = tracers || ce.source == ErrorSource::tracers;
      se.push_back(ce.stderr_w);
      dof.push_back(ce.dof);
    }
    double ss = 0.0;
    for (double s : se) ss += s * s;
    t.stderr_w = std::sqrt(ss);
    t.determined = determined;
    t.dof = determined ? satterthwaite_dof(se, dof) : 0.0;
    t.source =
        !determined ? ErrorSource::none : (tracers ? ErrorSource::tracers : ErrorSource::blocks);
  }
}

PowerResult estimate_power(std::span<const SizeClass> classes, const PowerOptions& o) {
  o.validate();
  if (classes.empty()) throw OptionError("classes", "no size class given");
  std::size_t nb = 0;
  std::vector<const grid::ClassGrid*> totals;
  std::vector<double> masses;
  for (std::size_t k = 0; k < classes.size(); ++k) {
    const SizeClass& c = classes[k];
    if (!c.grid) throw OptionError(fmt::format("classes[{}].grid", k), "is missing");
    if (!std::isfinite(c.mass_kg) || c.mass_kg <= 0.0)
      throw OptionError(fmt::format("classes[{}].mass_kg", k),
                        fmt::format("must be > 0 kg, got {}", c.mass_kg));
    if (k == 0) nb = c.grid->blocks.size();
    if (c.grid->blocks.size() != nb)
      throw Error(
          fmt::format("power: class '{}' has {} time blocks but class '{}' has {}; "
                      "bin every class with the same block count",
                      c.name, c.grid->blocks.size(), classes[0].name, nb));
    totals.push_back(&c.grid->total);
    masses.push_back(c.mass_kg);
  }
  const std::vector<Values> whole = evaluate(totals, masses, o);
  std::vector<std::vector<Values>> per_block;
  for (std::size_t b = 0; b < nb; ++b) {
    std::vector<const grid::ClassGrid*> gb;
    for (const SizeClass& c : classes) gb.push_back(&c.grid->blocks[b]);
    bool ok = true;
    for (const auto* g : gb) ok = ok && g->total_weight() > 0.0;
    if (!ok)
      throw Error(fmt::format(
          "power: time block {} is empty for some class; use fewer or longer blocks", b));
    per_block.push_back(evaluate(gb, masses, o));
  }

  PowerResult r;
  r.blocks = nb;
  for (const SizeClass& c : classes)
    r.has_velocity = r.has_velocity && c.grid->total.has_velocity();
  for (std::size_t k = 0; k < classes.size(); ++k) {
    ClassPower cp;
    cp.name = classes[k].name;
    cp.mass_kg = classes[k].mass_kg;
    cp.energy_terms = whole[k].energy;
    cp.fraction_outside = classes[k].grid->total.fraction_outside();
    for (std::size_t e = 0; e < kEstimators.size(); ++e) {
      Estimate& est = cp.estimates[e];
      est.value_w = whole[k].p[e];
      for (std::size_t b = 0; b < nb; ++b) est.block_values_w.push_back(per_block[b][k].p[e]);
      est.stderr_w = block_stderr(est.block_values_w);
      est.determined = nb >= 2;
      est.dof = est.determined ? static_cast<double>(nb - 1) : 0.0;
      est.source = est.determined ? ErrorSource::blocks : ErrorSource::none;
      r.total[e].value_w += est.value_w;
    }
    r.energy_terms.potential_w += cp.energy_terms.potential_w;
    r.energy_terms.kinetic_w += cp.energy_terms.kinetic_w;
    r.classes.push_back(std::move(cp));
  }
  combine_totals(r);
  return r;
}

}  // namespace peptflow::power
