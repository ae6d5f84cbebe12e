// peptflow/config/experiment.hpp - the experiment configuration of `peptflow power`.
//
// An INI file (sections [name], `key = value` lines, `#` or `;` comments, also after a
// value) describes one mill experiment: the mill ([mill]), the charge ([charge]), one
// [class] section per size class (repeated), the torque measurement ([measurement]), the
// Eulerian grid ([grid]), time blocks ([blocks]), the power estimators ([power]), the
// reconstruction and tracking of raw recordings ([reconstruct], [track]) and the time
// range ([time]). README.md ("Mill power") lists every key; data-samples/mill/experiment.ini
// is a commented example.
//
// Frames and units: [mill] vectors in the camera frame (mm); masses kg; speeds rpm; torques
// N m; times in the [time] section in seconds. Relative paths are relative to the folder of
// the configuration file.
//
// Errors: an unknown section or key, a value that is not what the key needs, a repeated
// key, or a missing required key is an InputError "FILE:line N: key 'section.key': WHAT"
// (or "FILE: missing key 'section.key'").
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "peptflow/grid/descriptors.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/grid/mill_frame.hpp"
#include "peptflow/io/dump_options.hpp"
#include "peptflow/power/estimators.hpp"
#include "peptflow/reconstruct/options.hpp"
#include "peptflow/sim/camera.hpp"
#include "peptflow/track/track.hpp"

