// peptflow/track/periodic.hpp - periodic boundaries of a DEM slice: unwrap before tracking.
//
// A DEM slice that is periodic along an axis writes each particle's coordinate wrapped into
// [lo, lo + period): a bead that crosses the boundary jumps by one period between two dump
// steps. Fed to the camera model and the tracker, the jump becomes a location averaged
// across the slice, a velocity window that spans the jump (an axial speed of a period per
// window) and, with a tight gate, a cut track. Unwrapping makes the path continuous; after
// tracking, the coordinate is wrapped back into the slice for binning, where only the
// position across the axis matters.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "peptflow/core/batch.hpp"

namespace peptflow::track {

/// Unwraps coordinate `axis` (0 = x, 1 = y, 2 = z) of a path in time order: where two
/// consecutive positions differ by more than half a period, the later ones are shifted by
/// whole periods to make the step the shortest one. `period` in the positions' unit, > 0.
/// Returns the number of jumps removed. A particle can only be followed across the boundary
/// if it moves less than half a period between two positions.
std::size_t unwrap_periodic(std::vector<Eigen::Vector3d>& path, int axis, double period);

/// Wraps coordinate `axis` of every row of `b` into [lo, lo + period) (velocities are kept).
void wrap_periodic(LocationBatch& b, int axis, double lo, double period);

}  // namespace peptflow::track
