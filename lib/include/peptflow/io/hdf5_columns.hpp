// peptflow/io/hdf5_columns.hpp - named groups of 1-D float64 columns as an HDF5 file.
//
// The writer behind `peptflow bin -o fields.h5` (report::write_cell_fields_hdf5): the file
// holds text and number attributes at the root and, under one group (e.g. /fields), one
// subgroup per named table with number attributes and one 1-D dataset per column, each
// with a `units` text attribute. No object times: the same tables give the same bytes.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace peptflow::io {

/// One column: a name, its unit ("1" for a pure number) and one value per row.
struct Hdf5Column {
  std::string name;
  std::string unit;
  std::vector<double> values;
};

/// One table: written as the group PARENT/name.
struct Hdf5ColumnGroup {
  std::string name;
  std::vector<std::pair<std::string, double>> attributes;
  std::vector<Hdf5Column> columns;
};

/// The whole file.
struct Hdf5ColumnFile {
  std::vector<std::pair<std::string, std::string>> text_attributes;  ///< root
  std::vector<std::pair<std::string, double>> number_attributes;     ///< root
  std::string parent = "fields";                                     ///< group of the tables
  std::vector<Hdf5ColumnGroup> groups;
};

/// Writes `file` at `path` atomically (temporary file, then rename). Throws IoError naming
/// the path, Error for an empty or repeated group name.
void write_hdf5_columns(const Hdf5ColumnFile& file, const std::filesystem::path& path);

}  // namespace peptflow::io
