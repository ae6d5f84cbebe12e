#include "peptflow/reconstruct/cutpoints.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace peptflow::reconstruct {

ClosestApproach closest_approach(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                                 const Eigen::Vector3d& b1, const Eigen::Vector3d& b2) noexcept {
  const Eigen::Vector3d u = (a2 - a1).normalized();
  const Eigen::Vector3d v = (b2 - b1).normalized();
  const Eigen::Vector3d w = a1 - b1;
  const Eigen::Vector3d n = u.cross(v);
  const double s2 = n.squaredNorm();  // sin^2 of the angle; = 1 - (u.v)^2 but accurate
  ClosestApproach r;
  r.sin_angle = std::sqrt(s2);
  if (r.sin_angle < 1e-9) {
    // Parallel: the foot of a1 on line b is as close as any point.
    const Eigen::Vector3d foot = b1 + v * v.dot(w);
    r.parallel = true;
    r.midpoint = 0.5 * (a1 + foot);
    r.distance = (a1 - foot).norm();
    return r;
  }
  // Minimise |w + s u - t v|^2: s = (b e - d) / s2, t = (e - b d) / s2 with b = u.v,
  // d = u.w, e = v.w.
  const double b = u.dot(v), d = u.dot(w), e = v.dot(w);
  const double s = (b * e - d) / s2;
  const double t = (e - b * d) / s2;
  const Eigen::Vector3d pa = a1 + s * u;
  const Eigen::Vector3d pb = b1 + t * v;
  r.midpoint = 0.5 * (pa + pb);
  r.distance = std::abs(w.dot(n)) / r.sin_angle;
  return r;
}

}  // namespace peptflow::reconstruct
