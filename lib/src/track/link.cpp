// Multi-target tracking: frame-by-frame optimal assignment, then re-linking of segments.
#include "peptflow/track/link.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "peptflow/core/error.hpp"
#include "track/assignment.hpp"
#include "track/relink.hpp"
#include "track/rows.hpp"

namespace peptflow::track {

std::string_view to_string(PredictionModel model) noexcept {
  switch (model) {
    case PredictionModel::constant_position:
      return "constant_position";
    case PredictionModel::constant_velocity:
      return "constant_velocity";
  }
  return "?";
}

PredictionModel prediction_model_from_string(std::string_view name) {
  if (name == "constant_position" || name == "position") return PredictionModel::constant_position;
  if (name == "constant_velocity" || name == "velocity") return PredictionModel::constant_velocity;
  throw OptionError("prediction", fmt::format("unknown model '{}' (constant_position, "
                                              "constant_velocity)",
                                              name));
}

void LinkOptions::validate() const {
  auto positive = [](const char* name, double v, const char* unit) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw OptionError(name, fmt::format("must be a finite value > 0 {}, got {}", unit, v));
  };
  positive("max_gap_ms", max_gap_ms, "ms");
  positive("max_speed_mm_per_ms", max_speed_mm_per_ms, "mm/ms");
  positive("max_jump_mm", max_jump_mm, "mm");
  if (!(frame_ms >= 0.0) || !std::isfinite(frame_ms))
    throw OptionError("frame_ms", fmt::format("must be >= 0 ms, got {}", frame_ms));
  if (frame_ms >= max_gap_ms)
    throw OptionError("frame_ms",
                      fmt::format("{} ms must be below max_gap_ms = {} ms", frame_ms, max_gap_ms));
  if (expected_tracers < 0 || expected_tracers > kMaxExpectedTracers)
    throw OptionError("expected_tracers",
                      fmt::format("must be in 0..{} (more tracers than PEPT resolves), got {}",
                                  kMaxExpectedTracers, expected_tracers));
  if (relink_fit_points < 2)
    throw OptionError("relink_fit_points", fmt::format("must be >= 2, got {}", relink_fit_points));
  if (prediction_points < 2)
    throw OptionError("prediction_points", fmt::format("must be >= 2, got {}", prediction_points));
  if (!(relink_max_gap_ms >= 0.0) || !std::isfinite(relink_max_gap_ms))
    throw OptionError("relink_max_gap_ms",
                      fmt::format("must be >= 0 ms, got {}", relink_max_gap_ms));
  if (!(crossing_mm >= 0.0) || !std::isfinite(crossing_mm))
    throw OptionError("crossing_mm", fmt::format("must be >= 0 mm, got {}", crossing_mm));
  if (min_segment_points < 1)
    throw OptionError("min_segment_points",
                      fmt::format("must be >= 1, got {}", min_segment_points));
}

std::string LinkSummary::brief() const {
  return fmt::format(
      "{} tracers, {} of {} rows assigned; {} frames, {} segments ({} noise, {} rows dropped), "
      "{} clutter rows dropped, "
      "{} crossing cuts, {} re-links, {} merges, {} rows filled in, {} rows of extra chains "
      "dropped",
      tracers, assigned_rows, input_rows, frames, segments, noise_segments, dropped_noise_rows,
      clutter_rows, crossing_cuts, relinks, merges, filled_rows, dropped_extra_rows);
}

