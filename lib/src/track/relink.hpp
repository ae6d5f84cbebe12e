// lib/src/track/relink.hpp - stages 2 and 3 of link_trajectories (private): segment ends,
// gated re-linking into chains, merging chains into a known number of ids, bridges.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/track/link.hpp"
#include "track/lanes.hpp"

namespace peptflow::track::detail {

/// End states of a segment: positions and velocities of straight lines fitted to its
/// first and last relink_fit_points locations (the raw end points with constant-position
/// prediction). Fitted ends carry the location noise divided by about sqrt(points): with
/// noise of several mm per location, raw end points would decide re-linking by noise.
struct SegEnds {
  double ts = 0.0, te = 0.0;  // first / last time (ms)
  Eigen::Vector3d start = Eigen::Vector3d::Zero(), end = Eigen::Vector3d::Zero();
  Eigen::Vector3d vstart = Eigen::Vector3d::Zero(), vend = Eigen::Vector3d::Zero();
  std::size_t points = 0;
};

/// Straight line fitted (least squares) to rows[first, first + count) of `in`, position
/// and velocity (mm/ms) at time `at` (ms).
struct LineState {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Vector3d vel = Eigen::Vector3d::Zero();
};
LineState fit_line(const LocationBatch& in, const std::vector<std::size_t>& rows, std::size_t first,
                   std::size_t count, double at);

/// The same fit (the same operations, so the same bits) of the points point(0 ..
/// count - 1), each a pointer to its t, x, y, z (ms, mm; contiguous).
template <class PointAt>
LineState fit_line_points(PointAt point, std::size_t count, double at) {
  // The sums in lanes: (t, x) and (y, z), each lane the scalar sum in the same order.
  LineState s;
  Lanes2 m01 = {0.0, 0.0}, m23 = {0.0, 0.0};  // tm, xm[0] | xm[1], xm[2]
  for (std::size_t k = 0; k < count; ++k) {
    const double* p = point(k);
    m01 += Lanes2{p[0], p[1]};
    m23 += Lanes2{p[2], p[3]};
  }
  const double n = static_cast<double>(count);
  m01 /= Lanes2{n, n};
  m23 /= Lanes2{n, n};
  Lanes2 s01 = {0.0, 0.0}, s23 = {0.0, 0.0};  // stt, stx[0] | stx[1], stx[2]
  for (std::size_t k = 0; k < count; ++k) {
    const double* p = point(k);
    const Lanes2 d01 = Lanes2{p[0], p[1]} - m01;  // dt, x - xm
    const Lanes2 dt = {d01[0], d01[0]};
    s01 += dt * d01;
    s23 += dt * (Lanes2{p[2], p[3]} - m23);
  }
  const double tm = m01[0], stt = s01[0];
  const double xm[3] = {m01[1], m23[0], m23[1]}, stx[3] = {s01[1], s23[0], s23[1]};
  // Equal times (or one point): no velocity information, constant position.
  if (stt > 0.0) s.vel = Eigen::Vector3d(stx[0] / stt, stx[1] / stt, stx[2] / stt);
  const double h = at - tm;
  s.pos = Eigen::Vector3d(xm[0] + s.vel.x() * h, xm[1] + s.vel.y() * h, xm[2] + s.vel.z() * h);
  return s;
}

SegEnds seg_ends(const LocationBatch& in, const std::vector<std::size_t>& rows,
                 const LinkOptions& o);

/// Mean miss (mm) of the join a.end -> b.start (b after a) at both ends under constant
/// velocity, or a negative value if the gate max_jump_mm + max_speed * gap forbids it.
double join_miss(const SegEnds& a, const SegEnds& b, const LinkOptions& o);

/// Cubic Hermite interpolation between a's end and b's start at time t (ms).
Eigen::Vector3d bridge(const SegEnds& a, const SegEnds& b, double t);

/// Stage 2: chains of segments (indices into `ends`, segments ordered by start time),
/// from the forced links `next` (a stage-1 track's pieces; -1: none) and gated re-links.
std::vector<std::vector<std::size_t>> relink_chains(const std::vector<SegEnds>& ends,
                                                    std::vector<long> next, const LinkOptions& o,
                                                    LinkSummary& s);

/// Stage 3: exactly expected_tracers ids where possible (chains unchanged if the count
/// is unknown or already reached). Segments of each id in time order.
std::vector<std::vector<std::size_t>> merge_into_ids(std::vector<std::vector<std::size_t>> chains,
                                                     const std::vector<SegEnds>& ends,
                                                     const LinkOptions& o, LinkSummary& s);

}  // namespace peptflow::track::detail
