// Stages 2 and 3 of the tracker: re-linking segments across gaps, merging into known ids.
#include "track/relink.hpp"

#include <algorithm>
#include <tuple>

#include "track/rows.hpp"

namespace peptflow::track::detail {

using Vec3 = Eigen::Vector3d;

LineState fit_line(const LocationBatch& in, const std::vector<std::size_t>& rows, std::size_t first,
                   std::size_t count, double at) {
  static_assert(LocationBatch::t == 0 && LocationBatch::x == 1 && LocationBatch::y == 2 &&
                LocationBatch::z == 3);
  const double* d = in.data();
  const std::size_t* r = rows.data() + first;
  return fit_line_points([&](std::size_t k) { return d + r[k] * LocationBatch::kCoreColumns; },
                         count, at);
}

SegEnds seg_ends(const LocationBatch& in, const std::vector<std::size_t>& rows,
                 const LinkOptions& o) {
  SegEnds e;
  e.ts = in(rows.front(), LocationBatch::t);
  e.te = in(rows.back(), LocationBatch::t);
  e.start = position(in, rows.front());
  e.end = position(in, rows.back());
  e.points = rows.size();
  const std::size_t count =
      std::min<std::size_t>(static_cast<std::size_t>(o.relink_fit_points), rows.size());
  if (o.prediction == PredictionModel::constant_velocity && count >= 2) {
    const LineState s0 = fit_line(in, rows, 0, count, e.ts);
    const LineState s1 = fit_line(in, rows, rows.size() - count, count, e.te);
    e.start = s0.pos;
    e.vstart = s0.vel;
    e.end = s1.pos;
    e.vend = s1.vel;
  }
  return e;
}

// The mean of |a's end extrapolated to b's start time - b's start| and |b's start
// extrapolated back to a's end time - a's end|. Comparing at both ends uses the
// velocities on both sides, which is what tells two tracers apart after a crossing (at
// the middle of the gap, head-on tracers meet).
double join_miss(const SegEnds& a, const SegEnds& b, const LinkOptions& o) {
  const double gap = b.ts - a.te;
  if (gap <= 0.0) return -1.0;
  const double gate = o.max_jump_mm + o.max_speed_mm_per_ms * gap;
  if ((b.start - a.end).norm() >= gate) return -1.0;
  const double d =
      0.5 * ((a.end + a.vend * gap - b.start).norm() + (b.start - b.vstart * gap - a.end).norm());
  return d < gate ? d : -1.0;
}

Vec3 bridge(const SegEnds& a, const SegEnds& b, double t) {
  const double h = b.ts - a.te;
  if (!(h > 0.0)) return a.end;
  const double u = (t - a.te) / h, u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * a.end + (u3 - 2 * u2 + u) * h * a.vend +
         (-2 * u3 + 3 * u2) * b.start + (u3 - u2) * h * b.vstart;
}

namespace {

/// Cost of a gated join (mm): the miss plus max_jump_mm per max_gap_ms of gap. The gap
/// term is what keeps one tracer one chain: the gate grows with max_speed * gap, so
/// without it a join that skips a short segment of the same tracer (and leaves it to
/// start a chain of its own, interleaved in time with this one) would cost no more than
/// the join to that segment, the miss being mostly location noise at both ends. A miss
/// of one noise allowance is traded against one max_gap_ms without a location.
double join_cost(const SegEnds& a, const SegEnds& b, const LinkOptions& o) {
  const double miss = join_miss(a, b, o);
  if (miss < 0.0) return -1.0;
  return miss + o.max_jump_mm * (b.ts - a.te) / o.max_gap_ms;
}

}  // namespace

std::vector<std::vector<std::size_t>> relink_chains(const std::vector<SegEnds>& ends,
                                                    std::vector<long> next, const LinkOptions& o,
                                                    LinkSummary& s) {
  const std::size_t ns = ends.size();
  std::vector<long> prev(ns, -1);
  for (std::size_t k = 0; k < ns; ++k)
    if (next[k] >= 0) prev[static_cast<std::size_t>(next[k])] = static_cast<long>(k);
  if (o.relink_max_gap_ms > 0.0) {
    std::vector<std::tuple<double, std::size_t, std::size_t>> cand;
    std::vector<double> starts(ns);
    for (std::size_t k = 0; k < ns; ++k) starts[k] = ends[k].ts;
    for (std::size_t a = 0; a < ns; ++a) {
      auto lo = std::upper_bound(starts.begin(), starts.end(), ends[a].te);
      for (auto it = lo; it != starts.end() && *it - ends[a].te <= o.relink_max_gap_ms; ++it) {
        const std::size_t b = static_cast<std::size_t>(it - starts.begin());
        const double c = join_cost(ends[a], ends[b], o);
        if (c >= 0.0) cand.emplace_back(c, a, b);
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
    for (long c = static_cast<long>(k); c >= 0; c = next[static_cast<std::size_t>(c)])
      ch.push_back(static_cast<std::size_t>(c));
    chains.push_back(std::move(ch));
  }
  return chains;
}

namespace {

/// Inserts the run of segments `run` (consecutive in time) into the id it fits best:
/// no time overlap with the id's segments, gated joins at both sides, least cost.
/// Returns false if it fits nowhere.
bool insert_run(std::vector<std::vector<std::size_t>>& ids, const std::vector<std::size_t>& run,
                const std::vector<SegEnds>& ends, const LinkOptions& o) {
  const SegEnds& first = ends[run.front()];
  const SegEnds& last = ends[run.back()];
  double best = -1.0;
  std::size_t best_id = ids.size(), best_pos = 0;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const auto& segs_k = ids[k];
    // Insertion position: the first piece that starts after the run starts.
    std::size_t pos = 0;
    while (pos < segs_k.size() && ends[segs_k[pos]].ts < first.ts) ++pos;
    if (pos > 0 && ends[segs_k[pos - 1]].te >= first.ts) continue;         // overlaps before
    if (pos < segs_k.size() && ends[segs_k[pos]].ts <= last.te) continue;  // overlaps after
    double c = 0.0;
    bool ok = true;
    if (pos > 0) {
      const double x = join_cost(ends[segs_k[pos - 1]], first, o);
      ok = ok && x >= 0.0;
      c += x;
    }
    if (pos < segs_k.size()) {
      const double x = join_cost(last, ends[segs_k[pos]], o);
      ok = ok && x >= 0.0;
      c += x;
    }
    if (pos > 0 && pos < segs_k.size()) c *= 0.5;
    if (ok && (best < 0.0 || c < best)) {
      best = c;
      best_id = k;
      best_pos = pos;
    }
  }
  if (best_id == ids.size()) return false;
  auto& target = ids[best_id];
  target.insert(target.begin() + static_cast<std::ptrdiff_t>(best_pos), run.begin(), run.end());
  return true;
}

}  // namespace

std::vector<std::vector<std::size_t>> merge_into_ids(std::vector<std::vector<std::size_t>> chains,
                                                     const std::vector<SegEnds>& ends,
                                                     const LinkOptions& o, LinkSummary& s) {
  if (o.expected_tracers <= 0 || chains.size() <= static_cast<std::size_t>(o.expected_tracers))
    return chains;
  std::vector<std::size_t> by_size(chains.size());
  std::vector<std::size_t> points(chains.size(), 0);
  for (std::size_t c = 0; c < chains.size(); ++c) {
    by_size[c] = c;
    for (std::size_t g : chains[c]) points[c] += ends[g].points;
  }
  std::stable_sort(by_size.begin(), by_size.end(),
                   [&](std::size_t a, std::size_t b) { return points[a] > points[b]; });
  const std::size_t k_ids = static_cast<std::size_t>(o.expected_tracers);
  std::vector<std::vector<std::size_t>> ids;
  for (std::size_t r = 0; r < k_ids; ++r) ids.push_back(chains[by_size[r]]);
  for (std::size_t r = k_ids; r < by_size.size(); ++r) {
    const auto& ch = chains[by_size[r]];
    if (insert_run(ids, ch, ends, o)) {
      ++s.merges;
      continue;
    }
    // A chain interleaved in time with an id's chain (re-linking joined its segments
    // across the id's, or the id's across its own) fits no gap whole: its segments are
    // placed one by one.
    for (std::size_t g : ch) {
      if (insert_run(ids, std::vector<std::size_t>{g}, ends, o))
        ++s.merges;
      else
        s.dropped_extra_rows += ends[g].points;
    }
  }
  return ids;
}

}  // namespace peptflow::track::detail
