// peptflow/io/text.hpp - the text formats: Birmingham LoR files and CSV/TSV with a header.
#pragma once

#include <filesystem>
#include <memory>

#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"

namespace peptflow::io {

/// Birmingham text LoRs: free-text header containing `Separation= S`, then rows
/// `t x1 y1 x2 y2` (face 1 at z = 0, face 2 at z = S).
std::unique_ptr<LorReader> open_birmingham(const std::filesystem::path& path);
/// Header of a Birmingham file (separation, text) without reading its rows.
SourceInfo probe_birmingham(const std::filesystem::path& path);

/// Locations of the Birmingham `track` program / Cape Town's `ctrack` (`*.a`): a header
/// like the LoR text's (`Separation=` may be empty; `f(opt)` and `Fixed slices: N
/// events/slice` are kept in info().attributes as "fopt" and "lors_per_sample"), then rows
/// `t x y z error c6 c7 n_used` in the fixed widths of `%10.1f x6 %10.2f %5d` (fields may
/// touch). A short last row is dropped and counted. Layout: docs/formats.md.
std::unique_ptr<LocationReader> open_track_text(const std::filesystem::path& path);
/// Header of a track/ctrack location file without reading its rows.
SourceInfo probe_track_text(const std::filesystem::path& path);

/// CSV/TSV (comma, tab, semicolon or blank separated) with a header row naming the
/// columns, in any order: LoRs need t,x1,y1,z1,x2,y2,z2; locations t,x,y,z (error and
/// n_used optional). Other columns are carried as extras.
SourceInfo probe_csv(const std::filesystem::path& path);
std::unique_ptr<LorReader> open_csv_lors(const std::filesystem::path& path);
std::unique_ptr<LocationReader> open_csv_locations(const std::filesystem::path& path);

/// CSV writers: header row, core columns in pept order then extras, shortest
/// round-trip decimal numbers (reading the file back gives the same doubles).
std::unique_ptr<LorWriter> create_csv_lor_writer(const std::filesystem::path& path,
                                                 const WriteOptions& options);
std::unique_ptr<LocationWriter> create_csv_location_writer(const std::filesystem::path& path,
                                                           const WriteOptions& options);

}  // namespace peptflow::io
