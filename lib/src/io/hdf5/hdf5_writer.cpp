// The HDF5 writer: buffered whole-chunk writes into an extendible dataset, atomically.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "io/hdf5/hdf5_schema.hpp"
#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/io/hdf5.hpp"

namespace peptflow::io {

void Hdf5WriteOptions::validate() const {
  if (chunk_rows < 1 || chunk_rows > (std::size_t{1} << 22))
    throw OptionError("chunk_rows", fmt::format("is {}; must be 1 .. 4194304", chunk_rows));
  if (deflate_level < 0 || deflate_level > 9)
    throw OptionError("deflate_level", fmt::format("is {}; must be 0 (none) .. 9", deflate_level));
}

namespace {

namespace fs = std::filesystem;
using hdf5::Dataset;
using hdf5::Dataspace;
using hdf5::File;
using hdf5::PropertyList;

template <class Batch>
class Hdf5Writer final : public BatchWriter<Batch> {
  static constexpr std::size_t N = Batch::kCoreColumns;

 public:
  Hdf5Writer(const fs::path& path, const WriteOptions& options, const Hdf5WriteOptions& layout,
             DataKind kind)
      : output_(path), target_(path.string()), layout_(layout), kind_(kind) {
    hdf5::silence_errors();
    file_ = File(H5Fcreate(output_.temp_path().c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT));
    if (!file_)
      throw IoError("create", target_,
                    fmt::format("HDF5 cannot create {}: {}", output_.temp_path().string(),
                                hdf5::error_text()));
    const hid_t root = file_.get();
    hdf5::write_text_attribute(root, "peptflow_version", std::string(peptflow::version()), target_);
    hdf5::write_text_attribute(root, "schema", std::string(hdf5::kSchema), target_);
    hdf5::write_text_attribute(root, "kind", std::string(hdf5::dataset_name(kind_)), target_);
    // One source per line: file names may contain commas but (in practice) no newlines.
    hdf5::write_text_attribute(root, "source_files",
                               fmt::format("{}", fmt::join(options.provenance.sources, "\n")),
                               target_);
    hdf5::write_text_attribute(root, "command", options.provenance.command, target_);
    hdf5::write_text_attribute(root, "options", options.provenance.options, target_);
    if (options.separation_mm) {
      const double s = *options.separation_mm;
      if (!std::isfinite(s) || s <= 0)
        throw OptionError("separation_mm", fmt::format("is {}; must be a positive length", s));
      hdf5::write_double_attribute(root, "separation_mm", s, target_);
    }
  }

  void write(const Batch& batch) override {
    require_usable("write to");
    if (!started_) start(batch.extra_names());
    // Writer extra e comes from batch extra source[e]: batches may order them differently.
    std::vector<const ExtraColumn*> source(extras_.size(), nullptr);
    bool same = batch.extras().size() == extras_.size();
    for (std::size_t e = 0; same && e < extras_.size(); ++e)
      same = (source[e] = batch.find_extra(extras_[e])) != nullptr;
    if (!same)
      throw OptionError(
          "extra columns",
          fmt::format("{} was started with extra columns [{}]; a later batch has [{}]", target_,
                      fmt::join(extras_, ","), fmt::join(batch.extra_names(), ",")));
    validate(batch, source);
    try {
      append(batch, source);
    } catch (...) {
      broken_ = true;
      throw;
    }
  }

  void set_attribute(const std::string& name, const std::string& value) override {
    require_usable("set an attribute of");
    if (name.empty()) throw OptionError("attribute", "an attribute needs a name");
    for (std::string_view reserved : hdf5::kReservedRootAttributes)
      if (name == reserved)
        throw OptionError(
            "attribute", fmt::format("'{}' is written by peptflow itself and cannot be set", name));
    hdf5::write_text_attribute(file_.get(), name, value, target_);
  }

  void commit() override {
    require_usable("commit");
    try {
      if (!started_) start({});
      // A table smaller than one chunk is one chunk of exactly its rows: HDF5 would fill
      // and write a whole chunk_rows chunk for it (3 MiB for a few hundred locations).
      if (!dataset_) create_dataset(std::max<std::size_t>(1, buffered_), buffered_ > 0);
      if (buffered_ > 0) {
        flush(buffer_.data(), buffered_);
        buffered_ = 0;
      }
      hdf5::write_uint64_attribute(dataset_.get(), "rows", rows_, target_);
      // Closing is when HDF5 writes its metadata: a failure here means a broken file.
      const bool closed = dataset_.close() && file_.close();
      if (!closed) throw IoError("write", target_, "closing the HDF5 file: " + hdf5::error_text());
      output_.commit();
    } catch (...) {
      broken_ = true;
      throw;
    }
    committed_ = true;
  }

 private:
  void require_usable(std::string_view action) const {
    if (committed_) throw Error(fmt::format("cannot {} {}: already committed", action, target_));
    if (broken_) throw Error(fmt::format("cannot {} {}: an earlier write failed", action, target_));
  }

  [[noreturn]] void failed(const std::string& what) {
    broken_ = true;
    throw IoError("write", target_, fmt::format("{}: {}", what, hdf5::error_text()));
  }

