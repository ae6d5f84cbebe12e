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
#include "peptflow/core/options.hpp"
#include "peptflow/track/filter.hpp"
#include "peptflow/track/link.hpp"
#include "peptflow/track/velocity.hpp"

namespace peptflow::track {

/// Options of the whole chain. Their one table, track_option_table(), names every option:
/// the flags of `peptflow track`, the keys of an experiment file's [track] section and the
/// provenance string come from it.
struct TrackOptions {
  FilterOptions filter;
  LinkOptions link;
  VelocityOptions velocity;
  /// Compute velocities (else the output has only `tracer` added). Not in the table: it
  /// says what the output holds (`track --no-velocity`), not how tracking is done.
  bool compute_velocity = true;
  /// Validates every stage's options; the OptionError names the field by its table name
  /// (e.g. "max_gap_ms", "expected_tracers", "window").
  void validate() const;
  /// "name=value ..." for every entry of the table: the provenance string.
  std::string to_string() const;
};

/// The table of TrackOptions: every option, its flag, key, default, unit and check. The
/// field-of-view box, the prediction/relink fit lengths and the velocity fits' min_points are
/// library-only (not in it).
const options::Table<TrackOptions>& track_option_table();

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

/// The same, on rows the caller hands over: the chain works in their memory (no copy of
/// the batch; `locations` is left empty). For a whole recording read only to be tracked.
TrackResult track(LocationBatch&& locations, const TrackOptions& options);

}  // namespace peptflow::track
