// peptflow/io/writer.hpp - writers of LoRs and locations (CSV, HDF5), atomic.
//
// A writer writes under a temporary name and renames onto the target only on commit():
// a run that fails or is killed leaves no file, or the previous one, never a truncated one.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/io/format.hpp"

namespace peptflow::io {

/// Where the data came from and how they were made; stored as HDF5 attributes (CSV: none).
struct Provenance {
  std::vector<std::string> sources;  ///< input files
  std::string command;               ///< the peptflow command line or stage
  std::string options;               ///< the options that made the data, as text
};

/// Layout of CSV output.
enum class CsvDialect {
  standard,  ///< comma-separated, a header row of column names
  /// What pept reads back with its own reader: pept.read_csv (pandas, sep="\\s+", the
  /// first line names the columns) gives exactly the columns written, in order. Values are
  /// separated by one space and the header row has no '#' (numpy's "# t x1 ..." header would
  /// make pandas see one column more than there are values). docs/formats-pept.md.
  pept,
};
/// "standard", "pept".
std::string_view to_string(CsvDialect d) noexcept;
/// Inverse of to_string; throws OptionError naming `option` for an unknown name.
CsvDialect csv_dialect_from_string(std::string_view name,
                                   std::string_view option = "--csv-dialect");

struct WriteOptions {
  /// Output format; automatic: by extension (.csv/.tsv/.txt -> csv, .h5/.hdf5 -> hdf5).
  Format format = Format::automatic;
  Provenance provenance;
  /// Detector separation (mm) to record, if known.
  std::optional<double> separation_mm;
  /// CSV only: the layout (pept: space-separated for pept.read_csv).
  CsvDialect csv_dialect = CsvDialect::standard;
};

template <class Batch>
class BatchWriter {
 public:
  virtual ~BatchWriter() = default;  // without commit(): the temporary file is removed
  /// Appends rows. The first batch fixes the extra columns; later batches must carry the
  /// same extra columns (by name), else OptionError.
  virtual void write(const Batch& batch) = 0;
  /// Adds a text attribute to the output (HDF5: a root attribute; CSV: ignored).
  virtual void set_attribute(const std::string& name, const std::string& value) = 0;
  /// Finishes the file and renames it onto the target.
  virtual void commit() = 0;
};

using LorWriter = BatchWriter<LorBatch>;
using LocationWriter = BatchWriter<LocationBatch>;

/// The output format for `path` under `options` (by extension when automatic);
/// throws OptionError naming `-o` for an unknown extension.
Format output_format(const std::filesystem::path& path, const WriteOptions& options);

std::unique_ptr<LorWriter> create_lor_writer(const std::filesystem::path& path,
                                             const WriteOptions& options = {});
std::unique_ptr<LocationWriter> create_location_writer(const std::filesystem::path& path,
                                                       const WriteOptions& options = {});

}  // namespace peptflow::io
