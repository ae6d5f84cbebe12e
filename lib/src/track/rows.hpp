// lib/src/track/rows.hpp - small helpers shared by the tracking stages, private.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <initializer_list>
#include <utility>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/core/huge_pages.hpp"
#include "peptflow/track/filter.hpp"
#include "peptflow/track/link.hpp"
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

/// Which rows of `in` filter_locations keeps, counted into `s` (options already validated):
/// true if it keeps every row (`keep` left empty), else false and the kept rows in `keep`
/// (input order).
bool filter_rows(const LocationBatch& in, const FilterOptions& options, FilterSummary& s,
                 std::vector<std::size_t>& keep);

/// True if the rows of `in` are in time order (every stage's output, most files).
inline bool time_sorted(const LocationBatch& in) {
  const double* d = in.data();
  for (std::size_t i = 1; i < in.size(); ++i)
    if (d[i * LocationBatch::kCoreColumns] < d[(i - 1) * LocationBatch::kCoreColumns]) return false;
  return true;
}

/// Row indices of `in` sorted by time, ties in input order.
inline std::vector<std::size_t> time_order(const LocationBatch& in) {
  std::vector<std::size_t> order = row_vector<std::size_t>(in.size(), 0);
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const double* d = in.data();
  const auto earlier = [d](std::size_t a, std::size_t b) {
    return d[a * LocationBatch::kCoreColumns] < d[b * LocationBatch::kCoreColumns];
  };
  // Input in time order already needs no sort: the identity is what the stable sort returns.
  if (!time_sorted(in)) std::stable_sort(order.begin(), order.end(), earlier);
  return order;
}

/// time_order(in) without storing the identity when the rows are in time order already.
class TimeOrder {
 public:
  explicit TimeOrder(const LocationBatch& in) : n_(in.size()) {
    if (!time_sorted(in)) rows_ = time_order(in);
  }
  std::size_t operator[](std::size_t k) const { return rows_.empty() ? k : rows_[k]; }
  std::size_t size() const { return n_; }
  bool identity() const { return rows_.empty(); }
  /// The stored order (empty for the identity), moved out.
  std::vector<std::size_t> release() { return std::move(rows_); }

 private:
  std::vector<std::size_t> rows_;  // empty: the identity
  std::size_t n_;
};

/// Sets the extra column `name` of `b` to `values` (b.size() of them), as take_rows(...,
/// {name}) and add_extra would: an existing column keeps its place, a new one goes last.
inline void set_column(LocationBatch& b, const char* name, std::vector<double>&& values) {
  if (ExtraColumn* e = b.find_extra(name))
    e->values = std::move(values);
  else
    b.extras().push_back(ExtraColumn{name, std::move(values)});
}

/// Keeps the rows i of `b` with keep(i) true, in order, in place (a row only moves towards
/// the front), core and extra columns; returns how many remain.
template <class Keep>
std::size_t keep_rows_in_place(LocationBatch& b, Keep keep) {
  constexpr std::size_t kC = LocationBatch::kCoreColumns;
  const std::size_t n = b.size();
  double* core = b.data();
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep(i)) continue;
    if (kept != i) {
      std::copy(core + i * kC, core + (i + 1) * kC, core + kept * kC);
      for (auto& e : b.extras()) e.values[kept] = e.values[i];
    }
    ++kept;
  }
  b.storage().resize(kept * kC);
  for (auto& e : b.extras()) e.values.resize(kept);
  return kept;
}

/// A copy of `in` whose large buffers get huge pages advised before their first touch.
inline LocationBatch copy_batch(const LocationBatch& in) {
  LocationBatch out;
  peptflow::detail::reserve_with_huge_pages(out.storage(), in.storage().size());
  out.storage().assign(in.storage().begin(), in.storage().end());
  for (const auto& e : in.extras()) {
    ExtraColumn c{e.name, {}};
    peptflow::detail::reserve_with_huge_pages(c.values, e.values.size());
    c.values.assign(e.values.begin(), e.values.end());
    out.extras().push_back(std::move(c));
  }
  return out;
}

/// filter_rows on `b` itself: the rows it drops are removed in place.
void filter_in_place(LocationBatch& b, const FilterOptions& options, FilterSummary& s);

/// link_trajectories on `b` itself (its rows are replaced by the linked rows with their
/// `tracer` column, without a copy when they are in time order). The same rows and values.
LinkSummary link_in_place(LocationBatch& b, const LinkOptions& options);

/// compute_velocities on `b` itself: the velocity columns are moved in and the rows without
/// a velocity removed in place (no copy of the batch). The same rows and values.
VelocitySummary add_velocities(LocationBatch& b, const VelocityOptions& options);

inline Eigen::Vector3d position(const LocationBatch& in, std::size_t i) {
  return {in(i, LocationBatch::x), in(i, LocationBatch::y), in(i, LocationBatch::z)};
}

}  // namespace peptflow::track::detail
