// peptflow/power/experiment.hpp - the whole `peptflow power` chain for one experiment.
//
// For every size class of an ExperimentConfig: read its recordings (io::probe decides):
// LoRs are reconstructed (Birmingham, robust or multi-tracer, streamed) and tracked;
// locations without vx, vy, vz are tracked (tracer ids, velocities); trajectories with
// vx, vy, vz are used as they are. LIGGGHTS dumps (DEM) give the selected particles'
// trajectories (the dump's velocities), or, with ClassConfig::virtual_pept, each of
// tracer_ids is simulated as its own PEPT run: its DEM path plus [virtual_pept] offset_mm
// drives sim::Simulator, whose LoRs stream into the reconstruction; the locations are moved
// back by the offset, tracked and labelled with the particle id (docs/dem.md). The torque
// log may be a LIGGGHTS fix ave/time log (drive torque = minus its column). Rows outside the
// configured time range are dropped, the rest is transformed into the mill frame (grid::MillFrame),
// binned (grid::bin_class with time blocks) and described (grid::describe_charge). Then every power
// estimator (estimate_power), the measured net power from the torque and speed logs
// (measured_power, cropped to the same time range), the operating regime and the agreement of each
// estimator with the measurement (|P - P_measured| < 2 combined standard errors).
//
// Memory: raw LoRs are streamed through the reconstruction (bounded by its chunk size);
// only locations (one per sample, ~100 bytes each) and trajectories are held in memory.
// The library never prints: everything worth telling is in the result (`notes`).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "peptflow/config/experiment.hpp"
#include "peptflow/core/cancel.hpp"
#include "peptflow/grid/descriptors.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/power/estimators.hpp"
#include "peptflow/power/measured.hpp"
#include "peptflow/power/regime.hpp"

namespace peptflow::power {

/// What a class's recordings held: trajectories (with vx, vy, vz), locations (tracked
/// here), LoRs (reconstructed and tracked), DEM particles (dump trajectories used as they
/// are) or virtual PEPT (DEM tracers through the simulated camera, reconstructed, tracked).
enum class DataSource { trajectories, locations, lors, dem, virtual_pept };
/// "trajectories", "locations", "lors", "dem", "virtual_pept".
std::string_view to_string(DataSource s) noexcept;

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
};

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

struct ExperimentResult {
  config::ExperimentConfig config;
  double speed_rpm = 0.0;  ///< mill speed used by the estimators (mean over the torque span)
  double omega_rad_s = 0.0;
  std::vector<ClassRun> classes;
  grid::ClassGrid charge;  ///< mass-weighted over classes (grid::charge_grid)
  std::optional<grid::ChargeDescriptors> charge_descriptors;
  PowerResult power;
  MeasuredPower measured;
  double empty_torque_nm = 0.0, empty_torque_stderr_nm = 0.0;
  OperatingRegime regime;
  std::optional<ChargeState> state;  ///< with velocities
  std::array<bool, 5> agrees{};      ///< per estimator (kEstimators order)
  double charge_mass_kg = 0.0;
  std::vector<std::string> notes;  ///< things the report should say (descriptors not found, ...)
  /// Combined standard error of estimator e against the measurement (W).
  double combined_stderr_w(Estimator e) const;
};

/// Runs the chain. Throws the typed errors of the stages (files and lines named), and
/// Cancelled once `cancel` is set (polled between classes, files and reconstruction chunks).
ExperimentResult run_experiment(const config::ExperimentConfig& config,
                                CancelFlag cancel = nullptr);

/// Reads one class's recordings and returns its trajectories in the MILL frame (t in ms,
/// positions mm, velocities m/s when available), with the time range applied; `source`
/// and `rows_read` receive what the files held.
LocationBatch class_trajectories(const config::ExperimentConfig& config,
                                 const config::ClassConfig& cls, DataSource* source = nullptr,
                                 std::uint64_t* rows_read = nullptr, CancelFlag cancel = nullptr);

}  // namespace peptflow::power
