// The tracking chain: filter -> link -> velocities.
#include "peptflow/track/track.hpp"

#include <fmt/format.h>

#include "track/rows.hpp"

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
  // What filter_locations returns, without the copy when it keeps every row (the usual
  // case): each copy of a large batch is fresh memory, faulted in and zeroed.
  const std::vector<std::size_t> keep = detail::filter_rows(locations, options.filter, r.filter);
  LocationBatch filtered;
  if (keep.size() != locations.size()) filtered = detail::take_rows(locations, keep);
  LinkResult l =
      link_trajectories(keep.size() == locations.size() ? locations : filtered, options.link);
  r.link = l.summary;
  filtered = LocationBatch{};
  r.trajectories = std::move(l.locations);
  // The linked rows are this function's own: the velocities go into them in place.
  if (options.compute_velocity)
    r.velocity = detail::add_velocities(r.trajectories, options.velocity);
  return r;
}

}  // namespace peptflow::track
