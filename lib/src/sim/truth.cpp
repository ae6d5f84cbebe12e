// The ground truth of a scene: tracer positions sampled at fixed intervals (simulator.hpp).
#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/sim/simulator.hpp"

namespace peptflow::sim {

void TruthOptions::validate() const {
  if (!std::isfinite(interval_ms) || !(interval_ms > 0.0))
    throw OptionError("interval_ms", fmt::format("must be > 0, not {}", interval_ms));
  if (!std::isfinite(end_ms) || end_ms < 0.0)
    throw OptionError("end_ms", fmt::format("must be >= 0, not {}", end_ms));
}

TruthStream::TruthStream(Scene scene, TruthOptions options)
    : scene_(std::move(scene)), options_(options) {
  options_.validate();
  if (scene_.tracers.empty()) throw OptionError("tracers", "the scene has no tracer");
}

bool TruthStream::next(LocationBatch& out, std::size_t max_rows) {
  if (max_rows == 0) throw OptionError("max_rows", "must be at least 1");
  out.clear();
  if (out.extra_names() != std::vector<std::string>{"tracer", "vx", "vy", "vz"}) {
    out.extras().clear();
    for (const char* name : {"tracer", "vx", "vy", "vz"}) out.add_extra(name);
  }
  auto& extras = out.extras();
  while (out.size() < max_rows) {
    const double t = static_cast<double>(step_) * options_.interval_ms;
    if (t > options_.end_ms) break;
    const TracerState s = state_at(scene_.tracers[tracer_].motion, t);
    out.push_back({t, s.position.x(), s.position.y(), s.position.z(), 0.0, 0.0});
    const std::size_t r = out.size() - 1;
    extras[0].values[r] = static_cast<double>(tracer_ + 1);
    extras[1].values[r] = s.velocity.x();
    extras[2].values[r] = s.velocity.y();
    extras[3].values[r] = s.velocity.z();
    if (++tracer_ == scene_.tracers.size()) {
      tracer_ = 0;
      ++step_;
    }
  }
  return !out.empty();
}

LocationBatch sample_truth(const Scene& scene, const TruthOptions& options) {
  TruthStream stream(scene, options);
  LocationBatch all, chunk;
  while (stream.next(chunk, 1 << 16)) all.append(chunk);
  return all;
}

}  // namespace peptflow::sim
