// The Birmingham method with time of flight: each line also says where along it the
// tracer was.
//
// A LoR's time difference tof_dt = t2 - t1 puts the annihilation at its ToF point
//   q = p1 + d (L - c tof_dt) / 2        (d the unit direction, L the length; core/tof.hpp)
// known along the line to sigma_s = c sigma_t / 2, sigma_t = tof_fwhm_ps / 2.3548 the
// standard deviation of the time difference. Across the line the position is known to the
// camera's blur sigma_p (per axis). The least-squares point of a sample then minimises
//   sum_i |(I - d_i d_i^T)(x - q_i)|^2 + w (d_i . (x - q_i))^2,   w = sigma_p^2 / sigma_s^2,
// each term in units of sigma_p^2: its normal matrix is sum_i (I - (1 - w) d_i d_i^T). With
// w = 0 it is the classic fit. A line's squared distance D_i^2 is the bracket; the sample
// is trimmed by D^2 with pept's rule (drop lines beyond drop_factor x RMS until fopt of
// them are left), and Method::robust refines the point by Tukey-biweight IRLS on D.
//
// sigma_p is BirminghamOptions::robust_sigma_mm when set, otherwise estimated per sample
// from the classic fit (no time of flight) of the same lines: its lines are the closest
// fopt of the sample, whose mean squared distance for a 2-D Gaussian blur is
// 2 sigma_p^2 (1 - q (1 - f) / f), q = -ln(1 - f), f = fopt (the truncated exponential).
//
// A line whose ToF point lies further than 6 sigma_s beyond either end of the line (a time
// difference the camera cannot have recorded for a source between its detectors) is used
// without its time (w = 0 for it) and counted.
//
// Scalar code: the classic kernel (kernel.cpp) is not touched, so LoRs without time of
// flight are reconstructed bit for bit as before.
#include "peptflow/core/tof.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "peptflow/reconstruct/birmingham.hpp"
#include "tukey.hpp"

namespace peptflow::reconstruct {

namespace {

/// Median of the radius of a 2-D standard Gaussian: sqrt(2 ln 2).
constexpr double kRayleighMedian = 1.1774100225154747;
/// Standard deviation of a Gaussian of full width at half maximum 1.
constexpr double kSigmaPerFwhm = 0.42466090014400953;
/// ToF points further than this many sigma_s beyond an end of their line are not used.
constexpr double kTofOutsideSigmas = 6.0;

/// A line in the workspace: kLineDoubles doubles, ToF point q (or the midpoint when its
/// time is not used; centred), unit direction d, time t, 1 if the ToF point is used.
constexpr std::size_t kLineDoubles = 8;
struct Line {
  const double* v;
  Eigen::Map<const Eigen::Vector3d> q() const { return Eigen::Map<const Eigen::Vector3d>(v); }
  Eigen::Map<const Eigen::Vector3d> d() const { return Eigen::Map<const Eigen::Vector3d>(v + 3); }
  double t() const { return v[6]; }
  bool tof() const { return v[7] != 0.0; }
};

/// The per-sample state: lines, weights (0/1 trimming mask or Tukey weights), distances.
struct Fit {
  const std::vector<double>& store;
  std::size_t n;
  std::vector<double>& m;
  std::vector<double>& dev;  // D^2 of each line to x
  double w = 0;              // sigma_p^2 / sigma_s^2 for lines with a plausible ToF point
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();

  Line line(std::size_t i) const { return Line{store.data() + kLineDoubles * i}; }
  double along_weight(const Line& l) const { return l.tof() ? w : 0.0; }

  /// Solves the weighted normal equations; false if they are singular or not finite.
  bool solve() {
    A.setZero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      if (m[i] == 0.0) continue;
      const Line l = line(i);
      const Eigen::Matrix3d Mi =
          Eigen::Matrix3d::Identity() - (1.0 - along_weight(l)) * (l.d() * l.d().transpose());
      A += m[i] * Mi;
      b += m[i] * (Mi * l.q());
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    if (ldlt.info() != Eigen::Success) return false;
    const Eigen::Vector3d y = ldlt.solve(b);
    if (!y.allFinite()) return false;
    x = y;
    return true;
  }

