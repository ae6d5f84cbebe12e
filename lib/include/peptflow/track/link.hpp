// peptflow/track/link.hpp - give every location a stable tracer id across time.
//
// Input: locations of one or several tracers, in any order, without identity (e.g. one
// location per cluster per sample of LoRs from a multi-tracer reconstruction; clusters
// may be missing in some samples, and some locations may be spurious).
//
// Stage 1, frame-by-frame tracking. Locations are taken in time order and grouped into
// frames (locations within `frame_ms` of a frame's first location; 0: equal times). Each
// active track predicts its position at the location's time (constant velocity fitted to
// its last `prediction_points` points, or its last position), and the frame's locations
// are assigned to tracks by a globally optimal assignment (Hungarian method, with an exact
// shortcut when every track's nearest location is distinct): as many locations as the
// gates allow, with the least sum of squared residuals. The gate of a track is
// max_jump_mm + max_speed * dt: a location may only join a track if both its distance
// from the prediction and from the track's last point are within it (the latter is the
// physical speed limit). Established tracks (min_segment_points or more) are served
// before young ones, so that a spurious point's track cannot take a tracer's location;
// a location left over within max_jump_mm of an established track's prediction is
// clutter of that tracer (a second cluster): dropped and counted, it seeds no track.
// Unassigned locations start new tracks; a track that received nothing for more than
// max_gap_ms ends.
//
// Crossings. Where two tracks' predictions come closer than crossing_mm, which location
// belongs to which is decided by noise, and one wrong point would corrupt both velocity
// fits. Both tracks freeze: they refit their velocity on their last relink_fit_points
// clean points and coast on it (at most 4 max_gap_ms), the locations they take meanwhile
// are set aside, and once the predictions are 1.5 crossing_mm apart they resume with a
// new piece. Constant-velocity prediction is what carries a tracer through a straight
// crossing; with constant-position prediction the tracers swap half of the time.
//
// Stage 2, re-linking. Tracks end at gaps; the segments are joined end-to-start (greedily
// by increasing cost, each end and each start used once) when the time gap is at most
// relink_max_gap_ms and both constant-velocity extrapolations (the end forward to the
// start's time, the start backward to the end's time) land within the gate. If the
// number of tracers is known, the chains are then merged into exactly that many ids where
// their time spans do not overlap (largest chains first, each later chain to the id with
// the least extrapolation cost that the speed limit allows); chains that fit nowhere are
// dropped and counted.
//
// Fill-in. Locations set aside inside crossings, and those of noise segments, that fall
// in a gap between two consecutive pieces of one id join it if the id's bridge (cubic
// Hermite from the piece end to the next piece start) passes within max_jump_mm and no
// other id's bridge is within crossing_mm (per frame jointly optimal). The rest are
// dropped and counted: an ambiguous location is better lost than given to the wrong
// tracer.
//
// Tracks with fewer than min_segment_points locations are noise: dropped and counted.
// The result is deterministic: ties are broken by input order.
//
// Limitations: tracers that stay closer than crossing_mm for long (more than 4 max_gap_ms)
// cannot be told apart; a crossing within the first prediction_points locations of a
// track (before it has a velocity) may swap ids.
//
// Memory: the whole batch is held in memory, with a few copies (about 50 bytes per core
// column set and 8 per extra column each); the linking keeps only the active tracks.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "peptflow/core/batch.hpp"

namespace peptflow::track {

/// How a track predicts its next position.
enum class PredictionModel {
  constant_position,  ///< the last position
  constant_velocity,  ///< a straight line fitted to the last prediction_points points
};

/// "constant_position" / "constant_velocity".
std::string_view to_string(PredictionModel model) noexcept;
/// Parses to_string's names (also "position"/"velocity"); throws OptionError naming
/// "prediction" otherwise.
PredictionModel prediction_model_from_string(std::string_view name);

struct LinkOptions {
  /// A track that received no location for longer than this ends (ms); > 0.
  double max_gap_ms = 50.0;
  /// Fastest plausible tracer speed (mm/ms = m/s); > 0. Gates the distance a tracer can
  /// cover between two locations.
  double max_speed_mm_per_ms = 5.0;
  /// Allowance for location noise added to every gate (mm); > 0. A few times the
  /// location error is right.
  double max_jump_mm = 10.0;
  /// Locations whose times are within frame_ms of a frame's first location form one frame
  /// and are assigned jointly, at most one per track (ms); >= 0. Set it above the spread
  /// of times within one sample of a multi-tracer reconstruction and below the interval
  /// between samples. 0: only equal times form a frame.
  double frame_ms = 0.0;
  /// Number of tracers if known (0 = unknown): the chains are merged into this many ids;
  /// at most kMaxExpectedTracers.
  int expected_tracers = 0;
  /// More tracers than any PEPT recording resolves (multi-tracer PEPT separates tens): a
  /// larger count is a typo or a misread option, refused rather than silently ignored.
  static constexpr int kMaxExpectedTracers = 1000;
  PredictionModel prediction = PredictionModel::constant_velocity;
  /// Points of a track's end used to fit its velocity (>= 2).
  int prediction_points = 10;
  /// Points of a segment's start and end used to fit the velocities that re-linking
  /// extrapolates (>= 2); more than prediction_points, since they bridge longer times.
  int relink_fit_points = 20;
  /// Longest gap that re-linking bridges (ms); >= 0 (0 disables re-linking).
  double relink_max_gap_ms = 1000.0;
  /// Where two tracks' predictions come closer than this (mm), both tracks end and are
  /// re-joined after the crossing from velocities fitted on clean points; >= 0 (0: off).
  /// Set it to about 3-4 times the location error: closer than that, which location
  /// belongs to which tracer is decided by noise.
  double crossing_mm = 6.0;
  /// Segments with fewer points are dropped as noise (>= 1).
  int min_segment_points = 5;

  /// Throws OptionError naming the offending field (max_gap_ms, max_speed_mm_per_ms, ...).
  void validate() const;
};

struct LinkSummary {
  std::uint64_t input_rows = 0;
  std::uint64_t assigned_rows = 0;       ///< rows in the output (with a tracer id)
  std::uint64_t frames = 0;              ///< frames processed
  std::uint64_t segments = 0;            ///< tracks of stage 1 (before dropping noise)
  std::uint64_t noise_segments = 0;      ///< segments shorter than min_segment_points
  std::uint64_t dropped_noise_rows = 0;  ///< their rows and those set aside in crossings,
                                         ///< less those filled in
  std::uint64_t clutter_rows = 0;        ///< dropped: extra locations next to a tracer
  std::uint64_t crossing_cuts = 0;       ///< tracks frozen because another came close
  std::uint64_t relinks = 0;             ///< segment joins in stage 2 (gated)
  std::uint64_t merges = 0;              ///< chain merges to reach expected_tracers
  std::uint64_t filled_rows = 0;         ///< noise rows given to an id inside its gaps
  std::uint64_t dropped_extra_rows = 0;  ///< rows of chains that fit no expected tracer id
  int tracers = 0;                       ///< distinct ids in the output
  std::string brief() const;
};

struct LinkResult {
  /// The assigned rows, in time order (ties: input order), with all input extra columns
  /// and the column `tracer` (1-based id; ids numbered by first appearance in time).
  LocationBatch locations;
  LinkSummary summary;
};

/// Assigns tracer ids to `in` (any row order; an existing `tracer` column is replaced).
LinkResult link_trajectories(const LocationBatch& in, const LinkOptions& options);

}  // namespace peptflow::track