namespace peptflow::config {

/// One size class ([class] section).
struct ClassConfig {
  std::string name;
  double diameter_mm = 0.0;  ///< bead size (mm), > 0
  double mass_kg = 0.0;      ///< mass of this class in the mill (kg), > 0
  /// Recordings (`data`, comma-separated, absolute paths): LoRs, locations or trajectories,
  /// or LIGGGHTS `dump custom` files (recognised by content; several = one run in order).
  std::vector<std::filesystem::path> data;
  std::size_t line = 0;  ///< line of the [class] header (for messages)
  /// How DEM dumps of this class are read: dem_dt_s -> dt_s, dem_step_origin ->
  /// step_origin, dem_length_to_mm -> length_to_mm (default 1000: SI dumps), select_type ->
  /// select.types, select_radius_mm -> select.radius_min_mm/max_mm, tracer_ids -> select.ids.
  io::DumpReadOptions dump;
  /// `dem_every`: use every n-th dump step only (>= 1; all-particle classes): a lab mill
  /// dumped every 2.5 ms gives far more rows than the fields need.
  std::size_t dem_every = 1;
  /// Line of the first DEM key (select_*, tracer_ids, dem_*) or 0 if none is given: such
  /// keys need `data` to be DEM dumps.
  std::size_t dem_key_line = 0;
  /// Pass each of `tracer_ids` through the simulated camera ([virtual_pept]), the
  /// reconstruction ([reconstruct]) and tracking ([track]) instead of using its DEM
  /// trajectory directly.
  bool virtual_pept = false;
};

/// The simulated camera of virtual PEPT ([virtual_pept]): DEM tracers are seen by it.
struct VirtualPeptConfig {
  /// Camera geometry and response. Defaults as sim::CameraOptions (faces 600 x 500 mm,
  /// 600 mm apart, blur sigma 4 mm, 10 % scattered and 10 % random LoRs) except the rate:
  /// 10,000 recorded LoRs/s at the centre of the field of view (a glass-bead tracer in an
  /// ADAC Forte gives some 5-10 kHz of useful LoRs).
  sim::CameraOptions camera = [] {
    sim::CameraOptions c;
    c.lor_rate_per_s = 10000.0;
    return c;
  }();
  /// Added to DEM positions (mm, after dem_length_to_mm) to place the mill in the camera;
  /// unset: the [mill] centre goes to the centre of the field of view. Locations are moved
  /// back by the same offset, so [mill] stays in the DEM frame.
  std::optional<Eigen::Vector3d> offset_mm;
  /// Seed of the simulation; tracer id k is simulated with seed + k (one run per tracer).
  std::uint64_t seed = 1;
};

/// The torque measurement ([measurement]).
struct MeasurementConfig {
  std::filesystem::path torque_log;        ///< time_s, torque_Nm of the loaded mill
  std::optional<double> empty_torque_nm;   ///< constant empty-mill torque (N m)
  std::filesystem::path empty_torque_log;  ///< or a logged empty-mill run (time_s, torque_Nm)
  double empty_torque_stderr_nm = 0.0;     ///< standard error of a constant T_empty (N m)
  std::size_t revolutions_per_block = 10;  ///< revolutions per standard-error block
  /// A LIGGGHTS `fix ave/time` torque log (recognised by its '#' comment header, as
  /// scripts/dem writes torque.txt) is read with these: the column of the charge's torque
  /// on the shell about the direction the shell turns (+omega), the time step (s) and the
  /// step taken as t = 0. The drive torque used as T_loaded is minus that column, so that
  /// P = -T omega (docs/dem.md).
  std::string torque_column = "f_shell[5]";
  double dem_dt_s = 0.0;
  std::int64_t dem_step_origin = 0;
};

/// How raw LoR recordings become locations ([reconstruct]): every key of
/// reconstruct_option_table() (method, sample_size, overlap, fopt, threads, ...).
using ReconstructConfig = reconstruct::ReconstructOptions;

/// How locations become trajectories ([track]); used for data without vx, vy, vz: every key
/// of track::track_option_table() (tracers, max_error_mm, max_gap_ms, max_speed, window or
/// velocity_window, window_ms or velocity_window_ms, frame_ms, ...).
struct TrackConfig {
  track::TrackOptions options;
  /// [track] gives the velocity fit's window (points) or window_ms. Neither: 1/20 of a mill
  /// revolution in time, and where the location rate cannot fill that with
  /// kMinVelocityPoints locations, the kMinVelocityPoints nearest (a note says so;
  /// pipeline/classes.hpp).
  bool velocity_window_given = false;
};
/// The default velocity window as a fraction of a mill revolution.
inline constexpr double kVelocityWindowRevolutions = 1.0 / 20.0;
/// The fewest locations in a velocity window (degree 2 with two residual degrees of freedom).
inline constexpr int kMinVelocityPoints = 5;

/// Everything `peptflow power` needs.
struct ExperimentConfig {
  std::filesystem::path source;  ///< the configuration file
  grid::MillGeometry mill;
  std::optional<double> speed_rpm;   ///< constant mill speed (rpm)
  std::filesystem::path speed_log;   ///< or a tachometer log (time_s, speed_rpm)
  double bulk_density_kg_m3 = 0.0;   ///< [charge] bulk_density: for the filling degree, > 0
  std::vector<ClassConfig> classes;  ///< at least one
  MeasurementConfig measurement;
  grid::GridOptions grid;     ///< radius and length from [mill]
  grid::BlockOptions blocks;  ///< time blocks for standard errors
  power::PowerOptions power;  ///< mill_speed_rad_s filled in by the chain
  grid::DescriptorOptions descriptors;
  /// The cell-wise estimator shown first in reports ([power] cell_set = all|rising|en_masse).
  power::CellSet headline_cell_set = power::CellSet::rising;
  ReconstructConfig reconstruct;
  TrackConfig track;
  VirtualPeptConfig virtual_pept;
  std::optional<double> t_begin_s, t_end_s;  ///< [time] begin, end: the span analysed (s)
};

/// Reads and validates the configuration at `path`. Throws IoError if it cannot be read
/// and InputError naming the file, line and key for anything wrong in it.
ExperimentConfig load_experiment(const std::filesystem::path& path);

/// Every file the experiment reads: the configuration itself, the logs and each class's
/// data (for outputs to check that they never replace one).
std::vector<std::filesystem::path> input_files(const ExperimentConfig& cfg);

/// The same from text; `path` names the file in messages and is the base of relative paths.
ExperimentConfig parse_experiment(const std::string& text, const std::filesystem::path& path);

}  // namespace peptflow::config
