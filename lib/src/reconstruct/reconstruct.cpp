// The one reconstruction entry point: dispatch on ReconstructOptions::method.
#include "peptflow/reconstruct/reconstruct.hpp"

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

ReconstructReport reconstruct(io::LorReader& source, io::LocationWriter& sink,
                              const ReconstructOptions& options) {
  options.validate();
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
  options.validate();
  ReconstructReport r;
  r.method = options.method;
  LocationBatch out = options.method == ReconstructMethod::multi
                          ? multi_tracer(lors, options.multi_options(), &r.multi)
                          : birmingham(lors, options.birmingham_options(), &r.single);
  if (report) *report = r;
  return out;
}

}  // namespace peptflow::reconstruct
