// peptflow/reconstruct/birmingham.hpp - tracer locations from LoRs: the Birmingham method.
//
// The Birmingham method (Parker et al. 1993, as the Python `pept` library implements it):
// for each sample of N lines of response, find the point minimising the sum of squared
// perpendicular distances to the lines in use (a 3x3 linear system), drop the lines
// further than `drop_factor` times the RMS distance, and repeat until a fraction `fopt`
// of the N lines remains. Each sample gives one location row: t = mean time of the lines
// used, x, y, z, error = RMS perpendicular distance of the lines used, n_used.
//
// `Method::robust` starts from that solution and refines it by iteratively reweighted
// least squares with Tukey's biweight on the perpendicular distance, using every line of
// the sample; it keeps its precision on heavily corrupted data (docs/reconstruction.md).
//
// Samples that cannot give a trustworthy point are never written: they are counted in the
// summary under a RejectReason instead (too few lines, non-finite input, near-parallel
// lines, ill-conditioned system). NaN or Inf never reaches the output.
//
// Units: ms and mm, camera frame, as in LorBatch / LocationBatch.
//
// Determinism: every sample's result depends only on its own lines, and results are
// written in sample order, so the output is identical for every thread count and (for the
// streaming driver, reconstruct/stream.hpp) every chunk size.
//
// Thread safety: all functions are reentrant; a SampleWorkspace serves one thread at a time.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/core/cancel.hpp"

namespace peptflow::reconstruct {

/// Which estimator locates the tracer within a sample.
enum class Method {
  birmingham,  ///< the classic iterative trimming of pept (Parker et al. 1993)
  robust,      ///< classic start, then Tukey-biweight IRLS over all lines of the sample
};
/// "birmingham", "robust".
std::string_view to_string(Method m) noexcept;
/// Inverse of to_string; throws OptionError naming `option` for an unknown name.
Method method_from_string(std::string_view name, std::string_view option = "--method");

/// Why a sample gave no location.
enum class RejectReason : std::uint8_t {
  too_few_lines,     ///< fewer usable lines than needed for the final fit (see min_used)
  non_finite_input,  ///< a NaN or Inf among the sample's LoR values
  ill_conditioned,   ///< the 3x3 solve broke down (a pivot vanished, a non-finite result)
  near_parallel,     ///< the lines used are (nearly) parallel: no point is determined
};
inline constexpr std::size_t kRejectReasonCount = 4;
/// "too_few_lines", "non_finite_input", "ill_conditioned", "near_parallel".
std::string_view to_string(RejectReason r) noexcept;

/// Options of the Birmingham-method reconstruction.
struct BirminghamOptions {
  /// Estimator; see Method.
  Method method = Method::birmingham;

  /// LoRs per sample (count-based samples, used when time_window_ms == 0). The last,
  /// incomplete sample of a recording is not reconstructed (as in pept).
  std::size_t sample_size = 200;
  /// LoRs shared by consecutive samples; must be < sample_size. Samples start every
  /// sample_size - overlap LoRs.
  std::size_t overlap = 0;
  /// > 0: samples are time windows of this length (ms) instead of LoR counts; windows
  /// start every time_window_ms - time_overlap_ms at the first LoR's time, a window holds
  /// the LoRs with start <= t < start + window. Empty windows are skipped (not samples).
  /// Times must be non-decreasing.
  double time_window_ms = 0.0;
  /// Overlap of consecutive time windows (ms), 0 <= time_overlap_ms < time_window_ms.
  double time_overlap_ms = 0.0;

  /// Fraction of a sample's usable lines left at the end: floor(n * fopt) lines, as pept.
  double fopt = 0.5;
  /// Lines with distance > drop_factor * RMS distance are dropped each iteration (pept:
  /// 1.5, its `Con_factor` of 150 %). Must be > 0.
  double drop_factor = 1.5;
  /// Minimum number of lines in the final fit (>= 2: two skew lines fix a point).
  std::size_t min_used = 2;
  /// A sample is near_parallel when the smallest eigenvalue of the final normal matrix
  /// sum(I - d d^T) is below this fraction of the largest. The matrix's eigenvalues are
  /// sums of sin^2 of the lines' angles to the eigenvector, so 1e-6 means an angular
  /// spread of about 1 mrad: a purely numerical guard (the position along the common
  /// direction would be uncertain by ~1000 x the blur). Must be in (0, 1).
  double min_eigen_ratio = 1e-6;
  /// LoRs shorter than this (mm) have no direction: they are dropped from their sample and
  /// counted (ReconstructSummary::zero_length_lors). 1e-6 mm is far below any detector
  /// resolution and far above rounding of coordinates up to 10^6 mm.
  double min_lor_length_mm = 1e-6;

