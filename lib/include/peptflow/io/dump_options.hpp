// peptflow/io/dump_options.hpp - how to read a LIGGGHTS / LAMMPS `dump custom` file: time
// step and units, and which particles become rows. Separate from liggghts.hpp so that
// io::ReadOptions (reader.hpp) can carry them: io::open_locations returns the dump reader
// for a file that starts with `ITEM: TIMESTEP`.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace peptflow::io {

/// Which particles of a dump become rows. Criteria combine with AND; empty = no criterion.
struct DumpSelection {
  /// Particle types to keep (LIGGGHTS atom types; in scripts/dem/ type k = size class k).
  std::vector<int> types;
  /// Keep radius_min_mm <= radius <= radius_max_mm (mm). Needs a `radius` column when
  /// either bound is set.
  double radius_min_mm = 0.0;
  double radius_max_mm = std::numeric_limits<double>::infinity();
  /// Particle ids to keep; a single id makes that particle a virtual tracer.
  std::vector<std::int64_t> ids;
};

/// How to read a `dump custom` file.
struct DumpReadOptions {
  /// Simulation time step (s). Time of a step = (timestep - step_origin) * dt_s. Required
  /// (> 0) unless the dump carries `ITEM: TIME`, which then takes precedence.
  double dt_s = 0.0;
  /// Timestep taken as t = 0 (e.g. the step the shell started to turn). Default 0.
  std::int64_t step_origin = 0;
  /// Dump length unit in mm (1000: metres, LIGGGHTS `units si`). Applies to x, y, z, radius.
  double length_to_mm = 1000.0;
  /// Dump velocity unit in m/s (= mm/ms); 1 for `units si`.
  double velocity_to_m_per_s = 1.0;
  /// Dump time unit in s, for `ITEM: TIME` (1 for `units si`).
  double time_to_s = 1.0;
  /// Wrap coordinates along the axes the BOX BOUNDS mark periodic ("pp") into [lo, hi):
  /// LIGGGHTS dumps positions that lie slightly outside the box until the next neighbour
  /// rebuild. Default on.
  bool wrap_periodic = true;
  DumpSelection select;

  /// Throws OptionError naming the option if a value cannot be used.
  void validate() const;
};

}  // namespace peptflow::io
