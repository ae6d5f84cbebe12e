// Velocities by sliding local polynomial least squares on the real sample times.
#include "peptflow/track/velocity.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "peptflow/core/error.hpp"
#include "track/ldlt4.hpp"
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

/// A location's position (mm).
struct Xyz {
  double x, y, z;
};

/// A row's fit weight: 1 / error^2 when `weighted`, else 1; and its position.
inline double row_weight(const double* row, bool weighted) {
  if (!weighted) return 1.0;
  const double e = row[LocationBatch::error];
  return 1.0 / (e * e);
}
inline Xyz row_xyz(const double* row) {
  return {row[LocationBatch::x], row[LocationBatch::y], row[LocationBatch::z]};
}

/// A piece's points read in place: consecutive rows of the batch (one tracer in time order).
struct InPlace {
  const double* rows;  // the piece's first row
  bool weighted;
  const double* row(std::size_t k) const { return rows + k * LocationBatch::kCoreColumns; }
  double t(std::size_t k) const { return row(k)[LocationBatch::t]; }
  Xyz at(std::size_t k) const { return row_xyz(row(k)); }
  double w(std::size_t k) const { return row_weight(row(k), weighted); }
};

/// A piece's points read where they are through their row numbers (the rows of several
/// tracers interleave in time order): no copy of the piece.
struct Indexed {
  const double* data;       // the batch's rows
  const std::size_t* rows;  // the piece's row numbers
  bool weighted;
  const double* row(std::size_t k) const { return data + rows[k] * LocationBatch::kCoreColumns; }
  double t(std::size_t k) const { return row(k)[LocationBatch::t]; }
  Xyz at(std::size_t k) const { return row_xyz(row(k)); }
  double w(std::size_t k) const { return row_weight(row(k), weighted); }
};

/// The fit of a window that detail::Ldlt4 cannot prove well conditioned: Eigen's LDLT, its
/// rcond() estimate against the 1e-12 refusal threshold, and its solve (the same factors
/// as Ldlt4's, so the same velocity where both apply).
bool fit_with_eigen(const double (&a)[4][4], const double (&b)[4][3], double (&coef)[4][3]) {
  Mat4 am;
  Mat43 bm;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) am(r, c) = a[r][c];
    for (int c = 0; c < 3; ++c) bm(r, c) = b[r][c];
  }
  const Eigen::LDLT<Mat4> ldlt(am);
  if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12) return false;
  const Mat43 x = ldlt.solve(bm);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 3; ++c) coef[r][c] = x(r, c);
  return true;
}

/// True if A's reciprocal condition number (1-norm) is certainly far above the 1e-12 that
/// the fit refuses, proven from the factorisation alone (every pivot > 0). For an SPD
/// matrix, LDLT's largest-diagonal pivoting keeps |L_ij| <= 1, so for 4 x 4
/// ||L^-1||_1 <= 2^3 and ||A^-1||_1 <= 64 / min D. Eigen's rcond() estimates ||A^-1||_1
/// from below, so its value is at least the true rcond >= min D / (64 ||A||_1): where that
/// bound is >= 1e-9 (1000 times the threshold, for rounding) rcond() >= 1e-12 too and the
/// decision is rcond()'s without the estimate, which would cost more than the whole fit.
bool surely_conditioned(const double (&a)[4][4], const double (&d)[4]) {
  double d_min = d[0], l1 = 0.0;
  for (int k = 1; k < 4; ++k) d_min = std::min(d_min, d[k]);
  for (int c = 0; c < 4; ++c) {
    double col = 0.0;
    for (int r = 0; r < 4; ++r) col += std::abs(a[r][c]);
    l1 = std::max(l1, col);
  }
  return d_min >= 64e-9 * l1;
}

/// The power sums S_e = sum w tau^e (e <= 2D) and moments B_e = sum w tau^e (x, y, z)
/// (e <= D) of the window [lo, hi) around time ti, tau = (t - ti) * inv, each summed from
/// lo upwards.
template <int D, class Pts>
void window_sums(const Pts& p, double ti, double inv, std::size_t lo, std::size_t hi,
                 double (&pw)[2 * D + 1], double (&b)[4][3]) {
  for (std::size_t k = lo; k < hi; ++k) {
    const double tau = (p.t(k) - ti) * inv;
    const auto q = p.at(k);
    double tp = p.w(k);
    for (int e = 0; e <= 2 * D; ++e) {
      pw[e] += tp;
      if (e <= D) {
        b[e][0] += tp * q.x;
        b[e][1] += tp * q.y;
        b[e][2] += tp * q.z;
      }
      tp *= tau;
    }
  }
}