namespace {

using detail::bridge;
using detail::fit_line_points;
using detail::LineState;
using detail::position;
using detail::SegEnds;
using Vec3 = Eigen::Vector3d;

/// A location's time (ms) and position (mm), as a fit reads it.
struct Txyz {
  double v[4];
};

/// Appends to a row list that may grow to the whole input of n rows (a tracer's piece).
/// Past 4096 rows the list grows eightfold (at most to n) instead of doubling: each growth
/// copies it into fresh memory, and first touches of pages are slow on virtual machines.
/// (Address space only: pages are touched as rows arrive; large buffers get huge pages.)
void push_row(std::vector<std::size_t>& v, std::size_t row, std::size_t n) {
  if (v.size() == v.capacity()) {
    const std::size_t want = v.size() >= 4096 ? std::min(n, 8 * v.size()) : 0;
    peptflow::detail::reserve_with_huge_pages(v, std::max(want, v.size() + 1));
  }
  v.push_back(row);
}

struct Track {
  std::vector<std::size_t> piece;  // rows of the current piece, in time order
  // The last clean locations (at least the most a fit reads, oldest first), and how many
  // clean rows the track has had.
  std::vector<Txyz> recent;
  std::size_t clean = 0;
  std::vector<std::size_t> amb;                  // rows taken inside a crossing (not used for fits)
  std::vector<std::vector<std::size_t>> pieces;  // finished pieces
  double last_t = 0.0;                           // time of the last row of any kind
  bool frozen = false;                           // inside a crossing: prediction from before it
  bool split = false;                            // the next clean row starts a new piece
  // Cached velocity fit of the track's clean end (refreshed when a clean row is added).
  Vec3 fit_pos = Vec3::Zero();  // fitted position at fit_t
  Vec3 fit_vel = Vec3::Zero();
  double fit_t = 0.0;
  std::size_t rows() const { return clean + amb.size(); }
  Vec3 last_clean() const { return {recent.back().v[1], recent.back().v[2], recent.back().v[3]}; }
};

/// The output of stage 1: per track its pieces (consecutive, the same tracer) and the
/// rows it took inside crossings.
struct Stage1Track {
  std::vector<std::vector<std::size_t>> pieces;
  std::vector<std::size_t> amb;
  std::size_t rows = 0;
};

class Linker {
 public:
  Linker(const LocationBatch& in, const LinkOptions& o)
      : in_(in),
        o_(o),
        frame_of_row_(detail::row_vector<std::uint64_t>(in.size(), 0)),
        fit_points_(static_cast<std::size_t>(std::max(o.prediction_points, o.relink_fit_points))) {}

  /// Rows set aside as clutter of an established track (after run()).
  const std::vector<std::size_t>& clutter() const { return clutter_; }

  /// Frame index of each input row (after run()).
  const std::vector<std::uint64_t>& frame_of_row() const { return frame_of_row_; }

  /// Refits the track's end velocity from its last `points` clean rows
  /// (prediction_points by default; relink_fit_points when it freezes at a crossing, as
  /// the prediction must then hold over the whole crossing).
  void refresh(Track& tr, int points = 0) const {
    const std::size_t p = static_cast<std::size_t>(points > 0 ? points : o_.prediction_points);
    const double tl = tr.recent.back().v[0];
    if (o_.prediction == PredictionModel::constant_velocity && tr.clean >= 2) {
      const std::size_t count = std::min(p, tr.clean);
      const Txyz* first = tr.recent.data() + (tr.recent.size() - count);
      const LineState st =
          fit_line_points([first](std::size_t k) { return first[k].v; }, count, tl);
      tr.fit_pos = st.pos;
      tr.fit_vel = st.vel;
    } else {
      tr.fit_pos = tr.last_clean();
      tr.fit_vel = Vec3::Zero();
    }
    tr.fit_t = tl;
  }

  Vec3 predict(const Track& tr, double t) const { return tr.fit_pos + tr.fit_vel * (t - tr.fit_t); }

  /// Cost of adding row q to track tr: the squared residual (mm^2) from the track's
  /// prediction, or a negative value if a gate forbids the pair. Raw residuals (not
  /// normalised by the gate) keep costs comparable between tracks that waited different
  /// times.
  double cost(const Track& tr, std::size_t q) const {
    const double tq = in_(q, LocationBatch::t);
    const double dt = std::max(0.0, tq - tr.fit_t);
    const double gate = o_.max_jump_mm + o_.max_speed_mm_per_ms * dt;
    const Vec3 x = position(in_, q);
    const double disp = (x - tr.last_clean()).norm();
    if (disp >= gate) return -1.0;
    const double r = (x - predict(tr, tq)).norm();
    if (r >= gate) return -1.0;
    return r * r;
  }