  /// Fixes the extra columns; the dataset is created by the first flush (or commit), when
  /// it is known whether the table fills a chunk.
  void start(const std::vector<std::string>& extras) {
    const std::vector<std::string_view> core = hdf5::core_columns(kind_);
    for (std::size_t e = 0; e < extras.size(); ++e) {
      const std::string& name = extras[e];
      if (name.empty() || name.find(',') != std::string::npos)
        throw OptionError("extra columns", fmt::format("'{}' cannot be a column name in {} "
                                                       "(empty or containing a comma)",
                                                       name, target_));
      if (std::find(core.begin(), core.end(), name) != core.end())
        throw OptionError("extra columns", fmt::format("'{}' is a core column", name));
    }
    width_ = N + extras.size();
    if (layout_.chunk_rows * width_ * sizeof(double) >= (std::size_t{1} << 32))
      throw OptionError("chunk_rows", fmt::format("{} rows of {} columns exceed HDF5's 4 GiB "
                                                  "chunk limit",
                                                  layout_.chunk_rows, width_));
    extras_ = extras;
    column_names_.assign(core.begin(), core.end());
    column_names_.insert(column_names_.end(), extras.begin(), extras.end());
    // Room for one chunk, reserved but not touched: the rows buffered touch only their own
    // pages (a small output never a whole chunk), and growing never copies the buffer into
    // fresh pages again (a first touch costs ~10 us a page on a VM).
    buffer_.clear();
    buffer_.reserve(layout_.chunk_rows * width_);
    started_ = true;
  }

  /// Creates the dataset (chunks of `chunk_rows` rows) with its `columns` and `units`.
  /// `one_full_chunk`: the table is exactly one chunk, written whole; HDF5 then need not
  /// fill it first (its default fill sends the write through the chunk cache, which
  /// allocates and zero-fills a chunk buffer), and no byte of it is left unwritten.
  void create_dataset(std::size_t chunk_rows, bool one_full_chunk = false) {
    const std::size_t chunk_bytes = chunk_rows * width_ * sizeof(double);
    const std::string name(hdf5::dataset_name(kind_));
    const hsize_t dims[2] = {0, width_};
    const hsize_t max_dims[2] = {H5S_UNLIMITED, width_};
    const hsize_t chunk[2] = {chunk_rows, width_};
    Dataspace space(H5Screate_simple(2, dims, max_dims));
    PropertyList dcpl(H5Pcreate(H5P_DATASET_CREATE));
    if (!space || !dcpl || H5Pset_chunk(dcpl.get(), 2, chunk) < 0) failed("dataset layout");
    // No creation/modification times in the object header: the same rows give the same
    // bytes (determinism, docs/robustness.md).
    if (H5Pset_obj_track_times(dcpl.get(), 0) < 0) failed("dataset times");
    if (one_full_chunk && H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER) < 0)
      failed("dataset fill time");
    if (layout_.deflate_level > 0) {
      if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0)
        throw OptionError("deflate_level", "this HDF5 library has no deflate filter");
      if (H5Pset_shuffle(dcpl.get()) < 0 ||
          H5Pset_deflate(dcpl.get(), static_cast<unsigned>(layout_.deflate_level)) < 0)
        failed("compression");
    }
    // Compressed chunks go through the chunk cache: it must hold the chunk being written.
    PropertyList dapl(H5Pcreate(H5P_DATASET_ACCESS));
    if (!dapl) failed("dataset access");
    if (layout_.deflate_level > 0 &&
        H5Pset_chunk_cache(dapl.get(), 521, chunk_bytes + (std::size_t{1} << 20), 1.0) < 0)
      failed("chunk cache");
    dataset_ = Dataset(H5Dcreate2(file_.get(), name.c_str(), H5T_IEEE_F64LE, space.get(),
                                  H5P_DEFAULT, dcpl.get(), dapl.get()));
    if (!dataset_) failed(fmt::format("cannot create /{}", name));

    std::vector<std::string> units;
    for (std::string_view u : hdf5::core_units(kind_)) units.emplace_back(u);
    for (const auto& e : extras_) units.emplace_back(extra_column_unit(e));
    hdf5::write_text_attribute(dataset_.get(), "columns",
                               fmt::format("{}", fmt::join(column_names_, ",")), target_);
    hdf5::write_text_attribute(dataset_.get(), "units", fmt::format("{}", fmt::join(units, ",")),
                               target_);
  }

  /// A peptflow file holds what its reader accepts: finite values, non-decreasing times.
  void validate(const Batch& batch, const std::vector<const ExtraColumn*>& source) const {
    const std::size_t n = batch.size();
    const double* core = batch.data();
    bool finite = hdf5::all_finite(core, n * N);
    for (const ExtraColumn* c : source) finite = finite && hdf5::all_finite(c->values.data(), n);
    if (finite) {
      validate_times(core, n);
      return;
    }
    for (std::size_t i = 0; i < n * N; ++i)
      if (!std::isfinite(core[i]))
        throw Error(
            fmt::format("cannot write {}: batch row {}, column {} is {} (files hold "
                        "finite numbers only)",
                        target_, i / N, column_names_[i % N], core[i]));
    for (std::size_t e = 0; e < source.size(); ++e)
      for (std::size_t i = 0; i < n; ++i)
        if (!std::isfinite(source[e]->values[i]))
          throw Error(
              fmt::format("cannot write {}: batch row {}, column {} is {} (files hold "
                          "finite numbers only)",
                          target_, i, extras_[e], source[e]->values[i]));
    validate_times(core, n);
  }

