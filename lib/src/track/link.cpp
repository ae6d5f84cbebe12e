// Multi-target tracking: frame-by-frame optimal assignment, then re-linking of segments.
#include "peptflow/track/link.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <vector>

#include <fmt/format.h>

#include "peptflow/core/error.hpp"
#include "track/assignment.hpp"
#include "track/rows.hpp"

namespace peptflow::track {

std::string_view to_string(PredictionModel model) noexcept {
  switch (model) {
    case PredictionModel::constant_position: return "constant_position";
    case PredictionModel::constant_velocity: return "constant_velocity";
  }
  return "?";
}

PredictionModel prediction_model_from_string(std::string_view name) {
  if (name == "constant_position" || name == "position") return PredictionModel::constant_position;
  if (name == "constant_velocity" || name == "velocity") return PredictionModel::constant_velocity;
  throw OptionError("prediction", fmt::format("unknown model '{}' (constant_position, "
                                              "constant_velocity)", name));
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
    throw OptionError("frame_ms", fmt::format("{} ms must be below max_gap_ms = {} ms", frame_ms,
                                              max_gap_ms));
  if (expected_tracers < 0)
    throw OptionError("expected_tracers", fmt::format("must be >= 0, got {}", expected_tracers));
  if (prediction_points < 2)
    throw OptionError("prediction_points", fmt::format("must be >= 2, got {}", prediction_points));
  if (!(relink_max_gap_ms >= 0.0) || !std::isfinite(relink_max_gap_ms))
    throw OptionError("relink_max_gap_ms", fmt::format("must be >= 0 ms, got {}", relink_max_gap_ms));
  if (min_segment_points < 1)
    throw OptionError("min_segment_points",
                      fmt::format("must be >= 1, got {}", min_segment_points));
}

std::string LinkSummary::brief() const {
  return fmt::format(
      "{} tracers, {} of {} rows assigned; {} frames, {} segments ({} noise, {} rows dropped), "
      "{} re-links, {} merges, {} rows of extra chains dropped",
      tracers, assigned_rows, input_rows, frames, segments, noise_segments, dropped_noise_rows,
      relinks, merges, dropped_extra_rows);
}

namespace {

using detail::position;
using Vec3 = Eigen::Vector3d;

/// Position and velocity of a straight line fitted (least squares) to points
/// rows[first, first + count) of `in`, evaluated at time `at` (ms).
struct LineState {
  Vec3 pos = Vec3::Zero();  // at `at`
  Vec3 vel = Vec3::Zero();  // mm/ms
};

LineState fit_line(const LocationBatch& in, const std::vector<std::size_t>& rows,
                   std::size_t first, std::size_t count, double at) {
  LineState s;
  double tm = 0.0;
  Vec3 xm = Vec3::Zero();
  for (std::size_t k = first; k < first + count; ++k) {
    tm += in(rows[k], LocationBatch::t);
    xm += position(in, rows[k]);
  }
  tm /= static_cast<double>(count);
  xm /= static_cast<double>(count);
  double stt = 0.0;
  Vec3 stx = Vec3::Zero();
  for (std::size_t k = first; k < first + count; ++k) {
    const double dt = in(rows[k], LocationBatch::t) - tm;
    stt += dt * dt;
    stx += dt * (position(in, rows[k]) - xm);
  }
  // Equal times (or one point): no velocity information, constant position.
  if (stt > 0.0) s.vel = stx / stt;
  s.pos = xm + s.vel * (at - tm);
  return s;
}

struct Track {
  std::vector<std::size_t> rows;  // input row indices, in time order
  double last_t = 0.0;
  // Cached velocity fit of the track's end (refreshed when a row is added).
  Vec3 fit_pos = Vec3::Zero();  // fitted position at fit_t
  Vec3 fit_vel = Vec3::Zero();
  double fit_t = 0.0;
};

class Linker {
 public:
  Linker(const LocationBatch& in, const LinkOptions& o) : in_(in), o_(o) {}

