// peptflow/io/reader.hpp - streaming readers of LoRs and locations.
//
// A reader hands out its rows in chunks: memory does not grow with the file. Each reader
// checks every row it delivers: no NaN or Inf, times non-decreasing; anything else is an
// InputError naming the file and the line or byte offset.
//
//     auto reader = peptflow::io::open_lors({"run.da01"});
//     peptflow::LorBatch batch;
//     while (reader->next(batch, 1 << 16)) { ... batch.size() rows ... }
//
// Lifetime and threading: a reader owns its open files; one thread at a time.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/dump_options.hpp"
#include "peptflow/io/ecat_options.hpp"
#include "peptflow/io/format.hpp"
#include "peptflow/io/gate_options.hpp"
#include "peptflow/io/modular_options.hpp"

namespace peptflow::io {

/// Reader of rows of type Batch (LorBatch or LocationBatch).
template <class Batch>
class BatchReader {
 public:
  virtual ~BatchReader() = default;
  /// What the recording is; complete after construction (declared_rows may be empty).
  virtual const SourceInfo& info() const noexcept = 0;
  /// Replaces the contents of `out` with the next rows (at most `max_rows`, at least one
  /// unless the data are exhausted). Returns false, with `out` empty, at the end.
  virtual bool next(Batch& out, std::size_t max_rows) = 0;
  /// Counts of what was skipped or noticed so far (empty for most formats).
  virtual ReadCounters counters() const { return {}; }
};

using LorReader = BatchReader<LorBatch>;
using LocationReader = BatchReader<LocationBatch>;

/// How to open a recording.
struct ReadOptions {
  /// Force a format instead of detecting it.
  Format format = Format::automatic;
  /// How to read LIGGGHTS / LAMMPS dumps (Format::liggghts): time step, units, selection.
  /// A dump without `ITEM: TIME` needs dump.dt_s > 0 to be opened (probe() does not).
  DumpReadOptions dump;
  /// GATE coincidences (Format::gate): which GATE axis becomes camera x, y, z.
  GateAxes gate_axes;
  /// Siemens ECAT HR++ list mode (Format::ecat): ring geometry, orientation, randoms.
  EcatOptions ecat;
  /// Birmingham modular camera (Format::modular): tick length and geometry, both required.
  ModularOptions modular;
};

/// Opens `paths` as one stream of LoRs, in order. For ADAC, `x.da01` alone also brings in
/// the consecutive parts `x.da02`, `x.da03`, ... that exist. Throws IoError/InputError.
std::unique_ptr<LorReader> open_lors(const std::vector<std::filesystem::path>& paths,
                                     const ReadOptions& options = {});

/// Opens `paths` as one stream of locations (CSV or HDF5 location files, or LIGGGHTS dumps:
/// several dump files are one run in order, read by io::LiggghtsDumpReader with
/// options.dump; see liggghts.hpp for its rows).
std::unique_ptr<LocationReader> open_locations(const std::vector<std::filesystem::path>& paths,
                                               const ReadOptions& options = {});

/// Format and kind of `path` without reading its rows (the first bytes, a header).
SourceInfo probe(const std::filesystem::path& path, const ReadOptions& options = {});

/// Reads a whole (small) LoR recording into memory; for tests and small tools.
LorBatch read_all_lors(const std::vector<std::filesystem::path>& paths,
                       const ReadOptions& options = {});
/// Reads a whole (small) location file into memory.
LocationBatch read_all_locations(const std::vector<std::filesystem::path>& paths,
                                 const ReadOptions& options = {});

}  // namespace peptflow::io
