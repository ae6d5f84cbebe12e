// reconstruct/kernel_passes.hpp (private) - the data layout and the vectorised passes of
// the Birmingham kernel (kernel.cpp), shared with its selection helpers (kernel_select.cpp).
// Only those two files include it.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "peptflow/reconstruct/birmingham.hpp"

// The vector helpers are internal and always inlined: their ABI never matters.
#pragma GCC diagnostic ignored "-Wpsabi"
#define PEPTFLOW_HOT inline __attribute__((always_inline))
#define PEPTFLOW_HOT_LAMBDA __attribute__((always_inline))

namespace peptflow::reconstruct::kernel_detail {

constexpr std::size_t kLanes = 8;
constexpr std::size_t kArrays = 18;
/// Relative pivot threshold of the 3x3 LDL^T solve (against the trace): below it the
/// system is singular to working precision.
constexpr double kPivotTolerance = 1e-13;

struct Lines {
  double *ax, *ay, *az, *dx, *dy, *dz, *pxx, *pxy, *pxz, *pyy, *pyz, *pzz, *t, *dev, *m, *tmp,
      *tmp2, *tmp3;
};

inline Lines lines_of(SampleWorkspace& ws) {
  // Arrays start on a 64-byte boundary (capacity is a multiple of kLanes): no vector load
  // straddles two cache lines. reserve() allocates kLanes doubles more for this.
  const auto addr = reinterpret_cast<std::uintptr_t>(ws.soa.data());
  double* b = ws.soa.data() + ((64 - addr % 64) % 64) / sizeof(double);
  const std::size_t c = ws.capacity;
  return Lines{b,          b + c,      b + 2 * c,  b + 3 * c,  b + 4 * c,  b + 5 * c,
               b + 6 * c,  b + 7 * c,  b + 8 * c,  b + 9 * c,  b + 10 * c, b + 11 * c,
               b + 12 * c, b + 13 * c, b + 14 * c, b + 15 * c, b + 16 * c, b + 17 * c};
}

/// sum m_i P_i (6), sum m_i a_i (3), sum m_i.
struct Normal {
  double a[6];  // xx, xy, xz, yy, yz, zz
  double b[3];
  double n;
};

// kLanes-wide vectors (GCC/Clang vector extensions): the compiler maps them onto whatever
// the entry point's target has (one AVX-512 register, two AVX2, four SSE2).
using Vec = double __attribute__((vector_size(kLanes * sizeof(double))));
using VecU = double __attribute__((vector_size(kLanes * sizeof(double)), aligned(8)));
PEPTFLOW_HOT Vec load(const double* p) { return *reinterpret_cast<const VecU*>(p); }
PEPTFLOW_HOT void store(double* p, Vec v) { *reinterpret_cast<VecU*>(p) = v; }
PEPTFLOW_HOT Vec splat(double x) { return Vec{} + x; }
using Vec4 = double __attribute__((vector_size(4 * sizeof(double))));
using Vec2 = double __attribute__((vector_size(2 * sizeof(double))));
PEPTFLOW_HOT double hsum(Vec v) {  // fixed pairwise order: deterministic
  const Vec4 h = Vec4{v[0], v[1], v[2], v[3]} + Vec4{v[4], v[5], v[6], v[7]};
  const Vec2 q = Vec2{h[0], h[1]} + Vec2{h[2], h[3]};
  return q[0] + q[1];
}

/// Columns 0..6 of kLanes consecutive rows of 7 doubles (row-major, `rows`): c[k] lane r is
/// rows[7 r + k]. Reads 8 doubles a row, so the double after the last row must exist. An
/// 8x8 transpose in three stages of two-input shuffles (pairs, then quads, then halves).
PEPTFLOW_HOT void transpose_rows(const double* rows, Vec c[7]) {
  static_assert(kLanes == 8, "the transpose is written for 8 lanes");
  Vec r[8];
  for (std::size_t k = 0; k < 8; ++k) r[k] = load(rows + 7 * k);
  Vec u[8];  // u[2m] = columns 0,2,4,6 of rows 2m, 2m+1 interleaved; u[2m+1] the odd ones
  for (std::size_t m = 0; m < 4; ++m) {
    u[2 * m] = __builtin_shufflevector(r[2 * m], r[2 * m + 1], 0, 8, 2, 10, 4, 12, 6, 14);
    u[2 * m + 1] = __builtin_shufflevector(r[2 * m], r[2 * m + 1], 1, 9, 3, 11, 5, 13, 7, 15);
  }
  Vec v[8];  // v[4h + q]: rows 4h..4h+3 of columns {0,4}, {2,6}, {1,5}, {3,7} (q = 0..3)
  for (std::size_t h = 0; h < 2; ++h) {
    const Vec &e0 = u[4 * h], &o0 = u[4 * h + 1], &e1 = u[4 * h + 2], &o1 = u[4 * h + 3];
    v[4 * h + 0] = __builtin_shufflevector(e0, e1, 0, 1, 8, 9, 4, 5, 12, 13);
    v[4 * h + 1] = __builtin_shufflevector(e0, e1, 2, 3, 10, 11, 6, 7, 14, 15);
    v[4 * h + 2] = __builtin_shufflevector(o0, o1, 0, 1, 8, 9, 4, 5, 12, 13);
    v[4 * h + 3] = __builtin_shufflevector(o0, o1, 2, 3, 10, 11, 6, 7, 14, 15);
  }
  c[0] = __builtin_shufflevector(v[0], v[4], 0, 1, 2, 3, 8, 9, 10, 11);
  c[4] = __builtin_shufflevector(v[0], v[4], 4, 5, 6, 7, 12, 13, 14, 15);
  c[2] = __builtin_shufflevector(v[1], v[5], 0, 1, 2, 3, 8, 9, 10, 11);
  c[6] = __builtin_shufflevector(v[1], v[5], 4, 5, 6, 7, 12, 13, 14, 15);
  c[1] = __builtin_shufflevector(v[2], v[6], 0, 1, 2, 3, 8, 9, 10, 11);
  c[5] = __builtin_shufflevector(v[2], v[6], 4, 5, 6, 7, 12, 13, 14, 15);
  c[3] = __builtin_shufflevector(v[3], v[7], 0, 1, 2, 3, 8, 9, 10, 11);
}

PEPTFLOW_HOT Normal reduce(const Vec s[10]) {
  return Normal{{hsum(s[0]), hsum(s[1]), hsum(s[2]), hsum(s[3]), hsum(s[4]), hsum(s[5])},
                {hsum(s[6]), hsum(s[7]), hsum(s[8])},
                hsum(s[9])};
}

PEPTFLOW_HOT void add_line(Vec s[10], const Lines& L, std::size_t i, Vec w) {
  s[0] += w * load(L.pxx + i);
  s[1] += w * load(L.pxy + i);
  s[2] += w * load(L.pxz + i);
  s[3] += w * load(L.pyy + i);
  s[4] += w * load(L.pyz + i);
  s[5] += w * load(L.pzz + i);
  s[6] += w * load(L.ax + i);
  s[7] += w * load(L.ay + i);
  s[8] += w * load(L.az + i);
  s[9] += w;
}

/// Accumulates the normal equations with weights m over npad (multiple of kLanes) lines.
PEPTFLOW_HOT Normal accumulate(const Lines& L, std::size_t npad) {
  Vec s[10] = {};
  for (std::size_t i = 0; i < npad; i += kLanes) add_line(s, L, i, load(L.m + i));
  return reduce(s);
}

/// The offsets of the point (px, py, pz) from lines i .. i + kLanes - 1, across them:
/// v - (v . d) d with v = p - a.
struct Offset {
  Vec x, y, z;
};
PEPTFLOW_HOT Offset offset(const Lines& L, std::size_t i, Vec px, Vec py, Vec pz) {
  const Vec dx = load(L.dx + i), dy = load(L.dy + i), dz = load(L.dz + i);
  const Vec vx = px - load(L.ax + i), vy = py - load(L.ay + i), vz = pz - load(L.az + i);
  const Vec s = vx * dx + vy * dy + vz * dz;
  return {vx - s * dx, vy - s * dy, vz - s * dz};
}

/// Squared distances of all npad lines to p into L.dev; returns their sum over the set
/// (sum m_i dev_i). Padding lines sit at 1e150 mm, so their distance is huge (finite) and
/// they are never selected.
PEPTFLOW_HOT double distances(const Lines& L, std::size_t npad, const double p[3]) {
  Vec e = {};
  const Vec px = splat(p[0]), py = splat(p[1]), pz = splat(p[2]);
  for (std::size_t i = 0; i < npad; i += kLanes) {
    const auto [wx, wy, wz] = offset(L, i, px, py, pz);
    const Vec d2 = wx * wx + wy * wy + wz * wz;
    store(L.dev + i, d2);
    e += load(L.m + i) * d2;
  }
  return hsum(e);
}

/// m_i = [dev_i <= thr2] (m was 0/1) and the normal equations of the new set, in one pass.
/// `changed`: how many m_i changed (0: the threshold keeps exactly the current set).
PEPTFLOW_HOT Normal select_and_accumulate(const Lines& L, std::size_t npad, double thr2,
                                          std::size_t& changed) {
  Vec s[10] = {}, c = {};
  const Vec thr = splat(thr2), one = splat(1.0), zero = {};
  for (std::size_t i = 0; i < npad; i += kLanes) {
    const Vec w = load(L.dev + i) <= thr ? one : zero;
    c += w != load(L.m + i) ? one : zero;
    store(L.m + i, w);
    add_line(s, L, i, w);
  }
  changed = static_cast<std::size_t>(hsum(c));
  return reduce(s);
}

/// One IRLS pass: distances to p (into L.dev), Tukey biweights
/// m_i = (1 - dev_i / cut2)^2 for dev_i < cut2 else 0 (into L.m), and the weighted normal
/// equations, all in one sweep.
PEPTFLOW_HOT Normal tukey_pass(const Lines& L, std::size_t npad, const double p[3], double cut2) {
  Vec s[10] = {};
  const Vec inv = splat(1.0 / cut2), one = splat(1.0), zero = {};
  const Vec px = splat(p[0]), py = splat(p[1]), pz = splat(p[2]);
  for (std::size_t i = 0; i < npad; i += kLanes) {
    const auto [wx, wy, wz] = offset(L, i, px, py, pz);
    const Vec d2 = wx * wx + wy * wy + wz * wz;
    store(L.dev + i, d2);
    const Vec u = one - d2 * inv;
    const Vec w = u > zero ? u * u : zero;
    store(L.m + i, w);
    add_line(s, L, i, w);
  }
  return reduce(s);
}

/// The pieces of the sandwich covariance A^-1 B A^-1 of the Tukey point with cut2 at p
/// (the M-estimator's asymptotic covariance, estimated from the sample): with e_i the
/// offset of p from line i across it, u_i = |e_i|^2 / cut2 and t_i = 1 - u_i (lines with
/// u_i >= 1 add nothing), A = sum t^2 P_i - (4 t / cut2) e_i e_i^T (the derivative of the
/// weighted residuals sum w_i e_i by p) and B = sum t^4 e_i e_i^T (their scatter). Both
/// symmetric, 6 entries each (xx, xy, xz, yy, yz, zz). One sweep, L unchanged.
PEPTFLOW_HOT void tukey_sandwich(const Lines& L, std::size_t npad, const double p[3], double cut2,
                                 double a[6], double b[6]) {
  Vec sa[6] = {}, sb[6] = {};
  const Vec inv = splat(1.0 / cut2), g4 = splat(-4.0 / cut2), one = splat(1.0), zero = {};
  const Vec px = splat(p[0]), py = splat(p[1]), pz = splat(p[2]);
  for (std::size_t i = 0; i < npad; i += kLanes) {
    const auto [wx, wy, wz] = offset(L, i, px, py, pz);
    const Vec u = (wx * wx + wy * wy + wz * wz) * inv;
    const Vec t = u < one ? one - u : zero;  // far (and padding) lines: 0
    const Vec w = t * t, g = g4 * t, w2 = w * w;
    const Vec e[6] = {wx * wx, wx * wy, wx * wz, wy * wy, wy * wz, wz * wz};
    const Vec P[6] = {load(L.pxx + i), load(L.pxy + i), load(L.pxz + i),
                      load(L.pyy + i), load(L.pyz + i), load(L.pzz + i)};
    for (std::size_t k = 0; k < 6; ++k) {
      sa[k] += w * P[k] + g * e[k];
      sb[k] += w2 * e[k];
    }
  }
  for (std::size_t k = 0; k < 6; ++k) {
    a[k] = hsum(sa[k]);
    b[k] = hsum(sb[k]);
  }
}

/// trace(A^-1 B A^-1) for symmetric A, B (6 entries each, as tukey_sandwich gives them):
/// the summed variance of the point's three coordinates (mm^2). Infinity when A is not
/// positive definite (the fit is not a minimum there).
double sandwich_trace(const double a[6], const double b[6]);

/// Solves the 3x3 symmetric positive (semi)definite system by LDL^T. Returns false when
/// a pivot is not clearly positive relative to the trace (singular to working precision).
PEPTFLOW_HOT bool solve3(const Normal& N, double p[3]) {
  const double a00 = N.a[0], a01 = N.a[1], a02 = N.a[2], a11 = N.a[3], a12 = N.a[4], a22 = N.a[5];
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

/// The lowest-index line with the largest distance in the set (want_used) or the
/// smallest distance outside it (!want_used), by one vectorised scan.
PEPTFLOW_HOT std::size_t arg_extreme(const Lines& L, std::size_t npad, bool want_used) {
  const double inf = std::numeric_limits<double>::infinity();
  const double sign = want_used ? 1.0 : -1.0;  // search the max of sign * dev
  const Vec vs = splat(sign), low = splat(-inf), step = splat(static_cast<double>(kLanes));
  Vec best = low, bi = {}, idx;
  for (std::size_t l = 0; l < kLanes; ++l) idx[l] = static_cast<double>(l);
  for (std::size_t i = 0; i < npad; i += kLanes) {
    const auto in = load(L.m + i) > 0.0;
    const Vec d = vs * load(L.dev + i);
    const Vec v = want_used ? (in ? d : low) : (in ? low : d);
    const auto bigger = v > best;
    best = bigger ? v : best;
    bi = bigger ? idx : bi;
    idx += step;
  }
  double bv = -inf;
  std::size_t arg = 0;
  for (std::size_t l = 0; l < kLanes; ++l) {
    const auto li = static_cast<std::size_t>(bi[l]);
    if (best[l] > bv || (best[l] == bv && li < arg)) {
      bv = best[l];
      arg = li;
    }
  }
  return arg;
}

/// lambda_min / lambda_max >= ratio for the normal matrix? Cheap sufficient test first:
/// lambda_max <= trace and lambda_mid * lambda_max <= (trace / 2)^2 give
/// lambda_min / lambda_max >= 4 det / trace^3; only when that bound is not clearly above
/// `ratio` are the eigenvalues computed (closed form). The decision is the exact one.
bool well_conditioned(const Normal& N, double ratio);

/// Makes the set (m = 1) the `keep` lines of [0, n) with the smallest distance, ties
/// broken by lower index (uses L.tmp, L.tmp2, L.tmp3). After the threshold step the set is always a
/// distance-prefix of all lines, so pept's "restore the closest unused line until nfin"
/// and "remove the furthest used line until fewer than before" both end in this set.
void keep_smallest(const Lines& L, std::size_t n, std::size_t keep);

/// Lower median of dev over lines [0, n) with m > 0 (uses L.tmp, L.tmp2, L.tmp3). 0 if none.
double median_dev(const Lines& L, std::size_t n);

}  // namespace peptflow::reconstruct::kernel_detail