  /// D^2 of every line to x.
  void distances() {
    for (std::size_t i = 0; i < n; ++i) {
      const Line l = line(i);
      const Eigen::Vector3d r = x - l.q();
      const double s = l.d().dot(r);
      const double perp2 = std::max(0.0, r.squaredNorm() - s * s);
      dev[i] = perp2 + along_weight(l) * s * s;
    }
  }

  /// The perpendicular part of D^2 of line i (the classic distance).
  double perpendicular2(std::size_t i) const {
    const Line l = line(i);
    const Eigen::Vector3d r = x - l.q();
    const double s = l.d().dot(r);
    return std::max(0.0, r.squaredNorm() - s * s);
  }

  /// Marks the `keep` lines of smallest D^2 (the lowest index first among equals).
  void keep_smallest(std::size_t keep, std::vector<double>& scratch) {
    scratch.assign(dev.begin(), dev.end());
    std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(keep - 1),
                     scratch.end());
    const double v = scratch[keep - 1];
    std::size_t below = 0;
    for (double d : dev) below += d < v ? 1 : 0;
    std::size_t ties = keep - below;
    for (std::size_t i = 0; i < dev.size(); ++i) {
      bool in = dev[i] < v;
      if (dev[i] == v && ties > 0) {
        in = true;
        --ties;
      }
      m[i] = in ? 1.0 : 0.0;
    }
  }

  /// pept's trimming from every line down to nfin lines. False if a solve broke down.
  bool trim(std::size_t nfin, double factor2, std::size_t& iterations,
            std::vector<double>& scratch) {
    std::fill(m.begin(), m.end(), 1.0);
    std::size_t used = n;
    for (;;) {
      ++iterations;
      if (!solve()) return false;
      distances();
      double err2 = 0;
      for (std::size_t i = 0; i < n; ++i) err2 += m[i] * dev[i];
      err2 /= static_cast<double>(used);
      if (used == nfin) return true;
      const double thr2 = factor2 * err2;
      std::size_t selected = 0;
      for (double d : dev) selected += d <= thr2 ? 1 : 0;
      std::size_t keep = 0;
      if (selected < nfin)
        keep = nfin;
      else if (selected >= used)
        keep = used - 1;
      if (keep > 0) {
        keep_smallest(keep, scratch);
        used = keep;
      } else {
        for (std::size_t i = 0; i < n; ++i) m[i] = dev[i] <= thr2 ? 1.0 : 0.0;
        used = selected;
      }
    }
  }

  /// Median of D^2 over the lines in use (m > 0).
  double median_dev(std::vector<double>& scratch) const {
    scratch.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (m[i] > 0.0) scratch.push_back(dev[i]);
    if (scratch.empty()) return 0.0;
    const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>((scratch.size() - 1) / 2);
    std::nth_element(scratch.begin(), mid, scratch.end());
    return *mid;
  }

  /// Tukey weights of every line at x for the cut D^2 < cut2 (distances updated).
  void weigh(double cut2) {
    distances();
    for (std::size_t i = 0; i < n; ++i) {
      const double u = dev[i] / cut2;
      m[i] = u < 1.0 ? (1.0 - u) * (1.0 - u) : 0.0;
    }
  }

