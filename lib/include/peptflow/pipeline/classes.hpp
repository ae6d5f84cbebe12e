// peptflow/pipeline/classes.hpp - each size class of an experiment: its data read (and
// reconstructed, tracked, or simulated) into mill-frame trajectories, and binned.
//
// What a class's recordings hold decides the route (io::probe): LoRs are reconstructed
// (Birmingham, robust or multi-tracer, streamed) and tracked; locations without vx, vy, vz
// are tracked (tracer ids, velocities); trajectories with vx, vy, vz are used as they are.
// LIGGGHTS dumps (DEM) give the selected particles' trajectories (the dump's velocities,
// dem/particles.hpp), or, with ClassConfig::virtual_pept, each of tracer_ids is simulated as
// its own PEPT run (dem/virtual_pept.hpp) through [reconstruct] and [track]. Rows outside
// the configured time range are dropped, the rest is transformed into the mill frame
// (grid::MillFrame).
//
// This is the one per-class loop of the library: `peptflow power`, `bin`, `export-vtk`, the
// Python module and the C API all bin through bin_classes.
//
// Memory: raw LoRs are streamed through the reconstruction (bounded by its chunk size);
// only locations (one per sample, ~100 bytes each) and trajectories are held in memory.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/config/experiment.hpp"
#include "peptflow/core/batch.hpp"
#include "peptflow/core/cancel.hpp"
#include "peptflow/grid/descriptors.hpp"
#include "peptflow/grid/eulerian.hpp"

namespace peptflow::pipeline {

/// What a class's recordings held: trajectories (with vx, vy, vz), locations (tracked
/// here), LoRs (reconstructed and tracked), DEM particles (dump trajectories used as they
/// are) or virtual PEPT (DEM tracers through the simulated camera, reconstructed, tracked).
enum class DataSource { trajectories, locations, lors, dem, virtual_pept };
/// "trajectories", "locations", "lors", "dem", "virtual_pept".
std::string_view to_string(DataSource s) noexcept;

/// How the chain's tracking found a class's velocities (all zero: the data had them).
struct ClassTracking {
  /// In: the mean mill speed (rpm) for the default velocity window of 1/20 revolution;
  /// 0: [mill] speed, and without it a window of 11 points.
  double mill_speed_rpm = 0.0;
  double velocity_window_ms = 0.0;  ///< out: the time window used (0: a window of points)
  std::uint64_t rows = 0;           ///< out: rows given a velocity
  /// Out: rows whose time window held fewer than config::kMinVelocityPoints locations (the
  /// location rate too low for it), fitted on that many nearest instead, and the sum of
  /// those windows' spans (ms).
  std::uint64_t widened_rows = 0;
  double widened_span_ms = 0.0;
  /// Out, virtual PEPT: jumps of one period removed from the DEM paths (periodic box).
  std::size_t periodic_jumps = 0;
};

/// One size class after reading, tracking and binning.
struct ClassRun {
  std::string name;
  double mass_kg = 0.0;
  double diameter_mm = 0.0;
  DataSource source = DataSource::trajectories;
  std::uint64_t rows_read = 0;  ///< LoRs or locations read (simulated LoRs for virtual PEPT)
  std::uint64_t locations = 0;  ///< trajectory rows binned (after the time range)
  grid::BinnedClass binned;     ///< mill frame, with time blocks
  std::optional<grid::ChargeDescriptors> descriptors;  ///< polar grids with velocities
  /// With BinOptions::tracer_groups: the class's tracers in up to 32 groups (by the rank of
  /// the tracer id), each binned over the whole time line: independent repeats of the
  /// experiment (power::tracer_group_grids, power::apply_tracer_jackknife). Empty for fewer
  /// than 3 tracers.
  std::vector<grid::ClassGrid> tracer_groups;
  /// With BinOptions::memory_window_ms: the class's memory (power::memory_time_ms), unset if
  /// the run is too short to tell.
  std::optional<double> memory_ms;
  ClassTracking tracking;  ///< the velocity window (classes tracked by the chain)
};

/// How bin_classes bins.
struct BinOptions {
  grid::BlockOptions blocks;   ///< time blocks (experiment_blocks: [blocks] and [time])
  bool tracer_groups = false;  ///< also bin the tracer groups (ClassRun::tracer_groups)
  /// > 0: also measure each class's memory with windows of this length (ms; two mill
  /// revolutions), ClassRun::memory_ms.
  double memory_window_ms = 0.0;
  /// The mean mill speed (rpm) for the default velocity window (ClassTracking).
  double mill_speed_rpm = 0.0;
  /// Called with each class's mill-frame trajectories before they are binned (e.g. to write
  /// them out); may be empty.
  std::function<void(const config::ClassConfig&, const LocationBatch&)> on_trajectories;
};

/// [blocks] with the time line set to the [time] range where one is given.
grid::BlockOptions experiment_blocks(const config::ExperimentConfig& config);

/// Reads one class's recordings and returns its trajectories in the MILL frame (t in ms,
/// positions mm, velocities m/s when available), with the time range applied; `source`
/// and `rows_read` receive what the files held, `tracking` (in: the mill speed) how the
/// velocities were found.
LocationBatch class_trajectories(const config::ExperimentConfig& config,
                                 const config::ClassConfig& cls, DataSource* source = nullptr,
                                 std::uint64_t* rows_read = nullptr, CancelFlag cancel = nullptr,
                                 ClassTracking* tracking = nullptr);

/// Every class of `config`: read (class_trajectories) and binned (grid::bin_class on
/// config.grid and options.blocks). Errors of the binning are prefixed with the class's name;
/// Cancelled once `cancel` is set.
std::vector<ClassRun> bin_classes(const config::ExperimentConfig& config, const BinOptions& options,
                                  CancelFlag cancel = nullptr);

}  // namespace peptflow::pipeline