  void add(Track& tr, std::size_t q) const {
    tr.last_t = in_(q, LocationBatch::t);
    if (tr.frozen) {
      tr.amb.push_back(q);
      return;
    }
    if (tr.split) {
      // After a crossing the track continues with a new piece (the locations of the
      // crossing itself lie between the pieces and are filled in where clear).
      if (!tr.piece.empty()) tr.pieces.push_back(std::move(tr.piece));
      tr.piece.clear();
      tr.split = false;
    }
    push_row(tr.piece, q, in_.size());
    // Keep the last fit_points_ clean locations, contiguous: drop the older half when full.
    if (tr.recent.size() == 2 * fit_points_)
      tr.recent.erase(tr.recent.begin(),
                      tr.recent.begin() + static_cast<std::ptrdiff_t>(fit_points_));
    tr.recent.push_back({{in_(q, LocationBatch::t), in_(q, LocationBatch::x),
                          in_(q, LocationBatch::y), in_(q, LocationBatch::z)}});
    ++tr.clean;
    refresh(tr);
  }

  /// Assigns the frame's rows `frame` (in/out: assigned ones are set to kNone) to the
  /// tracks `cands` (indices into tracks_), jointly optimal.
  void assign(const std::vector<std::size_t>& cands, std::vector<std::size_t>& frame) {
    std::vector<std::size_t>& pts = pts_;  // scratch reused across frames
    pts.clear();
    for (std::size_t q : frame)
      if (q != kNone) pts.push_back(q);
    if (cands.empty() || pts.empty()) return;
    if (cands.size() == 1 && pts.size() == 1) {
      // One track, one location (the usual frame): assign_with_dummies matches them
      // exactly when the gates allow the pair (a finite cost >= 0), and nothing else.
      const double x = cost(tracks_[cands[0]], pts[0]);
      if (x >= 0.0 && std::isfinite(x)) {
        add(tracks_[cands[0]], pts[0]);
        for (auto& f : frame)
          if (f == pts[0]) f = kNone;
        return;
      }
      if (x < 0.0) return;
    }
    const int rows = static_cast<int>(cands.size()), cols = static_cast<int>(pts.size());
    std::vector<double>& c = cost_;
    c.assign(static_cast<std::size_t>(rows) * cols, 0.0);
    double worst = 0.0;
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) {
        const double x = cost(tracks_[cands[i]], pts[j]);
        c[static_cast<std::size_t>(i) * cols + j] = x;
        worst = std::max(worst, x);
      }
    // Leaving a point unmatched costs more than any allowed pair: as many points as the
    // gates allow are matched, and among those matchings the least total squared residual
    // wins.
    const double unmatched = 2.0 * worst + 1.0, forbidden = 4.0 * worst + 4.0;
    for (auto& x : c)
      if (x < 0.0) x = forbidden;
    const std::vector<int>& match =
        detail::assign_with_dummies(c.data(), rows, cols, 0.0, unmatched, forbidden, scratch_);
    for (int i = 0; i < rows; ++i) {
      if (match[i] < 0) continue;
      const std::size_t q = pts[match[i]];
      add(tracks_[cands[i]], q);
      for (auto& f : frame)
        if (f == q) f = kNone;
    }
  }

