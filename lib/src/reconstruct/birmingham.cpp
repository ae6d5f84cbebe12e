// Options, summary, sample planning, the threaded runner and the in-memory driver.
#include "peptflow/reconstruct/birmingham.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "peptflow/core/error.hpp"
#include "peptflow/core/tof.hpp"
#include "reconstruct/engine.hpp"

namespace peptflow::reconstruct {

std::string_view to_string(Method m) noexcept {
  switch (m) {
    case Method::birmingham:
      return "birmingham";
    case Method::robust:
      return "robust";
  }
  return "?";
}

Method method_from_string(std::string_view name, std::string_view option) {
  if (name == "birmingham" || name == "classic") return Method::birmingham;
  if (name == "robust") return Method::robust;
  throw OptionError(std::string(option),
                    fmt::format("unknown method '{}' (expected birmingham or robust)", name));
}

std::string_view to_string(RejectReason r) noexcept {
  switch (r) {
    case RejectReason::too_few_lines:
      return "too_few_lines";
    case RejectReason::non_finite_input:
      return "non_finite_input";
    case RejectReason::ill_conditioned:
      return "ill_conditioned";
    case RejectReason::near_parallel:
      return "near_parallel";
  }
  return "?";
}

void BirminghamOptions::validate() const {
  if (time_window_ms == 0.0) {
    if (sample_size < 2) throw OptionError("sample_size", "must be at least 2");
    if (sample_size > detail::kMaxSampleLors)
      throw OptionError("sample_size",
                        fmt::format("{} LoRs per sample is more than {}: a sample's fit costs "
                                    "time quadratic in its size (some 40 s at {})",
                                    sample_size, detail::kMaxSampleLors, detail::kMaxSampleLors));
    if (overlap >= sample_size)
      throw OptionError("overlap", fmt::format("must be less than sample_size ({}), got {}",
                                               sample_size, overlap));
    if (sample_size / (sample_size - overlap) > detail::kMaxSamplesPerLor)
      throw OptionError("overlap", fmt::format("{} of {} puts every LoR in more than {} samples "
                                               "(the work grows with that): use a smaller overlap",
                                               overlap, sample_size, detail::kMaxSamplesPerLor));
  } else {
    if (!(time_window_ms > 0.0) || !std::isfinite(time_window_ms))
      throw OptionError("time_window_ms", "must be a positive number of milliseconds");
    if (!(time_overlap_ms >= 0.0) || !(time_overlap_ms < time_window_ms))
      throw OptionError("time_overlap_ms", "must be >= 0 and less than time_window_ms");
    if (time_window_ms / (time_window_ms - time_overlap_ms) >
        static_cast<double>(detail::kMaxSamplesPerLor))
      throw OptionError("time_overlap_ms",
                        fmt::format("{} ms of a {} ms window puts every LoR in more than {} "
                                    "samples (the work and memory grow with that): use a "
                                    "smaller overlap",
                                    time_overlap_ms, time_window_ms, detail::kMaxSamplesPerLor));
  }
  if (!(fopt > 0.0 && fopt <= 1.0)) throw OptionError("fopt", "must be in (0, 1]");
  if (!(drop_factor > 0.0) || !std::isfinite(drop_factor))
    throw OptionError("drop_factor", "must be a positive number");
  if (min_used < 2) throw OptionError("min_used", "must be at least 2");
  if (!(min_eigen_ratio > 0.0 && min_eigen_ratio < 1.0))
    throw OptionError("min_eigen_ratio", "must be in (0, 1)");
  if (!(min_lor_length_mm >= 0.0) || !std::isfinite(min_lor_length_mm))
    throw OptionError("min_lor_length_mm", "must be >= 0");
  if (!(tukey_c > 0.0) || !std::isfinite(tukey_c))
    throw OptionError("tukey_c", "must be a positive number");
  if (!(tukey_c_efficient >= 0.0) || !std::isfinite(tukey_c_efficient))
    throw OptionError("tukey_c_efficient", "must be >= 0 (0: tukey_c only)");
  if (!(robust_sigma_mm >= 0.0) || !std::isfinite(robust_sigma_mm))
    throw OptionError("robust_sigma_mm", "must be >= 0 (0: estimate per sample)");
  if (robust_iterations < 1) throw OptionError("robust_iterations", "must be at least 1");
  if (!(robust_tolerance_mm > 0.0)) throw OptionError("robust_tolerance_mm", "must be > 0");
  if (chunk_rows < 1) throw OptionError("chunk_rows", "must be at least 1");
  // 10^6 ps (1 us) would place a LoR to 64 m: no camera is that slow and still a ToF camera.
  if (!(tof_fwhm_ps >= 0.0 && tof_fwhm_ps <= 1e6))
    throw OptionError("tof_fwhm_ps", "must be in [0, 10^6] ps (0: ignore time of flight)");
  if (threads > 4096) throw OptionError("threads", "must be at most 4096");
}

std::string BirminghamOptions::to_string() const {
  std::string s = fmt::format("method={}", reconstruct::to_string(method));
  if (time_window_ms > 0.0)
    s += fmt::format(" time_window_ms={} time_overlap_ms={}", time_window_ms, time_overlap_ms);
  else
    s += fmt::format(" sample_size={} overlap={}", sample_size, overlap);
  s += fmt::format(" fopt={} drop_factor={} min_used={} min_eigen_ratio={} min_lor_length_mm={}",
                   fopt, drop_factor, min_used, min_eigen_ratio, min_lor_length_mm);
  if (method == Method::robust)
    s += fmt::format(" tukey_c={} tukey_c_efficient={} robust_sigma_mm={} robust_iterations={}",
                     tukey_c, tukey_c_efficient, robust_sigma_mm, robust_iterations);
  if (tof_fwhm_ps > 0.0) s += fmt::format(" tof_fwhm_ps={}", tof_fwhm_ps);
  return s;
}

std::uint64_t ReconstructSummary::rejected_total() const noexcept {
  std::uint64_t n = 0;
  for (auto r : rejected) n += r;
  return n;
}

std::string ReconstructSummary::brief() const {
  std::string rej;
  for (std::size_t k = 0; k < kRejectReasonCount; ++k)
    if (rejected[k] > 0)
      rej += fmt::format("{}{} {}", rej.empty() ? "" : ", ", rejected[k],
                         to_string(static_cast<RejectReason>(k)));
  std::string s = fmt::format("{} LoRs -> {} samples -> {} locations ({} rejected{}{})", lors_read,
                              samples, locations, rejected_total(), rej.empty() ? "" : ": ", rej);
  if (zero_length_lors > 0) s += fmt::format(", {} zero-length LoRs dropped", zero_length_lors);
  if (tof_outside_lors > 0)
    s += fmt::format(", {} LoRs' time of flight outside the line (not used)", tof_outside_lors);
  if (seconds > 0.0)
    s += fmt::format(" in {:.3f} s ({:.3g} LoRs/s)", seconds,
                     static_cast<double>(lors_read) / seconds);
  return s;
}

void ReconstructSummary::merge(const ReconstructSummary& o) noexcept {
  lors_read += o.lors_read;
  samples += o.samples;
  locations += o.locations;
  zero_length_lors += o.zero_length_lors;
  unsampled_lors += o.unsampled_lors;
  tof_outside_lors += o.tof_outside_lors;
  for (std::size_t k = 0; k < kRejectReasonCount; ++k) rejected[k] += o.rejected[k];
  seconds += o.seconds;
}

namespace detail {

void check_time_windows(double window_ms, double step_ms, double t_ms) {
  // 64 spacings of doubles: window starts t0 + k * step then land within 1/64 of a step
  // of where they should; below that the windows stop advancing (a run that never ends).
  const double spacing = std::nextafter(t_ms, std::numeric_limits<double>::infinity()) - t_ms;
  if (step_ms < 64.0 * spacing || window_ms < 64.0 * spacing)
    throw OptionError(
        "time_window_ms",
        fmt::format("windows of {} ms advancing by {} ms (window - overlap) cannot be told apart "
                    "at the recording's times near {} ms, where adjacent doubles are {:.3g} ms "
                    "apart: use a window and a step of at least {:.3g} ms",
                    window_ms, step_ms, t_ms, spacing, 64.0 * spacing));
}

std::string window_too_full(double window_ms, double t_ms) {
  return fmt::format(
      "the {} ms window from {} ms holds more than {} LoRs (a sample's fit costs "
      "time quadratic in its size, and the window is held in memory): use a "
      "shorter window",
      window_ms, t_ms, kMaxSampleLors);
}

namespace {
/// First row in [from, n) with time >= t (rows sorted by time).
std::size_t lower_bound_time(const double* rows, std::size_t from, std::size_t n, double t) {
  std::size_t lo = from, hi = n;
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (rows[7 * mid] < t)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}
}  // namespace

std::size_t Sampler::plan(const double* rows, std::size_t n, bool final,
                          std::vector<SampleRange>& out, std::uint64_t first_row_number) {
  if (o_.time_window_ms <= 0.0) {
    const std::size_t size = o_.sample_size, step = o_.sample_size - o_.overlap;
    std::size_t s = 0;
    while (n >= size && s <= n - size) {
      out.push_back({s, s + size});
      s += step;
    }
    return std::min(s, n);
  }
  // Time windows: the rows must be in time order, with finite times.
  for (std::size_t i = checked_; i < n; ++i) {
    const double t = rows[7 * i];
    if (!std::isfinite(t))
      throw InputError::in_file("LoR stream",
                                fmt::format("LoR {}: time is not finite", first_row_number + i));
    if ((have_t0_ || i > 0) && t < last_t_)
      throw InputError::in_file("LoR stream",
                                fmt::format("LoR {}: time {} ms is before the previous LoR's {} ms",
                                            first_row_number + i, t, last_t_));
    last_t_ = t;
    if (!have_t0_) {
      have_t0_ = true;
      t0_ = t;
      k_ = 0;
    }
  }
  checked_ = n;
  if (n == 0) return 0;
  const double w = o_.time_window_ms, step = o_.time_window_ms - o_.time_overlap_ms;
  check_time_windows(w, step, std::max(std::abs(t0_), std::abs(last_t_)));
  for (;;) {
    const double start = t0_ + static_cast<double>(k_) * step;
    const double stop = start + w;
    const std::size_t b = lower_bound_time(rows, 0, n, start);
    const std::size_t e = lower_bound_time(rows, b, n, stop);
    if (e == n && !final) break;  // the window may still grow
    if (b == e) {                 // empty window: jump to the next one holding a row
      if (b == n) break;
      const double tb = rows[7 * b];
      const double kk = std::floor((tb - t0_ - w) / step) + 1.0;
      const auto jump = kk > 0.0 ? static_cast<std::uint64_t>(kk) : std::uint64_t{0};
      k_ = std::max(k_ + 1, jump);
      continue;
    }
    if (e - b > kMaxSampleLors)
      throw OptionError("time_window_ms", window_too_full(w, rows[7 * b]));
    out.push_back({b, e});
    ++k_;
  }
  if (!final &&
      n - lower_bound_time(rows, 0, n, t0_ + static_cast<double>(k_) * step) > kMaxSampleLors)
    throw OptionError("time_window_ms", window_too_full(w, t0_ + static_cast<double>(k_) * step));
  const std::size_t keep = lower_bound_time(rows, 0, n, t0_ + static_cast<double>(k_) * step);
  checked_ -= keep;
  return keep;
}

Runner::Runner(const BirminghamOptions& options)
    : o_(options), pool_(resolve_threads(options.threads)) {
  workspaces_.resize(pool_.size());
}

void Runner::run(const double* rows, const std::vector<SampleRange>& ranges, LocationBatch& out,
                 ReconstructSummary& summary, const double* tof_dt) {
  const bool tof = tof_dt != nullptr && o_.tof_fwhm_ps > 0.0;
  const std::size_t count = ranges.size();
  results_.resize(count);
  // Blocks of samples; each result goes to its own slot, so the order of completion does
  // not matter. An exception in a worker (bad_alloc included) reaches the caller.
  constexpr std::size_t kBlock = 32;
  pool_.run(
      count,
      [&](std::size_t s, std::size_t w) {
        const std::size_t b = ranges[s].begin, n = ranges[s].end - b;
        results_[s] = tof ? locate_sample_tof(rows + 7 * b, tof_dt + b, n, o_, workspaces_[w])
                          : locate_sample(rows + 7 * b, n, o_, workspaces_[w]);
      },
      nullptr, kBlock);
  throw_if_cancelled(o_.cancel);  // samples stopped by the flag are not results
  out.reserve(out.size() + count);
  for (const SampleResult& r : results_) {
    ++summary.samples;
    summary.zero_length_lors += r.zero_length;
    summary.tof_outside_lors += r.tof_outside;
    if (r.valid) {
      out.push_back({r.t, r.x, r.y, r.z, r.error, static_cast<double>(r.n_used)});
      ++summary.locations;
    } else {
      ++summary.rejected[static_cast<std::size_t>(r.reason)];
    }
  }
}

}  // namespace detail

LocationBatch birmingham(LorView lors, const BirminghamOptions& options,
                         ReconstructSummary* summary) {
  return birmingham(lors, std::span<const double>(), options, summary);
}

LocationBatch birmingham(LorView lors, std::span<const double> tof_dt,
                         const BirminghamOptions& options, ReconstructSummary* summary) {
  options.validate();
  if (options.tof_fwhm_ps > 0.0 && tof_dt.size() != lors.size())
    throw OptionError(
        "tof_fwhm_ps",
        tof_dt.empty()
            ? fmt::format("the LoRs carry no time of flight (no column {}): set 0", kTofColumn)
            : fmt::format("{} time differences for {} LoRs", tof_dt.size(), lors.size()));
  const auto t_start = std::chrono::steady_clock::now();
  ReconstructSummary s;
  s.lors_read = lors.size();
  detail::Sampler sampler(options);
  std::vector<detail::SampleRange> ranges;
  const std::size_t keep = sampler.plan(lors.data(), lors.size(), true, ranges, 0);
  (void)keep;
  if (options.time_window_ms <= 0.0)
    s.unsampled_lors = ranges.empty() ? lors.size() : lors.size() - ranges.back().end;
  LocationBatch out;
  detail::Runner runner(options);
  runner.run(lors.data(), ranges, out, s, options.tof_fwhm_ps > 0.0 ? tof_dt.data() : nullptr);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (summary) *summary = s;
  return out;
}

}  // namespace peptflow::reconstruct
