// Shares of the charge in flight, en masse and cascading (power/charge_state.hpp).
#include "peptflow/power/charge_state.hpp"

#include <algorithm>

namespace peptflow::power {

ChargeState charge_state(const grid::ClassGrid& charge, double charge_fraction,
                         const PowerOptions& options) {
  ChargeState st;
  const auto en_masse = cell_set(charge, CellSet::en_masse, options);
  double max_density = 0.0, inside = 0.0;
  for (std::size_t i = 0; i < charge.cell_count(); ++i) {
    const double a = charge.geometry(i).area_mm2;
    if (a > 0.0) max_density = std::max(max_density, charge.occupancy(i) / a);
    inside += charge.occupancy(i);
  }
  for (std::size_t i = 0; i < charge.cell_count() && inside > 0.0; ++i) {
    const double f = charge.occupancy(i) / inside;
    if (f <= 0.0) continue;
    const double a = charge.geometry(i).area_mm2;
    const bool dense = a > 0.0 && charge.occupancy(i) / a >= charge_fraction * max_density;
    if (!dense) st.free_flight += f;
    if (en_masse[i]) st.en_masse += f;
    if (dense && charge.field(i).vt <= 0.0) st.cascading += f;
  }
  return st;
}

}  // namespace peptflow::power