  /// Throws if a time of the n rows `core` decreases (also from the last row written).
  void validate_times(const double* core, std::size_t n) const {
    double previous = last_time_;
    for (std::size_t i = 0; i < n; ++i) {
      const double t = core[i * N];
      if (t < previous)
        throw Error(
            fmt::format("cannot write {}: batch row {} has time {} ms, before the "
                        "previous row's {} ms (times must not decrease)",
                        target_, i, t, previous));
      previous = t;
    }
  }

  void append(const Batch& batch, const std::vector<const ExtraColumn*>& source) {
    const std::size_t n = batch.size();
    const std::size_t chunk = layout_.chunk_rows;
    std::size_t i = 0;
    // Whole chunks of a batch without extras go straight from its storage to the file.
    if (extras_.empty() && buffered_ == 0 && n >= chunk) {
      const std::size_t m = n / chunk * chunk;
      flush(batch.data(), m);
      i = m;
    }
    while (i < n) {
      const std::size_t m = std::min(chunk - buffered_, n - i);
      if (buffer_.size() < (buffered_ + m) * width_) buffer_.resize((buffered_ + m) * width_);
      double* dst = buffer_.data() + buffered_ * width_;
      const double* src = batch.data() + i * N;
      // The extra columns' values from plain pointers (not reloaded through the column
      // objects for every value).
      columns_.clear();
      for (const ExtraColumn* c : source) columns_.push_back(c->values.data() + i);
      const std::size_t extras = columns_.size();
      const double* const* col = columns_.data();
      for (std::size_t r = 0; r < m; ++r) {
        double* row = dst + r * width_;
        std::copy(src + r * N, src + (r + 1) * N, row);
        for (std::size_t e = 0; e < extras; ++e) row[N + e] = col[e][r];
      }
      buffered_ += m;
      i += m;
      if (buffered_ == chunk) {
        flush(buffer_.data(), buffered_);
        buffered_ = 0;
      }
    }
    if (n > 0) last_time_ = batch(n - 1, 0);
  }

  /// Extends the dataset by `count` rows and writes them from row-major `rows`.
  void flush(const double* rows, std::size_t count) {
    if (!dataset_) create_dataset(layout_.chunk_rows);
    const hsize_t dims[2] = {rows_ + count, width_};
    if (H5Dset_extent(dataset_.get(), dims) < 0) failed("cannot extend the dataset");
    Dataspace file_space(H5Dget_space(dataset_.get()));
    const hsize_t start[2] = {rows_, 0};
    const hsize_t shape[2] = {count, width_};
    Dataspace memory_space(H5Screate_simple(2, shape, nullptr));
    if (!file_space || !memory_space ||
        H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, shape, nullptr) < 0 ||
        H5Dwrite(dataset_.get(), H5T_NATIVE_DOUBLE, memory_space.get(), file_space.get(),
                 H5P_DEFAULT, rows) < 0)
      failed(fmt::format("cannot write rows {}..{}", rows_, rows_ + count));
    rows_ += count;
    // A large block is on its way to disk while the next one is computed and written: the
    // commit's fsync then waits for little more than the last block.
    if (count * width_ * sizeof(double) >= (std::size_t{1} << 20)) output_.start_writeback();
  }

  // Declaration order matters: the handles close before output_ removes an uncommitted file.
  AtomicOutput output_;
  std::string target_;
  Hdf5WriteOptions layout_;
  DataKind kind_;
  File file_;
  Dataset dataset_;
  std::vector<std::string> extras_;
  std::vector<std::string> column_names_;
  std::size_t width_ = 0;
  std::vector<double> buffer_;          // one chunk, row-major, file layout
  std::vector<const double*> columns_;  // append()'s extra columns, reused
  std::size_t buffered_ = 0;
  std::uint64_t rows_ = 0;  // rows in the dataset
  double last_time_ = -std::numeric_limits<double>::infinity();
  bool started_ = false;  // extra columns fixed (start())
  bool broken_ = false;
  bool committed_ = false;
};

}  // namespace

std::unique_ptr<LorWriter> create_hdf5_lor_writer(const fs::path& path, const WriteOptions& options,
                                                  const Hdf5WriteOptions& layout) {
  layout.validate();
  return std::make_unique<Hdf5Writer<LorBatch>>(path, options, layout, DataKind::lors);
}

std::unique_ptr<LocationWriter> create_hdf5_location_writer(const fs::path& path,
                                                            const WriteOptions& options,
                                                            const Hdf5WriteOptions& layout) {
  layout.validate();
  return std::make_unique<Hdf5Writer<LocationBatch>>(path, options, layout, DataKind::locations);
}

}  // namespace peptflow::io
