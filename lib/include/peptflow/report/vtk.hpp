// peptflow/report/vtk.hpp - trajectories and Eulerian grids as VTK XML files for ParaView.
//
// Trajectories (.vtp, VTK XML PolyData): one polyline per tracer id (rows of a tracer in
// time order; without a `tracer` column the whole batch is one polyline). Points are the
// locations x, y, z in mm, in whatever frame the batch is in (camera frame for `peptflow
// track` output, mill frame for pipeline::class_trajectories). Point data: `time` (ms),
// `tracer`, `error` (mm) and, when the batch has vx, vy, vz, `velocity` (3 components,
// m/s = mm/ms) and `speed` (|v|, m/s). Cell data (one value per polyline): `tracer`.
//
// Grids (.vtu, VTK XML UnstructuredGrid): one planar polygon per cell in the transverse
// plane Z = 0 of the mill frame (mm; X horizontal towards the rising charge, Y up): polar
// cells are annular sectors drawn with `arc_segments` straight segments per arc, cartesian
// cells are quads. The fields are integrated over the mill length. Cell data, for each
// named grid NAME (a size class, or "charge"): NAME_COLUMN for every column of its cell
// table (report/cells.hpp, docs/cells.md: NAME_f, NAME_x_mm, ..., NAME_omega, NAME_samples,
// NAME_passes, and with a mill speed NAME_cell_power_W), and, when the grid has velocities,
// NAME_velocity (3 components vx, vy, vz, m/s). Empty cells hold 0.
//
// Numbers are written in ASCII with the shortest round-trip decimal form, so a reader gets
// the same doubles back. Files are written atomically (AtomicOutput). Non-finite values are
// refused (Error): ParaView would show them as garbage.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/report/cells.hpp"

namespace peptflow::report {

/// The .vtp document of `trajectories` (t, x, y, z, error, n_used [+ tracer, vx, vy, vz]).
/// Throws Error for non-finite values or only some of vx, vy, vz.
std::string trajectories_vtp(const LocationBatch& trajectories);

/// Writes trajectories_vtp(trajectories) to `path` atomically; throws IoError.
void write_trajectories_vtp(const LocationBatch& trajectories, const std::filesystem::path& path);

/// Options of the grid export.
struct VtkGridOptions {
  /// Straight segments per polar arc (>= 1): 4 keeps the outline within 0.1 % of the
  /// arc's radius for the default 10 degree sectors.
  std::size_t arc_segments = 4;
  /// Throws OptionError naming "arc_segments".
  void validate() const;
};

/// The .vtu document of `grids` (all of one layout; NamedGrid::omega_rad_s > 0 and
/// mass_kg > 0 add the power column). Throws Error if the layouts differ or `grids` is empty.
std::string grids_vtu(const std::vector<NamedGrid>& grids, const VtkGridOptions& options = {});

/// Writes grids_vtu(grids, options) to `path` atomically; throws IoError.
void write_grids_vtu(const std::vector<NamedGrid>& grids, const std::filesystem::path& path,
                     const VtkGridOptions& options = {});

}  // namespace peptflow::report