  void refresh(Track& tr) const {
    tr.last_t = in_(tr.rows.back(), LocationBatch::t);
    const std::size_t p = static_cast<std::size_t>(o_.prediction_points);
    if (o_.prediction == PredictionModel::constant_velocity && tr.rows.size() >= 2) {
      const std::size_t count = std::min(p, tr.rows.size());
      const LineState s = fit_line(in_, tr.rows, tr.rows.size() - count, count, tr.last_t);
      tr.fit_pos = s.pos;
      tr.fit_vel = s.vel;
    } else {
      tr.fit_pos = position(in_, tr.rows.back());
      tr.fit_vel = Vec3::Zero();
    }
    tr.fit_t = tr.last_t;
  }

  /// Cost of adding row q to track tr: the squared residual (mm^2) from the track's
  /// prediction, or a negative value if a gate forbids the pair. Raw residuals (not
  /// normalised by the gate) keep costs comparable between tracks that waited different
  /// times.
  double cost(const Track& tr, std::size_t q) const {
    const double tq = in_(q, LocationBatch::t);
    const double dt = std::max(0.0, tq - tr.last_t);
    const double gate = o_.max_jump_mm + o_.max_speed_mm_per_ms * dt;
    const Vec3 x = position(in_, q);
    const double disp = (x - position(in_, tr.rows.back())).norm();
    if (disp >= gate) return -1.0;
    const Vec3 pred = tr.fit_pos + tr.fit_vel * (tq - tr.fit_t);
    const double r = (x - pred).norm();
    if (r >= gate) return -1.0;
    return r * r;
  }

  /// Assigns the frame's rows `frame` (in/out: assigned ones are set to SIZE_MAX) to the
  /// tracks `cands` (indices into tracks_), jointly optimal.
  void assign(const std::vector<std::size_t>& cands, std::vector<std::size_t>& frame) {
    std::vector<std::size_t> pts;
    for (std::size_t q : frame)
      if (q != kNone) pts.push_back(q);
    if (cands.empty() || pts.empty()) return;
    const int rows = static_cast<int>(cands.size()), cols = static_cast<int>(pts.size());
    std::vector<double> c(static_cast<std::size_t>(rows) * cols);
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
    const std::vector<int> match =
        detail::assign_with_dummies(c, rows, cols, 0.0, unmatched, forbidden);
    for (int i = 0; i < rows; ++i) {
      if (match[i] < 0) continue;
      const std::size_t q = pts[match[i]];
      Track& tr = tracks_[cands[i]];
      tr.rows.push_back(q);
      refresh(tr);
      for (auto& f : frame)
        if (f == q) f = kNone;
    }
  }

  /// Stage 1: returns the segments (tracks), ordered by their first row's time.
  std::vector<std::vector<std::size_t>> run(const std::vector<std::size_t>& order,
                                            LinkSummary& s) {
    std::vector<std::size_t> active;  // indices into tracks_, in creation order
    const std::size_t confirmed = static_cast<std::size_t>(o_.min_segment_points);
    std::size_t i = 0;
    while (i < order.size()) {
      const double t0 = in_(order[i], LocationBatch::t);
      std::size_t j = i;
      std::vector<std::size_t> frame;
      while (j < order.size() && in_(order[j], LocationBatch::t) - t0 <= o_.frame_ms)
        frame.push_back(order[j++]);
      ++s.frames;
      // End tracks that have waited longer than max_gap_ms.
      std::erase_if(active, [&](std::size_t a) { return t0 - tracks_[a].last_t > o_.max_gap_ms; });
      // Confirmed tracks first, then tentative ones: a spurious point's young track must
      // not take a location that an established tracer explains.
      std::vector<std::size_t> strong, weak;
      for (std::size_t a : active) (tracks_[a].rows.size() >= confirmed ? strong : weak).push_back(a);
      assign(strong, frame);
      assign(weak, frame);
      for (std::size_t q : frame) {
        if (q == kNone) continue;
        tracks_.push_back(Track{});
        tracks_.back().rows.push_back(q);
        refresh(tracks_.back());
        active.push_back(tracks_.size() - 1);
      }
      i = j;
    }
    std::vector<std::vector<std::size_t>> segs;
    segs.reserve(tracks_.size());
    for (auto& tr : tracks_) segs.push_back(std::move(tr.rows));
    tracks_.clear();
    return segs;
  }

