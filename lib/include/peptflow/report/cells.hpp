// peptflow/report/cells.hpp - the per-cell table of a binned class: one builder, one set
// of column names for every output (cells.csv, fields HDF5, VTK cell data, Python).
//
// Columns (docs/cells.md), in this order: cell (index), ir, it (polar ring and sector, or
// cartesian column and row), x_mm, y_mm (mean tracer position; the cell centroid for an
// empty cell), area_mm2, f (time fraction), mass_kg (M f_i), vx, vy, vz, vt, vr, speed
// (m/s), omega (rad/s), samples, passes and, when the grid has a mill speed
// (NamedGrid::omega_rad_s > 0), cell_power_W (power::cell_power_w: M f_i g X_i omega_i).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/grid/eulerian.hpp"

namespace peptflow::report {

/// One named grid for a table of cell fields.
struct NamedGrid {
  std::string name;
  const grid::ClassGrid* grid = nullptr;
  double mass_kg = 0.0;      ///< for cell mass and power; 0: not given
  double omega_rad_s = 0.0;  ///< > 0: add the cell power column
  double g = 9.81;
};

/// One column of a cell table.
struct CellColumn {
  std::string name;
  std::string unit;  ///< "1" for pure numbers and counts
  /// Significant digits in text outputs; 0: a whole number (index or count).
  int digits = 6;
  std::vector<double> values;  ///< one per cell, in cell order
};

/// The cell table of one named grid.
struct CellTable {
  std::string name;  ///< the class (or "charge")
  std::vector<CellColumn> columns;
  /// The column called `name`, or nullptr.
  const CellColumn* find(std::string_view name) const noexcept;
};

/// The column names, in order; `with_power` adds cell_power_W.
std::vector<std::string> cell_column_names(bool with_power);

/// The table of one grid (Error if the grid is missing).
CellTable cell_table(const NamedGrid& grid);

/// CSV of the tables of `grids`: a first column `class`, then the columns above
/// (cell_power_W only when every grid has a mill speed).
std::string cell_fields_csv(const std::vector<NamedGrid>& grids);

/// A text field of a CSV table, quoted as RFC 4180 wants when it holds the separator, a
/// quote or a line break (a class named "a,b" must not add a column).
std::string csv_quote(const std::string& text);

/// The same tables as HDF5 at `path` (atomically): root attributes grid_kind, n1, n2 (nr,
/// ntheta or nx, ny), radius_mm, length_mm, frame; per class the group /fields/NAME with
/// attributes mass_kg, observed_s, fraction_outside and one 1-D float64 dataset per column
/// (one value per cell, in cell order, each with a `units` attribute). Throws IoError.
void write_cell_fields_hdf5(const std::vector<NamedGrid>& grids, const std::filesystem::path& path);

}  // namespace peptflow::report