/// window_sums of two windows of n points at once, window j = [lo_j, lo_j + n) around ti_j
/// in lane j: per lane the same operations in the same order as window_sums, so the same
/// sums bit for bit, at half the instructions.
template <int D, class Pts>
void window_sums2(const Pts& p, const double (&ti)[2], const double (&inv)[2],
                  const std::size_t (&lo)[2], std::size_t n, double (&pw)[2][2 * D + 1],
                  double (&b)[2][4][3]) {
  detail::Lanes2 s[2 * D + 1] = {}, m[D + 1][3] = {};
  const detail::Lanes2 t0 = {ti[0], ti[1]}, scale = {inv[0], inv[1]};
  // Two passes: the power sums with the x moments, then the y and z moments, the scaled
  // times and weight powers computed again in the second (the same operations, so the same
  // values): each sum gets the same operations in the same order as in window_sums, and
  // neither pass needs more vector registers than SSE2 has.
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t k0 = lo[0] + k, k1 = lo[1] + k;
    const detail::Lanes2 tau = (detail::Lanes2{p.t(k0), p.t(k1)} - t0) * scale;
    const detail::Lanes2 x = {p.at(k0).x, p.at(k1).x};
    detail::Lanes2 tp = {p.w(k0), p.w(k1)};
    for (int e = 0; e <= 2 * D; ++e) {
      s[e] += tp;
      if (e <= D) m[e][0] += tp * x;
      tp *= tau;
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t k0 = lo[0] + k, k1 = lo[1] + k;
    const detail::Lanes2 tau = (detail::Lanes2{p.t(k0), p.t(k1)} - t0) * scale;
    const auto q0 = p.at(k0);
    const auto q1 = p.at(k1);
    const detail::Lanes2 y = {q0.y, q1.y}, z = {q0.z, q1.z};
    detail::Lanes2 tp = {p.w(k0), p.w(k1)};
    for (int e = 0; e <= D; ++e) {
      m[e][1] += tp * y;
      m[e][2] += tp * z;
      tp *= tau;
    }
  }
  for (int j = 0; j < 2; ++j) {
    for (int e = 0; e <= 2 * D; ++e) pw[j][e] = s[e][j];
    for (int e = 0; e <= D; ++e)
      for (int c = 0; c < 3; ++c) b[j][e][c] = m[e][c][j];
  }
}

/// The normal equations' matrix from the power sums: a Hankel matrix, the unused
/// dimensions padded with the identity.
template <int D>
void normal_matrix(const double (&pw)[2 * D + 1], double (&a)[4][4]) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a[r][c] = r == c ? 1.0 : 0.0;
  for (int r = 0; r <= D; ++r)
    for (int c = 0; c <= D; ++c) a[r][c] = pw[r + c];
}

/// The velocity (mm/ms) from a window's sums (window_sums) with a polynomial of degree D;
/// false if singular.
template <int D>
bool solve_velocity(const double (&pw)[2 * D + 1], const double (&b)[4][3], double inv,
                    Eigen::Vector3d& vel) {
  // Normal equations in the scaled time tau = (t - t_i) / scale in [-1, 1]: for degree <= 3
  // the condition number stays below ~1e4, so LDLT of the (at most 4x4) system is accurate.
  // They are built from the power sums (normal_matrix) and the moments.
  double a[4][4];
  normal_matrix<D>(pw, a);
  detail::Ldlt4 f;
  double coef[4][3];
  if (f.factor(a) && surely_conditioned(a, {f.d(0), f.d(1), f.d(2), f.d(3)})) {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 3; ++c) coef[r][c] = b[r][c];
    f.solve(coef);
  } else if (!fit_with_eigen(a, b, coef)) {
    return false;
  }
  vel = Eigen::Vector3d(coef[1][0] * inv, coef[1][1] * inv, coef[1][2] * inv);
  return vel.allFinite();
}