  /// Stage 1: the tracks, ordered by their first row's time.
  std::vector<Stage1Track> run(const detail::TimeOrder& order, LinkSummary& s) {
    std::vector<std::size_t> active;  // indices into tracks_, in creation order
    const std::size_t confirmed = static_cast<std::size_t>(o_.min_segment_points);
    // Per-frame scratch, reused (one allocation each for the whole run, not per frame).
    std::vector<std::size_t> frame, strong, weak, established;
    std::vector<Vec3> pred;
    std::size_t i = 0;
    while (i < order.size()) {
      const double t0 = in_(order[i], LocationBatch::t);
      std::size_t j = i;
      frame.clear();
      while (j < order.size() && in_(order[j], LocationBatch::t) - t0 <= o_.frame_ms)
        frame.push_back(order[j++]);
      for (std::size_t q : frame) frame_of_row_[q] = s.frames;
      ++s.frames;
      // End tracks that have waited longer than max_gap_ms.
      // A frozen track (inside a crossing, below) that keeps receiving locations may coast
      // on its prediction for up to 4 max_gap_ms (shallow crossings take long), then ends.
      std::erase_if(active, [&](std::size_t a) {
        const Track& tr = tracks_[a];
        return t0 - tr.last_t > o_.max_gap_ms || (tr.frozen && t0 - tr.fit_t > 4.0 * o_.max_gap_ms);
      });
      // Crossings: while two tracks' predictions are closer than crossing_mm, which
      // location belongs to which is a coin toss, and one wrong point would corrupt both
      // velocities. Such tracks freeze: they keep predicting from their clean points
      // before the crossing, the locations they take meanwhile are set aside (filled in
      // later where the assignment is clear), and they resume with a new piece after.
      if (o_.crossing_mm > 0.0 && active.size() >= 2) {
        const std::size_t na = active.size();
        pred.resize(na);
        // Only established tracks make a crossing: a spurious point's young track next
        // to a tracer must not freeze it. (Nothing below changes a track's rows.)
        established.clear();
        for (std::size_t a = 0; a < na; ++a) {
          pred[a] = predict(tracks_[active[a]], t0);
          if (tracks_[active[a]].rows() >= confirmed) established.push_back(a);
        }
        for (std::size_t a = 0; a < na; ++a) {
          Track& tr = tracks_[active[a]];
          // Hysteresis: a frozen track resumes only beyond 1.5 crossing_mm, so that the
          // errors of extrapolated predictions do not end the crossing too early.
          const double lim = tr.frozen ? 1.5 * o_.crossing_mm : o_.crossing_mm;
          bool near = false;
          if (tr.rows() >= confirmed)
            for (std::size_t k = 0; k < established.size() && !near; ++k) {
              const std::size_t b = established[k];
              near = b != a && (pred[a] - pred[b]).norm() < lim;
            }
          if (near && !tr.frozen) {
            tr.frozen = true;
            refresh(tr, std::max(o_.relink_fit_points, o_.prediction_points));
            ++s.crossing_cuts;
          } else if (!near && tr.frozen) {
            tr.frozen = false;
            tr.split = true;
          }
        }
      }
      // Confirmed tracks first, then tentative ones: a spurious point's young track must
      // not take a location that an established tracer explains.
      strong.clear();
      weak.clear();
      for (std::size_t a : active) (tracks_[a].rows() >= confirmed ? strong : weak).push_back(a);
      assign(strong, frame);
      // Clutter: a location left over within max_jump_mm of an established track's
      // prediction is a second cluster of that tracer (scatter, a split cluster), not a
      // new tracer; it must not seed a track that shadows the tracer.
      for (auto& q : frame) {
        if (q == kNone) continue;
        const double tq = in_(q, LocationBatch::t);
        for (std::size_t a : strong)
          if ((position(in_, q) - predict(tracks_[a], tq)).norm() < o_.max_jump_mm) {
            clutter_.push_back(q);
            q = kNone;
            break;
          }
      }
      assign(weak, frame);
      for (std::size_t q : frame) {
        if (q == kNone) continue;
        // (huge pages advised as the list of tracks grows: one per spurious location)
        if (tracks_.size() == tracks_.capacity())
          peptflow::detail::reserve_with_huge_pages(tracks_, tracks_.size() + 1);
        tracks_.push_back(Track{});
        add(tracks_.back(), q);
        active.push_back(tracks_.size() - 1);
      }
      i = j;
    }
    std::vector<Stage1Track> out;
    out.reserve(tracks_.size());
    for (auto& tr : tracks_) {
      if (!tr.piece.empty()) tr.pieces.push_back(std::move(tr.piece));
      Stage1Track t;
      t.rows = tr.rows();
      t.pieces = std::move(tr.pieces);
      t.amb = std::move(tr.amb);
      out.push_back(std::move(t));
    }
    tracks_.clear();
    return out;
  }

