// Multi-tracer reconstruction: options, sampling, threads, streaming.
#include "peptflow/reconstruct/multi.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "peptflow/core/error.hpp"
#include "peptflow/core/parallel.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "reconstruct/engine.hpp"
#include "reconstruct/multi/sample.hpp"

namespace peptflow::reconstruct {

std::string_view to_string(Refine r) noexcept {
  switch (r) {
    case Refine::lors:
      return "lors";
    case Refine::cutpoints:
      return "cutpoints";
  }
  return "?";
}

Refine refine_from_string(std::string_view name, std::string_view option) {
  if (name == "lors") return Refine::lors;
  if (name == "cutpoints") return Refine::cutpoints;
  throw OptionError(std::string(option),
                    fmt::format("unknown refinement '{}' (expected lors or cutpoints)", name));
}

void MultiOptions::validate() const {
  auto fail = [](const char* name, const std::string& what) { throw OptionError(name, what); };
  auto finite_pos = [&](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0)) fail(name, fmt::format("must be > 0 (got {})", v));
  };
  if (time_window_ms == 0.0) {
    if (sample_size < 2 || sample_size > 4096)
      fail("sample_size", fmt::format("must be in [2, 4096] (got {})", sample_size));
    if (overlap >= sample_size)
      fail("overlap", fmt::format("must be < sample_size {} (got {})", sample_size, overlap));
  } else {
    if (!(std::isfinite(time_window_ms) && time_window_ms > 0))
      fail("time_window_ms", fmt::format("must be >= 0 and finite (got {})", time_window_ms));
    if (!(std::isfinite(time_overlap_ms) && time_overlap_ms >= 0 &&
          time_overlap_ms < time_window_ms))
      fail("time_overlap_ms", fmt::format("must be in [0, time_window_ms {}) (got {})",
                                          time_window_ms, time_overlap_ms));
    if (time_window_ms / (time_window_ms - time_overlap_ms) >
        static_cast<double>(reconstruct::detail::kMaxSamplesPerLor))
      fail("time_overlap_ms",
           fmt::format("{} ms of a {} ms window puts every LoR in more than {} samples: use a "
                       "smaller overlap",
                       time_overlap_ms, time_window_ms, reconstruct::detail::kMaxSamplesPerLor));
  }
  if (max_sample_lors < 2 || max_sample_lors > 4096)
    fail("max_sample_lors", fmt::format("must be in [2, 4096] (got {})", max_sample_lors));
  finite_pos("max_distance_mm", max_distance_mm);
  if (!(min_angle_deg >= 0 && min_angle_deg < 90))
    fail("min_angle_deg", fmt::format("must be in [0, 90) (got {})", min_angle_deg));
  if (fov_set)
    for (std::size_t c = 0; c < 3; ++c)
      if (!(std::isfinite(fov_min[c]) && std::isfinite(fov_max[c]) && fov_min[c] < fov_max[c]))
        fail("fov", fmt::format("axis {}: need finite min < max (got {} .. {})", "xyz"[c],
                                fov_min[c], fov_max[c]));
  finite_pos("cell_mm", cell_mm);
  if (min_cell_points < 1) fail("min_cell_points", "must be >= 1 (got 0)");
  if (!(cell_fraction >= 0 && cell_fraction <= 1))
    fail("cell_fraction", fmt::format("must be in [0, 1] (got {})", cell_fraction));
  for (std::size_t k = 0; k < split_levels.size(); ++k)
    if (!(split_levels[k] > 0 && split_levels[k] <= 1) ||
        (k > 0 && !(split_levels[k] > split_levels[k - 1])))
      fail("split_levels", fmt::format("need increasing values in (0, 1] (got {} at position {})",
                                       split_levels[k], k));
  if (!(cluster_fraction >= 0 && cluster_fraction <= 1))
    fail("cluster_fraction", fmt::format("must be in [0, 1] (got {})", cluster_fraction));
  if (!(vote_fraction >= 0 && vote_fraction <= 1))
    fail("vote_fraction", fmt::format("must be in [0, 1] (got {})", vote_fraction));
  finite_pos("clip_factor", clip_factor);
  if (min_used < 2) fail("min_used", fmt::format("must be >= 2 (got {})", min_used));
  if (!(std::isfinite(merge_distance_mm) && merge_distance_mm >= 0))
    fail("merge_distance_mm", fmt::format("must be >= 0 (got {})", merge_distance_mm));
  if (!(used_fraction >= 0 && used_fraction <= 1))
    fail("used_fraction", fmt::format("must be in [0, 1] (got {})", used_fraction));
  if (!(merge_shared_fraction >= 0 && merge_shared_fraction <= 1))
    fail("merge_shared_fraction", fmt::format("must be in [0, 1] (got {})", merge_shared_fraction));
  finite_pos("min_lor_length_mm", min_lor_length_mm);
  if (chunk_rows < 1) fail("chunk_rows", "must be >= 1 (got 0)");
}

