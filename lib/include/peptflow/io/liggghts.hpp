// peptflow/io/liggghts.hpp - LIGGGHTS / LAMMPS DEM output: `dump custom` text and the
// shell-torque log of `fix ave/time`.
//
// Dump format (one block per step, any number of steps per file, several files in order):
//
//     ITEM: TIMESTEP
//     15000
//     ITEM: NUMBER OF ATOMS
//     329
//     ITEM: BOX BOUNDS ff pp ff
//     -0.0632 0.0632
//     0 0.012
//     -0.0632 0.0632
//     ITEM: ATOMS id type radius x y z vx vy vz
//     1 2 0.003 0.0195961 0.00702804 -0.0358587 0.0005 9.4e-05 0.000136
//     ...
//
// The columns come from the `ITEM: ATOMS` line, in any order: id, x, y, z are required;
// type, radius, vx, vy, vz are optional; other columns are ignored. An optional
// `ITEM: TIME` block (LAMMPS `dump_modify time yes`) gives the time in the dump's units.
//
// Units and frames: the dump is in the simulation's units (LIGGGHTS `units si`: m, m/s,
// s); rows come out in peptflow's units: t in ms, x, y, z and radius in mm, velocities in
// m/s (= mm/ms). The frame is the simulation's; for scripts/dem/ cases the mill axis is +y
// through the origin and gravity is -z (docs/dem.md).
//
// Lifetime and threading: a reader owns its open file; one thread at a time.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/io/dump_options.hpp"
#include "peptflow/io/reader.hpp"

namespace peptflow::io {

/// The header of one dump step.
struct DumpStep {
  std::int64_t timestep = 0;
  double time_ms = 0.0;
  /// Number of particles the step declares (before selection).
  std::uint64_t atoms = 0;
  /// Box bounds in mm, (lo, hi) per axis x, y, z; periodic[a] if the dump says "pp".
  double lo_mm[3] = {0, 0, 0};
  double hi_mm[3] = {0, 0, 0};
  bool periodic[3] = {false, false, false};
  /// 1-based line of the `ITEM: TIMESTEP` line, and its file.
  std::uint64_t line = 0;
  std::filesystem::path path;
};

/// Streaming reader of LIGGGHTS/LAMMPS `dump custom` text. Rows are LocationBatch rows:
/// t (ms), x, y, z (mm), error = 0 and n_used = 0 (DEM positions are exact, from no LoRs),
/// with the extra columns `tracer` (= particle id), and, when the dump has them, `type`,
/// `radius` (mm), `vx`, `vy`, `vz` (m/s). Rows of a step keep the dump's order (scripts/dem
/// sorts by id). Memory: one line at a time plus the rows handed out.
///
/// Errors (InputError naming the file and line): a step with fewer rows than its NUMBER OF
/// ATOMS, a row with the wrong number of fields, a non-numeric or non-finite value, a
/// missing required column, timesteps running backwards (also across files), a step whose
/// columns differ from the first step's, an unknown ITEM block. Every used field (id, type,
/// radius, x, y, z, vx, vy, vz) is checked, also in rows the selection drops; other
/// columns are skipped unparsed.
class LiggghtsDumpReader final : public LocationReader {
 public:
  /// Opens `paths` (read in that order as one stream) and reads up to the first step's
  /// ATOMS line. Throws OptionError, IoError, InputError.
  LiggghtsDumpReader(std::vector<std::filesystem::path> paths, DumpReadOptions options);
  ~LiggghtsDumpReader() override;
  LiggghtsDumpReader(const LiggghtsDumpReader&) = delete;
  LiggghtsDumpReader& operator=(const LiggghtsDumpReader&) = delete;

  const SourceInfo& info() const noexcept override;
  /// Next rows of selected particles (at most max_rows; may span steps).
  bool next(LocationBatch& out, std::size_t max_rows) override;
  /// Reads the rest of the current step, or the whole next step, into `out` (the selected
  /// particles; possibly none) and its header into `step`. False at the end of the data.
  bool next_step(LocationBatch& out, DumpStep& step);
  /// Counts: "steps" (started so far), "atoms" (rows read), "selected" (rows delivered).
  ReadCounters counters() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One column of a torque log in SI units.
struct TorqueSeries {
  /// Time of each row (s): (timestep - step_origin) * dt_s. fix ave/time stamps a block
  /// mean with the last step of its block, so row k averages (t[k] - block, t[k]].
  std::vector<double> time_s;
  /// The chosen column (N*m for a torque): the charge's torque on the shell.
  std::vector<double> torque_Nm;
  /// Name of the column read.
  std::string column;
};

/// How to read a `fix ave/time` log.
struct TorqueReadOptions {
  /// Simulation time step (s); required > 0.
  double dt_s = 0.0;
  /// Timestep taken as t = 0.
  std::int64_t step_origin = 0;
  /// Column to read, by the name on the `# TimeStep ...` comment line. scripts/dem writes
  /// f_shell[1..6] = Fx Fy Fz Tx Ty Tz about the origin; the mill axis is +y, so the
  /// torque about the axis is f_shell[5].
  std::string column = "f_shell[5]";
  void validate() const;
};

/// Reads a `fix ave/time` file: lines starting with '#' are comments, the last comment line
/// before the data names the columns ("# TimeStep c1 c2 ..."), then rows of a timestep and
/// the values. Throws IoError / InputError (file and line) / OptionError.
TorqueSeries read_torque_log(const std::filesystem::path& path, const TorqueReadOptions& options);

// The shell power from a torque log is physics: power::shell_power (power/shell_power.hpp).

}  // namespace peptflow::io