 private:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  const LocationBatch& in_;
  const LinkOptions& o_;
  std::vector<Track> tracks_;
};

/// End states of a segment for re-linking.
struct SegEnds {
  double ts = 0.0, te = 0.0;
  Vec3 start = Vec3::Zero(), end = Vec3::Zero();  // first / last location
  Vec3 vstart = Vec3::Zero(), vend = Vec3::Zero();
  std::size_t points = 0;
};

SegEnds seg_ends(const LocationBatch& in, const std::vector<std::size_t>& rows,
                 const LinkOptions& o) {
  SegEnds e;
  e.ts = in(rows.front(), LocationBatch::t);
  e.te = in(rows.back(), LocationBatch::t);
  e.start = position(in, rows.front());
  e.end = position(in, rows.back());
  e.points = rows.size();
  const std::size_t count = std::min<std::size_t>(static_cast<std::size_t>(o.prediction_points),
                                                  rows.size());
  if (o.prediction == PredictionModel::constant_velocity && count >= 2) {
    e.vstart = fit_line(in, rows, 0, count, e.ts).vel;
    e.vend = fit_line(in, rows, rows.size() - count, count, e.te).vel;
  }
  return e;
}

/// Normalised cost of the join a.end -> b.start (b after a), or >= 1 if the gate
/// forbids it. The distance is the smaller of the constant-velocity extrapolations
/// (both to the middle of the gap) and the plain distance (which is the safer guess over
/// gaps long enough for the velocity to have changed).
double join_cost(const SegEnds& a, const SegEnds& b, const LinkOptions& o) {
  const double gap = b.ts - a.te;
  if (gap <= 0.0) return 1.0;
  const double gate = o.max_jump_mm + o.max_speed_mm_per_ms * gap;
  const double plain = (b.start - a.end).norm();
  if (plain >= gate) return 1.0;
  const Vec3 pa = a.end + a.vend * (0.5 * gap);
  const Vec3 pb = b.start - b.vstart * (0.5 * gap);
  const double d = std::min(plain, (pa - pb).norm());
  return (d / gate) * (d / gate);
}

}  // namespace

LinkResult link_trajectories(const LocationBatch& in, const LinkOptions& options) {
  options.validate();
  LinkResult result;
  LinkSummary& s = result.summary;
  s.input_rows = in.size();
  const std::vector<std::size_t> order = detail::time_order(in);

  Linker linker(in, options);
  std::vector<std::vector<std::size_t>> all = linker.run(order, s);
  s.segments = all.size();

  // Noise: too short to be a tracer.
  std::vector<std::vector<std::size_t>> segs;
  for (auto& seg : all) {
    if (seg.size() < static_cast<std::size_t>(options.min_segment_points)) {
      ++s.noise_segments;
      s.dropped_noise_rows += seg.size();
    } else {
      segs.push_back(std::move(seg));
    }
  }
  all.clear();
  const std::size_t ns = segs.size();
  std::vector<SegEnds> ends(ns);
  for (std::size_t k = 0; k < ns; ++k) ends[k] = seg_ends(in, segs[k], options);

  // Stage 2: gated re-linking, greedily by cost. Segments are ordered by start time.
  std::vector<long> next(ns, -1), prev(ns, -1);
  if (options.relink_max_gap_ms > 0.0) {
    std::vector<std::tuple<double, std::size_t, std::size_t>> cand;
    std::vector<double> starts(ns);
    for (std::size_t k = 0; k < ns; ++k) starts[k] = ends[k].ts;
    for (std::size_t a = 0; a < ns; ++a) {
      auto lo = std::upper_bound(starts.begin(), starts.end(), ends[a].te);
      for (auto it = lo; it != starts.end() && *it - ends[a].te <= options.relink_max_gap_ms; ++it) {
        const std::size_t b = static_cast<std::size_t>(it - starts.begin());
        const double c = join_cost(ends[a], ends[b], options);
        if (c < 1.0) cand.emplace_back(c, a, b);
      }
    }
    std::sort(cand.begin(), cand.end());
    for (const auto& [c, a, b] : cand) {
      if (next[a] >= 0 || prev[b] >= 0) continue;
      next[a] = static_cast<long>(b);
      prev[b] = static_cast<long>(a);
      ++s.relinks;
    }
  }
  // Chains of segments, in order of their first segment.
  std::vector<std::vector<std::size_t>> chains;
  for (std::size_t k = 0; k < ns; ++k) {
    if (prev[k] >= 0) continue;
    std::vector<std::size_t> ch;
    for (long c = static_cast<long>(k); c >= 0; c = next[c]) ch.push_back(static_cast<std::size_t>(c));
    chains.push_back(std::move(ch));
  }

  // Stage 3: exactly expected_tracers ids where possible.
  std::vector<std::vector<std::size_t>> ids;  // segments of each id, in time order
  if (options.expected_tracers > 0 && chains.size() > static_cast<std::size_t>(options.expected_tracers)) {
    std::vector<std::size_t> by_size(chains.size());
    std::vector<std::size_t> points(chains.size(), 0);
    for (std::size_t c = 0; c < chains.size(); ++c) {
      by_size[c] = c;
      for (std::size_t g : chains[c]) points[c] += ends[g].points;
    }
    std::stable_sort(by_size.begin(), by_size.end(),
                     [&](std::size_t a, std::size_t b) { return points[a] > points[b]; });
    const std::size_t k_ids = static_cast<std::size_t>(options.expected_tracers);
    for (std::size_t r = 0; r < k_ids; ++r) ids.push_back(chains[by_size[r]]);
    for (std::size_t r = k_ids; r < by_size.size(); ++r) {
      const auto& ch = chains[by_size[r]];
      const SegEnds& first = ends[ch.front()];
      const SegEnds& last = ends[ch.back()];
      double best = 1.0;
      std::size_t best_id = ids.size(), best_pos = 0;
      for (std::size_t k = 0; k < ids.size(); ++k) {
        const auto& segs_k = ids[k];
        // Insertion position: the first piece that starts after the chain starts.
        std::size_t pos = 0;
        while (pos < segs_k.size() && ends[segs_k[pos]].ts < first.ts) ++pos;
        if (pos > 0 && ends[segs_k[pos - 1]].te >= first.ts) continue;  // overlaps before
        if (pos < segs_k.size() && ends[segs_k[pos]].ts <= last.te) continue;  // overlaps after
        double c = 0.0;
        if (pos > 0) c += join_cost(ends[segs_k[pos - 1]], first, options);
        if (pos < segs_k.size()) c += join_cost(last, ends[segs_k[pos]], options);
        if (pos > 0 && pos < segs_k.size()) c *= 0.5;
        if (c < best) {
          best = c;
          best_id = k;
          best_pos = pos;
        }
      }
      if (best_id == ids.size()) {
        for (std::size_t g : ch) s.dropped_extra_rows += ends[g].points;
        continue;
      }
      auto& target = ids[best_id];
      target.insert(target.begin() + static_cast<std::ptrdiff_t>(best_pos), ch.begin(), ch.end());
      ++s.merges;
    }
  } else {
    ids = std::move(chains);
  }

  // Number the ids by first appearance in time; label rows; output in time order.
  std::vector<std::pair<double, std::size_t>> first_t;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    double t = std::numeric_limits<double>::infinity();
    for (std::size_t g : ids[k]) t = std::min(t, ends[g].ts);
    first_t.emplace_back(t, k);
  }
  std::sort(first_t.begin(), first_t.end());
  std::vector<double> label(in.size(), 0.0);
  for (std::size_t r = 0; r < first_t.size(); ++r)
    for (std::size_t g : ids[first_t[r].second])
      for (std::size_t row : segs[g]) label[row] = static_cast<double>(r + 1);
  std::vector<std::size_t> keep;
  keep.reserve(in.size());
  for (std::size_t row : order)
    if (label[row] > 0.0) keep.push_back(row);
  result.locations = detail::take_rows(in, keep);
  auto& col = result.locations.extras()[result.locations.add_extra("tracer")].values;
  for (std::size_t k = 0; k < keep.size(); ++k) col[k] = label[keep[k]];
  s.assigned_rows = keep.size();
  s.tracers = static_cast<int>(ids.size());
  return result;
}

}  // namespace peptflow::track
