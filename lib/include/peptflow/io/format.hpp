// peptflow/io/format.hpp - the file formats peptflow reads and writes, and what a file holds.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace peptflow::io {

/// A file format. `automatic` means: decide from the content, then the extension.
/// `liggghts` is a LIGGGHTS / LAMMPS `dump custom` text file (DEM particles; read only),
/// recognised by its first line `ITEM: TIMESTEP`. `track` is the location text of the
/// Birmingham `track` program and of Cape Town's `ctrack` (`*.a`); `gate` GATE's ASCII
/// coincidences (io/gate.hpp); `ecat` Siemens ECAT HR++ list mode (io/ecat.hpp); `modular` the
/// Birmingham modular camera (io/modular.hpp, experimental). The one list of them, with names and
/// descriptions, is formats().
enum class Format { automatic, birmingham, csv, hdf5, adac, liggghts, track, gate, ecat, modular };

/// One row of the table of formats: every `--format` flag, the Python `format=` argument and
/// the C API take `name`; `--help` prints `summary`.
struct FormatEntry {
  Format format;
  std::string_view name;
  std::string_view summary;
};

/// The table of formats, `auto` first, in the order help texts list them.
std::span<const FormatEntry> formats() noexcept;

/// The names of formats(), joined by ", " ("auto, birmingham, csv, ..."), for messages.
std::string format_names();

/// A help text for a `--format` option: one line per format, "  NAME  SUMMARY".
std::string format_help();

/// "auto", "birmingham", "csv", "hdf5", "adac", "liggghts", "track", "gate", "ecat",
/// "modular" (formats()).
std::string_view to_string(Format f) noexcept;
/// Inverse of to_string; throws OptionError naming `option` for an unknown name.
Format format_from_string(std::string_view name, std::string_view option = "--format");

/// What the rows of a file are.
enum class DataKind { lors, locations };
std::string_view to_string(DataKind k) noexcept;

/// Guesses the format of `path` from its first bytes, then its extension.
/// Throws IoError if it cannot be opened, InputError if it is empty or unrecognised.
Format detect_format(const std::filesystem::path& path);

/// Everything known about a recording besides its rows.
struct SourceInfo {
  Format format = Format::automatic;
  DataKind kind = DataKind::lors;
  /// The files, in reading order (several for a multi-part ADAC recording).
  std::vector<std::filesystem::path> paths;
  /// Distance between the detector faces (mm), where the file says it.
  std::optional<double> separation_mm;
  /// Free text the file carries (a Birmingham header, the ADAC acquisition text).
  std::string header_text;
  /// All column names in the order the reader delivers them (core columns, then extras).
  std::vector<std::string> columns;
  /// Number of rows the file declares (HDF5 dataset size), if it declares one.
  std::optional<std::uint64_t> declared_rows;
  /// Attributes stored with the data (HDF5 provenance etc.), name -> value.
  std::map<std::string, std::string> attributes;
};

/// What a reader met on its way that did not become rows (e.g. ADAC words it could not
/// decode), name -> count. Filled as reading proceeds; complete at the end.
using ReadCounters = std::map<std::string, std::uint64_t>;

}  // namespace peptflow::io
