// peptflow/pipeline/experiment.hpp - the whole `peptflow power` chain for one experiment.
//
// For every size class of an ExperimentConfig: its trajectories and grids (pipeline/
// classes.hpp: read, reconstructed or simulated, tracked, put in the mill frame, binned with
// time blocks) and its charge descriptors (grid::describe_charge). Then every power
// estimator (power::estimate_power; standard errors from memory-length time blocks or the
// jackknife over physical tracers, power/uncertainty.hpp), the measured net power from the torque
// and speed logs (power::measured_power, cropped to the same time range; the torque log may be a
// LIGGGHTS fix ave/time log: drive torque = minus its column), the state of the charge, the
// operating regime and the agreement of each estimator with the measurement (|P - P_measured| <
// t_{0.975, nu} times the combined standard error, power::in_agreement_t).
//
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
#include "peptflow/pipeline/classes.hpp"
#include "peptflow/power/charge_state.hpp"
#include "peptflow/power/estimators.hpp"
#include "peptflow/power/measured.hpp"
#include "peptflow/power/regime.hpp"

namespace peptflow::pipeline {

struct ExperimentResult {
  config::ExperimentConfig config;
  double speed_rpm = 0.0;  ///< mill speed used by the estimators (mean over the torque span)
  double omega_rad_s = 0.0;
  std::vector<ClassRun> classes;
  grid::ClassGrid charge;  ///< mass-weighted over classes (grid::charge_grid)
  std::optional<grid::ChargeDescriptors> charge_descriptors;
  power::PowerResult power;
  power::MeasuredPower measured;
  double empty_torque_nm = 0.0, empty_torque_stderr_nm = 0.0;
  power::OperatingRegime regime;
  std::optional<power::ChargeState> state;  ///< with velocities
  std::array<bool, 5> agrees{};             ///< per estimator (kEstimators order)
  double charge_mass_kg = 0.0;
  std::vector<std::string> notes;  ///< things the report should say (descriptors not found, ...)
  /// Combined standard error of estimator e against the measurement (W).
  double combined_stderr_w(power::Estimator e) const;
  /// Degrees of freedom of the measured power's error: B - 1 of its revolution blocks (1 with
  /// fewer than 2 blocks).
  double measured_dof() const;
  /// Half-width of the t agreement test of estimator e with the measurement (W):
  /// t_{0.975, nu} combined_stderr_w(e), nu by Welch-Satterthwaite; NaN if e's error is not
  /// determined. `agrees` is |P - P_measured| < this.
  double agreement_interval95_w(power::Estimator e) const;
};

/// Runs the chain. Throws the typed errors of the stages (files and lines named), and
/// Cancelled once `cancel` is set (polled between classes, files and reconstruction chunks).
ExperimentResult run_experiment(const config::ExperimentConfig& config,
                                CancelFlag cancel = nullptr);

}  // namespace peptflow::pipeline
