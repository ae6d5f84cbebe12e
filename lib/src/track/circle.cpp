// Circle and angular-speed fit for tracers on circular paths.
#include "peptflow/track/circle.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "peptflow/core/error.hpp"
#include "track/rows.hpp"

namespace peptflow::track {

double CircleFit::rpm() const noexcept {
  return omega_rad_per_ms * 60000.0 / (2.0 * std::numbers::pi);
}
double CircleFit::rpm_se() const noexcept {
  return omega_se_rad_per_ms * 60000.0 / (2.0 * std::numbers::pi);
}

CircleFit fit_circle(const LocationBatch& trajectory) {
  const std::size_t n = trajectory.size();
  if (n < 5)
    throw OptionError("trajectory", fmt::format("a circle fit needs at least 5 points, got {}", n));
  const std::vector<std::size_t> order = detail::time_order(trajectory);
  std::vector<Eigen::Vector3d> p(n);
  std::vector<double> t(n);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    p[k] = detail::position(trajectory, order[k]);
    t[k] = trajectory(order[k], LocationBatch::t);
    c += p[k];
  }
  c /= static_cast<double>(n);
  // Plane of best fit: the normal is the direction of least spread about the centroid.
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& q : p) cov.noalias() += (q - c) * (q - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  if (!(lambda[1] > 1e-12 * lambda[2]) || !(lambda[2] > 0.0))
    throw OptionError("trajectory", "the points are collinear or coincide: no circle to fit");
  Eigen::Vector3d normal = eig.eigenvectors().col(0);
  Eigen::Index big;
  normal.cwiseAbs().maxCoeff(&big);
  if (normal[big] < 0) normal = -normal;
  const Eigen::Vector3d u = eig.eigenvectors().col(2).normalized();
  const Eigen::Vector3d v = normal.cross(u);  // (u, v, normal) right-handed

  std::vector<Eigen::Vector2d> q(n);
  double plane_ss = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d d = p[k] - c;
    q[k] = {d.dot(u), d.dot(v)};
    plane_ss += d.dot(normal) * d.dot(normal);
  }
  // Algebraic (Kasa) fit: x^2 + y^2 + D x + E y + F = 0, linear least squares.
  Eigen::MatrixXd a(static_cast<Eigen::Index>(n), 3);
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    a(i, 0) = q[k].x();
    a(i, 1) = q[k].y();
    a(i, 2) = 1.0;
    rhs[i] = -q[k].squaredNorm();
  }
  const Eigen::Vector3d def = a.colPivHouseholderQr().solve(rhs);
  Eigen::Vector2d ctr(-0.5 * def[0], -0.5 * def[1]);
  double r2 = ctr.squaredNorm() - def[2];
  if (!(r2 > 0.0) || !std::isfinite(r2))
    throw OptionError("trajectory", "the points do not lie on a circle");
  double radius = std::sqrt(r2);
  // Gauss-Newton on the geometric distances |q - ctr| - radius (removes the Kasa bias).
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (const auto& x : q) {
      const Eigen::Vector2d d = x - ctr;
      const double dist = d.norm();
      if (dist == 0.0) continue;
      const Eigen::Vector3d j(-d.x() / dist, -d.y() / dist, -1.0);
      const double r = dist - radius;
      jtj.noalias() += j * j.transpose();
      jtr += j * r;
    }
    const Eigen::Vector3d step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) break;
    ctr += step.head<2>();
    radius += step[2];
    if (step.norm() < 1e-12 * (1.0 + radius)) break;
  }
  CircleFit fit;
  fit.centre = c + u * ctr.x() + v * ctr.y();
  fit.normal = normal;
  fit.radius_mm = radius;
  fit.points = n;
  fit.rms_plane_mm = std::sqrt(plane_ss / static_cast<double>(n));

  // Unwrapped phase (right-handed about the normal) against time: a straight line.
  std::vector<double> phi(n);
  double radial_ss = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d d = q[k] - ctr;
    radial_ss += (d.norm() - radius) * (d.norm() - radius);
    phi[k] = std::atan2(d.y(), d.x());
    if (k > 0) {
      double step = phi[k] - phi[k - 1];
      step -= 2.0 * std::numbers::pi * std::round(step / (2.0 * std::numbers::pi));
      phi[k] = phi[k - 1] + step;
    }
  }
  fit.rms_radial_mm = std::sqrt(radial_ss / static_cast<double>(n));
  double tm = 0.0, pm = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    tm += t[k];
    pm += phi[k];
  }
  tm /= static_cast<double>(n);
  pm /= static_cast<double>(n);
  double stt = 0.0, stp = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    stt += (t[k] - tm) * (t[k] - tm);
    stp += (t[k] - tm) * (phi[k] - pm);
  }
  if (!(stt > 0.0)) throw OptionError("trajectory", "all points have the same time");
  fit.omega_rad_per_ms = stp / stt;
  double ss = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = phi[k] - pm - fit.omega_rad_per_ms * (t[k] - tm);
    ss += r * r;
  }
  fit.rms_phase_rad = std::sqrt(ss / static_cast<double>(n));
  fit.omega_se_rad_per_ms = std::sqrt(ss / static_cast<double>(n - 2) / stt);
  return fit;
}

LocationBatch select_tracer(const LocationBatch& in, int tracer) {
  const ExtraColumn* col = in.find_extra("tracer");
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < in.size(); ++i)
    if (col ? col->values[i] == static_cast<double>(tracer) : tracer == 1) rows.push_back(i);
  return detail::take_rows(in, rows);
}

}  // namespace peptflow::track
