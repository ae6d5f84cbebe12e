// peptflow/track/track.hpp - the whole tracking chain: filter, link, velocities.
//
//     peptflow::track::TrackOptions opt;
//     opt.link.expected_tracers = 2;
//     auto result = peptflow::track::track(locations, opt);
//     // result.trajectories: t,x,y,z,error,n_used + tracer, vx, vy, vz
//
// Memory: the chain works on a batch in memory (about 100 bytes per location, so 10^7
// locations take about 1 GB); re-linking after gaps needs the segments' whole history,
// which is why there is no streaming variant.
#pragma once

#include <string>

#include "peptflow/core/batch.hpp"
#include "peptflow/track/filter.hpp"
#include "peptflow/track/link.hpp"
#include "peptflow/track/velocity.hpp"

namespace peptflow::track {

struct TrackOptions {
  FilterOptions filter;
  LinkOptions link;
  VelocityOptions velocity;
  /// Compute velocities (else the output has only `tracer` added).
  bool compute_velocity = true;
  /// Validates every stage's options; the OptionError names the field (e.g. "max_gap_ms").
  void validate() const;
};

struct TrackResult {
  LocationBatch trajectories;
  FilterSummary filter;
  LinkSummary link;
  VelocitySummary velocity;
  /// Several lines, one per stage.
  std::string report() const;
};

/// Runs filter_locations, link_trajectories and (if enabled) compute_velocities.
TrackResult track(const LocationBatch& locations, const TrackOptions& options);

}  // namespace peptflow::track
