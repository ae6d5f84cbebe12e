// The tracking chain: filter -> link -> velocities.
#include "peptflow/track/track.hpp"

#include <fmt/format.h>

namespace peptflow::track {

void TrackOptions::validate() const {
  filter.validate();
  link.validate();
  if (compute_velocity) velocity.validate();
}

std::string TrackResult::report() const {
  std::string s = fmt::format("filter:   {}\nlink:     {}\n", filter.brief(), link.brief());
  if (velocity.input_rows > 0 || velocity.pieces > 0)
    s += fmt::format("velocity: {}\n", velocity.brief());
  return s;
}

TrackResult track(const LocationBatch& locations, const TrackOptions& options) {
  options.validate();
  TrackResult r;
  FilterResult f = filter_locations(locations, options.filter);
  r.filter = f.summary;
  LinkResult l = link_trajectories(f.locations, options.link);
  r.link = l.summary;
  f.locations = LocationBatch{};
  if (options.compute_velocity) {
    VelocityResult v = compute_velocities(l.locations, options.velocity);
    r.velocity = v.summary;
    r.trajectories = std::move(v.locations);
  } else {
    r.trajectories = std::move(l.locations);
  }
  return r;
}

}  // namespace peptflow::track
