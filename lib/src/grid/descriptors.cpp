// Charge descriptors; definitions in descriptors.hpp.
#include "peptflow/grid/descriptors.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "peptflow/core/error.hpp"

namespace peptflow::grid {

void DescriptorOptions::validate() const {
  if (!(charge_fraction > 0.0 && charge_fraction <= 1.0))
    throw OptionError("descriptors.charge_fraction",
                      fmt::format("must be in (0, 1], got {}", charge_fraction));
  if (!(contact_fraction > 0.0 && contact_fraction <= 1.0))
    throw OptionError("descriptors.contact_fraction",
                      fmt::format("must be in (0, 1], got {}", contact_fraction));
}

ChargeDescriptors describe_charge(const ClassGrid& grid, const DescriptorOptions& options) {
  options.validate();
  const GridOptions& go = grid.options();
  if (go.kind != GridKind::polar)
    throw OptionError("grid.kind", "charge descriptors need a polar grid");
  if (!grid.has_velocity()) throw Error("charge descriptors need velocities (vx, vy, vz)");
  const std::size_t nr = go.nr, nt = go.ntheta, n = grid.cell_count();
  std::vector<double> density(n);
  std::vector<CellField> field(n);
  std::vector<CellGeometry> geom(n);
  double dmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    field[i] = grid.field(i);
    geom[i] = grid.geometry(i);
    density[i] = field[i].f / geom[i].area_mm2;
    dmax = std::max(dmax, density[i]);
  }
  if (!(dmax > 0.0)) throw Error("charge descriptors: the grid has no occupied cell");
  auto in_charge = [&](std::size_t i) {
    return field[i].occupied && density[i] >= options.charge_fraction * dmax;
  };

  ChargeDescriptors d;
  // Equilibrium surface, ray by ray from the shell inwards.
  for (std::size_t it = 0; it < nt; ++it) {
    std::optional<std::size_t> outer;
    for (std::size_t k = nr; k-- > 0;) {
      const std::size_t i = grid.index(k, it);
      if (!in_charge(i)) continue;
      if (outer && field[*outer].vt > 0.0 && field[i].vt <= 0.0) {
        const CellField& a = field[*outer];
        const CellField& b = field[i];
        const double ra = std::hypot(a.x_mm, a.y_mm), rb = std::hypot(b.x_mm, b.y_mm);
        const double u = a.vt / (a.vt - b.vt);  // in (0, 1]
        EquilibriumPoint p;
        p.theta = 0.5 * (geom[i].theta0 + geom[i].theta1);
        p.r_mm = ra + u * (rb - ra);
        p.x_mm = p.r_mm * std::cos(p.theta);
        p.y_mm = p.r_mm * std::sin(p.theta);
        p.speed = a.speed + u * (b.speed - a.speed);
        d.equilibrium_surface.push_back(p);
        break;
      }
      outer = i;
    }
  }
  for (const EquilibriumPoint& p : d.equilibrium_surface)
    if (!d.centre_of_circulation || p.speed < d.centre_of_circulation->speed)
      d.centre_of_circulation = p;

  // Shoulder and toe from the outer ring.
  const std::size_t ring = nr - 1;
  double rmax = 0.0;
  std::size_t imax = 0;
  for (std::size_t it = 0; it < nt; ++it)
    if (density[grid.index(ring, it)] > rmax) {
      rmax = density[grid.index(ring, it)];
      imax = it;
    }
  if (rmax > 0.0) {
    auto contact = [&](std::size_t it) {
      return density[grid.index(ring, it % nt)] >= options.contact_fraction * rmax;
    };
    std::size_t up = 0, down = 0;  // sectors beyond imax in each direction
    while (up < nt && contact(imax + up + 1)) ++up;
    while (down < nt && contact(imax + nt - down - 1)) ++down;
    if (up + down + 1 < nt) {
      d.has_contact_arc = true;
      const double R = go.radius_mm;
      d.shoulder_theta =
          std::remainder(geom[grid.index(ring, (imax + up) % nt)].theta1, 2 * std::numbers::pi);
      d.toe_theta = std::remainder(geom[grid.index(ring, (imax + nt - down) % nt)].theta0,
                                   2 * std::numbers::pi);
      d.shoulder_x_mm = R * std::cos(d.shoulder_theta);
      d.shoulder_y_mm = R * std::sin(d.shoulder_theta);
      d.toe_x_mm = R * std::cos(d.toe_theta);
      d.toe_y_mm = R * std::sin(d.toe_theta);
    }
  }

  // Head: the highest mean position of a cell in the charge.
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i)
    if (in_charge(i) && field[i].y_mm > best) {
      best = field[i].y_mm;
      d.head_y_mm = field[i].y_mm;
      d.head_x_mm = field[i].x_mm;
    }
  return d;
}

}  // namespace peptflow::grid
