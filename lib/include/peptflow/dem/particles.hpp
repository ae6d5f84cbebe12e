// peptflow/dem/particles.hpp - DEM particles of a LIGGGHTS dump as PEPT data: every selected
// particle's path as a trajectory (the dump's velocities), or a few tracers' paths for
// virtual PEPT (dem/virtual_pept.hpp).
//
// Units and frames: as io::LiggghtsDumpReader delivers them (t ms, positions mm, velocities
// m/s, the simulation's frame); `tracer` is the particle id.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/io/dump_options.hpp"
#include "peptflow/io/liggghts.hpp"
#include "peptflow/sim/scene.hpp"

namespace peptflow::dem {

/// Opens `dumps` (one run, read in order) with the selection of `options`. Throws the
/// reader's OptionError, IoError, InputError.
std::unique_ptr<io::LiggghtsDumpReader> open_dump(const std::vector<std::filesystem::path>& dumps,
                                                  const io::DumpReadOptions& options);

/// Every selected particle of every `every`-th dump step (the first included) as trajectory
/// rows with the dump's vx, vy, vz (the `type` and `radius` columns are dropped: the binning
/// does not use them). `rows_read` is increased by the rows kept. Throws InputError naming
/// `first_file` if the dump has no velocities. Memory: ~80 bytes per row kept.
LocationBatch read_particles(io::LiggghtsDumpReader& dump, std::size_t every,
                             const std::filesystem::path& first_file, std::uint64_t& rows_read);

/// Each selected particle's DEM path (t ms, positions mm), by particle id; a step repeated
/// at the seam of two dump files is kept once. Small: one point per dump step and tracer.
std::map<std::int64_t, sim::Trajectory> read_tracer_paths(io::LocationReader& dump);

/// The periodic axes of a dump's box.
struct PeriodicBox {
  bool periodic[3] = {false, false, false};               ///< per axis x, y, z ("pp")
  double lo_mm[3] = {0, 0, 0}, period_mm[3] = {0, 0, 0};  ///< of the first step's box
};

/// The same from a LIGGGHTS dump, step by step; `box` receives the box's periodic axes (the
/// coordinates along them are wrapped into the box: unwrap the paths with
/// track::unwrap_periodic before the camera and the tracker see them, as pipeline does).
/// Throws InputError naming the file and line of a step whose periodic bounds differ from
/// the first step's.
std::map<std::int64_t, sim::Trajectory> read_tracer_paths(io::LiggghtsDumpReader& dump,
                                                          PeriodicBox& box);

}  // namespace peptflow::dem
