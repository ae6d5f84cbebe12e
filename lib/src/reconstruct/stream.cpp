// The streaming driver: chunks in, locations out, a tail kept between chunks.
#include "peptflow/reconstruct/stream.hpp"

#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <mutex>

#include "peptflow/core/error.hpp"
#include "peptflow/core/huge_pages.hpp"
#include "peptflow/core/tof.hpp"
#include "peptflow/io/prefetch.hpp"
#include "reconstruct/engine.hpp"

namespace peptflow::reconstruct {

namespace {

/// Time of flight: appends the chunk's tof_dt column to `tof`; OptionError if it has none.
void append_tof(const io::LorReader& source, const LorBatch& chunk, std::vector<double>& tof) {
  const ExtraColumn* dt = chunk.find_extra(kTofColumn);
  if (!dt) {
    const auto& paths = source.info().paths;
    throw OptionError(
        "tof_fwhm_ps",
        fmt::format("{}: the LoRs carry no time of flight (no column {}, as pept's "
                    "t1 ... t2 files give): use 0",
                    paths.empty() ? std::string("input") : paths.front().string(), kTofColumn));
  }
  tof.insert(tof.end(), dt->values.begin(), dt->values.end());
}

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
  ReconstructSummary s;
  detail::Sampler sampler(options);
  detail::Runner runner(options);
  std::vector<detail::SampleRange> ranges;
  std::vector<double> buffer;      // row-major LoRs not yet consumed (the tail + new rows)
  std::vector<double> tof;         // time of flight: tof_dt of each row of buffer
  std::uint64_t buffer_first = 0;  // LoR number of buffer's first row
  LorBatch chunk;
  LocationBatch located;
  bool more = true;
  std::size_t last_end = 0;  // end of the last sample within the buffer (count mode)
  bool any_sample = false;
  while (more) {
    throw_if_cancelled(options.cancel);
    more = reader.next(chunk, options.chunk_rows);
    if (more) {
      s.lors_read += chunk.size();
      if (options.tof_fwhm_ps > 0.0) append_tof(source, chunk, tof);
      if (buffer.empty()) {
        // Nothing kept from the last chunk (the first chunk, or samples that ended with
        // it): take the chunk's rows instead of copying them.
        buffer.swap(chunk.storage());
        chunk.clear();
      } else {
        // Grow by doubling (not to the exact size, which a varying tail would exceed again
        // and again, each time faulting in fresh pages).
        peptflow::detail::reserve_with_huge_pages(buffer, buffer.size() + chunk.storage().size());
        buffer.insert(buffer.end(), chunk.storage().begin(), chunk.storage().end());
      }
    }
    const std::size_t n = buffer.size() / 7;
    ranges.clear();
    const std::size_t keep = sampler.plan(buffer.data(), n, !more, ranges, buffer_first);
    if (!ranges.empty()) {
      located.clear();
      runner.run(buffer.data(), ranges, located, s, tof.empty() ? nullptr : tof.data());
      if (!located.empty()) {
        std::lock_guard<std::mutex> lock(io_lock);
        writer.write(located);
      }
      last_end = ranges.back().end;
      any_sample = true;
    }
    if (!more && options.time_window_ms <= 0.0) {
      s.unsampled_lors = n - (any_sample ? std::min(last_end, n) : 0);
    }
    buffer.erase(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(7 * keep));
    if (!tof.empty()) tof.erase(tof.begin(), tof.begin() + static_cast<std::ptrdiff_t>(keep));
    buffer_first += keep;
    last_end = last_end >= keep ? last_end - keep : 0;
  }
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
