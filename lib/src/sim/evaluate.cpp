#include "peptflow/sim/evaluate.hpp"

#include <cmath>
#include <limits>

namespace peptflow::sim {

TruthErrors errors_against_scene(const LocationBatch& locations, const Scene& scene) {
  TruthErrors e;
  e.per_tracer.assign(scene.tracers.size(), 0);
  double sx = 0, sy = 0, sz = 0;
  for (std::size_t i = 0; i < locations.size(); ++i) {
    const double t = locations(i, LocationBatch::t);
    const Eigen::Vector3d p(locations(i, LocationBatch::x), locations(i, LocationBatch::y),
                            locations(i, LocationBatch::z));
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    std::size_t which = 0;
    for (std::size_t k = 0; k < scene.tracers.size(); ++k) {
      const Eigen::Vector3d dk = p - position_at(scene.tracers[k].motion, t);
      if (dk.squaredNorm() < best) best = dk.squaredNorm(), d = dk, which = k;
    }
    if (scene.tracers.empty()) continue;
    ++e.per_tracer[which];
    sx += d.x() * d.x(), sy += d.y() * d.y(), sz += d.z() * d.z();
    ++e.locations;
  }
  if (e.locations) {
    const double n = static_cast<double>(e.locations);
    e.rms_x = std::sqrt(sx / n), e.rms_y = std::sqrt(sy / n), e.rms_z = std::sqrt(sz / n);
    e.rms_3d = std::sqrt((sx + sy + sz) / n);
  }
  return e;
}

}  // namespace peptflow::sim