 private:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  const LocationBatch& in_;
  const LinkOptions& o_;
  std::vector<Track> tracks_;
  std::vector<std::size_t> clutter_;
  std::vector<std::uint64_t> frame_of_row_;
  std::size_t fit_points_;        // the most clean locations a fit reads
  std::vector<std::size_t> pts_;  // assign()'s scratch
  std::vector<double> cost_;
  detail::AssignScratch scratch_;
};

/// Stage 1's tracks cut into segments: pieces of tracks long enough to be a tracer, the
/// next piece of each (-1: none), and the rows left over (noise tracks, crossings).
struct Segments {
  std::vector<std::vector<std::size_t>> segs;
  std::vector<long> forced_next;  // a track's pieces are one tracer: linked in order
  std::vector<std::size_t> orphans;
};

/// Noise: tracks too short to be a tracer. Their rows, and those taken inside crossings,
/// may be filled in later.
Segments split_noise(std::vector<Stage1Track>& all, const LinkOptions& options, LinkSummary& s) {
  Segments out;
  auto& segs = out.segs;
  auto& orphans = out.orphans;
  for (auto& tr : all) {
    if (tr.rows < static_cast<std::size_t>(options.min_segment_points)) {
      ++s.noise_segments;
      s.dropped_noise_rows += tr.rows;
      for (const auto& p : tr.pieces) orphans.insert(orphans.end(), p.begin(), p.end());
      orphans.insert(orphans.end(), tr.amb.begin(), tr.amb.end());
      continue;
    }
    orphans.insert(orphans.end(), tr.amb.begin(), tr.amb.end());
    s.dropped_noise_rows += tr.amb.size();
    for (std::size_t k = 0; k < tr.pieces.size(); ++k) {
      segs.push_back(std::move(tr.pieces[k]));
      out.forced_next.push_back(k + 1 < tr.pieces.size() ? static_cast<long>(segs.size()) : -1);
    }
  }
  return out;
}

/// Segments in order of their start time (pieces of one track were pushed in order).
void sort_by_start(const LocationBatch& in, Segments& g) {
  auto& segs = g.segs;
  const std::size_t ns = segs.size();
  std::vector<std::size_t> by_start(ns);
  for (std::size_t k = 0; k < ns; ++k) by_start[k] = k;
  std::stable_sort(by_start.begin(), by_start.end(), [&](std::size_t a, std::size_t b) {
    return in(segs[a].front(), LocationBatch::t) < in(segs[b].front(), LocationBatch::t);
  });
  std::vector<std::size_t> rank(ns);
  for (std::size_t k = 0; k < ns; ++k) rank[by_start[k]] = k;
  std::vector<std::vector<std::size_t>> sorted(ns);
  std::vector<long> fn(ns, -1);
  for (std::size_t k = 0; k < ns; ++k) {
    sorted[rank[k]] = std::move(segs[k]);
    if (g.forced_next[k] >= 0)
      fn[rank[k]] = static_cast<long>(rank[static_cast<std::size_t>(g.forced_next[k])]);
  }
  segs = std::move(sorted);
  g.forced_next = std::move(fn);
}

