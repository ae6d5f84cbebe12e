// The per-sample kernel of the Birmingham method (classic and robust).
//
// Layout: each sample's lines are copied once into structure-of-arrays scratch (the
// workspace), centred on the sample's mean endpoint and reduced to
//   a_i  the point of line i closest to the centre (so a_i . d_i = 0),
//   d_i  its unit direction,
//   P_i  = I - d_i d_i^T (6 entries, each computed without cancellation: P_xx = dy^2+dz^2),
// padded with inert lines to a multiple of kLanes. The normal equations of
// min_p sum_i m_i |(I - d_i d_i^T)(p - a_i)|^2 are (sum m_i P_i) p = sum m_i a_i.
//
// Every reduction keeps kLanes independent partial sums combined in a fixed order, so the
// compiler can vectorise it without reassociating (no -ffast-math) and the result does
// not depend on anything but the sample. The hot loops are compiled for several x86-64
// levels (target_clones) and the best one for the processor is chosen at load time.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Eigenvalues>

#include "peptflow/reconstruct/birmingham.hpp"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__)
#define PEPTFLOW_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define PEPTFLOW_CLONES
#endif

namespace peptflow::reconstruct {

namespace {

constexpr std::size_t kLanes = 8;
constexpr std::size_t kArrays = 16;
/// Relative pivot threshold of the 3x3 LDL^T solve (against the trace): below it the
/// system is singular to working precision.
constexpr double kPivotTolerance = 1e-13;
/// Median of the radius of a 2-D standard Gaussian: sqrt(2 ln 2).
constexpr double kRayleighMedian = 1.1774100225154747;

struct Lines {
  double *ax, *ay, *az, *dx, *dy, *dz, *pxx, *pxy, *pxz, *pyy, *pyz, *pzz, *t, *dev, *m, *tmp;
};

Lines lines_of(SampleWorkspace& ws) {
  double* b = ws.soa.data();
  const std::size_t c = ws.capacity;
  return Lines{b,          b + c,      b + 2 * c,  b + 3 * c,  b + 4 * c,  b + 5 * c,
               b + 6 * c,  b + 7 * c,  b + 8 * c,  b + 9 * c,  b + 10 * c, b + 11 * c,
               b + 12 * c, b + 13 * c, b + 14 * c, b + 15 * c};
}

/// sum m_i P_i (6), sum m_i a_i (3), sum m_i.
struct Normal {
  double a[6];  // xx, xy, xz, yy, yz, zz
  double b[3];
  double n;
};

/// Accumulates the normal equations with weights m over npad (multiple of kLanes) lines.
inline Normal accumulate(const Lines& L, std::size_t npad) {
  double s[10][kLanes] = {};
  for (std::size_t i = 0; i < npad; i += kLanes) {
    for (std::size_t l = 0; l < kLanes; ++l) {
      const double w = L.m[i + l];
      s[0][l] += w * L.pxx[i + l];
      s[1][l] += w * L.pxy[i + l];
      s[2][l] += w * L.pxz[i + l];
      s[3][l] += w * L.pyy[i + l];
      s[4][l] += w * L.pyz[i + l];
      s[5][l] += w * L.pzz[i + l];
      s[6][l] += w * L.ax[i + l];
      s[7][l] += w * L.ay[i + l];
      s[8][l] += w * L.az[i + l];
      s[9][l] += w;
    }
  }
  double r[10];
  for (int k = 0; k < 10; ++k) {
    double acc = 0;
    for (std::size_t l = 0; l < kLanes; ++l) acc += s[k][l];
    r[k] = acc;
  }
  return Normal{{r[0], r[1], r[2], r[3], r[4], r[5]}, {r[6], r[7], r[8]}, r[9]};
}

/// Squared distances of all npad lines to p into L.dev; returns sum m_i dev_i.
inline double distances(const Lines& L, std::size_t npad, const double p[3]) {
  double e[kLanes] = {};
  const double px = p[0], py = p[1], pz = p[2];
  for (std::size_t i = 0; i < npad; i += kLanes) {
    for (std::size_t l = 0; l < kLanes; ++l) {
      const std::size_t j = i + l;
      const double vx = px - L.ax[j], vy = py - L.ay[j], vz = pz - L.az[j];
      const double s = vx * L.dx[j] + vy * L.dy[j] + vz * L.dz[j];
      const double wx = vx - s * L.dx[j], wy = vy - s * L.dy[j], wz = vz - s * L.dz[j];
      const double d2 = wx * wx + wy * wy + wz * wz;
      L.dev[j] = d2;
      e[l] += L.m[j] * d2;
    }
  }
  double acc = 0;
  for (std::size_t l = 0; l < kLanes; ++l) acc += e[l];
  return acc;
}

/// m_i = [dev_i <= thr2] and the normal equations of the new set, in one pass.
inline Normal select_and_accumulate(const Lines& L, std::size_t npad, double thr2) {
  double s[10][kLanes] = {};
  for (std::size_t i = 0; i < npad; i += kLanes) {
    for (std::size_t l = 0; l < kLanes; ++l) {
      const std::size_t j = i + l;
      const double w = L.dev[j] <= thr2 ? 1.0 : 0.0;
      L.m[j] = w;
      s[0][l] += w * L.pxx[j];
      s[1][l] += w * L.pxy[j];
      s[2][l] += w * L.pxz[j];
      s[3][l] += w * L.pyy[j];
      s[4][l] += w * L.pyz[j];
      s[5][l] += w * L.pzz[j];
      s[6][l] += w * L.ax[j];
      s[7][l] += w * L.ay[j];
      s[8][l] += w * L.az[j];
      s[9][l] += w;
    }
  }
  double r[10];
  for (int k = 0; k < 10; ++k) {
    double acc = 0;
    for (std::size_t l = 0; l < kLanes; ++l) acc += s[k][l];
    r[k] = acc;
  }
  return Normal{{r[0], r[1], r[2], r[3], r[4], r[5]}, {r[6], r[7], r[8]}, r[9]};
}

/// Tukey biweight m_i = (1 - dev_i / cut2)^2 for dev_i < cut2, else 0; then accumulate.
inline Normal tukey_accumulate(const Lines& L, std::size_t npad, double cut2) {
  const double inv = 1.0 / cut2;
  for (std::size_t j = 0; j < npad; ++j) {
    const double u = 1.0 - L.dev[j] * inv;
    L.m[j] = u > 0.0 ? u * u : 0.0;
  }
  return accumulate(L, npad);
}

/// Solves the 3x3 symmetric positive (semi)definite system by LDL^T. Returns false when
/// a pivot is not clearly positive relative to the trace (singular to working precision).
inline bool solve3(const Normal& N, double p[3]) {
  const double a00 = N.a[0], a01 = N.a[1], a02 = N.a[2], a11 = N.a[3], a12 = N.a[4],
               a22 = N.a[5];
  const double tol = kPivotTolerance * (a00 + a11 + a22);
  const double d0 = a00;
  if (!(d0 > tol)) return false;
  const double l10 = a01 / d0, l20 = a02 / d0;
  const double d1 = a11 - l10 * a01;
  if (!(d1 > tol)) return false;
  const double l21 = (a12 - l20 * a01) / d1;
  const double d2 = a22 - l20 * a02 - l21 * l21 * d1;
  if (!(d2 > tol)) return false;
  const double y0 = N.b[0];
  const double y1 = N.b[1] - l10 * y0;
  const double y2 = N.b[2] - l20 * y0 - l21 * y1;
  const double x2 = y2 / d2;
  const double x1 = y1 / d1 - l21 * x2;
  const double x0 = y0 / d0 - l10 * x1 - l20 * x2;
  p[0] = x0;
  p[1] = x1;
  p[2] = x2;
  return std::isfinite(x0) && std::isfinite(x1) && std::isfinite(x2);
}

/// Smallest / largest eigenvalue of the normal matrix (closed form for 3x3).
double eigen_ratio(const Normal& N) {
  Eigen::Matrix3d A;
  A << N.a[0], N.a[1], N.a[2], N.a[1], N.a[3], N.a[4], N.a[2], N.a[4], N.a[5];
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(A, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  if (!(ev[2] > 0.0)) return 0.0;
  return ev[0] / ev[2];
}

/// Index among lines [0, n) with flag m == want, ordered by (dev, index) ascending
/// (want == 0) or (dev descending, index ascending) (want == 1): moves the first k of
/// that order to the front of idx.
void select_extremes(const Lines& L, std::size_t n, double want, std::size_t k,
                     std::vector<std::uint32_t>& idx, std::size_t& count) {
  count = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (L.m[i] == want) idx[count++] = static_cast<std::uint32_t>(i);
  if (k >= count) return;
  const double* dev = L.dev;
  if (want == 0.0)
    std::nth_element(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(k),
                     idx.begin() + static_cast<std::ptrdiff_t>(count),
                     [dev](std::uint32_t a, std::uint32_t b) {
                       return dev[a] < dev[b] || (dev[a] == dev[b] && a < b);
                     });
  else
    std::nth_element(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(k),
                     idx.begin() + static_cast<std::ptrdiff_t>(count),
                     [dev](std::uint32_t a, std::uint32_t b) {
                       return dev[a] > dev[b] || (dev[a] == dev[b] && a < b);
                     });
}

/// Lower median of dev over lines [0, n) with m > 0 (uses L.tmp). 0 if none.
double median_dev(const Lines& L, std::size_t n) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (L.m[i] > 0.0) L.tmp[k++] = L.dev[i];
  if (k == 0) return 0.0;
  const std::size_t mid = (k - 1) / 2;
  std::nth_element(L.tmp, L.tmp + mid, L.tmp + k);
  return L.tmp[mid];
}

/// Copies, centres and reduces the sample into SoA form. Returns the number of usable
/// lines (zero-length ones dropped) and sets `finite` false on any NaN/Inf.
PEPTFLOW_CLONES
std::size_t prepare(const double* rows, std::size_t count, double min_len2, const Lines& L,
                    double centre[3], bool& finite) {
  // x - x is 0 for finite x and NaN for NaN/Inf; the sum is 0 only if all are finite.
  double probe = 0.0;
  double cx = 0, cy = 0, cz = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double* r = rows + 7 * i;
    for (int c = 0; c < 7; ++c) probe += r[c] - r[c];
    cx += r[1] + r[4];
    cy += r[2] + r[5];
    cz += r[3] + r[6];
  }
  finite = (probe == 0.0);
  if (!finite || count == 0) return 0;
  const double inv2n = 0.5 / static_cast<double>(count);
  cx *= inv2n;
  cy *= inv2n;
  cz *= inv2n;
  centre[0] = cx;
  centre[1] = cy;
  centre[2] = cz;
  std::size_t k = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double* r = rows + 7 * i;
    // Direction from the raw coordinates (one rounding), midpoint relative to the centre.
    const double ux = r[4] - r[1], uy = r[5] - r[2], uz = r[6] - r[3];
    const double len2 = ux * ux + uy * uy + uz * uz;
    if (!(len2 > min_len2)) continue;
    const double inv = 1.0 / std::sqrt(len2);
    const double dx = ux * inv, dy = uy * inv, dz = uz * inv;
    const double ex = 0.5 * (r[1] + r[4]) - cx, ey = 0.5 * (r[2] + r[5]) - cy,
                 ez = 0.5 * (r[3] + r[6]) - cz;
    const double s = ex * dx + ey * dy + ez * dz;
    L.ax[k] = ex - s * dx;
    L.ay[k] = ey - s * dy;
    L.az[k] = ez - s * dz;
    L.dx[k] = dx;
    L.dy[k] = dy;
    L.dz[k] = dz;
    L.pxx[k] = dy * dy + dz * dz;
    L.pyy[k] = dx * dx + dz * dz;
    L.pzz[k] = dx * dx + dy * dy;
    L.pxy[k] = -dx * dy;
    L.pxz[k] = -dx * dz;
    L.pyz[k] = -dy * dz;
    L.t[k] = r[0];
    L.m[k] = 1.0;
    ++k;
  }
  return k;
}

