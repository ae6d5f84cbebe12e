// Filtering of locations by error, LoR count, time and field of view.
#include "peptflow/track/filter.hpp"

#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "peptflow/core/error.hpp"
#include "track/rows.hpp"

namespace peptflow::track {

void FilterOptions::validate() const {
  if (std::isnan(max_error_mm) || max_error_mm <= 0.0)
    throw OptionError("max_error_mm", fmt::format("must be > 0 mm, got {}", max_error_mm));
  if (std::isnan(min_n_used) || min_n_used < 0.0)
    throw OptionError("min_n_used", fmt::format("must be >= 0, got {}", min_n_used));
  if (std::isnan(t_min_ms)) throw OptionError("t_min_ms", "is NaN");
  if (std::isnan(t_max_ms)) throw OptionError("t_max_ms", "is NaN");
  if (t_min_ms > t_max_ms)
    throw OptionError("t_min_ms",
                      fmt::format("{} ms is after t_max_ms = {} ms", t_min_ms, t_max_ms));
  for (int k = 0; k < 3; ++k) {
    if (std::isnan(fov_min[k]) || std::isnan(fov_max[k]))
      throw OptionError("fov_min", "a field-of-view bound is NaN");
    if (fov_min[k] > fov_max[k])
      throw OptionError("fov_min", fmt::format("axis {}: fov_min {} mm > fov_max {} mm", "xyz"[k],
                                               fov_min[k], fov_max[k]));
  }
}

std::string FilterSummary::brief() const {
  std::vector<std::string> parts;
  auto add = [&](const char* name, std::uint64_t n) {
    if (n) parts.push_back(fmt::format("{} {}", name, n));
  };
  add("non-finite", dropped_nonfinite);
  add("error", dropped_error);
  add("n_used", dropped_n_used);
  add("time", dropped_time);
  add("field of view", dropped_fov);
  return fmt::format(
      "kept {} of {} rows (dropped: {})", kept_rows, input_rows,
      parts.empty() ? std::string("none") : fmt::format("{}", fmt::join(parts, ", ")));
}

FilterResult filter_locations(const LocationBatch& in, const FilterOptions& options) {
  options.validate();
  FilterResult result;
  std::vector<std::size_t> keep;
  if (detail::filter_rows(in, options, result.summary, keep))
    result.locations = detail::copy_batch(in);
  else
    result.locations = detail::take_rows(in, keep);
  return result;
}

void detail::filter_in_place(LocationBatch& b, const FilterOptions& options, FilterSummary& s) {
  std::vector<std::size_t> keep;
  if (filter_rows(b, options, s, keep)) return;
  std::size_t next = 0;  // keep is ascending: the next kept row
  keep_rows_in_place(b, [&](std::size_t i) {
    if (next == keep.size() || keep[next] != i) return false;
    ++next;
    return true;
  });
}

bool detail::filter_rows(const LocationBatch& in, const FilterOptions& options, FilterSummary& s,
                         std::vector<std::size_t>& keep) {
  s.input_rows = in.size();
  keep.clear();
  bool all = true;  // every row so far kept: `keep` not written yet
  for (std::size_t i = 0; i < in.size(); ++i) {
    const auto r = in.row(i);
    bool finite = true;
    for (double v : r) finite = finite && std::isfinite(v);
    bool kept = false;
    if (!finite) {
      ++s.dropped_nonfinite;
    } else if (r[LocationBatch::error] > options.max_error_mm) {
      ++s.dropped_error;
    } else if (r[LocationBatch::n_used] < options.min_n_used) {
      ++s.dropped_n_used;
    } else if (r[LocationBatch::t] < options.t_min_ms || r[LocationBatch::t] > options.t_max_ms) {
      ++s.dropped_time;
    } else {
      bool inside = true;
      for (int k = 0; k < 3; ++k) {
        const double v = r[1 + k];
        inside = inside && v >= options.fov_min[k] && v <= options.fov_max[k];
      }
      kept = inside;
      if (!inside) ++s.dropped_fov;
    }
    if (kept && !all) {
      keep.push_back(i);
    } else if (!kept && all) {
      // The first dropped row: from now on the kept rows are listed.
      all = false;
      peptflow::detail::reserve_with_huge_pages(keep, in.size() - 1);
      for (std::size_t k = 0; k < i; ++k) keep.push_back(k);
    }
  }
  s.kept_rows = all ? in.size() : keep.size();
  return all;
}

}  // namespace peptflow::track