/// Fills the orphans [first, last) of one frame (time tf) into the gaps of the ids
/// (see fill_gaps).
void fill_frame(const LocationBatch& in, const std::vector<std::vector<std::size_t>>& ids,
                const std::vector<SegEnds>& ends, const std::vector<std::size_t>& orphans,
                std::size_t i, std::size_t j, const LinkOptions& options, LinkSummary& s,
                std::vector<std::vector<std::size_t>>& extra_rows) {
  // Candidate ids: a gap of the id covers the frame's times.
  std::vector<std::size_t> cand_ids;
  std::vector<std::pair<std::size_t, std::size_t>> cand_gap;  // (piece before, after)
  const double tf = in(orphans[i], LocationBatch::t);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const auto& p = ids[k];
    for (std::size_t g = 0; g + 1 < p.size(); ++g)
      if (ends[p[g]].te < tf && ends[p[g + 1]].ts > tf) {
        cand_ids.push_back(k);
        cand_gap.emplace_back(p[g], p[g + 1]);
        break;
      }
  }
  if (cand_ids.empty()) return;
  const int rows = static_cast<int>(cand_ids.size()), cols = static_cast<int>(j - i);
  std::vector<double> c(static_cast<std::size_t>(rows) * cols);
  const double lim = options.max_jump_mm * options.max_jump_mm;
  for (int r = 0; r < rows; ++r)
    for (int q = 0; q < cols; ++q) {
      const std::size_t row = orphans[i + q];
      const Vec3 x =
          bridge(ends[cand_gap[r].first], ends[cand_gap[r].second], in(row, LocationBatch::t));
      c[static_cast<std::size_t>(r) * cols + q] = (position(in, row) - x).squaredNorm();
    }
  // Where two bridges pass closer than crossing_mm, which tracer a location
  // belongs to is noise: those locations stay unassigned (dropped, counted).
  std::vector<char> clear(cand_ids.size(), 1);
  if (options.crossing_mm > 0.0)
    for (std::size_t r = 0; r < cand_ids.size(); ++r)
      for (std::size_t r2 = 0; r2 < cand_ids.size(); ++r2) {
        if (r2 == r) continue;
        const Vec3 x1 = bridge(ends[cand_gap[r].first], ends[cand_gap[r].second], tf);
        const Vec3 x2 = bridge(ends[cand_gap[r2].first], ends[cand_gap[r2].second], tf);
        if ((x1 - x2).norm() < options.crossing_mm) clear[r] = 0;
      }
  const auto match = detail::assign_with_dummies(c, rows, cols, 0.0, 2.0 * lim + 1.0, lim);
  for (int r = 0; r < rows; ++r)
    if (match[r] >= 0 && clear[r]) {
      extra_rows[cand_ids[r]].push_back(orphans[i + match[r]]);
      ++s.filled_rows;
    }
}

/// Fill: locations of noise segments that fall in a gap between two consecutive pieces
/// of one id (typically the points of a crossing) join the id whose bridge (cubic
/// Hermite from the piece end to the next piece start) passes within max_jump_mm; per
/// frame jointly optimal, at most one per id. Returns each id's extra rows.
std::vector<std::vector<std::size_t>> fill_gaps(const LocationBatch& in,
                                                const std::vector<std::vector<std::size_t>>& ids,
                                                const std::vector<SegEnds>& ends,
                                                std::vector<std::size_t>& orphans,
                                                const std::vector<std::uint64_t>& frame_of,
                                                const LinkOptions& options, LinkSummary& s) {
  std::vector<std::vector<std::size_t>> extra_rows(ids.size());
  if (orphans.empty()) return extra_rows;
  std::sort(orphans.begin(), orphans.end(), [&](std::size_t a, std::size_t b) {
    return std::make_pair(frame_of[a], a) < std::make_pair(frame_of[b], b);
  });
  std::size_t i = 0;
  while (i < orphans.size()) {
    std::size_t j = i;
    while (j < orphans.size() && frame_of[orphans[j]] == frame_of[orphans[i]]) ++j;
    fill_frame(in, ids, ends, orphans, i, j, options, s, extra_rows);
    i = j;
  }
  s.dropped_noise_rows -= s.filled_rows;
  return extra_rows;
}