enum class Status { ok, ill, parallel };

/// The classic Birmingham iteration (pept's rule). On return p is the final point,
/// L.m the final set (0/1), L.dev the distances to p, err2 the mean dev of the set.
PEPTFLOW_CLONES
Status classic(const Lines& L, std::size_t n, std::size_t npad, std::size_t nfin, double factor2,
               std::vector<std::uint32_t>& idx, double p[3], double& err2, std::size_t& used,
               std::size_t& iterations, Normal& N) {
  N = accumulate(L, npad);
  used = n;
  iterations = 0;
  for (;;) {
    ++iterations;
    if (!solve3(N, p)) return Status::ill;
    err2 = distances(L, npad, p) / static_cast<double>(used);
    if (used == nfin) return Status::ok;
    const std::size_t nprev = used;
    // Padding lines have m = 0 and must stay 0: give them an infinite distance.
    for (std::size_t j = n; j < npad; ++j) L.dev[j] = std::numeric_limits<double>::infinity();
    N = select_and_accumulate(L, npad, factor2 * err2);
    used = static_cast<std::size_t>(N.n);
    bool adjusted = false;
    std::size_t count = 0;
    if (used < nfin) {  // too many dropped: restore the closest unused lines
      const std::size_t k = nfin - used;
      select_extremes(L, n, 0.0, k, idx, count);
      for (std::size_t q = 0; q < k && q < count; ++q) L.m[idx[q]] = 1.0;
      used += std::min(k, count);
      adjusted = true;
    }
    if (used >= nprev) {  // none dropped: drop the furthest lines
      const std::size_t k = used - nprev + 1;
      select_extremes(L, n, 1.0, k, idx, count);
      for (std::size_t q = 0; q < k && q < count; ++q) L.m[idx[q]] = 0.0;
      used -= std::min(k, count);
      adjusted = true;
    }
    if (adjusted) N = accumulate(L, npad);
  }
}

