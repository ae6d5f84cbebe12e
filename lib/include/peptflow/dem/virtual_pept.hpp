// peptflow/dem/virtual_pept.hpp - virtual PEPT: DEM tracers seen by the simulated camera.
//
// Each tracer's DEM path plus an offset (mm, placing the mill in the camera's field of view)
// drives sim::Simulator, whose LoRs are handed to the caller's reconstruction; the locations
// are moved back by the offset (so the mill stays in the DEM frame), handed to the caller's
// tracking and labelled with the particle id (docs/dem.md). The simulation of tracer id k
// uses seed + k, so every run is reproducible.
//
// Units: t ms, positions mm. The library never prints; errors name the class (`label`).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/sim/camera.hpp"
#include "peptflow/sim/scene.hpp"

namespace peptflow::dem {

struct VirtualPeptOptions {
  sim::CameraOptions camera;           ///< the simulated camera
  Eigen::Vector3d offset_mm{0, 0, 0};  ///< added to DEM positions (mm)
  std::uint64_t seed = 1;              ///< tracer id k is simulated with seed + k
};

/// The stages that turn one tracer's simulated LoR stream into trajectories: the caller's
/// reconstruction (LoRs -> locations) and tracking (locations -> trajectories).
struct VirtualPeptStages {
  std::function<LocationBatch(io::LorReader&)> reconstruct;
  std::function<LocationBatch(const LocationBatch&)> track;
};

/// Virtual PEPT of each of `ids` (in that order) along its path in `paths`. Returns the
/// trajectories (DEM frame) with `tracer` = particle id. Throws InputError naming
/// `first_file` for an id in fewer than two dump steps, Error if a tracer gives no location
/// or no trajectory; `label` (e.g. "class 'fine'") starts those messages.
LocationBatch virtual_pept(std::map<std::int64_t, sim::Trajectory> paths,
                           const std::vector<std::int64_t>& ids, const VirtualPeptOptions& options,
                           const VirtualPeptStages& stages, const std::string& label,
                           const std::string& first_file);

}  // namespace peptflow::dem