std::string MultiOptions::to_string() const {
  std::string s = fmt::format(
      "method=multi tracers={} sample_size={} overlap={} time_window_ms={} time_overlap_ms={} "
      "max_sample_lors={} max_partners={} max_distance_mm={} min_angle_deg={} ",
      tracers, sample_size, overlap, time_window_ms, time_overlap_ms, max_sample_lors, max_partners,
      max_distance_mm, min_angle_deg);
  if (fov_set)
    s += fmt::format("fov={},{},{}..{},{},{} ", fov_min[0], fov_min[1], fov_min[2], fov_max[0],
                     fov_max[1], fov_max[2]);
  else
    s += "fov=sample ";
  s += fmt::format(
      "cell_mm={} min_cell_points={} cell_fraction={} split_levels={} min_cluster_cutpoints={} "
      "cluster_fraction={} refine={} vote_fraction={} clip_factor={} clip_iterations={} "
      "min_used={} used_fraction={} merge_distance_mm={} merge_shared_fraction={} "
      "min_lor_length_mm={}",
      cell_mm, min_cell_points, cell_fraction, fmt::join(split_levels, ","), min_cluster_cutpoints,
      cluster_fraction, reconstruct::to_string(refine), vote_fraction, clip_factor, clip_iterations,
      min_used, used_fraction, merge_distance_mm, merge_shared_fraction, min_lor_length_mm);
  return s;
}

MultiSummary& MultiSummary::operator+=(const MultiSummary& o) noexcept {
  lors += o.lors;
  samples += o.samples;
  samples_without_cluster += o.samples_without_cluster;
  samples_non_finite += o.samples_non_finite;
  samples_subsampled += o.samples_subsampled;
  zero_length_lors += o.zero_length_lors;
  pairs += o.pairs;
  cutpoints += o.cutpoints;
  clusters_found += o.clusters_found;
  clusters_merged += o.clusters_merged;
  clusters_dropped += o.clusters_dropped;
  clusters_failed += o.clusters_failed;
  clusters_weak += o.clusters_weak;
  locations += o.locations;
  for (std::size_t k = 0; k < samples_by_locations.size(); ++k)
    samples_by_locations[k] += o.samples_by_locations[k];
  return *this;
}

std::string MultiSummary::brief() const {
  return fmt::format(
      "lors {}, samples {}, locations {}, samples without cluster {}, non-finite samples {}, "
      "subsampled windows {}, zero-length lors {}, cutpoints {} of {} pairs, clusters found {} "
      "merged {} dropped {} failed {} weak {}",
      lors, samples, locations, samples_without_cluster, samples_non_finite, samples_subsampled,
      zero_length_lors, cutpoints, pairs, clusters_found, clusters_merged, clusters_dropped,
      clusters_failed, clusters_weak);
}

namespace multi_detail {

std::vector<SampleRows> cut_samples(LorView lors, const MultiOptions& o, bool final, double t0,
                                    std::uint64_t& k_next, std::size_t& next_keep) {
  std::vector<SampleRows> out;
  const std::size_t n = lors.size();
  if (o.time_window_ms == 0.0) {
    const std::size_t step = o.sample_size - o.overlap;
    std::size_t start = 0;
    for (; start + o.sample_size <= n; start += step) out.push_back({start, o.sample_size, 1});
    next_keep = std::min(start, n);
    return out;
  }
  const double w = o.time_window_ms, step = o.time_window_ms - o.time_overlap_ms;
  auto time = [&](std::size_t i) { return lors(i, LorBatch::t); };
  if (n > 0)
    reconstruct::detail::check_time_windows(w, step, std::max(std::abs(t0), std::abs(time(n - 1))));
  auto first_at_or_after = [&](double tt) {
    std::size_t a = 0, b = n;
    while (a < b) {
      const std::size_t mid = (a + b) / 2;
      if (time(mid) < tt)
        a = mid + 1;
      else
        b = mid;
    }
    return a;
  };
  std::uint64_t k = k_next;
  for (;;) {
    const double start = t0 + static_cast<double>(k) * step, end = start + w;
    const std::size_t lo = first_at_or_after(start);
    if (lo == n) break;  // nothing at or after this window's start (yet)
    const std::size_t hi = first_at_or_after(end);
    if (hi == n && !final) break;  // a later row may still fall in this window
    if (hi > lo) {
      const std::size_t count = hi - lo;
      if (count > o.max_sample_lors) {
        // Evenly spaced subset: stride ceil(count / max) keeps <= max lines.
        const std::size_t stride = (count + o.max_sample_lors - 1) / o.max_sample_lors;
        out.push_back({lo, (count + stride - 1) / stride, stride});
      } else {
        out.push_back({lo, count, 1});
      }
      ++k;
    } else {
      // Empty window: jump to the first window that can hold row lo.
      const double kk = std::floor((time(lo) - t0 - w) / step) + 1.0;
      k = std::max(k + 1, kk > 0 ? static_cast<std::uint64_t>(kk) : std::uint64_t{0});
    }
  }
  k_next = k;
  next_keep = first_at_or_after(t0 + static_cast<double>(k) * step);
  return out;
}

namespace {

void check_times(LorView lors, double previous) {
  for (std::size_t i = 0; i < lors.size(); ++i) {
    const double t = lors(i, LorBatch::t);
    if (!std::isfinite(t))
      throw InputError::in_file("LoR batch", fmt::format("row {}: time is not finite", i));
    if (t < previous)
      throw InputError::in_file("LoR batch",
                                fmt::format("row {}: time {} ms decreases (previous {} ms); time "
                                            "windows need non-decreasing times",
                                            i, t, previous));
    previous = t;
  }
}

/// Runs `samples` on `pool` in contiguous parts; appends rows in sample order.
void run_samples(ThreadPool& pool, LorView lors, const std::vector<SampleRows>& samples,
                 const MultiOptions& o, LocationBatch& out, std::size_t cluster_column,
                 MultiSummary& summary) {
  // A few parts a thread balance the load; each part's rows and counts go to its own slot.
  const std::size_t parts = std::min(samples.size(), 4 * pool.size());
  std::vector<std::vector<Found>> found(parts);
  std::vector<MultiSummary> sums(parts);
  std::vector<Workspace> workspaces(std::min(parts, pool.size()));
  for (const SampleRows& s : samples)
    if (s.stride > 1) ++summary.samples_subsampled;
  pool.run(parts, [&](std::size_t part, std::size_t w) {
    const std::size_t a = samples.size() * part / parts;
    const std::size_t b = samples.size() * (part + 1) / parts;
    for (std::size_t s = a; s < b; ++s)
      process_sample(lors, samples[s], o, workspaces[w], found[part], sums[part]);
  });
  std::size_t rows = out.size();
  for (const auto& f : found) rows += f.size();
  out.reserve(rows);
  for (std::size_t part = 0; part < parts; ++part) {
    summary += sums[part];
    for (const Found& f : found[part]) {
      out.push_back({f.t, f.x, f.y, f.z, f.error, static_cast<double>(f.n_used)});
      out.extras()[cluster_column].values.back() = static_cast<double>(f.cluster);
    }
  }
}

}  // namespace
}  // namespace multi_detail

