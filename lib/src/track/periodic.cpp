// Unwrapping and wrapping of coordinates along a periodic axis.
#include "peptflow/track/periodic.hpp"

#include <fmt/format.h>

#include <cmath>

#include "peptflow/core/error.hpp"

namespace peptflow::track {

namespace {
void check(int axis, double period) {
  if (axis < 0 || axis > 2)
    throw OptionError("axis", fmt::format("must be 0, 1 or 2, got {}", axis));
  if (!(period > 0.0) || !std::isfinite(period))
    throw OptionError("period", fmt::format("must be a finite value > 0, got {}", period));
}
}  // namespace

std::size_t unwrap_periodic(std::vector<Eigen::Vector3d>& path, int axis, double period) {
  check(axis, period);
  std::size_t jumps = 0;
  double shift = 0.0, prev_raw = 0.0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const double raw = path[i][axis];
    if (i > 0) {
      const double k = std::round((raw - prev_raw) / period);
      if (k != 0.0) {
        shift -= k * period;
        ++jumps;
      }
    }
    prev_raw = raw;
    path[i][axis] = raw + shift;
  }
  return jumps;
}

void wrap_periodic(LocationBatch& b, int axis, double lo, double period) {
  check(axis, period);
  const std::size_t c = static_cast<std::size_t>(1 + axis);
  for (std::size_t i = 0; i < b.size(); ++i) {
    double v = lo + std::fmod(b(i, c) - lo, period);
    if (v < lo) v += period;
    if (v >= lo + period) v -= period;
    b(i, c) = v;
  }
}

}  // namespace peptflow::track