/// solve_velocity of two windows (ok[j]: window j has a velocity): both factorised and
/// solved at once in the lanes of detail::Ldlt4x2 where they take the same path and both
/// are surely conditioned (then Ldlt4's bits in each lane), else each alone.
template <int D>
void solve_velocity2(const double (&pw)[2][2 * D + 1], const double (&b)[2][4][3],
                     const double (&inv)[2], Eigen::Vector3d (&vel)[2], bool (&ok)[2]) {
  double a[2][4][4];
  normal_matrix<D>(pw[0], a[0]);
  normal_matrix<D>(pw[1], a[1]);
  detail::Ldlt4x2 f;
  bool positive[2];
  if (f.factor(a, positive) && positive[0] && positive[1]) {
    double d[2][4];
    for (int k = 0; k < 4; ++k) {
      d[0][k] = f.d(k)[0];
      d[1][k] = f.d(k)[1];
    }
    double coef[2][4][3];
    std::copy(&b[0][0][0], &b[0][0][0] + 24, &coef[0][0][0]);
    if (surely_conditioned(a[0], d[0]) && surely_conditioned(a[1], d[1]) && f.solve(coef)) {
      for (int j = 0; j < 2; ++j) {
        vel[j] =
            Eigen::Vector3d(coef[j][1][0] * inv[j], coef[j][1][1] * inv[j], coef[j][1][2] * inv[j]);
        ok[j] = vel[j].allFinite();
      }
      return;
    }
  }
  for (int j = 0; j < 2; ++j) ok[j] = solve_velocity<D>(pw[j], b[j], inv[j], vel[j]);
}

/// A window [lo, hi) around point i and its time scale: the larger distance in time from
/// t_i to the window's ends (the window is unusable unless > 0).
struct Window {
  std::size_t i, lo, hi;
  double ti, inv;
  bool usable;
};

template <class Pts>
Window make_window(const Pts& p, std::size_t i, std::size_t lo, std::size_t hi) {
  const double ti = p.t(i);
  const double scale = std::max(ti - p.t(lo), p.t(hi - 1) - ti);
  return {i, lo, hi, ti, 1.0 / scale, scale > 0.0};
}

/// Velocity at point i of the piece `p` (InPlace or Indexed) from the window [lo, hi)
/// with a polynomial of degree D; false if singular.
template <int D, class Pts>
bool fit_velocity(const Pts& p, const Window& w, Eigen::Vector3d& vel) {
  if (!w.usable) return false;
  double pw[2 * D + 1] = {};
  double b[4][3] = {};
  window_sums<D>(p, w.ti, w.inv, w.lo, w.hi, pw, b);
  return solve_velocity<D>(pw, b, w.inv, vel);
}

/// Velocities per input row (valid where `has`).
struct RowVelocities {
  std::vector<double> vx, vy, vz;
  std::vector<char> has;
  void set(std::size_t r, const Eigen::Vector3d& vel) {
    vx[r] = vel.x();
    vy[r] = vel.y();
    vz[r] = vel.z();
    has[r] = 1;
  }
};

/// The fit windows of a piece's points in order: fixed point counts, or time windows that
/// slide with the points (their own bounds only move forward).
template <class Pts>
class Windows {
 public:
  Windows(const Pts& p, std::size_t len, const VelocityOptions& options)
      : p_(p),
        len_(len),
        o_(options),
        need_(static_cast<std::size_t>(options.degree) + 2),
        t_first_(p.t(0)),
        t_last_(p.t(len - 1)) {}

  /// The window of point i (called for i = 0, 1, ... in order); false if it holds too
  /// few points for a fit (counted in `s`).
  bool next(std::size_t i, VelocitySummary& s, Window& w) {
    std::size_t lo = 0, hi = 0;
    if (o_.window_ms == 0.0) {
      point_window(i, static_cast<std::size_t>(o_.window), len_, lo, hi);
    } else {
      // Shift the time window to stay inside the piece.
      const double width = o_.window_ms;
      double a = p_.t(i) - 0.5 * width;
      if (a + width > t_last_) a = t_last_ - width;
      if (a < t_first_) a = t_first_;
      const double b = a + width;
      while (tlo_ < len_ && p_.t(tlo_) < a) ++tlo_;
      thi_ = std::max(thi_, tlo_);
      while (thi_ < len_ && p_.t(thi_) <= b) ++thi_;
      lo = tlo_;
      hi = thi_;
      const auto min_points = static_cast<std::size_t>(o_.min_points);
      if (min_points > 0 && hi - lo < min_points && len_ >= need_) {
        point_window(i, min_points, len_, lo, hi);
        ++s.widened_rows;
        s.widened_span_ms += p_.t(hi - 1) - p_.t(lo);
      }
      if (hi - lo < need_) {
        ++s.dropped_singular_rows;
        return false;
      }
    }
    w = make_window(p_, i, lo, hi);
    return true;
  }

 private:
  const Pts& p_;
  std::size_t len_;
  const VelocityOptions& o_;
  std::size_t need_;
  double t_first_, t_last_;
  std::size_t tlo_ = 0, thi_ = 0;  // the time window's sliding bounds
};