/// Tukey-biweight IRLS from the classic point (robust method).
PEPTFLOW_CLONES
Status robust(const Lines& L, std::size_t n, std::size_t npad, const BirminghamOptions& o,
              double p[3], std::size_t& iterations, Normal& N) {
  const double c2 = o.tukey_c * o.tukey_c;
  // Scale: the median distance of the classic set (L.m is its 0/1 mask).
  double sigma = o.robust_sigma_mm;
  for (int round = 0; round < 2; ++round) {
    if (round == 1 || sigma <= 0.0) {
      const double med2 = median_dev(L, n);
      if (o.robust_sigma_mm <= 0.0) sigma = std::sqrt(med2) / kRayleighMedian;
    }
    if (!(sigma > 0.0)) return Status::ok;  // lines meet exactly: nothing to refine
    const double cut2 = c2 * sigma * sigma;
    for (std::size_t it = 0; it < o.robust_iterations; ++it) {
      ++iterations;
      N = tukey_accumulate(L, npad, cut2);
      for (std::size_t j = n; j < npad; ++j) L.m[j] = 0.0;
      double q[3];
      if (!solve3(N, q)) return Status::ill;
      const double step2 = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                           (q[2] - p[2]) * (q[2] - p[2]);
      p[0] = q[0];
      p[1] = q[1];
      p[2] = q[2];
      distances(L, npad, p);
      if (step2 < o.robust_tolerance_mm * o.robust_tolerance_mm) break;
    }
    if (o.robust_sigma_mm > 0.0) break;
  }
  N = tukey_accumulate(L, npad, c2 * sigma * sigma);
  for (std::size_t j = n; j < npad; ++j) L.m[j] = 0.0;
  return Status::ok;
}

}  // namespace

