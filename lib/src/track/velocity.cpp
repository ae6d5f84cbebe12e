// Velocities by sliding local polynomial least squares on the real sample times.
#include "peptflow/track/velocity.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "peptflow/core/error.hpp"
#include "track/rows.hpp"

namespace peptflow::track {

void VelocityOptions::validate() const {
  if (degree < 1 || degree > 3)
    throw OptionError("degree", fmt::format("must be 1, 2 or 3, got {}", degree));
  if (window_ms == 0.0) {
    if (window < 3 || window % 2 == 0)
      throw OptionError("window", fmt::format("must be odd and >= 3, got {}", window));
    // A fit over thousands of points averages the motion of whole circulations away:
    // every velocity would come out flattened, without an error.
    if (window > 1001)
      throw OptionError("window", fmt::format("{} points is more than 1001: a fit that wide "
                                              "flattens the velocities it should measure",
                                              window));
    if (window < degree + 2)
      throw OptionError("window", fmt::format("{} points cannot fit degree {} with a residual "
                                              "(need at least {})",
                                              window, degree, degree + 2));
  } else if (!(window_ms > 0.0) || !std::isfinite(window_ms)) {
    throw OptionError("window_ms",
                      fmt::format("must be 0 (use window) or > 0 ms, got {}", window_ms));
  } else if (window_ms > 10000.0) {
    throw OptionError("window_ms", fmt::format("{} ms is more than 10 s: a fit that long "
                                               "flattens the velocities it should measure",
                                               window_ms));
  }
  if (min_points != 0 && (min_points < degree + 2 || min_points % 2 == 0 || min_points > 1001))
    throw OptionError("min_points",
                      fmt::format("must be 0 or odd, >= degree + 2 = {} and <= 1001, got {}",
                                  degree + 2, min_points));
  if (!(max_gap_ms > 0.0) || !std::isfinite(max_gap_ms))
    throw OptionError("max_gap_ms",
                      fmt::format("must be a finite value > 0 ms, got {}", max_gap_ms));
}

std::string VelocitySummary::brief() const {
  return fmt::format(
      "velocity for {} of {} rows; {} pieces ({} too short, {} rows dropped), "
      "{} rows in windows that cannot carry the fit dropped{}",
      rows_with_velocity, input_rows, pieces, short_pieces, dropped_short_rows,
      dropped_singular_rows,
      widened_rows > 0
          ? fmt::format("; {} time windows widened to the minimum points (mean {:.1f} ms)",
                        widened_rows, widened_span_ms / static_cast<double>(widened_rows))
          : std::string());
}

namespace {

/// The window [lo, hi) of n points centred on i, shifted to stay inside [0, len).
void point_window(std::size_t i, std::size_t n, std::size_t len, std::size_t& lo, std::size_t& hi) {
  n = std::min(n, len);
  const std::size_t half = n / 2;
  lo = i >= half ? i - half : 0;
  lo = std::min(lo, len - n);
  hi = lo + n;
}

using Mat4 = Eigen::Matrix4d;
using Mat43 = Eigen::Matrix<double, 4, 3>;

/// One trajectory piece in contiguous arrays (time order).
struct Piece {
  std::vector<double> t, x, y, z, w;
};

/// True if A's reciprocal condition number (1-norm) is certainly far above the 1e-12 that
/// fit_velocity refuses, proven from the factorisation alone; false: ask LDLT::rcond().
/// For an SPD matrix, LDLT's largest-diagonal pivoting keeps |L_ij| <= 1, so for 4 x 4
/// ||L^-1||_1 <= 2^3 and ||A^-1||_1 <= 64 / min D. rcond() estimates ||A^-1||_1 from below,
/// so its value is at least the true rcond >= min D / (64 ||A||_1): where that bound is
/// >= 1e-9 (1000 times the threshold, for rounding) rcond() >= 1e-12 too and the decision is
/// the same without the estimate, which costs about a third of a fit.
bool surely_conditioned(const Mat4& a, const Eigen::LDLT<Mat4>& ldlt) {
  const double d_min = ldlt.vectorD().minCoeff();
  if (!(d_min > 0.0)) return false;
  const double l1 = a.cwiseAbs().colwise().sum().maxCoeff();
  return d_min >= 64e-9 * l1;
}

/// Velocity (mm/ms) at point i of `p` from the window [lo, hi); false if singular.
bool fit_velocity(const Piece& p, std::size_t i, std::size_t lo, std::size_t hi, int degree,
                  Eigen::Vector3d& vel) {
  const double ti = p.t[i];
  const double scale = std::max(ti - p.t[lo], p.t[hi - 1] - ti);
  if (!(scale > 0.0)) return false;
  const int m = degree + 1;
  // Normal equations in the scaled time tau = (t - t_i) / scale in [-1, 1]: for degree <= 3
  // the condition number stays below ~1e4, so LDLT of the (at most 4x4) system is accurate.
  // They are built from the power sums S_k = sum w tau^k (a Hankel matrix) and the
  // moments sum w tau^k x. Unused dimensions are padded with the identity.
  double pw[7] = {0, 0, 0, 0, 0, 0, 0};
  Mat43 b = Mat43::Zero();
  const double inv = 1.0 / scale;
  for (std::size_t k = lo; k < hi; ++k) {
    const double tau = (p.t[k] - ti) * inv;
    double tp = p.w[k];
    for (int e = 0; e <= 2 * degree; ++e) {
      pw[e] += tp;
      if (e < m) {
        b(e, 0) += tp * p.x[k];
        b(e, 1) += tp * p.y[k];
        b(e, 2) += tp * p.z[k];
      }
      tp *= tau;
    }
  }
  Mat4 a = Mat4::Identity();
  for (int r = 0; r < m; ++r)
    for (int c = 0; c < m; ++c) a(r, c) = pw[r + c];
  Eigen::LDLT<Mat4> ldlt(a);
  if (ldlt.info() != Eigen::Success) return false;
  if (!surely_conditioned(a, ldlt) && ldlt.rcond() < 1e-12) return false;
  const Mat43 coef = ldlt.solve(b);
  vel = coef.row(1).transpose() * inv;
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

  std::vector<Eigen::Vector3d> vel = detail::row_vector(in.size(), Eigen::Vector3d::Zero().eval());
  std::vector<char> has = detail::row_vector<char>(in.size(), 0);
  const std::size_t need = static_cast<std::size_t>(options.degree) + 2;
  for (const auto& [id, rows] : groups) {
    std::size_t p0 = 0;
    while (p0 < rows.size()) {
      std::size_t p1 = p0 + 1;
      while (p1 < rows.size() &&
             in(rows[p1], LocationBatch::t) - in(rows[p1 - 1], LocationBatch::t) <=
                 options.max_gap_ms)
        ++p1;
      ++s.pieces;
      const std::size_t len = p1 - p0;
      if (len < need) {
        ++s.short_pieces;
        s.dropped_short_rows += len;
        p0 = p1;
        continue;
      }
      Piece pc;
      for (auto* v : {&pc.t, &pc.x, &pc.y, &pc.z, &pc.w}) v->resize(len);
      for (std::size_t k = 0; k < len; ++k) {
        const std::size_t r = rows[p0 + k];
        pc.t[k] = in(r, LocationBatch::t);
        pc.x[k] = in(r, LocationBatch::x);
        pc.y[k] = in(r, LocationBatch::y);
        pc.z[k] = in(r, LocationBatch::z);
        const double e = in(r, LocationBatch::error);
        pc.w[k] = options.weight_by_error ? 1.0 / (e * e) : 1.0;
      }
      const double t_first = pc.t.front(), t_last = pc.t.back();
      std::size_t lo = 0, hi = 0;    // window [lo, hi) in the piece, sliding (times sorted)
      std::size_t tlo = 0, thi = 0;  // the time window's own sliding bounds
      const auto min_points = static_cast<std::size_t>(options.min_points);
      for (std::size_t i = 0; i < len; ++i) {
        if (options.window_ms == 0.0) {
          point_window(i, static_cast<std::size_t>(options.window), len, lo, hi);
        } else {
          // Shift the time window to stay inside the piece.
          const double w = options.window_ms;
          double a = pc.t[i] - 0.5 * w;
          if (a + w > t_last) a = t_last - w;
          if (a < t_first) a = t_first;
          const double b = a + w;
          while (tlo < len && pc.t[tlo] < a) ++tlo;
          thi = std::max(thi, tlo);
          while (thi < len && pc.t[thi] <= b) ++thi;
          lo = tlo;
          hi = thi;
          if (min_points > 0 && hi - lo < min_points && len >= need) {
            point_window(i, min_points, len, lo, hi);
            ++s.widened_rows;
            s.widened_span_ms += pc.t[hi - 1] - pc.t[lo];
          }
          if (hi - lo < need) {
            ++s.dropped_singular_rows;
            continue;
          }
        }
        Eigen::Vector3d v;
        if (fit_velocity(pc, i, lo, hi, options.degree, v)) {
          vel[rows[p0 + i]] = v;
          has[rows[p0 + i]] = 1;
        } else {
          ++s.dropped_singular_rows;
        }
      }
      p0 = p1;
    }
  }
  std::vector<std::size_t> keep;
  peptflow::detail::reserve_with_huge_pages(keep, in.size());
  for (std::size_t i = 0; i < in.size(); ++i)
    if (has[i]) keep.push_back(i);
  result.locations = detail::take_rows(in, keep, {"vx", "vy", "vz"});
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