/// Fits every point of one piece (`len` points `p`; point k is row row_of(k)) into `v`:
/// two consecutive points' windows of equal length at once (window_sums2), others alone.
template <int D, class Pts, class RowOf>
void fit_piece(const Pts& p, std::size_t len, RowOf row_of, const VelocityOptions& options,
               VelocitySummary& s, RowVelocities& v) {
  Windows<Pts> windows(p, len, options);
  const auto fit_one = [&](const Window& w) {
    Eigen::Vector3d vel;
    if (fit_velocity<D>(p, w, vel))
      v.set(row_of(w.i), vel);
    else
      ++s.dropped_singular_rows;
  };
  for (std::size_t i = 0; i < len; i += 2) {
    Window w[2];
    const bool ok0 = windows.next(i, s, w[0]);
    const bool ok1 = i + 1 < len && windows.next(i + 1, s, w[1]);
    if (ok0 && ok1 && w[0].usable && w[1].usable && w[0].hi - w[0].lo == w[1].hi - w[1].lo) {
      double pw[2][2 * D + 1], b[2][4][3] = {};
      window_sums2<D>(p, {w[0].ti, w[1].ti}, {w[0].inv, w[1].inv}, {w[0].lo, w[1].lo},
                      w[0].hi - w[0].lo, pw, b);
      Eigen::Vector3d vel[2];
      bool ok[2];
      solve_velocity2<D>(pw, b, {w[0].inv, w[1].inv}, vel, ok);
      for (int j = 0; j < 2; ++j) {
        if (ok[j])
          v.set(row_of(w[j].i), vel[j]);
        else
          ++s.dropped_singular_rows;
      }
    } else {
      if (ok0) fit_one(w[0]);
      if (ok1) fit_one(w[1]);
    }
  }
}

template <class Pts, class RowOf>
void fit_piece(const Pts& p, std::size_t len, RowOf row_of, const VelocityOptions& options,
               VelocitySummary& s, RowVelocities& v) {
  if (options.degree == 1)
    fit_piece<1>(p, len, row_of, options, s, v);
  else if (options.degree == 2)
    fit_piece<2>(p, len, row_of, options, s, v);
  else
    fit_piece<3>(p, len, row_of, options, s, v);
}

/// The rows of `in` grouped by the `tracer` column: groups in ascending tracer value, the
/// rows of each in time order; group g is rows[starts[g] .. starts[g + 1]). `rows` stays
/// empty when it would be the identity (one group, rows in time order).
struct Groups {
  std::vector<std::size_t> rows, starts;
  std::size_t operator[](std::size_t k) const { return rows.empty() ? k : rows[k]; }
};

/// The group numbers of tracer values: by first appearance, matched as a std::map of
/// groups matches them, with the last few values found kept beside it (rows of several
/// tracers alternate: a value equal (==) to a cached one is that map entry's).
class GroupNumbers {
 public:
  std::size_t operator()(double v) {
    for (const auto& [value, g] : recent_)
      if (v == value) return g;
    const auto [it, added] = first_seen_.try_emplace(v, count_.size());
    if (added) count_.push_back(0);
    recent_[next_] = {v, it->second};
    next_ = (next_ + 1) % kRecent;
    return it->second;
  }
  const std::map<double, std::size_t>& first_seen() const { return first_seen_; }
  std::vector<std::size_t>& count() { return count_; }

 private:
  std::map<double, std::size_t> first_seen_;
  std::vector<std::size_t> count_;
  static constexpr std::size_t kRecent = 4;
  static constexpr double kEmpty = std::numeric_limits<double>::quiet_NaN();  // equals nothing
  std::pair<double, std::size_t> recent_[kRecent] = {
      {kEmpty, 0}, {kEmpty, 0}, {kEmpty, 0}, {kEmpty, 0}};
  std::size_t next_ = 0;
};

