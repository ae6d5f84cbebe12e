// peptflow/reconstruct/reconstruct.hpp - the one reconstruction entry point.
//
// reconstruct() runs the method ReconstructOptions::method names (the Birmingham method,
// its robust variant, or several tracers by cutpoint clustering) over a LoR stream or over
// LoRs in memory. The CLI, the experiment pipeline, Python, the C API and the benchmarks
// call it instead of choosing between the methods' own functions themselves.
//
// Output, determinism and memory are those of the method (birmingham.hpp, stream.hpp,
// multi.hpp): identical for every thread count and chunk size.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "peptflow/core/batch.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "peptflow/reconstruct/multi.hpp"
#include "peptflow/reconstruct/options.hpp"

namespace peptflow::io {
template <class Batch>
class BatchReader;
template <class Batch>
class BatchWriter;
}  // namespace peptflow::io

namespace peptflow::reconstruct {

/// What a reconstruction did: the summary of the method that ran.
struct ReconstructReport {
  ReconstructMethod method = ReconstructMethod::birmingham;
  ReconstructSummary single;  ///< birmingham, robust
  MultiSummary multi;         ///< multi

  /// LoRs read.
  std::uint64_t lors() const noexcept;
  /// Location rows written.
  std::uint64_t locations() const noexcept;
  /// The method's one-line summary.
  std::string brief() const;
};

/// Reconstructs every sample of `source` into `sink` and stores the method's summary as
/// writer attributes, without committing. Throws OptionError (validate()) for invalid
/// options, Cancelled once options.cancel is set, and whatever reader and writer throw.
ReconstructReport reconstruct(io::BatchReader<LorBatch>& source,
                              io::BatchWriter<LocationBatch>& sink,
                              const ReconstructOptions& options);

/// The same over LoRs in memory (a view: a LorBatch or any row-major (n, 7) buffer, read in
/// place). Returns the locations in sample order; fills `report` if given.
LocationBatch reconstruct(LorView lors, const ReconstructOptions& options,
                          ReconstructReport* report = nullptr);

/// The same with time of flight: `tof_dt` holds t2 - t1 (ms) of every LoR (the column tof_dt
/// of a LorBatch), used when options.tof_fwhm_ps > 0 (Birmingham and robust; multi ignores
/// it, as ignored_options() says). Throws OptionError (tof_fwhm_ps) if tof_fwhm_ps > 0 and
/// the sizes differ.
LocationBatch reconstruct(LorView lors, std::span<const double> tof_dt,
                          const ReconstructOptions& options, ReconstructReport* report = nullptr);

}  // namespace peptflow::reconstruct
