// peptflow/power/charge_state.hpp - how the charge moves: shares of its mass in flight, moving
// with the shell and cascading back, from the mass-weighted grid of the whole charge.
//
// Frame and units: the grid is in the mill frame (grid::charge_grid; occupancies are mass
// fractions); velocities m/s, areas mm^2.
#pragma once

#include "peptflow/grid/eulerian.hpp"
#include "peptflow/power/estimators.hpp"

namespace peptflow::power {

/// Shares of the charge (mass fractions of what is inside the mill) in three kinds of cell.
struct ChargeState {
  /// Cells below DescriptorOptions::charge_fraction of the largest occupancy density:
  /// the dilute region of particles in flight.
  double free_flight = 0.0;
  /// Cells moving with the shell (|omega - Omega| <= en_masse_tolerance Omega).
  double en_masse = 0.0;
  /// Dense cells whose mean tangential velocity is <= 0 (cascading back).
  double cascading = 0.0;
};

/// The state of `charge` (a grid with velocities): a cell is dense when its occupancy per
/// area is at least `charge_fraction` of the largest; en masse as cell_set(en_masse).
/// Throws Error for a grid without velocities.
ChargeState charge_state(const grid::ClassGrid& charge, double charge_fraction,
                         const PowerOptions& options);

}  // namespace peptflow::power
