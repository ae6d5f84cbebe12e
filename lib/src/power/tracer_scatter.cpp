// The scatter between a class's tracer groups as a floor of its standard errors
// (power/estimators.hpp: apply_tracer_scatter).
#include <array>
#include <cmath>

#include "peptflow/power/estimators.hpp"

namespace peptflow::power {

std::vector<std::string> apply_tracer_scatter(
    PowerResult& power, const std::vector<std::vector<grid::ClassGrid>>& groups,
    const grid::ClassGrid& charge, const PowerOptions& po) {
  std::vector<std::string> notes;
  std::array<std::vector<char>, 3> masks;
  if (power.has_velocity) {
    masks[0] = cell_set(charge, CellSet::all, po);
    masks[1] = cell_set(charge, CellSet::rising, po);
    masks[2] = cell_set(charge, CellSet::en_masse, po);
  }
  for (std::size_t k = 0; k < power.classes.size(); ++k) {
    if (groups[k].size() < 2) continue;
    ClassPower& cp = power.classes[k];
    std::string raised;
    for (std::size_t e = 0; e < kEstimators.size(); ++e) {
      const Estimator est = kEstimators[e];
      if (!power.has_velocity && est != Estimator::lever_arm) continue;
      std::vector<double> v;
      for (const grid::ClassGrid& g : groups[k]) {
        switch (est) {
          case Estimator::cellwise_all:
            v.push_back(cellwise_power(g, cp.mass_kg, masks[0], po));
            break;
          case Estimator::cellwise_rising:
            v.push_back(cellwise_power(g, cp.mass_kg, masks[1], po));
            break;
          case Estimator::cellwise_en_masse:
            v.push_back(cellwise_power(g, cp.mass_kg, masks[2], po));
            break;
          case Estimator::lever_arm:
            v.push_back(lever_arm_power(g, cp.mass_kg, po));
            break;
          case Estimator::energy:
            v.push_back(energy_power(g, cp.mass_kg, masks[1], po).total());
            break;
        }
      }
      const double se = block_stderr(v);
      if (se > cp.estimates[e].stderr_w) {
        cp.estimates[e].stderr_w = se;
        raised += (raised.empty() ? "" : ", ") + std::string(to_string(est));
      }
    }
    if (!raised.empty())
      notes.push_back("class '" + cp.name + "': the scatter between " +
                      std::to_string(groups[k].size()) +
                      " groups of its tracers is larger than the time-block standard error of " +
                      raised + "; the larger is reported");
  }
  for (std::size_t e = 0; e < kEstimators.size(); ++e) {
    double ss = 0.0;
    for (const ClassPower& cp : power.classes)
      ss += cp.estimates[e].stderr_w * cp.estimates[e].stderr_w;
    power.total[e].stderr_w = std::sqrt(ss);
  }
  return notes;
}

}  // namespace peptflow::power
