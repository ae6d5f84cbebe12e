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

namespace {

/// Link and velocity stages on the filtered rows `b` (this function's own: both work in
/// place, so the chain copies no batch).
TrackResult link_and_fit(LocationBatch&& b, const TrackOptions& options, TrackResult&& r) {
  r.link = detail::link_in_place(b, options.link);
  if (options.compute_velocity) r.velocity = detail::add_velocities(b, options.velocity);
  r.trajectories = std::move(b);
  return std::move(r);
}

}  // namespace

TrackResult track(const LocationBatch& locations, const TrackOptions& options) {
  options.validate();
  TrackResult r;
  // One copy of the rows the filter keeps (what filter_locations returns).
  std::vector<std::size_t> keep;
  LocationBatch b = detail::filter_rows(locations, options.filter, r.filter, keep)
                        ? detail::copy_batch(locations)
                        : detail::take_rows(locations, keep);
  return link_and_fit(std::move(b), options, std::move(r));
}

TrackResult track(LocationBatch&& locations, const TrackOptions& options) {
  options.validate();
  TrackResult r;
  LocationBatch b = std::move(locations);
  detail::filter_in_place(b, options.filter, r.filter);
  return link_and_fit(std::move(b), options, std::move(r));
}

}  // namespace peptflow::track