  /// Method::robust: Tukey biweight tuning constant, in units of the per-axis scale
  /// sigma estimated from the classic solution. 4.685 is 95 % efficient for a 1-D
  /// Gaussian residual, but a line's residual is 2-D (its offset across the line), where
  /// the same constant is 92.9 % efficient: the robust one of the two constants.
  double tukey_c = 4.685;
  /// Method::robust: the efficient tuning constant (6.0: 97.4 % efficient for a 2-D
  /// Gaussian residual). Once the scale is re-estimated, each sample's last IRLS round
  /// uses whichever of tukey_c and tukey_c_efficient gives the smaller estimated variance
  /// of the point (the sandwich estimate at the current point): few corrupt lines near
  /// the tracer favour the wider window, many the narrower one. 0 = tukey_c only (the
  /// method before 2026-12).
  double tukey_c_efficient = 6.0;
  /// Method::robust: per-axis blur scale sigma (mm) of the perpendicular distances; 0 =
  /// estimate it per sample (median distance of the classic fit's lines / 1.1774, the
  /// median of a 2-D Gaussian radius).
  double robust_sigma_mm = 0.0;
  /// Method::robust: maximum IRLS iterations per scale estimate (two scale estimates).
  std::size_t robust_iterations = 10;
  /// Method::robust: IRLS stops when the point moves less than this (mm); 0.1 um is far
  /// below any PEPT precision.
  double robust_tolerance_mm = 1e-4;

  /// Time of flight: the camera's coincidence timing resolution, the FWHM (ps) of the
  /// LoRs' time differences t2 - t1 (column tof_dt, core/tof.hpp), which places each LoR's
  /// annihilation along it to sigma = c FWHM / (2 x 2.3548) (100 ps: 6.4 mm). 0 (default):
  /// time of flight is ignored and the fit is exactly the classic one. > 0: the LoRs must
  /// carry tof_dt, and every line also pulls the point towards its ToF point
  /// (locate_sample_tof). Birmingham and robust only.
  double tof_fwhm_ps = 0.0;

  /// Worker threads; 0 = all the cores this process may use (peptflow::available_cores()).
  std::size_t threads = 0;
  /// Streaming: LoRs asked of the reader per call.
  /// 8192 rows (458 KB) are reused chunk after chunk while they are still in the cache; a
  /// first touch of fresh memory costs ~10 us a 4 KiB page on a VM (65536-row chunks
  /// made a 10^5-LoR run touch all its 5.6 MB anew).
  std::size_t chunk_rows = std::size_t{1} << 13;
  /// Streaming: read the next chunk on a background thread while the current one is
  /// reconstructed (the output does not depend on it).
  bool prefetch = true;
  /// Streaming: polled before every chunk; once set, reconstruct_stream() throws
  /// Cancelled (core/cancel.hpp). Not part of to_string(): it does not change the output.
  CancelFlag cancel = nullptr;

  /// Throws OptionError naming the first invalid option.
  void validate() const;
  /// The options as one line of text (for provenance).
  std::string to_string() const;
};

/// What a reconstruction did.
struct ReconstructSummary {
  std::uint64_t lors_read = 0;         ///< LoRs seen
  std::uint64_t samples = 0;           ///< samples formed
  std::uint64_t locations = 0;         ///< location rows written
  std::uint64_t zero_length_lors = 0;  ///< LoRs dropped for having no direction
  std::uint64_t unsampled_lors = 0;    ///< LoRs after the last complete sample
  /// Time of flight: LoRs of samples whose time difference puts the annihilation more than
  /// 6 sigma beyond an end of the line (used without their time).
  std::uint64_t tof_outside_lors = 0;
  /// Rejected samples, indexed by RejectReason.
  std::array<std::uint64_t, kRejectReasonCount> rejected{};
  double seconds = 0.0;  ///< wall time

