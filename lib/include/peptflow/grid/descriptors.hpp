// peptflow/grid/descriptors.hpp - charge-motion descriptors from an Eulerian grid.
//
// Definitions (mill frame: the shell turns counter-clockwise about +Z, from +X towards +Y;
// angles theta = atan2(Y, X) in radians, in (-pi, pi]). A cell is "in the charge" when its
// occupancy density f_i / area_i is at least `charge_fraction` times the largest density
// in the grid, so that cells visited only by flying particles do not count.
//
// - Equilibrium surface: along each radial ray (polar sector), walking inwards from the
//   shell, the first place where the mean tangential velocity changes sign from positive
//   (moving with the shell) to non-positive (cascading back); the radius is interpolated
//   linearly in Vt between the two cells' mean radii. Sectors with no such change have no
//   point.
// - Centre of circulation: the equilibrium-surface point with the smallest mean speed
//   (interpolated like the radius), i.e. the stagnation point of the mean flow.
// - Shoulder and toe: in the outer ring, the contiguous arc of sectors whose occupancy
//   density is at least `contact_fraction` of the outer ring's largest, containing that
//   largest: the shoulder is its counter-clockwise end (the upper edge of the last sector,
//   where the charge leaves the shell), the toe its clockwise end (the lower edge of the
//   first sector, where the charge meets the shell again). Resolution: one sector.
//   If the whole ring is in contact (centrifuging), has_contact_arc is false.
// - Head: the highest mean Y of a cell in the charge.
//
// Only polar grids are supported (the definitions are along rays and the shell).
#pragma once

#include <optional>
#include <vector>

#include "peptflow/grid/eulerian.hpp"

namespace peptflow::grid {

struct DescriptorOptions {
  double charge_fraction = 0.05;  ///< cell in the charge: density >= this x the largest, in (0, 1]
  double contact_fraction =
      0.5;  ///< outer-ring sector in contact: density >= this x the ring's largest, in (0, 1]
  /// Throws OptionError naming "descriptors.charge_fraction" or "descriptors.contact_fraction".
  void validate() const;
};

/// A point on the equilibrium surface (mm, m/s, mill frame).
struct EquilibriumPoint {
  double theta = 0.0;  ///< ray angle (rad)
  double r_mm = 0.0;
  double x_mm = 0.0, y_mm = 0.0;
  double speed = 0.0;  ///< interpolated mean speed there (m/s)
};

struct ChargeDescriptors {
  std::vector<EquilibriumPoint> equilibrium_surface;  ///< one per sector where found, by theta
  std::optional<EquilibriumPoint> centre_of_circulation;
  bool has_contact_arc = false;
  double shoulder_theta = 0.0, toe_theta = 0.0;     ///< rad
  double shoulder_x_mm = 0.0, shoulder_y_mm = 0.0;  ///< on the shell
  double toe_x_mm = 0.0, toe_y_mm = 0.0;
  double head_y_mm = 0.0, head_x_mm = 0.0;
};

/// Descriptors of the charge in `grid` (a polar grid with velocities, e.g. from
/// charge_grid()). Throws OptionError("grid.kind") for a cartesian grid and Error for a
/// grid without velocities or without any occupied cell.
ChargeDescriptors describe_charge(const ClassGrid& grid, const DescriptorOptions& options = {});

}  // namespace peptflow::grid
