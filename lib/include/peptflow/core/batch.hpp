// peptflow/core/batch.hpp - LoR and location batches: value types over contiguous buffers.
//
// A batch holds a fixed set of core columns, stored row-major in one contiguous
// std::vector<double> (so that a row is one cache-friendly record and the whole block can
// be viewed as an Eigen matrix without copying), plus any number of named extra columns
// (stored column-wise) that readers found in the file and writers carry along.
//
// Units: times in milliseconds, lengths in millimetres (the camera's units, as every PEPT
// tool writes them).
//
// Thread safety: a batch is a plain value; concurrent reads are safe, writes are not.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace peptflow {

/// A named column that is not one of a batch's core columns (e.g. `tracer`, `vx`).
struct ExtraColumn {
  std::string name;
  std::vector<double> values;
};

/// Rows of N core columns (row-major) plus named extra columns (column-major).
template <std::size_t N>
class RowBatch {
 public:
  static constexpr std::size_t kCoreColumns = N;
  using CoreMatrix = Eigen::Matrix<double, Eigen::Dynamic, static_cast<int>(N), Eigen::RowMajor>;
  using CoreMap = Eigen::Map<CoreMatrix>;
  using ConstCoreMap = Eigen::Map<const CoreMatrix>;

  /// Number of rows.
  std::size_t size() const noexcept { return core_.size() / N; }
  bool empty() const noexcept { return core_.empty(); }

  /// Removes all rows; extra columns keep their names.
  void clear() noexcept {
    core_.clear();
    for (auto& e : extras_) e.values.clear();
  }

  void reserve(std::size_t rows) {
    core_.reserve(rows * N);
    for (auto& e : extras_) e.values.reserve(rows);
  }

  /// Sets the number of rows; new rows (and their extra values) are zero.
  void resize(std::size_t rows) {
    core_.resize(rows * N, 0.0);
    for (auto& e : extras_) e.values.resize(rows, 0.0);
  }

  /// Appends one row of core values; extra columns get `extra_fill` in that row.
  void push_back(const std::array<double, N>& row, double extra_fill = 0.0) {
    core_.insert(core_.end(), row.begin(), row.end());
    for (auto& e : extras_) e.values.push_back(extra_fill);
  }

  /// Core values, row-major: element (i, c) is data()[i * N + c].
  double* data() noexcept { return core_.data(); }
  const double* data() const noexcept { return core_.data(); }
  double& operator()(std::size_t row, std::size_t col) noexcept { return core_[row * N + col]; }
  double operator()(std::size_t row, std::size_t col) const noexcept {
    return core_[row * N + col];
  }
  std::span<double, N> row(std::size_t i) noexcept {
    return std::span<double, N>(&core_[i * N], N);
  }
  std::span<const double, N> row(std::size_t i) const noexcept {
    return std::span<const double, N>(&core_[i * N], N);
  }

  /// The core block as an (size() x N) row-major Eigen matrix, without copying.
  CoreMap matrix() noexcept { return CoreMap(core_.data(), static_cast<Eigen::Index>(size()), N); }
  ConstCoreMap matrix() const noexcept {
    return ConstCoreMap(core_.data(), static_cast<Eigen::Index>(size()), N);
  }

  /// The underlying row-major storage (size() * N values).
  std::vector<double>& storage() noexcept { return core_; }
  const std::vector<double>& storage() const noexcept { return core_; }

  const std::vector<ExtraColumn>& extras() const noexcept { return extras_; }
  std::vector<ExtraColumn>& extras() noexcept { return extras_; }

  /// The extra column called `name`, or nullptr.
  const ExtraColumn* find_extra(std::string_view name) const noexcept {
    for (const auto& e : extras_)
      if (e.name == name) return &e;
    return nullptr;
  }
  ExtraColumn* find_extra(std::string_view name) noexcept {
    for (auto& e : extras_)
      if (e.name == name) return &e;
    return nullptr;
  }

  /// Adds (or finds) an extra column; new values are `fill`. Returns its index in extras().
  std::size_t add_extra(std::string name, double fill = 0.0) {
    for (std::size_t k = 0; k < extras_.size(); ++k)
      if (extras_[k].name == name) return k;
    extras_.push_back(ExtraColumn{std::move(name), std::vector<double>(size(), fill)});
    return extras_.size() - 1;
  }

  /// Names of the extra columns, in order.
  std::vector<std::string> extra_names() const {
    std::vector<std::string> names;
    names.reserve(extras_.size());
    for (const auto& e : extras_) names.push_back(e.name);
    return names;
  }

