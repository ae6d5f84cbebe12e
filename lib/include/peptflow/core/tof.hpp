// peptflow/core/tof.hpp - time of flight: the column readers fill and the constants the
// reconstruction and the simulator share.
//
// A time-of-flight camera stamps each end of a LoR with its own time. pept's layout
// (pept.tracking.TimeOfFlight) is the columns t1, x1, y1, z1, x2, y2, z2, t2: t1 is the time
// of the photon that reached (x1, y1, z1), t2 that of the one that reached (x2, y2, z2).
// peptflow keeps t = t1 as the LoR's time and the difference tof_dt = t2 - t1 (ms) as an
// extra column. The annihilation point then lies at the distance
//   s1 = (L - c * tof_dt) / 2
// from the first endpoint (L the LoR's length, c the speed of light), pept's formula: a
// photon that arrives later (tof_dt > 0) travelled further, so the point is nearer end 1.
#pragma once

#include <string_view>

namespace peptflow {

/// Name of the extra column holding t2 - t1 (ms) of a time-of-flight LoR.
inline constexpr std::string_view kTofColumn = "tof_dt";
/// Speed of light in the camera's units: mm per ms (299,792,458 m/s).
inline constexpr double kLightMmPerMs = 299792458.0;
/// Milliseconds per picosecond.
inline constexpr double kMsPerPs = 1e-9;

}  // namespace peptflow
