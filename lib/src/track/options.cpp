// The table of TrackOptions (track/track.hpp): flags of `peptflow track`, keys of [track].
#include <climits>

#include "peptflow/track/track.hpp"

namespace peptflow::track {
namespace {

namespace op = options;
using O = TrackOptions;

/// The counts below are int fields: the table refuses what an int cannot hold, the stage's
/// validate() gives the reason of the narrower range (1..3 for a degree, odd windows, ...).
op::Bounds int_range(double lo = 0) { return op::between(lo, INT_MAX); }

std::vector<op::Entry<O>> filter_entries() {
  return {
      op::with_flag(op::real<O>(
                        "max_error_mm", "mm", "drop locations with error above this",
                        [](auto& o) -> auto& { return o.filter.max_error_mm; }, op::positive()),
                    "max-error"),
      op::real<O>(
          "min_n_used", "", "drop locations from fewer LoRs than this",
          [](auto& o) -> auto& { return o.filter.min_n_used; }, op::at_least(0)),
      op::with_flag(op::real<O>(
                        "t_min_ms", "ms", "drop locations before this time",
                        [](auto& o) -> auto& { return o.filter.t_min_ms; }),
                    "t-min"),
      op::with_flag(op::real<O>(
                        "t_max_ms", "ms", "drop locations after this time",
                        [](auto& o) -> auto& { return o.filter.t_max_ms; }),
                    "t-max"),
  };
}

/// max_gap_ms is one option of linking and of the velocity fits.
op::Entry<O> max_gap_entry() {
  auto e = op::real<O>(
      "max_gap_ms", "ms", "a longer gap ends a track and splits velocity windows",
      [](auto& o) -> auto& { return o.link.max_gap_ms; }, op::positive());
  auto set_one = e.set;
  e.set = [set_one](O& o, std::string_view v) {
    set_one(o, v);
    o.velocity.max_gap_ms = o.link.max_gap_ms;
  };
  return e;
}

std::vector<op::Entry<O>> link_entries() {
  return {
      max_gap_entry(),
      op::with_aliases(
          op::with_flag(
              op::real<O>(
                  "max_speed_mm_per_ms", "mm/ms = m/s", "fastest plausible tracer speed",
                  [](auto& o) -> auto& { return o.link.max_speed_mm_per_ms; }, op::positive()),
              "max-speed"),
          {"max_speed"}),
      op::with_flag(op::real<O>(
                        "max_jump_mm", "mm", "noise allowance added to every gate",
                        [](auto& o) -> auto& { return o.link.max_jump_mm; }, op::positive()),
                    "max-jump"),
      op::real<O>(
          "frame_ms", "ms", "locations this close in time are assigned jointly (0: equal times)",
          [](auto& o) -> auto& { return o.link.frame_ms; }, op::at_least(0)),
      op::real<O>(
          "crossing_mm", "mm", "tracks closer than this coast through the crossing (0: off)",
          [](auto& o) -> auto& { return o.link.crossing_mm; }, op::at_least(0)),
      op::with_flag(op::count<O>(
                        "expected_tracers", "", "number of tracers if known (0: unknown)",
                        [](auto& o) -> auto& { return o.link.expected_tracers; }, int_range()),
                    "tracers"),
      op::with_flag(
          op::real<O>(
              "relink_max_gap_ms", "ms", "longest gap that re-linking bridges (0: no re-linking)",
              [](auto& o) -> auto& { return o.link.relink_max_gap_ms; }, op::at_least(0)),
          "relink-gap-ms"),
      op::with_flag(
          op::count<O>(
              "min_segment_points", "", "tracks with fewer locations are dropped as noise",
              [](auto& o) -> auto& { return o.link.min_segment_points; }, int_range()),
          "min-points"),
      op::choice<O>(
          "prediction", "how a track's next position is predicted",
          {"constant_velocity", "constant_position"},
          [](auto& o) -> auto& { return o.link.prediction; },
          [](PredictionModel m) { return to_string(m); },
          [](std::string_view v, const std::string&) { return prediction_model_from_string(v); }),
  };
}

std::vector<op::Entry<O>> velocity_entries() {
  return {
      op::with_aliases(op::count<O>(
                           "window", "", "points per velocity fit (odd)",
                           [](auto& o) -> auto& { return o.velocity.window; }, int_range()),
                       {"velocity_window"}),
      op::with_aliases(
          op::real<O>(
              "window_ms", "ms", "velocity fit window in ms instead of points (0: use --window)",
              [](auto& o) -> auto& { return o.velocity.window_ms; }, op::at_least(0)),
          {"velocity_window_ms"}),
      op::count<O>(
          "degree", "", "degree of the local polynomial (1-3)",
          [](auto& o) -> auto& { return o.velocity.degree; }, int_range()),
      op::as_switch(op::boolean<O>(
          "weight_by_error", "weight velocity fits by 1/error^2",
          [](auto& o) -> auto& { return o.velocity.weight_by_error; })),
  };
}

op::Table<O> make_table() {
  std::vector<op::Entry<O>> all = filter_entries();
  for (auto& e : link_entries()) all.push_back(std::move(e));
  for (auto& e : velocity_entries()) all.push_back(std::move(e));
  return op::Table<O>(std::move(all));
}

}  // namespace

const options::Table<TrackOptions>& track_option_table() {
  static const options::Table<TrackOptions> table = make_table();
  return table;
}

std::string TrackOptions::to_string() const { return track_option_table().provenance(*this); }

}  // namespace peptflow::track