  std::uint64_t rejected_total() const noexcept;
  std::uint64_t rejected_for(RejectReason r) const noexcept {
    return rejected[static_cast<std::size_t>(r)];
  }
  /// One line: "N LoRs -> M samples -> K locations (R rejected: ...) in S s (X LoRs/s)".
  std::string brief() const;
  /// Adds another summary's counts (and seconds).
  void merge(const ReconstructSummary& other) noexcept;
};

/// The outcome of one sample.
struct SampleResult {
  bool valid = false;
  RejectReason reason = RejectReason::too_few_lines;  ///< meaningful when !valid
  double t = 0, x = 0, y = 0, z = 0;                  ///< ms, mm
  double error = 0;                                   ///< RMS distance of lines used, mm
  std::size_t n_used = 0;                             ///< lines in the final fit
  std::size_t zero_length = 0;                        ///< lines dropped as zero-length
  std::size_t iterations = 0;                         ///< solves performed
  std::size_t tof_outside = 0;  ///< time of flight: lines used without their time
};

/// Scratch memory for locate_sample, reused across samples so that a sample allocates
/// nothing once the workspace has grown to the largest sample. One per thread.
class SampleWorkspace {
 public:
  SampleWorkspace() = default;
  /// Grows the buffers for samples of up to `lines` LoRs.
  void reserve(std::size_t lines);

  // Structure-of-arrays scratch (internal; layout may change).
  std::vector<double> soa;
  std::size_t capacity = 0;
  // Time-of-flight scratch (locate_sample_tof).
  std::vector<double> tof_lines, tof_m, tof_dev, tof_scratch;
};

/// Locates the tracer from one sample: `count` LoRs stored row-major (t, x1, y1, z1, x2,
/// y2, z2; 7 doubles per row) at `rows`. Never throws for bad data: the result says why a
/// sample was rejected. `options` must be valid (validate()); sample-forming options are
/// ignored here.
SampleResult locate_sample(const double* rows, std::size_t count, const BirminghamOptions& options,
                           SampleWorkspace& workspace);

/// Convenience: rows [first, first + count) of `lors`, with a temporary workspace.
SampleResult locate_sample(const LorBatch& lors, std::size_t first, std::size_t count,
                           const BirminghamOptions& options);

/// Locates the tracer from one sample of time-of-flight LoRs: `rows` as locate_sample and
/// `tof_dt[i]` = t2 - t1 (ms) of row i. options.tof_fwhm_ps > 0 weighs each line's ToF
/// point against its perpendicular blur (the model and the estimate of the blur:
/// reconstruct/tof.cpp, docs/reconstruction.md); 0 gives the classic fit in a scalar
/// implementation. Never throws for bad data.
SampleResult locate_sample_tof(const double* rows, const double* tof_dt, std::size_t count,
                               const BirminghamOptions& options, SampleWorkspace& workspace);

/// Reconstructs all samples of in-memory LoRs (times non-decreasing for time windows).
/// `lors` is a view: a LorBatch converts to it, and any row-major (n, 7) buffer (a numpy
/// array, a C array) is read in place, without a copy. Returns one location per valid
/// sample, in sample order; fills `summary` if given. Throws OptionError for invalid
/// options, InputError for decreasing or non-finite times when samples are time windows.
LocationBatch birmingham(LorView lors, const BirminghamOptions& options = {},
                         ReconstructSummary* summary = nullptr);

/// The same with time of flight: `tof_dt` holds t2 - t1 (ms) of every LoR of `lors` (the
/// column tof_dt of a LorBatch). Throws OptionError (tof_dt) if the sizes differ. With
/// options.tof_fwhm_ps == 0 the times are ignored: the result is birmingham(lors, options).
LocationBatch birmingham(LorView lors, std::span<const double> tof_dt,
                         const BirminghamOptions& options, ReconstructSummary* summary = nullptr);

}  // namespace peptflow::reconstruct
