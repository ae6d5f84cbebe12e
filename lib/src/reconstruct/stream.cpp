// The streaming driver: chunks in, locations out, a tail kept between chunks.
#include "peptflow/reconstruct/stream.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <mutex>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/core/huge_pages.hpp"
#include "peptflow/core/tof.hpp"
#include "peptflow/io/prefetch.hpp"
#include "reconstruct/engine.hpp"

namespace peptflow::reconstruct {

namespace {

/// Time of flight: the chunk's tof_dt column; OptionError if it has none.
const double* tof_column(const io::LorReader& source, const LorBatch& chunk) {
  const ExtraColumn* dt = chunk.find_extra(kTofColumn);
  if (!dt) {
    const auto& paths = source.info().paths;
    throw OptionError(
        "tof_fwhm_ps",
        fmt::format("{}: the LoRs carry no time of flight (no column {}, as pept's "
                    "t1 ... t2 files give): use 0",
                    paths.empty() ? std::string("input") : paths.front().string(), kTofColumn));
  }
  return dt->values.data();
}

/// The samples of a stream of rows, planned and located piece by piece. A chunk is used
/// where it lies (no copy): only the rows a sample shares with the next chunk, the tail,
/// are copied, and a sample that spans two chunks is formed from the tail and the first
/// rows of the next chunk. The sampler sees the same rows in the same order whatever the
/// pieces, so the samples are those of one contiguous buffer.
class Stream {
 public:
  Stream(const BirminghamOptions& o, io::LocationWriter& writer, std::mutex& io_lock)
      : o_(o), writer_(writer), io_lock_(io_lock), sampler_(o), runner_(o) {}

  /// Rows [0, n) of a new chunk (row-major, 7 values a row; `tof`: one value a row or null).
  void add(const double* rows, const double* tof, std::size_t n) {
    std::size_t pos = 0;  // rows of the chunk appended to the tail
    // The tail's samples: append the chunk's first rows, a piece at a time (doubling),
    // until every row still needed lies in the chunk.
    std::size_t piece = o_.time_window_ms > 0.0 ? 1024 : 2 * o_.sample_size;
    while (!tail_.empty() && pos < n) {
      const std::size_t m = std::min(piece, n - pos);
      append_tail(rows + 7 * pos, tof ? tof + pos : nullptr, m);
      pos += m;
      drop_tail(step(tail_.data(), tof ? tail_tof_.data() : nullptr, tail_.size() / 7, false));
      const std::size_t left = tail_.size() / 7;
      if (left <= pos) {  // the tail is rows [pos - left, pos) of the chunk: use them there
        pos -= left;
        tail_.clear();
        tail_tof_.clear();
        break;
      }
      piece *= 2;
    }
    if (!tail_.empty()) return;  // the whole chunk went into the tail
    const std::size_t keep = step(rows + 7 * pos, tof ? tof + pos : nullptr, n - pos, false) + pos;
    append_tail(rows + 7 * keep, tof ? tof + keep : nullptr, n - keep);
  }

  /// The end of the data: windows cut short are complete (time windows).
  void finish() {
    const std::size_t n = tail_.size() / 7;
    step(tail_.data(), tail_tof_.empty() ? nullptr : tail_tof_.data(), n, true);
    if (o_.time_window_ms <= 0.0) {
      const std::size_t used =
          any_sample_ && last_end_ > first_ ? static_cast<std::size_t>(last_end_ - first_) : 0;
      summary_.unsampled_lors = n - std::min(used, n);
    }
  }

  ReconstructSummary& summary() noexcept { return summary_; }

 private:
  /// Plans and locates the complete samples of rows [0, n) (LoR numbers first_ ...);
  /// returns the rows no later sample needs.
  std::size_t step(const double* rows, const double* tof, std::size_t n, bool final) {
    ranges_.clear();
    const std::size_t keep = sampler_.plan(rows, n, final, ranges_, first_);
    if (!ranges_.empty()) {
      located_.clear();
      runner_.run(rows, ranges_, located_, summary_, tof);
      if (!located_.empty()) {
        std::lock_guard<std::mutex> lock(io_lock_);
        writer_.write(located_);
      }
      last_end_ = first_ + ranges_.back().end;
      any_sample_ = true;
    }
    if (!final) first_ += keep;
    return keep;
  }