  /// Appends rows [first, first + count) of `other`. Extra columns are matched by name;
  /// columns missing on one side are added (filled with 0) so no value is dropped.
  void append(const RowBatch& other, std::size_t first, std::size_t count) {
    if (first + count > other.size())
      throw std::out_of_range("RowBatch::append: rows out of range");
    const std::size_t old_rows = size();
    for (const auto& e : other.extras_) add_extra(e.name);
    core_.insert(core_.end(), other.core_.begin() + static_cast<std::ptrdiff_t>(first * N),
                 other.core_.begin() + static_cast<std::ptrdiff_t>((first + count) * N));
    for (auto& e : extras_) {
      const ExtraColumn* src = other.find_extra(e.name);
      e.values.resize(old_rows);
      if (src)
        e.values.insert(e.values.end(), src->values.begin() + static_cast<std::ptrdiff_t>(first),
                        src->values.begin() + static_cast<std::ptrdiff_t>(first + count));
      else
        e.values.resize(old_rows + count, 0.0);
    }
  }
  void append(const RowBatch& other) { append(other, 0, other.size()); }

  /// Removes the first `count` rows (used by streaming stages that keep a tail).
  void erase_front(std::size_t count) {
    if (count > size()) count = size();
    core_.erase(core_.begin(), core_.begin() + static_cast<std::ptrdiff_t>(count * N));
    for (auto& e : extras_)
      e.values.erase(e.values.begin(), e.values.begin() + static_cast<std::ptrdiff_t>(count));
  }

  friend bool operator==(const RowBatch& a, const RowBatch& b) {
    if (a.core_ != b.core_ || a.extras_.size() != b.extras_.size()) return false;
    for (std::size_t k = 0; k < a.extras_.size(); ++k)
      if (a.extras_[k].name != b.extras_[k].name || a.extras_[k].values != b.extras_[k].values)
        return false;
    return true;
  }

 private:
  std::vector<double> core_;
  std::vector<ExtraColumn> extras_;
};

/// A read-only, non-owning view of rows of N doubles stored row-major and contiguously
/// (element (i, c) at data()[i * N + c]): a RowBatch's core block, a C-contiguous (n, N)
/// numpy float64 array, a C caller's buffer. Algorithms that only read core columns take a
/// view, so data that already lie in this layout are never copied.
///
/// Lifetime: the view does not own its memory; the memory must outlive every use of the
/// view and must not change while an algorithm reads it. A RowBatch converts implicitly.
template <std::size_t N>
class RowView {
 public:
  static constexpr std::size_t kCoreColumns = N;
  RowView() = default;
  /// `rows` points at `count` * N doubles (may be null when count == 0).
  RowView(const double* rows, std::size_t count) noexcept : rows_(rows), count_(count) {}
  /// The core block of `batch` (valid until the batch is modified or destroyed).
  RowView(const RowBatch<N>& batch) noexcept  // NOLINT: implicit on purpose
      : rows_(batch.data()), count_(batch.size()) {}

  std::size_t size() const noexcept { return count_; }
  bool empty() const noexcept { return count_ == 0; }
  const double* data() const noexcept { return rows_; }
  double operator()(std::size_t row, std::size_t col) const noexcept {
    return rows_[row * N + col];
  }
  std::span<const double, N> row(std::size_t i) const noexcept {
    return std::span<const double, N>(rows_ + i * N, N);
  }

 private:
  const double* rows_ = nullptr;
  std::size_t count_ = 0;
};

/// Read-only view of LoR rows t, x1, y1, z1, x2, y2, z2 (ms, mm) in LorBatch's layout.
using LorView = RowView<7>;

/// Lines of response: t (ms), x1, y1, z1, x2, y2, z2 (mm, camera frame).
class LorBatch : public RowBatch<7> {
 public:
  enum Column : std::size_t { t = 0, x1, y1, z1, x2, y2, z2 };
  /// The core column names, in storage order (pept's LineData order).
  static constexpr std::array<std::string_view, 7> column_names{"t",  "x1", "y1", "z1",
                                                                "x2", "y2", "z2"};
  static constexpr std::array<std::string_view, 7> column_units{"ms", "mm", "mm", "mm",
                                                                "mm", "mm", "mm"};
};

/// Tracer locations: t (ms), x, y, z (mm), error (mm), n_used (count of LoRs), with the
/// optional extra columns `tracer`, `vx`, `vy`, `vz` (mm/ms = m/s) where known.
class LocationBatch : public RowBatch<6> {
 public:
  enum Column : std::size_t { t = 0, x, y, z, error, n_used };
  static constexpr std::array<std::string_view, 6> column_names{"t", "x",     "y",
                                                                "z", "error", "n_used"};
  static constexpr std::array<std::string_view, 6> column_units{"ms", "mm", "mm", "mm", "mm", "1"};
};

/// Unit of a well-known extra column ("tracer" -> "1", "vx" -> "mm/ms"), or "" if unknown.
std::string_view extra_column_unit(std::string_view name) noexcept;

}  // namespace peptflow