/// Numbers the ids by first appearance in time and labels their rows: label[row] is the
/// row's id (1, 2, ...), 0 for rows no id took.
std::vector<double> label_rows(std::size_t n, const std::vector<std::vector<std::size_t>>& segs,
                               const std::vector<std::vector<std::size_t>>& ids,
                               const std::vector<std::vector<std::size_t>>& extra_rows,
                               const std::vector<SegEnds>& ends) {
  std::vector<std::pair<double, std::size_t>> first_t;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    double t = std::numeric_limits<double>::infinity();
    for (std::size_t g : ids[k]) t = std::min(t, ends[g].ts);
    first_t.emplace_back(t, k);
  }
  std::sort(first_t.begin(), first_t.end());
  std::vector<double> label = detail::row_vector(n, 0.0);
  for (std::size_t r = 0; r < first_t.size(); ++r)
    for (std::size_t g : ids[first_t[r].second])
      for (std::size_t row : segs[g]) label[row] = static_cast<double>(r + 1);
  for (std::size_t r = 0; r < first_t.size(); ++r)
    for (std::size_t row : extra_rows[first_t[r].second]) label[row] = static_cast<double>(r + 1);
  return label;
}

/// Stages 1-3 and the fill: the label of every row of `in` (see label_rows).
std::vector<double> link_labels(const LocationBatch& in, const detail::TimeOrder& order,
                                const LinkOptions& options, LinkSummary& s) {
  s.input_rows = in.size();
  Linker linker(in, options);
  std::vector<Stage1Track> all = linker.run(order, s);
  Segments g = split_noise(all, options, s);
  s.segments = g.segs.size();
  all.clear();
  s.clutter_rows = linker.clutter().size();
  sort_by_start(in, g);
  const std::size_t ns = g.segs.size();
  std::vector<SegEnds> ends(ns);
  for (std::size_t k = 0; k < ns; ++k) ends[k] = detail::seg_ends(in, g.segs[k], options);

  // Stage 2: gated re-linking into chains; stage 3: exactly expected_tracers ids.
  std::vector<std::vector<std::size_t>> ids = detail::merge_into_ids(
      detail::relink_chains(ends, g.forced_next, options, s), ends, options, s);
  const std::vector<std::vector<std::size_t>> extra_rows =
      fill_gaps(in, ids, ends, g.orphans, linker.frame_of_row(), options, s);
  s.tracers = static_cast<int>(ids.size());
  return label_rows(in.size(), g.segs, ids, extra_rows, ends);
}

/// The labelled rows of `in` in time order with their `tracer` column (a copy).
LocationBatch labelled_copy(const LocationBatch& in, const detail::TimeOrder& order,
                            const std::vector<double>& label) {
  std::vector<std::size_t> keep;
  peptflow::detail::reserve_with_huge_pages(keep, in.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    if (label[order[k]] > 0.0) keep.push_back(order[k]);
  LocationBatch out = detail::take_rows(in, keep, {"tracer"});
  auto& col = out.extras()[out.add_extra("tracer")].values;
  for (std::size_t k = 0; k < keep.size(); ++k) col[k] = label[keep[k]];
  return out;
}

}  // namespace

LinkResult link_trajectories(const LocationBatch& in, const LinkOptions& options) {
  options.validate();
  LinkResult result;
  const detail::TimeOrder order(in);
  const std::vector<double> label = link_labels(in, order, options, result.summary);
  result.locations = labelled_copy(in, order, label);
  result.summary.assigned_rows = result.locations.size();
  return result;
}

LinkSummary detail::link_in_place(LocationBatch& b, const LinkOptions& options) {
  options.validate();
  LinkSummary s;
  const detail::TimeOrder order(b);
  std::vector<double> label = link_labels(b, order, options, s);
  if (!order.identity()) {
    b = labelled_copy(b, order, label);
  } else {
    // Rows in time order already: the labelled ones close up in place, and the labels,
    // closed up the same way, become the tracer column.
    const std::size_t kept = keep_rows_in_place(b, [&](std::size_t i) { return label[i] > 0.0; });
    std::size_t k = 0;
    for (double x : label)
      if (x > 0.0) label[k++] = x;
    label.resize(kept);
    set_column(b, "tracer", std::move(label));
  }
  s.assigned_rows = b.size();
  return s;
}

}  // namespace peptflow::track
