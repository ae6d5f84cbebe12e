// The one reconstruction entry point: dispatch on ReconstructOptions::method.
#include "peptflow/reconstruct/reconstruct.hpp"

#include <filesystem>
#include <system_error>
#include <utility>

#include "peptflow/reconstruct/stream.hpp"

namespace peptflow::reconstruct {

std::uint64_t ReconstructReport::lors() const noexcept {
  return method == ReconstructMethod::multi ? multi.lors : single.lors_read;
}

std::uint64_t ReconstructReport::locations() const noexcept {
  return method == ReconstructMethod::multi ? multi.locations : single.locations;
}

std::string ReconstructReport::brief() const {
  return method == ReconstructMethod::multi ? multi.brief() : single.brief();
}

namespace {

/// The LoRs of a source, as far as known before reading: the rows its files declare, else
/// their size at 32 bytes a LoR (text rows are longer, binary events shorter); 0 when
/// unknown (a FIFO).
std::pair<double, const char*> source_lors(const io::SourceInfo& info) {
  if (info.declared_rows) return {static_cast<double>(*info.declared_rows), "declared"};
  double bytes = 0;
  for (const auto& p : info.paths) {
    std::error_code ec;
    const auto size = std::filesystem::is_regular_file(p, ec) ? std::filesystem::file_size(p, ec)
                                                              : std::uintmax_t{0};
    if (!ec) bytes += static_cast<double>(size);
  }
  return {bytes / 32.0, "from the size of the input, at 32 bytes a LoR"};
}

}  // namespace

ReconstructReport reconstruct(io::LorReader& source, io::LocationWriter& sink,
                              const ReconstructOptions& options) {
  options.validate();
  const auto [lors, what] = source_lors(source.info());
  check_work(options, lors, what);
  ReconstructReport r;
  r.method = options.method;
  if (options.method == ReconstructMethod::multi)
    r.multi = multi_tracer_stream(source, sink, options.multi_options());
  else
    r.single = reconstruct_stream(source, sink, options.birmingham_options());
  return r;
}

LocationBatch reconstruct(LorView lors, const ReconstructOptions& options,
                          ReconstructReport* report) {
  return reconstruct(lors, {}, options, report);
}

LocationBatch reconstruct(LorView lors, std::span<const double> tof_dt,
                          const ReconstructOptions& options, ReconstructReport* report) {
  options.validate();
  check_work(options, static_cast<double>(lors.size()), "given");
  ReconstructReport r;
  r.method = options.method;
  LocationBatch out = options.method == ReconstructMethod::multi
                          ? multi_tracer(lors, options.multi_options(), &r.multi)
                          : birmingham(lors, tof_dt, options.birmingham_options(), &r.single);
  if (report) *report = r;
  return out;
}

}  // namespace peptflow::reconstruct
