// peptflow/io/hdf5.hpp - peptflow's own HDF5 schema ("peptflow-1", docs/formats-hdf5.md).
//
// One file holds one table: a 2-D float64 dataset /lors (N x (7 + extras): t, x1, y1, z1,
// x2, y2, z2, then extra columns) or /locations (N x (6 + extras): t, x, y, z, error,
// n_used, then extras such as tracer, vx, vy, vz), chunked along the rows and extendible.
// The dataset's attributes name the columns (`columns`), give their units (`units`) and
// the number of valid rows (`rows`); root attributes carry the provenance (peptflow
// version, schema, kind, source files, command, options, separation) and any attribute a
// stage adds with set_attribute(). Files written by other tools are read as long as the
// columns are named: they may come in any order, and extra columns are carried along.
//
// Readers stream: memory is bounded by the chunk a caller asks for, whatever the file
// size. Every value is checked (no NaN/Inf; times non-decreasing) and an InputError names
// the file, the row (0-based, as h5py indexes it) and the column.
//
// Threading: Debian's libhdf5 is the serial (not thread-safe) build. A reader or writer
// must be used from one thread, and no two threads may use HDF5 (any peptflow HDF5 reader
// or writer) at the same time.
//
// HDF5 is linked privately: this header exposes only the standard library.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>

#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"

namespace peptflow::io {

/// True if `path` starts with the HDF5 signature (at byte 0, or after a user block at
/// byte 512, 1024, 2048, ...). False for anything else, including unreadable files.
bool is_hdf5_file(const std::filesystem::path& path);

/// Kind (lors/locations), columns (core then extras, as a reader delivers them), declared
/// rows and root attributes (as text), without reading rows. Checks the whole schema:
/// throws IoError if the file cannot be opened, InputError if it is not a usable table.
SourceInfo probe_hdf5(const std::filesystem::path& path);

/// Opens the /lors table of `path` for streaming. Throws IoError/InputError (e.g. the
/// file holds locations, a required column is missing, `rows` exceeds the dataset).
std::unique_ptr<LorReader> open_hdf5_lors(const std::filesystem::path& path);
/// Opens the /locations table of `path`; a file without `error` or `n_used` columns gives
/// 0 (unknown) in them.
std::unique_ptr<LocationReader> open_hdf5_locations(const std::filesystem::path& path);

/// Layout of the HDF5 files peptflow writes.
struct Hdf5WriteOptions {
  /// Rows per chunk (the unit HDF5 reads, writes and compresses). The writer buffers one
  /// chunk: chunk_rows x columns x 8 bytes (65536 x 7 x 8 = 3.5 MiB). 1 .. 4194304.
  std::size_t chunk_rows = 65536;
  /// 0: no compression (fastest to read and write). 1-9: byte shuffle + deflate at this
  /// level (typically 2-3x smaller for camera data, several times slower to read).
  int deflate_level = 0;
  /// Throws OptionError naming "chunk_rows" or "deflate_level".
  void validate() const;
};

/// Creates an HDF5 LoR file at `path`, written under a temporary name and renamed onto
/// `path` by commit(); without commit() no file appears and an existing one is kept.
/// Records options.provenance and options.separation_mm as root attributes.
/// Throws OptionError (bad layout), IoError (cannot create).
std::unique_ptr<LorWriter> create_hdf5_lor_writer(const std::filesystem::path& path,
                                                  const WriteOptions& options,
                                                  const Hdf5WriteOptions& layout = {});
/// As create_hdf5_lor_writer(), for locations.
std::unique_ptr<LocationWriter> create_hdf5_location_writer(const std::filesystem::path& path,
                                                            const WriteOptions& options,
                                                            const Hdf5WriteOptions& layout = {});

}  // namespace peptflow::io
