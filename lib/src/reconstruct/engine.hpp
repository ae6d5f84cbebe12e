// Private: sample planning and the multi-threaded sample runner shared by birmingham()
// (in memory) and reconstruct_stream(), so that both form exactly the same samples.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "peptflow/core/parallel.hpp"
#include "peptflow/reconstruct/birmingham.hpp"

namespace peptflow::reconstruct::detail {

/// Most LoRs in one sample (count or time window): the classic iteration may drop one line
/// per pass, so a sample costs time quadratic in its size (30,000 LoRs: some 4 s).
inline constexpr std::size_t kMaxSampleLors = 100'000;
/// Most samples one LoR may be part of (overlap close to the sample size or the window).
inline constexpr std::size_t kMaxSamplesPerLor = 10'000;

/// Throws OptionError (time_window_ms) if windows of `window_ms` advancing by `step_ms`
/// cannot be placed at times near `t_ms` (the spacing of doubles there is too coarse).
void check_time_windows(double window_ms, double step_ms, double t_ms);
/// The message for a time window holding more than kMaxSampleLors LoRs.
std::string window_too_full(double window_ms, double t_ms);

/// A sample: rows [begin, end) of the current buffer.
struct SampleRange {
  std::size_t begin = 0;
  std::size_t end = 0;
};

/// Splits a growing buffer of LoRs (row-major, 7 doubles a row) into samples.
///
/// plan() is called with the buffer after new rows were appended. It appends the samples
/// that are complete to `out` and returns the index of the first row still needed by a
/// later sample; the caller drops the rows before it and calls plan() again with more
/// rows. With `final` set, windows cut short by the end of the data are complete (time
/// windows); count-based samples cut short are never reconstructed.
class Sampler {
 public:
  explicit Sampler(const BirminghamOptions& options) : o_(options) {}

  std::size_t plan(const double* rows, std::size_t n, bool final, std::vector<SampleRange>& out,
                   std::uint64_t first_row_number);

 private:
  const BirminghamOptions& o_;
  // Time windows: window k starts at t0_ + k * step.
  bool have_t0_ = false;
  double t0_ = 0.0;
  std::uint64_t k_ = 0;
  double last_t_ = 0.0;
  std::size_t checked_ = 0;  // rows of the buffer already checked for time order
};

/// Runs locate_sample over many samples on `threads` threads, in sample order.
class Runner {
 public:
  explicit Runner(const BirminghamOptions& options);

  /// Locates every sample of `ranges` over `rows` and appends valid results to `out`,
  /// counting samples and rejections in `summary`. `tof_dt` (one value a row of `rows`, or
  /// null): time-of-flight LoRs, located by locate_sample_tof when options.tof_fwhm_ps > 0.
  void run(const double* rows, const std::vector<SampleRange>& ranges, LocationBatch& out,
           ReconstructSummary& summary, const double* tof_dt = nullptr);

 private:
  const BirminghamOptions& o_;
  ThreadPool pool_;                          // started once, reused for every chunk
  std::vector<SampleWorkspace> workspaces_;  // one a worker
  std::vector<SampleResult> results_;
};

}  // namespace peptflow::reconstruct::detail
