// Velocities by sliding local polynomial least squares on the real sample times.
#include "peptflow/track/velocity.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include <fmt/format.h>

#include "peptflow/core/error.hpp"
#include "track/rows.hpp"

namespace peptflow::track {

void VelocityOptions::validate() const {
  if (degree < 1 || degree > 3)
    throw OptionError("degree", fmt::format("must be 1, 2 or 3, got {}", degree));
  if (window_ms == 0.0) {
    if (window < 3 || window % 2 == 0)
      throw OptionError("window", fmt::format("must be odd and >= 3, got {}", window));
    if (window < degree + 2)
      throw OptionError("window", fmt::format("{} points cannot fit degree {} with a residual "
                                              "(need at least {})", window, degree, degree + 2));
  } else if (!(window_ms > 0.0) || !std::isfinite(window_ms)) {
    throw OptionError("window_ms", fmt::format("must be 0 (use window) or > 0 ms, got {}", window_ms));
  }
  if (!(max_gap_ms > 0.0) || !std::isfinite(max_gap_ms))
    throw OptionError("max_gap_ms", fmt::format("must be a finite value > 0 ms, got {}", max_gap_ms));
}

std::string VelocitySummary::brief() const {
  return fmt::format("velocity for {} of {} rows; {} pieces ({} too short, {} rows dropped), "
                     "{} rows in windows that cannot carry the fit dropped",
                     rows_with_velocity, input_rows, pieces, short_pieces, dropped_short_rows,
                     dropped_singular_rows);
}

namespace {

using Mat4 = Eigen::Matrix4d;
using Mat43 = Eigen::Matrix<double, 4, 3>;

/// Velocity (mm/ms) at row `rows[i]` from the window rows[lo, hi); false if singular.
bool fit_velocity(const LocationBatch& in, const std::vector<std::size_t>& rows, std::size_t i,
                  std::size_t lo, std::size_t hi, int degree, bool weighted,
                  Eigen::Vector3d& vel) {
  const double ti = in(rows[i], LocationBatch::t);
  double scale = 0.0;
  for (std::size_t k = lo; k < hi; ++k) scale = std::max(scale, std::abs(in(rows[k], LocationBatch::t) - ti));
  if (!(scale > 0.0)) return false;
  const int m = degree + 1;
  // Normal equations in the scaled time tau = (t - t_i) / scale in [-1, 1]: for degree <= 3
  // the condition number stays below ~1e4, so Cholesky of the 4x4 system is accurate.
  // Unused dimensions are padded with the identity (their coefficients come out 0).
  Mat4 a = Mat4::Zero();
  Mat43 b = Mat43::Zero();
  for (std::size_t k = lo; k < hi; ++k) {
    const std::size_t r = rows[k];
    const double tau = (in(r, LocationBatch::t) - ti) / scale;
    double w = 1.0;
    if (weighted) {
      const double e = in(r, LocationBatch::error);
      w = 1.0 / (e * e);
    }
    Eigen::Vector4d phi(1.0, tau, tau * tau, tau * tau * tau);
    for (int c = m; c < 4; ++c) phi[c] = 0.0;
    a.noalias() += w * phi * phi.transpose();
    b.noalias() += w * phi * Eigen::RowVector3d(in(r, LocationBatch::x), in(r, LocationBatch::y),
                                                in(r, LocationBatch::z));
  }
  for (int c = m; c < 4; ++c) a(c, c) = 1.0;
  Eigen::LDLT<Mat4> ldlt(a);
  if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12) return false;
  const Mat43 coef = ldlt.solve(b);
  vel = coef.row(1).transpose() / scale;
  return vel.allFinite();
}

}  // namespace

VelocityResult compute_velocities(const LocationBatch& in, const VelocityOptions& options) {
  options.validate();
  VelocityResult result;
  VelocitySummary& s = result.summary;
  s.input_rows = in.size();
  const ExtraColumn* tracer = in.find_extra("tracer");
  if (options.weight_by_error)
    for (std::size_t i = 0; i < in.size(); ++i)
      if (!(in(i, LocationBatch::error) > 0.0))
        throw OptionError("weight_by_error",
                          fmt::format("row {} has error {} mm: weights 1/error^2 need error > 0", i,
                                      in(i, LocationBatch::error)));

  // Group rows by tracer, each in time order.
  const std::vector<std::size_t> order = detail::time_order(in);
  std::map<double, std::vector<std::size_t>> groups;
  for (std::size_t r : order) groups[tracer ? tracer->values[r] : 1.0].push_back(r);

  std::vector<Eigen::Vector3d> vel(in.size(), Eigen::Vector3d::Zero());
  std::vector<char> has(in.size(), 0);
  const std::size_t need = static_cast<std::size_t>(options.degree) + 2;
  for (const auto& [id, rows] : groups) {
    std::size_t p0 = 0;
    while (p0 < rows.size()) {
      std::size_t p1 = p0 + 1;
      while (p1 < rows.size() &&
             in(rows[p1], LocationBatch::t) - in(rows[p1 - 1], LocationBatch::t) <= options.max_gap_ms)
        ++p1;
      ++s.pieces;
      const std::size_t len = p1 - p0;
      if (len < need) {
        ++s.short_pieces;
        s.dropped_short_rows += len;
        p0 = p1;
        continue;
      }
      const double t_first = in(rows[p0], LocationBatch::t), t_last = in(rows[p1 - 1], LocationBatch::t);
      std::size_t lo = p0, hi = p0;  // window [lo, hi), sliding (times are sorted)
      for (std::size_t i = p0; i < p1; ++i) {
        if (options.window_ms == 0.0) {
          const std::size_t n = std::min(static_cast<std::size_t>(options.window), len);
          const std::size_t half = n / 2;
          lo = i - p0 >= half ? i - half : p0;
          lo = std::min(lo, p1 - n);
          hi = lo + n;
        } else {
          // Shift the time window to stay inside the piece.
          const double w = options.window_ms;
          double a = in(rows[i], LocationBatch::t) - 0.5 * w;
          if (a + w > t_last) a = t_last - w;
          if (a < t_first) a = t_first;
          const double b = a + w;
          while (lo < p1 && in(rows[lo], LocationBatch::t) < a) ++lo;
          hi = std::max(hi, lo);
          while (hi < p1 && in(rows[hi], LocationBatch::t) <= b) ++hi;
          if (hi - lo < need) {
            ++s.dropped_singular_rows;
            continue;
          }
        }
        Eigen::Vector3d v;
        if (fit_velocity(in, rows, i, lo, hi, options.degree, options.weight_by_error, v)) {
          vel[rows[i]] = v;
          has[rows[i]] = 1;
        } else {
          ++s.dropped_singular_rows;
        }
      }
      p0 = p1;
    }
  }
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < in.size(); ++i)
    if (has[i]) keep.push_back(i);
  result.locations = detail::take_rows(in, keep);
  LocationBatch& out = result.locations;
  const std::size_t cx = out.add_extra("vx"), cy = out.add_extra("vy"), cz = out.add_extra("vz");
  for (std::size_t k = 0; k < keep.size(); ++k) {
    out.extras()[cx].values[k] = vel[keep[k]].x();
    out.extras()[cy].values[k] = vel[keep[k]].y();
    out.extras()[cz].values[k] = vel[keep[k]].z();
  }
  s.rows_with_velocity = keep.size();
  return result;
}

}  // namespace peptflow::track