  /// The estimated variance of the Tukey point with the cut D^2 < cut2 at x: the trace of
  /// the sandwich covariance A^-1 B A^-1, with g_i = M_i (x - q_i) (half the gradient of
  /// D_i^2), t_i = 1 - D_i^2 / cut2, A = sum t^2 M_i - (4 t / cut2) g_i g_i^T and
  /// B = sum t^4 g_i g_i^T over the lines with D_i^2 < cut2 (kernel_passes.hpp's
  /// tukey_sandwich for the classic fit). Infinity when A is not positive definite.
  double sandwich_trace(double cut2) const {
    Eigen::Matrix3d Aj = Eigen::Matrix3d::Zero(), B = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const Line l = line(i);
      const Eigen::Matrix3d Mi =
          Eigen::Matrix3d::Identity() - (1.0 - along_weight(l)) * (l.d() * l.d().transpose());
      const Eigen::Vector3d g = Mi * (x - l.q());
      const double u = (x - l.q()).dot(g) / cut2;
      if (!(u < 1.0)) continue;
      const double t = 1.0 - u;
      Aj += t * t * Mi - (4.0 * t / cut2) * (g * g.transpose());
      B += t * t * t * t * (g * g.transpose());
    }
    const Eigen::LLT<Eigen::Matrix3d> llt(Aj);
    if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
    const Eigen::Matrix3d inv = llt.solve(Eigen::Matrix3d::Identity());
    const double tr = (inv * B * inv).trace();
    return std::isfinite(tr) ? tr : std::numeric_limits<double>::infinity();
  }

  /// Tukey-biweight IRLS on D from the trimmed fit, as the classic robust method: the
  /// scale sigma is robust_sigma_mm, or the median D of the lines in use over the median
  /// radius of a 2-D Gaussian, estimated twice (from the trimmed set, then from the lines
  /// the first IRLS kept); the last round's tuning constant is chosen as the classic kernel's
  /// (tukey.hpp), from this fit's sandwich_trace. False
  /// if a solve broke down.
  bool robust_rounds(const BirminghamOptions& o, std::vector<double>& scratch,
                     std::size_t& iterations) {
    double c2 = o.tukey_c * o.tukey_c;
    double sigma = o.robust_sigma_mm;
    for (int round = 0; round < 2; ++round) {
      if (o.robust_sigma_mm <= 0.0) sigma = std::sqrt(median_dev(scratch)) / kRayleighMedian;
      if (!(sigma > 0.0)) return true;  // lines meet exactly: nothing to refine
      if (detail::picks_tukey_c(o, round))
        c2 = detail::last_round_c2(o, sigma, [this](double cut) { return sandwich_trace(cut); });
      const double cut2 = c2 * sigma * sigma;
      for (std::size_t it = 0; it < o.robust_iterations; ++it) {
        ++iterations;
        weigh(cut2);
        const Eigen::Vector3d before = x;
        if (!solve()) return false;
        if ((x - before).squaredNorm() < o.robust_tolerance_mm * o.robust_tolerance_mm) break;
      }
      if (o.robust_sigma_mm > 0.0) break;
    }
    weigh(c2 * sigma * sigma);  // distances and weights at the final point
    return true;
  }
};

/// Mean squared 2-D Gaussian radius of the closest fraction f, in units of 2 sigma^2.
double trimmed_fraction(double f) {
  if (f >= 1.0) return 1.0;
  const double q = -std::log1p(-f);
  return 1.0 - q * (1.0 - f) / f;
}

/// Smallest / largest eigenvalue of A (symmetric).
double eigen_ratio(const Eigen::Matrix3d& A) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(A, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = es.eigenvalues();
  return ev[2] > 0.0 ? ev[0] / ev[2] : 0.0;
}

}  // namespace