LocationBatch multi_tracer(LorView lors, const MultiOptions& options, MultiSummary* summary) {
  using namespace multi_detail;
  options.validate();
  if (options.time_window_ms > 0) check_times(lors, -std::numeric_limits<double>::infinity());
  MultiSummary sum;
  sum.lors = lors.size();
  LocationBatch out;
  const std::size_t cluster_column = out.add_extra("cluster");
  if (!lors.empty()) {
    std::uint64_t k = 0;
    std::size_t keep = 0;
    const auto samples = cut_samples(lors, options, true, lors(0, LorBatch::t), k, keep);
    ThreadPool pool(
        std::min(resolve_threads(options.threads), std::max<std::size_t>(1, samples.size())));
    run_samples(pool, lors, samples, options, out, cluster_column, sum);
  }
  if (summary) *summary = sum;
  return out;
}

MultiSummary multi_tracer_stream(io::LorReader& reader, io::LocationWriter& writer,
                                 const MultiOptions& options) {
  using namespace multi_detail;
  options.validate();
  MultiSummary sum;
  ThreadPool pool(resolve_threads(options.threads));  // started once for every chunk
  LorBatch buffer, chunk;
  double t0 = 0, last_t = -std::numeric_limits<double>::infinity();
  bool have_t0 = false;
  std::uint64_t k = 0;
  bool more = true;
  while (more) {
    throw_if_cancelled(options.cancel);
    more = reader.next(chunk, options.chunk_rows);
    if (more) {
      if (options.time_window_ms > 0) {
        check_times(chunk, last_t);
        if (!chunk.empty()) last_t = chunk(chunk.size() - 1, LorBatch::t);
      }
      sum.lors += chunk.size();
      if (!have_t0 && !chunk.empty()) {
        t0 = chunk(0, LorBatch::t);
        have_t0 = true;
      }
      buffer.append(chunk);
    }
    if (buffer.empty()) continue;
    std::size_t keep = 0;
    const auto samples = cut_samples(buffer, options, !more, t0, k, keep);
    LocationBatch out;
    const std::size_t cluster_column = out.add_extra("cluster");
    run_samples(pool, buffer, samples, options, out, cluster_column, sum);
    if (!out.empty()) writer.write(out);
    buffer.erase_front(keep);
  }
  writer.set_attribute("multi_samples", std::to_string(sum.samples));
  writer.set_attribute("multi_locations", std::to_string(sum.locations));
  writer.set_attribute("multi_samples_without_cluster",
                       std::to_string(sum.samples_without_cluster));
  writer.set_attribute("multi_samples_non_finite", std::to_string(sum.samples_non_finite));
  writer.set_attribute("multi_zero_length_lors", std::to_string(sum.zero_length_lors));
  writer.set_attribute("multi_options", options.to_string());
  return sum;
}

}  // namespace peptflow::reconstruct
