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
// not depend on anything but the sample (see PEPTFLOW_DISPATCH below for the ISA levels).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "kernel_passes.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "tukey.hpp"

// The whole per-sample computation is one always-inlined body instantiated in up to three
// entry points compiled for x86-64-v4 (AVX-512), x86-64-v3 (AVX2 + FMA) and the baseline;
// locate_sample picks the best one the processor supports. Results may differ between
// processors in the last bits (FMA), never between threads or runs on one machine.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define PEPTFLOW_DISPATCH 1
#else
#define PEPTFLOW_DISPATCH 0
#endif

namespace peptflow::reconstruct {

using namespace kernel_detail;

namespace {

/// Median of the radius of a 2-D standard Gaussian: sqrt(2 ln 2).
constexpr double kRayleighMedian = 1.1774100225154747;

/// Copies the rows into columns (raw x1, y1, z1 -> ax, ay, az; x2, y2, z2 -> dx, dy, dz),
/// padded to a multiple of kLanes with unit lines (0,0,-0.5)-(0,0,0.5) that add nothing to
/// the centroid sums, and sets `centre` to the mean endpoint. Returns false on any NaN/Inf:
/// x - x is 0 for finite x and NaN for NaN/Inf, so the sum of them is 0 only if every value
/// is finite. Groups of kLanes rows are transposed in registers and summed from there; the
/// group holding the last row would read past it (8 doubles a row), so the last one to
/// kLanes rows go through memory. Every lane sums the same rows in the same order either way.
PEPTFLOW_HOT bool columns_and_centre(const double* rows, std::size_t count, const Lines& L,
                                     double centre[3]) {
  const std::size_t cpad = (count + kLanes - 1) / kLanes * kLanes;
  Vec probe = {}, sx = {}, sy = {}, sz = {};
  const auto add_group = [&](Vec t, Vec x1, Vec y1, Vec z1, Vec x2, Vec y2, Vec z2) {
    probe += (t - t) + (x1 - x1) + (y1 - y1) + (z1 - z1) + (x2 - x2) + (y2 - y2) + (z2 - z2);
    sx += x1 + x2;
    sy += y1 + y2;
    sz += z1 + z2;
  };
  std::size_t i = 0;
  for (; i + kLanes < count; i += kLanes) {
    Vec c[7];
    transpose_rows(rows + 7 * i, c);
    store(L.t + i, c[0]);
    store(L.ax + i, c[1]);
    store(L.ay + i, c[2]);
    store(L.az + i, c[3]);
    store(L.dx + i, c[4]);
    store(L.dy + i, c[5]);
    store(L.dz + i, c[6]);
    add_group(c[0], c[1], c[2], c[3], c[4], c[5], c[6]);
  }
  for (std::size_t j = i; j < count; ++j) {
    const double* r = rows + 7 * j;
    L.t[j] = r[0];
    L.ax[j] = r[1];
    L.ay[j] = r[2];
    L.az[j] = r[3];
    L.dx[j] = r[4];
    L.dy[j] = r[5];
    L.dz[j] = r[6];
  }
  for (std::size_t j = count; j < cpad; ++j) {
    L.t[j] = L.ax[j] = L.ay[j] = L.dx[j] = L.dy[j] = 0.0;
    L.az[j] = -0.5;
    L.dz[j] = 0.5;
  }
  for (; i < cpad; i += kLanes)
    add_group(load(L.t + i), load(L.ax + i), load(L.ay + i), load(L.az + i), load(L.dx + i),
              load(L.dy + i), load(L.dz + i));
  if (!(hsum(probe) == 0.0)) return false;
  const double inv2n = 0.5 / static_cast<double>(count);
  centre[0] = hsum(sx) * inv2n;
  centre[1] = hsum(sy) * inv2n;
  centre[2] = hsum(sz) * inv2n;
  return true;
}

/// Copies, centres and reduces the sample into SoA form. Returns the number of usable
/// lines (zero-length ones dropped) and sets `finite` false on any NaN/Inf. When no line
/// was dropped, `sums` holds the normal-equation sums (weight 1) of the first `summed`
/// lines (whole groups of kLanes, in order: what accumulate() adds first); else summed = 0.
PEPTFLOW_HOT std::size_t prepare(const double* rows, std::size_t count, double min_len2,
                                 const Lines& L, double centre[3], bool& finite, Vec sums[10],
                                 std::size_t& summed) {
  summed = 0;
  finite = true;
  if (count == 0) return 0;
  finite = columns_and_centre(rows, count, L, centre);
  if (!finite) return 0;
  // Geometry, in place: direction from the raw coordinates (one rounding), midpoint
  // relative to the centre, its part across the direction, the projector I - d d^T.
  const std::size_t cpad = (count + kLanes - 1) / kLanes * kLanes;
  const Vec vcx = splat(centre[0]), vcy = splat(centre[1]), vcz = splat(centre[2]),
            half = splat(0.5), one = splat(1.0), zero = {}, minl = splat(min_len2);
  Vec zeros = {};
  for (std::size_t i = 0; i < cpad; i += kLanes) {
    const Vec x1 = load(L.ax + i), y1 = load(L.ay + i), z1 = load(L.az + i), x2 = load(L.dx + i),
              y2 = load(L.dy + i), z2 = load(L.dz + i);
    const Vec ux = x2 - x1, uy = y2 - y1, uz = z2 - z1;
    const Vec len2 = ux * ux + uy * uy + uz * uz;
    const auto ok = len2 > minl;
    const Vec usable = ok ? one : zero;
    zeros += one - usable;
    Vec inv = one / (ok ? len2 : one);
    for (std::size_t l = 0; l < kLanes; ++l) inv[l] = std::sqrt(inv[l]);
    const Vec dx = ux * inv, dy = uy * inv, dz = uz * inv;
    const Vec ex = half * (x1 + x2) - vcx, ey = half * (y1 + y2) - vcy, ez = half * (z1 + z2) - vcz;
    const Vec s = ex * dx + ey * dy + ez * dz;
    // g: pxx, pxy, pxz, pyy, pyz, pzz, ax, ay, az (the order of Normal and add_line)
    const Vec g[9] = {dy * dy + dz * dz, -(dx * dy),  -(dx * dz),  dx * dx + dz * dz, -(dy * dz),
                      dx * dx + dy * dy, ex - s * dx, ey - s * dy, ez - s * dz};
    store(L.ax + i, g[6]);
    store(L.ay + i, g[7]);
    store(L.az + i, g[8]);
    store(L.dx + i, dx);
    store(L.dy + i, dy);
    store(L.dz + i, dz);
    store(L.pxx + i, g[0]);
    store(L.pxy + i, g[1]);
    store(L.pxz + i, g[2]);
    store(L.pyy + i, g[3]);
    store(L.pyz + i, g[4]);
    store(L.pzz + i, g[5]);
    store(L.m + i, usable);
    if (i + kLanes <= count) {  // a whole group of real lines: add it as add_line() would
      for (std::size_t k = 0; k < 9; ++k) sums[k] += usable * g[k];
      sums[9] += usable;
    }
  }
  // The padding lines have length 1: they count as dropped only if min_len2 >= 1.
  const std::size_t pad_dropped = 1.0 > min_len2 ? 0 : cpad - count;
  const auto dropped = static_cast<std::size_t>(hsum(zeros)) - pad_dropped;
  if (dropped == 0) {
    summed = count / kLanes * kLanes;
    return count;
  }
  // Rare: zero-length LoRs present; compact the usable ones to the front, in order.
  double* arrays[] = {L.ax,  L.ay,  L.az,  L.dx,  L.dy,  L.dz, L.pxx,
                      L.pxy, L.pxz, L.pyy, L.pyz, L.pzz, L.t};
  std::size_t k = 0;
  for (std::size_t j = 0; j < count; ++j) {
    if (L.m[j] == 0.0) continue;
    if (k != j)
      for (double* a : arrays) a[k] = a[j];
    L.m[k] = 1.0;
    ++k;
  }
  return k;
}

enum class Status { ok, ill };

/// The classic Birmingham iteration (pept's rule), from N = the sums of all n lines. On return p is
/// the final point, L.m the final set (0/1), L.dev the distances to p, err2 the mean dev of the
/// set. A sample may need as many iterations as lines (time quadratic in its size), so each
/// iteration polls `cancel` (one relaxed load beside an O(n) pass): once it is set the
/// sample stops as Status::ill and the caller throws Cancelled (Runner::run).
PEPTFLOW_HOT Status classic(const Lines& L, std::size_t n, std::size_t npad, std::size_t nfin,
                            double factor2, double p[3], double& err2, std::size_t& used,
                            std::size_t& iterations, Normal& N, CancelFlag cancel) {
  used = n;
  iterations = 0;
  for (;;) {
    ++iterations;
    if (cancel && cancel->load(std::memory_order_relaxed)) return Status::ill;
    if (!solve3(N, p)) return Status::ill;
    err2 = distances(L, npad, p) / static_cast<double>(used);
    if (used == nfin) return Status::ok;
    const std::size_t nprev = used;
    const double thr2 = factor2 * err2;
    std::size_t changed = 0;
    const Normal next = select_and_accumulate(L, npad, thr2, changed);
    if (changed == 0) {
      // The threshold keeps exactly the current set, so pept drops the furthest line
      // (lowest index among equals): update the sums by that one line.
      const std::size_t j = arg_extreme(L, npad, true);
      L.m[j] = 0.0;
      N.a[0] -= L.pxx[j];
      N.a[1] -= L.pxy[j];
      N.a[2] -= L.pxz[j];
      N.a[3] -= L.pyy[j];
      N.a[4] -= L.pyz[j];
      N.a[5] -= L.pzz[j];
      N.b[0] -= L.ax[j];
      N.b[1] -= L.ay[j];
      N.b[2] -= L.az[j];
      N.n -= 1.0;
      --used;
      continue;
    }
    N = next;
    used = static_cast<std::size_t>(N.n);
    // Too many dropped: restore the closest unused lines up to nfin. None dropped: drop
    // the furthest until fewer than before. Either way the set becomes the `keep` closest.
    std::size_t keep = 0;
    if (used < nfin)
      keep = nfin;
    else if (used >= nprev)
      keep = nprev - 1;
    if (keep > 0) {
      const std::size_t change = keep > used ? keep - used : used - keep;
      if (change <= 8) {  // a few scans beat a selection
        for (std::size_t q = 0; q < change; ++q)
          L.m[arg_extreme(L, npad, keep < used)] = keep < used ? 0.0 : 1.0;
      } else {
        keep_smallest(L, n, keep);
      }
      used = keep;
      N = accumulate(L, npad);
    }
  }
}

/// The squared tuning constant of the last IRLS round (tukey.hpp), from the sandwich
/// estimate of the point's variance at p.
PEPTFLOW_HOT double choose_c2(const Lines& L, std::size_t npad, const BirminghamOptions& o,
                              const double p[3], double sigma) {
  // The lambda is inlined too, so that its passes run at the entry point's ISA level.
  return detail::last_round_c2(o, sigma, [&](double cut2) PEPTFLOW_HOT_LAMBDA {
    double a[6], b[6];
    tukey_sandwich(L, npad, p, cut2, a, b);
    return sandwich_trace(a, b);
  });
}

/// Tukey-biweight IRLS from the classic point (robust method).
PEPTFLOW_HOT Status robust(const Lines& L, std::size_t n, std::size_t npad,
                           const BirminghamOptions& o, double p[3], std::size_t& iterations,
                           Normal& N) {
  double c2 = o.tukey_c * o.tukey_c;
  // Scale: the median distance of the classic set (L.m is its 0/1 mask).
  double sigma = o.robust_sigma_mm;
  for (int round = 0; round < 2; ++round) {
    if (round == 1 || sigma <= 0.0) {
      const double med2 = median_dev(L, n);
      if (o.robust_sigma_mm <= 0.0) sigma = std::sqrt(med2) / kRayleighMedian;
    }
    if (!(sigma > 0.0)) return Status::ok;  // lines meet exactly: nothing to refine
    // The last round (the scale is final) picks its tuning constant.
    if (detail::picks_tukey_c(o, round)) c2 = choose_c2(L, npad, o, p, sigma);
    const double cut2 = c2 * sigma * sigma;
    for (std::size_t it = 0; it < o.robust_iterations; ++it) {
      ++iterations;
      N = tukey_pass(L, npad, p, cut2);
      double q[3];
      if (!solve3(N, q)) return Status::ill;
      const double step2 = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                           (q[2] - p[2]) * (q[2] - p[2]);
      p[0] = q[0];
      p[1] = q[1];
      p[2] = q[2];
      if (step2 < o.robust_tolerance_mm * o.robust_tolerance_mm) break;
    }
    if (o.robust_sigma_mm > 0.0) break;
  }
  N = tukey_pass(L, npad, p, c2 * sigma * sigma);  // distances and weights at the final p
  return Status::ok;
}

}  // namespace

void SampleWorkspace::reserve(std::size_t lines) {
  const std::size_t cap = (lines + kLanes - 1) / kLanes * kLanes + kLanes;
  if (cap <= capacity) return;
  soa.assign(kArrays * cap + kLanes, 0.0);  // + kLanes: room to align (lines_of)
  capacity = cap;
}

namespace {

PEPTFLOW_HOT SampleResult locate_body(const double* rows, std::size_t count,
                                      const BirminghamOptions& o, SampleWorkspace& ws) {
  SampleResult res;
  const Lines L = lines_of(ws);
  double centre[3] = {0, 0, 0};
  bool finite = true;
  Vec sums[10] = {};
  std::size_t summed = 0;
  const std::size_t n = prepare(rows, count, o.min_lor_length_mm * o.min_lor_length_mm, L, centre,
                                finite, sums, summed);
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
    L.ax[j] = L.ay[j] = L.az[j] = 1e150;  // far away (distance^2 ~ 3e300, finite): never selected
    L.dx[j] = L.dy[j] = L.dz[j] = 0.0;
    L.pxx[j] = L.pxy[j] = L.pxz[j] = L.pyy[j] = L.pyz[j] = L.pzz[j] = 0.0;
    L.t[j] = 0.0;
    L.m[j] = 0.0;
  }