void SampleWorkspace::reserve(std::size_t lines) {
  const std::size_t cap = (lines + kLanes - 1) / kLanes * kLanes + kLanes;
  if (cap <= capacity) return;
  soa.assign(kArrays * cap, 0.0);
  index.assign(cap, 0);
  capacity = cap;
}

SampleResult locate_sample(const double* rows, std::size_t count, const BirminghamOptions& o,
                           SampleWorkspace& ws) {
  SampleResult res;
  ws.reserve(count);
  const Lines L = lines_of(ws);
  double centre[3] = {0, 0, 0};
  bool finite = true;
  const std::size_t n =
      prepare(rows, count, o.min_lor_length_mm * o.min_lor_length_mm, L, centre, finite);
  if (!finite) {
    res.reason = RejectReason::non_finite_input;
    return res;
  }
  res.zero_length = count - n;
  const auto nfin = static_cast<std::size_t>(static_cast<double>(n) * o.fopt);
  if (nfin < o.min_used || nfin < 2) {
    res.reason = RejectReason::too_few_lines;
    return res;
  }
  // Inert padding up to a multiple of kLanes: zero weight, zero geometry.
  const std::size_t npad = (n + kLanes - 1) / kLanes * kLanes;
  for (std::size_t j = n; j < npad; ++j) {
    L.ax[j] = L.ay[j] = L.az[j] = L.dx[j] = L.dy[j] = L.dz[j] = 0.0;
    L.pxx[j] = L.pxy[j] = L.pxz[j] = L.pyy[j] = L.pyz[j] = L.pzz[j] = 0.0;
    L.t[j] = 0.0;
    L.m[j] = 0.0;
  }

  double p[3] = {0, 0, 0};
  double err2 = 0;
  std::size_t used = 0;
  Normal N{};
  Status st = classic(L, n, npad, nfin, o.drop_factor * o.drop_factor, ws.index, p, err2, used,
                      res.iterations, N);
  if (st == Status::ok && o.method == Method::robust) st = robust(L, n, npad, o, p, res.iterations, N);
  if (st == Status::ill) {
    res.reason = RejectReason::ill_conditioned;
    return res;
  }
  if (!(eigen_ratio(N) >= o.min_eigen_ratio)) {
    res.reason = RejectReason::near_parallel;
    return res;
  }
  // Time, error and count over the lines of the final fit (m > 0).
  double tsum = 0, dsum = 0;
  std::size_t k = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (L.m[j] > 0.0) {
      tsum += L.t[j];
      dsum += L.dev[j];
      ++k;
    }
  }
  if (k < o.min_used || k < 2) {
    res.reason = RejectReason::too_few_lines;
    return res;
  }
  res.t = tsum / static_cast<double>(k);
  res.x = p[0] + centre[0];
  res.y = p[1] + centre[1];
  res.z = p[2] + centre[2];
  res.error = std::sqrt(dsum / static_cast<double>(k));
  res.n_used = k;
  if (!(std::isfinite(res.t) && std::isfinite(res.x) && std::isfinite(res.y) &&
        std::isfinite(res.z) && std::isfinite(res.error))) {
    res.reason = RejectReason::ill_conditioned;
    return res;
  }
  res.valid = true;
  return res;
}

SampleResult locate_sample(const LorBatch& lors, std::size_t first, std::size_t count,
                           const BirminghamOptions& options) {
  SampleWorkspace ws;
  if (first > lors.size() || count > lors.size() - first) count = 0;
  return locate_sample(lors.data() + 7 * first, count, options, ws);
}

}  // namespace peptflow::reconstruct