Groups tracer_groups(const LocationBatch& in) {
  Groups out;
  detail::TimeOrder order(in);
  out.starts = {0, order.size()};
  const ExtraColumn* tracer = in.find_extra("tracer");
  // One tracer (every value equal to the first): one group, nothing to number.
  bool one = true;
  if (tracer)
    for (double v : tracer->values) one = one && v == tracer->values.front();
  GroupNumbers number;
  std::vector<std::size_t>& count = number.count();
  if (tracer && order.size() > 0 && !one)
    for (std::size_t k = 0; k < order.size(); ++k) ++count[number(tracer->values[order[k]])];
  if (count.size() <= 1) {
    out.rows = order.release();
    return out;
  }
  // Groups in ascending value (the map's order), each row after the earlier ones of its
  // group: numbered again on the second pass, the same values give the same groups.
  std::vector<std::size_t> next(count.size());  // where each group's next row goes
  out.starts.clear();
  std::size_t at = 0;
  for (const auto& [value, g] : number.first_seen()) {
    out.starts.push_back(at);
    next[g] = at;
    at += count[g];
  }
  out.starts.push_back(at);
  out.rows = detail::row_vector<std::size_t>(order.size(), 0);
  for (std::size_t k = 0; k < order.size(); ++k)
    out.rows[next[number(tracer->values[order[k]])]++] = order[k];
  return out;
}

/// The velocity of every row of `in` that gets one (options validated).
RowVelocities fit_rows(const LocationBatch& in, const VelocityOptions& options,
                       VelocitySummary& s) {
  s.input_rows = in.size();
  if (options.weight_by_error)
    for (std::size_t i = 0; i < in.size(); ++i)
      if (!(in(i, LocationBatch::error) > 0.0))
        throw OptionError("weight_by_error",
                          fmt::format("row {} has error {} mm: weights 1/error^2 need error > 0", i,
                                      in(i, LocationBatch::error)));
  const Groups rows = tracer_groups(in);
  RowVelocities v;
  for (auto* c : {&v.vx, &v.vy, &v.vz}) *c = detail::row_vector(in.size(), 0.0);
  v.has = detail::row_vector<char>(in.size(), 0);
  const std::size_t need = static_cast<std::size_t>(options.degree) + 2;
  for (std::size_t g = 0; g + 1 < rows.starts.size(); ++g) {
    std::size_t p0 = rows.starts[g];
    const std::size_t end = rows.starts[g + 1];
    while (p0 < end) {
      std::size_t p1 = p0 + 1;
      while (p1 < end && in(rows[p1], LocationBatch::t) - in(rows[p1 - 1], LocationBatch::t) <=
                             options.max_gap_ms)
        ++p1;
      ++s.pieces;
      const std::size_t len = p1 - p0;
      if (len < need) {
        ++s.short_pieces;
        s.dropped_short_rows += len;
      } else if (rows.rows.empty()) {
        // Consecutive rows: the fit reads them where they are.
        const InPlace p{in.data() + p0 * LocationBatch::kCoreColumns, options.weight_by_error};
        fit_piece(
            p, len, [p0](std::size_t k) { return p0 + k; }, options, s, v);
      } else {
        const std::size_t* at = rows.rows.data() + p0;
        const Indexed p{in.data(), at, options.weight_by_error};
        fit_piece(
            p, len, [at](std::size_t k) { return at[k]; }, options, s, v);
      }
      p0 = p1;
    }
  }
  return v;
}

}  // namespace

VelocityResult compute_velocities(const LocationBatch& in, const VelocityOptions& options) {
  options.validate();
  VelocityResult result;
  RowVelocities v = fit_rows(in, options, result.summary);
  std::vector<std::size_t> keep;
  peptflow::detail::reserve_with_huge_pages(keep, in.size());
  for (std::size_t i = 0; i < in.size(); ++i)
    if (v.has[i]) keep.push_back(i);
  result.locations = detail::take_rows(in, keep, {"vx", "vy", "vz"});
  LocationBatch& out = result.locations;
  const std::size_t cx = out.add_extra("vx"), cy = out.add_extra("vy"), cz = out.add_extra("vz");
  for (std::size_t k = 0; k < keep.size(); ++k) {
    out.extras()[cx].values[k] = v.vx[keep[k]];
    out.extras()[cy].values[k] = v.vy[keep[k]];
    out.extras()[cz].values[k] = v.vz[keep[k]];
  }
  result.summary.rows_with_velocity = keep.size();
  return result;
}

VelocitySummary detail::add_velocities(LocationBatch& b, const VelocityOptions& options) {
  options.validate();
  VelocitySummary s;
  RowVelocities v = fit_rows(b, options, s);
  detail::set_column(b, "vx", std::move(v.vx));
  detail::set_column(b, "vy", std::move(v.vy));
  detail::set_column(b, "vz", std::move(v.vz));
  // Rows without a velocity leave; the others close up in order.
  s.rows_with_velocity =
      detail::keep_rows_in_place(b, [&](std::size_t i) { return v.has[i] != 0; });
  return s;
}

}  // namespace peptflow::track
