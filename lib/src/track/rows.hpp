// lib/src/track/rows.hpp - small helpers shared by the tracking stages, private.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <vector>

#include "peptflow/core/batch.hpp"

namespace peptflow::track::detail {

/// The rows `rows` of `in` (in that order), core and extra columns.
inline LocationBatch take_rows(const LocationBatch& in, const std::vector<std::size_t>& rows) {
  LocationBatch out;
  for (const auto& e : in.extras()) out.add_extra(e.name);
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

/// Row indices of `in` sorted by time, ties in input order.
inline std::vector<std::size_t> time_order(const LocationBatch& in) {
  std::vector<std::size_t> order(in.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const double* d = in.data();
  std::stable_sort(order.begin(), order.end(), [d](std::size_t a, std::size_t b) {
    return d[a * LocationBatch::kCoreColumns] < d[b * LocationBatch::kCoreColumns];
  });
  return order;
}

inline Eigen::Vector3d position(const LocationBatch& in, std::size_t i) {
  return {in(i, LocationBatch::x), in(i, LocationBatch::y), in(i, LocationBatch::z)};
}

}  // namespace peptflow::track::detail
