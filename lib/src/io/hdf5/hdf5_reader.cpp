// The streaming HDF5 reader: hyperslabs of rows straight into a batch.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "io/hdf5/hdf5_schema.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/huge_pages.hpp"
#include "peptflow/io/hdf5.hpp"

namespace peptflow::io {

namespace {

using hdf5::Dataspace;
using hdf5::Table;

/// Rows per HDF5 read. A piece is checked right after it is read, while it is still in the
/// cache (16384 rows x 7 columns x 8 bytes = 0.9 MiB); when a file's columns must be
/// rearranged (other order, extras) it is read into a scratch buffer of this many rows and
/// scattered into the batch. Reading a 2^18-row batch in one piece was 1.5x slower.
constexpr std::size_t kPieceRows = std::size_t{1} << 14;

std::string describe(double v) {
  if (std::isnan(v)) return "NaN";
  return v > 0 ? "+Inf" : "-Inf";
}

template <class Batch>
class Hdf5Reader final : public BatchReader<Batch> {
  static constexpr std::size_t N = Batch::kCoreColumns;

 public:
  explicit Hdf5Reader(Table table) : t_(std::move(table)), path_(t_.info.paths.front().string()) {
    file_space_ = Dataspace(H5Dget_space(t_.dataset.get()));
    if (!file_space_) read_failed(0, 0);
    core_first_ = true;
    for (std::size_t k = 0; k < N; ++k) {
      core_source_[k] = t_.core_source[k];
      core_first_ = core_first_ && core_source_[k] == static_cast<int>(k);
    }
    time_column_ = static_cast<std::size_t>(t_.core_source[0]);
    for (std::size_t j : t_.extra_source) extra_names_.push_back(t_.file_columns[j]);
    if (!t_.direct) scratch_.resize(kPieceRows * t_.width);
  }

  const SourceInfo& info() const noexcept override { return t_.info; }

  bool next(Batch& out, std::size_t max_rows) override {
    if (max_rows == 0) throw OptionError("max_rows", "must be at least 1");
    set_extras(out);
    if (pos_ >= t_.rows) {
      out.clear();
      return false;
    }
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(max_rows, t_.rows - pos_));
    // A new buffer: capacity (with huge pages advised) before resize touches it.
    if (out.storage().capacity() < n * N) {
      out.storage().reserve(n * N);
      detail::advise_huge_pages(out.storage().data(), n * N * sizeof(double));
    }
    out.resize(n);
    if (t_.direct) {
      // The file's columns are the batch's core columns in order: read straight into the
      // batch, in cache-sized pieces that are checked while they are still in the cache.
      for (std::size_t done = 0; done < n;) {
        const std::size_t m = std::min(kPieceRows, n - done);
        double* piece = out.data() + done * N;
        read_rows(pos_ + done, m, piece);
        check(piece, m, pos_ + done);
        done += m;
      }
    } else {
      for (std::size_t done = 0; done < n;) {
        const std::size_t m = std::min(kPieceRows, n - done);
        read_rows(pos_ + done, m, scratch_.data());
        check(scratch_.data(), m, pos_ + done);
        scatter(out, done, m);
        done += m;
      }
    }
    pos_ += n;
    return true;
  }

 private:
  /// Gives `out` exactly this file's extra columns (keeping their storage if they match).
  void set_extras(Batch& out) const {
    auto& extras = out.extras();
    bool same = extras.size() == extra_names_.size();
    for (std::size_t e = 0; same && e < extras.size(); ++e)
      same = extras[e].name == extra_names_[e];
    if (same) return;
    out.clear();
    extras.clear();
    for (const auto& name : extra_names_) extras.push_back(ExtraColumn{name, {}});
  }

  [[noreturn]] void read_failed(std::uint64_t first, std::size_t count) const {
    throw InputError::in_file(path_, fmt::format("{}: cannot read rows {}..{}: {}", t_.label, first,
                                                 first + count, hdf5::error_text()));
  }