  for (std::size_t j = summed; j < npad; j += kLanes) add_line(sums, L, j, load(L.m + j));
  Normal N = reduce(sums);  // = accumulate(L, npad): the same lanes in the same order
  double p[3] = {0, 0, 0};
  double err2 = 0;
  std::size_t used = 0;
  Status st = classic(L, n, npad, nfin, o.drop_factor * o.drop_factor, p, err2, used,
                      res.iterations, N, o.cancel);
  if (st == Status::ok && o.method == Method::robust)
    st = robust(L, n, npad, o, p, res.iterations, N);
  if (st == Status::ill) {
    res.reason = RejectReason::ill_conditioned;
    return res;
  }
  if (!well_conditioned(N, o.min_eigen_ratio)) {
    res.reason = RejectReason::near_parallel;
    return res;
  }
  // Time, error and count over the lines of the final fit (m > 0); padding has m = 0.
  Vec vt = {}, vd = {}, vk = {};
  const Vec zero = {}, one = splat(1.0);
  for (std::size_t j = 0; j < npad; j += kLanes) {
    const auto in = load(L.m + j) > 0.0;
    vt += in ? load(L.t + j) : zero;
    vd += in ? load(L.dev + j) : zero;
    vk += in ? one : zero;
  }
  const double tsum = hsum(vt), dsum = hsum(vd);
  const auto k = static_cast<std::size_t>(hsum(vk));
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

SampleResult locate_baseline(const double* rows, std::size_t count, const BirminghamOptions& o,
                             SampleWorkspace& ws) {
  return locate_body(rows, count, o, ws);
}
#if PEPTFLOW_DISPATCH
__attribute__((target("arch=x86-64-v3"))) SampleResult locate_v3(const double* rows,
                                                                 std::size_t count,
                                                                 const BirminghamOptions& o,
                                                                 SampleWorkspace& ws) {
  return locate_body(rows, count, o, ws);
}
__attribute__((target("arch=x86-64-v4"))) SampleResult locate_v4(const double* rows,
                                                                 std::size_t count,
                                                                 const BirminghamOptions& o,
                                                                 SampleWorkspace& ws) {
  return locate_body(rows, count, o, ws);
}
#endif

}  // namespace

SampleResult locate_sample(const double* rows, std::size_t count, const BirminghamOptions& o,
                           SampleWorkspace& ws) {
  ws.reserve(count);
#if PEPTFLOW_DISPATCH
  if (__builtin_cpu_supports("x86-64-v4")) return locate_v4(rows, count, o, ws);
  if (__builtin_cpu_supports("x86-64-v3")) return locate_v3(rows, count, o, ws);
#endif
  return locate_baseline(rows, count, o, ws);
}

SampleResult locate_sample(const LorBatch& lors, std::size_t first, std::size_t count,
                           const BirminghamOptions& options) {
  SampleWorkspace ws;
  if (first > lors.size() || count > lors.size() - first) count = 0;
  return locate_sample(lors.data() + 7 * first, count, options, ws);
}

}  // namespace peptflow::reconstruct