SampleResult locate_sample_tof(const double* rows, const double* tof_dt, std::size_t count,
                               const BirminghamOptions& o, SampleWorkspace& ws) {
  SampleResult res;
  std::vector<double>& store = ws.tof_lines;
  store.clear();
  // Centre on the mean endpoint (as the classic kernel), so that sums of squares keep
  // their precision for coordinates far from the origin.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < count; ++i) {
    const double* r = rows + 7 * i;
    for (int k = 0; k < 7; ++k)
      if (!std::isfinite(r[k])) {
        res.reason = RejectReason::non_finite_input;
        return res;
      }
    if (!std::isfinite(tof_dt[i])) {
      res.reason = RejectReason::non_finite_input;
      return res;
    }
    centre += 0.5 * Eigen::Vector3d(r[1] + r[4], r[2] + r[5], r[3] + r[6]);
  }
  if (count > 0) centre /= static_cast<double>(count);
  const double sigma_s = 0.5 * kLightMmPerMs * o.tof_fwhm_ps * kMsPerPs * kSigmaPerFwhm;
  const double min_len2 = o.min_lor_length_mm * o.min_lor_length_mm;
  for (std::size_t i = 0; i < count; ++i) {
    const double* r = rows + 7 * i;
    const Eigen::Vector3d p1(r[1], r[2], r[3]), p2(r[4], r[5], r[6]);
    const Eigen::Vector3d u = p2 - p1;
    const double len2 = u.squaredNorm();
    if (!(len2 > min_len2)) {
      ++res.zero_length;
      continue;
    }
    const double len = std::sqrt(len2);
    const Eigen::Vector3d d = u / len;
    const double s1 = 0.5 * (len - kLightMmPerMs * tof_dt[i]);  // from end 1, mm
    const double margin = kTofOutsideSigmas * sigma_s;
    const bool tof = s1 >= -margin && s1 <= len + margin;
    if (!tof) ++res.tof_outside;
    const Eigen::Vector3d q = (p1 - centre) + (tof ? s1 : 0.5 * len) * d;
    store.insert(store.end(), {q.x(), q.y(), q.z(), d.x(), d.y(), d.z(), r[0], tof ? 1.0 : 0.0});
  }
  const std::size_t n = store.size() / kLineDoubles;
  const auto nfin = static_cast<std::size_t>(static_cast<double>(n) * o.fopt);
  if (nfin < o.min_used || nfin < 2) {
    res.reason = RejectReason::too_few_lines;
    return res;
  }
  ws.tof_m.assign(n, 1.0);
  ws.tof_dev.assign(n, 0.0);
  Fit fit{store, n, ws.tof_m, ws.tof_dev};
  const double factor2 = o.drop_factor * o.drop_factor;
  // 1. The blur scale sigma_p: given, or from the classic fit of these lines.
  double sigma_p = o.robust_sigma_mm;
  if (!(sigma_p > 0.0)) {
    if (!fit.trim(nfin, factor2, res.iterations, ws.tof_scratch)) {
      res.reason = RejectReason::ill_conditioned;
      return res;
    }
    double err2 = 0;
    for (std::size_t i = 0; i < n; ++i) err2 += fit.m[i] * fit.dev[i];
    err2 /= static_cast<double>(nfin);
    sigma_p = std::sqrt(
        err2 / (2.0 * trimmed_fraction(static_cast<double>(nfin) / static_cast<double>(n))));
  }
  // 2. The fit with time of flight, trimmed by D^2; robust: Tukey IRLS on D.
  fit.w = sigma_s > 0.0 && sigma_p > 0.0 ? (sigma_p * sigma_p) / (sigma_s * sigma_s) : 0.0;
  bool ok = fit.trim(nfin, factor2, res.iterations, ws.tof_scratch);
  if (ok && o.method == Method::robust) ok = fit.robust_rounds(o, ws.tof_scratch, res.iterations);
  if (!ok) {
    res.reason = RejectReason::ill_conditioned;
    return res;
  }
  if (!(eigen_ratio(fit.A) >= o.min_eigen_ratio)) {
    res.reason = RejectReason::near_parallel;
    return res;
  }
  // Time, error (RMS perpendicular distance, as the classic method) over the lines in use.
  double tsum = 0, dsum = 0;
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(fit.m[i] > 0.0)) continue;
    tsum += fit.line(i).t();
    dsum += fit.perpendicular2(i);
    ++k;
  }
  if (k < o.min_used || k < 2) {
    res.reason = RejectReason::too_few_lines;
    return res;
  }
  res.t = tsum / static_cast<double>(k);
  res.x = fit.x.x() + centre.x();
  res.y = fit.x.y() + centre.y();
  res.z = fit.x.z() + centre.z();
  res.error = std::sqrt(dsum / static_cast<double>(k));
  res.n_used = k;
  res.valid = std::isfinite(res.t) && std::isfinite(res.x) && std::isfinite(res.y) &&
              std::isfinite(res.z) && std::isfinite(res.error);
  if (!res.valid) res.reason = RejectReason::ill_conditioned;
  return res;
}

}  // namespace peptflow::reconstruct
