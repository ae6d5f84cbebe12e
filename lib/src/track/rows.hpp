// lib/src/track/rows.hpp - small helpers shared by the tracking stages, private.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <initializer_list>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/core/huge_pages.hpp"
#include "peptflow/track/filter.hpp"
#include "peptflow/track/velocity.hpp"

namespace peptflow::track::detail {

/// A vector of n copies of `value`, its buffer advised huge pages when large (a row-sized
/// scratch array; the first touch of 4 KiB pages dominates on virtual machines).
template <class T>
std::vector<T> row_vector(std::size_t n, const T& value) {
  std::vector<T> v;
  peptflow::detail::reserve_with_huge_pages(v, n);
  v.assign(n, value);
  return v;
}

/// The rows `rows` of `in` (in that order), core and extra columns, and the extra columns
/// `add` (zero; a name `in` has already is not added twice). Large new buffers get huge
/// pages advised before their first touch.
inline LocationBatch take_rows(const LocationBatch& in, const std::vector<std::size_t>& rows,
                               std::initializer_list<const char*> add = {}) {
  LocationBatch out;
  for (const auto& e : in.extras()) out.add_extra(e.name);
  for (const char* name : add) out.add_extra(name);
  peptflow::detail::reserve_with_huge_pages(out.storage(),
                                            rows.size() * LocationBatch::kCoreColumns);
  for (auto& e : out.extras()) peptflow::detail::reserve_with_huge_pages(e.values, rows.size());
  out.resize(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto src = in.row(rows[k]);
    std::copy(src.begin(), src.end(), out.row(k).begin());
  }
  for (std::size_t c = 0; c < in.extras().size(); ++c) {
    const auto& src = in.extras()[c].values;
    auto& dst = out.extras()[c].values;
    for (std::size_t k = 0; k < rows.size(); ++k) dst[k] = src[rows[k]];
  }
  return out;
}

/// The rows of `in` that filter_locations keeps (in input order); counts into `s`.
/// (Options already validated.)
std::vector<std::size_t> filter_rows(const LocationBatch& in, const FilterOptions& options,
                                     FilterSummary& s);

/// Row indices of `in` sorted by time, ties in input order.
inline std::vector<std::size_t> time_order(const LocationBatch& in) {
  std::vector<std::size_t> order = row_vector<std::size_t>(in.size(), 0);
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const double* d = in.data();
  const auto earlier = [d](std::size_t a, std::size_t b) {
    return d[a * LocationBatch::kCoreColumns] < d[b * LocationBatch::kCoreColumns];
  };
  // Input in time order already (every stage's output, most files) needs no sort: the
  // identity is what the stable sort returns.
  if (!std::is_sorted(order.begin(), order.end(), earlier))
    std::stable_sort(order.begin(), order.end(), earlier);
  return order;
}

/// compute_velocities on `b` itself: the velocity columns are moved in and the rows without
/// a velocity removed in place (no copy of the batch). The same rows and values.
VelocitySummary add_velocities(LocationBatch& b, const VelocityOptions& options);

inline Eigen::Vector3d position(const LocationBatch& in, std::size_t i) {
  return {in(i, LocationBatch::x), in(i, LocationBatch::y), in(i, LocationBatch::z)};
}

}  // namespace peptflow::track::detail
