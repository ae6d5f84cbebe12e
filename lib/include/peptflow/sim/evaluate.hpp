// peptflow/sim/evaluate.hpp - how far reconstructed locations are from a scene's truth.
#pragma once

#include <cstddef>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/sim/scene.hpp"

namespace peptflow::sim {

/// RMS errors (mm) of locations against the true positions at the locations' times.
struct TruthErrors {
  std::size_t locations = 0;  ///< locations compared
  double rms_x = 0, rms_y = 0, rms_z = 0;
  double rms_3d = 0;  ///< sqrt(mean |r - r_true|^2)
  /// Per tracer of the scene: how many locations were nearest to it.
  std::vector<std::size_t> per_tracer;
};

/// Compares each location with the nearest tracer of `scene` at the location's time
/// (for a one-tracer scene: that tracer). Camera frame, mm.
TruthErrors errors_against_scene(const LocationBatch& locations, const Scene& scene);

}  // namespace peptflow::sim
