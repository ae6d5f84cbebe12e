// peptflow/reconstruct/options.hpp - one options type for every reconstruction method.
//
// ReconstructOptions holds the sampling options every method shares (sample size, overlap,
// time windows, threads, chunking), the method (birmingham, robust or multi) and each
// method's own options (BirminghamOptions, MultiOptions; their sampling fields are taken
// from the shared ones). Its one table, reconstruct_option_table(), names every option: the
// CLI flags of `peptflow reconstruct`, the keys of an experiment file's [reconstruct]
// section, the keywords of Python's peptflow.reconstruct and the fields of the C API's
// pf_reconstruct_options come from it, and so does the provenance string.
//
// Units: ms and mm, as the method headers. Thread safety: plain values; the table is
// immutable and may be shared.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/core/cancel.hpp"
#include "peptflow/core/options.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "peptflow/reconstruct/multi.hpp"

namespace peptflow::reconstruct {

/// Which reconstruction runs.
enum class ReconstructMethod {
  birmingham,  ///< Parker et al. 1993, exactly as pept (birmingham.hpp)
  robust,      ///< the Birmingham start refined by Tukey-biweight IRLS (birmingham.hpp)
  multi,       ///< several tracers: cutpoints clustered by density (multi.hpp)
};
/// "birmingham", "robust", "multi".
std::string_view to_string(ReconstructMethod m) noexcept;
/// Inverse of to_string ("classic" is accepted for birmingham); throws OptionError naming
/// `option` for an unknown name.
ReconstructMethod reconstruct_method_from_string(std::string_view name,
                                                 std::string_view option = "method");

/// Options of a reconstruction by any method.
struct ReconstructOptions {
  ReconstructMethod method = ReconstructMethod::birmingham;

  // ---- Sampling, shared by every method (meaning as in BirminghamOptions).
  /// LoRs per sample (count-based samples, used when time_window_ms == 0).
  std::size_t sample_size = 200;
  /// LoRs shared by consecutive samples; < sample_size.
  std::size_t overlap = 0;
  /// > 0: samples are time windows of this length (ms) instead of LoR counts.
  double time_window_ms = 0.0;
  /// Overlap of consecutive time windows (ms), 0 <= time_overlap_ms < time_window_ms.
  double time_overlap_ms = 0.0;
  /// Worker threads; 0 = all cores.
  std::size_t threads = 0;
  /// Streaming: LoRs asked of the reader per call.
  /// 8192 rows (458 KB) are reused chunk after chunk while they are still in the cache; a
  /// first touch of fresh memory costs ~10 us a 4 KiB page on a VM (65536-row chunks
  /// made a 10^5-LoR run touch all its 5.6 MB anew).
  std::size_t chunk_rows = std::size_t{1} << 13;
  /// A run estimated (from the input's size) to take longer than this many hours is
  /// refused before it starts (check_work); 0: no limit.
  double max_work_hours = 24.0;
  /// Streaming: polled before every chunk; once set, reconstruct() throws Cancelled. Not an
  /// option of the table: it does not change the output.
  CancelFlag cancel = nullptr;

  // ---- Each method's own options. Their sampling fields, `method` and `cancel` are
  // ignored: birmingham_options() / multi_options() fill them from the shared ones.
  BirminghamOptions birmingham;  ///< birmingham and robust
  MultiOptions multi;            ///< multi

  /// The options the Birmingham kernels take (method birmingham or robust).
  BirminghamOptions birmingham_options() const;
  /// The options the multi-tracer reconstruction takes.
  MultiOptions multi_options() const;
  /// Throws OptionError naming the first invalid option by its table name.
  void validate() const;
  /// "name=value ..." for every entry of the table: the provenance string.
  std::string to_string() const;
};

/// The table of ReconstructOptions: every option, its flag, key, default, unit and check.
const options::Table<ReconstructOptions>& reconstruct_option_table();

/// Estimated hours of reconstructing `lors` LoRs with `o` on its threads: every LoR is in
/// sample_size / (sample_size - overlap) samples (time windows: window / (window - overlap))
/// and a core handles about 10^7 (birmingham), 5 x 10^6 (robust) or 2 x 10^6 (multi) LoRs
/// of samples a second (measured rates, rounded up: the estimate errs low, never refusing a
/// run that would finish in time).
double estimated_hours(const ReconstructOptions& o, double lors);
/// Throws OptionError("max_work_hours", ...) with the estimate when estimated_hours(o, lors)
/// exceeds o.max_work_hours (> 0); `what` says where `lors` comes from ("from the file size").
void check_work(const ReconstructOptions& o, double lors, std::string_view what);

/// An option set to something other than its default that the run does not use.
struct IgnoredOption {
  std::string name;    ///< the table entry's name (its flag: table.find(name)->flag())
  std::string reason;  ///< "is used by method multi only: method birmingham ignores it"
};
/// The options of `o` that differ from their defaults but that its method ignores (another
/// method's options; sample_size / overlap with time windows; time_overlap_ms without them).
/// The library never prints: the CLI writes these as notes on stderr, Python as warnings.
std::vector<IgnoredOption> ignored_options(const ReconstructOptions& o);

}  // namespace peptflow::reconstruct