  void append_tail(const double* rows, const double* tof, std::size_t m) {
    peptflow::detail::reserve_with_huge_pages(tail_, tail_.size() + 7 * m);
    tail_.insert(tail_.end(), rows, rows + 7 * m);
    if (tof) tail_tof_.insert(tail_tof_.end(), tof, tof + m);
  }

  void drop_tail(std::size_t keep) {
    tail_.erase(tail_.begin(), tail_.begin() + static_cast<std::ptrdiff_t>(7 * keep));
    if (!tail_tof_.empty())
      tail_tof_.erase(tail_tof_.begin(), tail_tof_.begin() + static_cast<std::ptrdiff_t>(keep));
  }

  const BirminghamOptions& o_;
  io::LocationWriter& writer_;
  std::mutex& io_lock_;  // the reader and the writer may be the same library (HDF5)
  detail::Sampler sampler_;
  detail::Runner runner_;
  ReconstructSummary summary_;
  std::vector<detail::SampleRange> ranges_;
  LocationBatch located_;
  std::vector<double> tail_;      // rows kept for later samples (row-major), LoRs first_ ...
  std::vector<double> tail_tof_;  // their tof_dt (time of flight only)
  std::uint64_t first_ = 0;       // LoR number of the first row not yet dropped
  std::uint64_t last_end_ = 0;    // LoR number after the last sample's last row
  bool any_sample_ = false;
};

}  // namespace

ReconstructSummary reconstruct_stream(io::LorReader& source, io::LocationWriter& writer,
                                      const BirminghamOptions& options) {
  options.validate();
  // Read the next chunk while this one is reconstructed. The reader and the writer may be
  // the same non-thread-safe library (HDF5): `io_lock` keeps their calls apart.
  std::mutex io_lock;
  std::unique_ptr<io::PrefetchReader<LorBatch>> prefetch;
  if (options.prefetch)
    prefetch = std::make_unique<io::PrefetchReader<LorBatch>>(source, options.chunk_rows, &io_lock);
  io::LorReader& reader = prefetch ? static_cast<io::LorReader&>(*prefetch) : source;
  const auto t_start = std::chrono::steady_clock::now();
  Stream stream(options, writer, io_lock);
  LorBatch chunk;
  for (;;) {
    throw_if_cancelled(options.cancel);
    if (!reader.next(chunk, options.chunk_rows)) break;
    stream.summary().lors_read += chunk.size();
    const double* tof = options.tof_fwhm_ps > 0.0 ? tof_column(source, chunk) : nullptr;
    stream.add(chunk.data(), tof, chunk.size());
  }
  stream.finish();
  ReconstructSummary s = stream.summary();
  prefetch.reset();  // joins the reading thread before the writer is touched again
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  writer.set_attribute("reconstruct_method", std::string(to_string(options.method)));
  writer.set_attribute("reconstruct_options", options.to_string());
  writer.set_attribute("reconstruct_lors", std::to_string(s.lors_read));
  writer.set_attribute("reconstruct_samples", std::to_string(s.samples));
  writer.set_attribute("reconstruct_locations", std::to_string(s.locations));
  writer.set_attribute("reconstruct_zero_length_lors", std::to_string(s.zero_length_lors));
  if (options.tof_fwhm_ps > 0.0)
    writer.set_attribute("reconstruct_tof_outside_lors", std::to_string(s.tof_outside_lors));
  for (std::size_t k = 0; k < kRejectReasonCount; ++k)
    writer.set_attribute(
        fmt::format("reconstruct_rejected_{}", to_string(static_cast<RejectReason>(k))),
        std::to_string(s.rejected[k]));
  return s;
}

}  // namespace peptflow::reconstruct