  /// Rows [first, first + count), all columns, row-major into `buffer`.
  void read_rows(std::uint64_t first, std::size_t count, double* buffer) {
    const hsize_t start[2] = {first, 0};
    const hsize_t shape[2] = {count, t_.width};
    if (H5Sselect_hyperslab(file_space_.get(), H5S_SELECT_SET, start, nullptr, shape, nullptr) < 0)
      read_failed(first, count);
    if (count != memory_rows_) {
      memory_space_ = Dataspace(H5Screate_simple(2, shape, nullptr));
      memory_rows_ = count;
    }
    if (!memory_space_ || H5Dread(t_.dataset.get(), H5T_NATIVE_DOUBLE, memory_space_.get(),
                                  file_space_.get(), H5P_DEFAULT, buffer) < 0)
      read_failed(first, count);
  }

  /// Every value finite, times non-decreasing (also across calls). `block` holds `n` rows
  /// in file layout; `first` is the file row of its first row (for the message).
  void check(const double* block, std::size_t n, std::uint64_t first) {
    const std::size_t w = t_.width;
    if (!hdf5::all_finite(block, n * w)) {  // the values are searched only then
      for (std::size_t i = 0; i < n * w; ++i)
        if (!std::isfinite(block[i]))
          throw InputError::in_file(
              path_, fmt::format("{} row {}, column {}: value is {}", t_.label, first + i / w,
                                 t_.file_columns[i % w], describe(block[i])));
    }
    const double* t = block + time_column_;
    bool backwards = t[0] < last_time_;
    for (std::size_t i = 1; i < n; ++i) backwards |= t[i * w] < t[(i - 1) * w];
    if (backwards) {
      double previous = last_time_;
      for (std::size_t i = 0; i < n; ++i) {
        if (t[i * w] < previous)
          throw InputError::in_file(
              path_, fmt::format("{} row {}: time {} ms is before the previous row's {} ms "
                                 "(times must not decrease)",
                                 t_.label, first + i, t[i * w], previous));
        previous = t[i * w];
      }
    }
    last_time_ = t[(n - 1) * w];
  }

  /// Scratch rows [0, m) (file layout) -> rows [at, at + m) of `out`.
  void scatter(Batch& out, std::size_t at, std::size_t m) {
    const std::size_t w = t_.width;
    const double* src = scratch_.data();
    double* dst = out.data() + at * N;
    if (core_first_) {
      // peptflow's own files with extras: the core columns lead each row, in order.
      for (std::size_t i = 0; i < m; ++i) std::copy_n(src + i * w, N, dst + i * N);
    } else {
      for (std::size_t i = 0; i < m; ++i) {
        const double* s = src + i * w;
        double* d = dst + i * N;
        for (std::size_t k = 0; k < N; ++k) d[k] = core_source_[k] >= 0 ? s[core_source_[k]] : 0.0;
      }
    }
    auto& extras = out.extras();
    for (std::size_t e = 0; e < extras.size(); ++e) {
      const std::size_t j = t_.extra_source[e];
      double* v = extras[e].values.data() + at;
      for (std::size_t i = 0; i < m; ++i) v[i] = src[i * w + j];
    }
  }

  Table t_;
  std::string path_;
  Dataspace file_space_;
  Dataspace memory_space_;
  std::size_t memory_rows_ = 0;
  std::array<int, N> core_source_{};
  bool core_first_ = false;  // core_source_ is 0, 1, ..., N-1
  std::size_t time_column_ = 0;
  std::vector<std::string> extra_names_;
  std::vector<double> scratch_;
  std::uint64_t pos_ = 0;
  double last_time_ = -std::numeric_limits<double>::infinity();
};

}  // namespace

std::unique_ptr<LorReader> open_hdf5_lors(const std::filesystem::path& path) {
  return std::make_unique<Hdf5Reader<LorBatch>>(hdf5::open_table(path, DataKind::lors));
}

std::unique_ptr<LocationReader> open_hdf5_locations(const std::filesystem::path& path) {
  return std::make_unique<Hdf5Reader<LocationBatch>>(hdf5::open_table(path, DataKind::locations));
}

SourceInfo probe_hdf5(const std::filesystem::path& path) {
  return hdf5::open_table(path, std::nullopt).info;
}

bool is_hdf5_file(const std::filesystem::path& path) { return hdf5::has_hdf5_signature(path); }

}  // namespace peptflow::io
