// reconstruct/kernel_select.cpp - the scalar helpers of the Birmingham kernel: exact
// selection (the set of the closest lines, the median distance) and the conditioning test.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "kernel_passes.hpp"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#include <immintrin.h>
#define PEPTFLOW_SELECT_AVX512 1
#else
#define PEPTFLOW_SELECT_AVX512 0
#endif

namespace peptflow::reconstruct::kernel_detail {

namespace {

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

/// Values of in[0, n) below `pivot` to lo, above it to hi (kept in order); their counts.
struct Split {
  std::size_t below = 0, above = 0;
};

/// Branch-free scalar partition: every value is written to both outputs and the ends
/// advance by comparison results (no data-dependent branch to mispredict).
Split partition_scalar(const double* in, std::size_t n, double pivot, double* lo, double* hi) {
  Split sp;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = in[i];
    lo[sp.below] = v;
    hi[sp.above] = v;
    sp.below += v < pivot ? 1 : 0;
    sp.above += v > pivot ? 1 : 0;
  }
  return sp;
}

#if PEPTFLOW_SELECT_AVX512
/// The same partition, kLanes values at a time (AVX-512 compress). Writes up to kLanes - 1
/// doubles past the end of each output's values (the scratch arrays have that slack).
__attribute__((target("arch=x86-64-v4"))) Split partition_avx512(const double* in, std::size_t n,
                                                                 double pivot, double* lo,
                                                                 double* hi) {
  const __m512d p = _mm512_set1_pd(pivot);
  Split sp;
  for (std::size_t i = 0; i < n; i += 8) {
    const auto valid = static_cast<__mmask8>(n - i >= 8 ? 0xff : (1u << (n - i)) - 1);
    const __m512d v = _mm512_maskz_loadu_pd(valid, in + i);
    const __mmask8 below = _mm512_mask_cmp_pd_mask(valid, v, p, _CMP_LT_OQ);
    const __mmask8 above = _mm512_mask_cmp_pd_mask(valid, v, p, _CMP_GT_OQ);
    _mm512_storeu_pd(lo + sp.below, _mm512_maskz_compress_pd(below, v));
    _mm512_storeu_pd(hi + sp.above, _mm512_maskz_compress_pd(above, v));
    sp.below += static_cast<std::size_t>(__builtin_popcount(below));
    sp.above += static_cast<std::size_t>(__builtin_popcount(above));
  }
  return sp;
}
#endif

/// The k-th smallest (0-based, k < n) of src[0, n): the value std::nth_element finds (the
/// value is unique, whatever the order of the work), by a three-way quickselect over the
/// three scratch arrays s (each of n + kLanes values; src may be one of them). Values are
/// finite.
double select_kth(const double* src, double* const s[3], std::size_t n, std::size_t k) {
#if PEPTFLOW_SELECT_AVX512
  const bool wide = __builtin_cpu_supports("x86-64-v4");
#endif
  const double* in = src;
  const auto others = [&](double*& lo, double*& hi) {  // two scratch arrays that are not `in`
    double* pick[2] = {nullptr, nullptr};
    std::size_t q = 0;
    for (std::size_t j = 0; j < 3 && q < 2; ++j)
      if (s[j] != in) pick[q++] = s[j];
    lo = pick[0];
    hi = pick[1];
  };
  // Partitions pay until a few values are left (fewer with AVX-512: 8 at a time).
#if PEPTFLOW_SELECT_AVX512
  const std::size_t small = wide ? 8 : 32;
#else
  const std::size_t small = 32;
#endif
  for (int round = 0; n > small && round < 24; ++round) {
    const double x = in[0], y = in[n / 2], z = in[n - 1];
    const double pivot = std::max(std::min(x, y), std::min(std::max(x, y), z));
    double *lo = nullptr, *hi = nullptr;
    others(lo, hi);
#if PEPTFLOW_SELECT_AVX512
    const Split sp =
        wide ? partition_avx512(in, n, pivot, lo, hi) : partition_scalar(in, n, pivot, lo, hi);
#else
    const Split sp = partition_scalar(in, n, pivot, lo, hi);
#endif
    if (k >= sp.below && k < n - sp.above) return pivot;
    if (k < sp.below) {
      in = lo;
      n = sp.below;
    } else {
      k -= n - sp.above;
      in = hi;
      n = sp.above;
    }
  }
  double *a = nullptr, *unused = nullptr;
  others(a, unused);
  std::copy(in, in + n, a);
  std::nth_element(a, a + k, a + n);
  return a[k];
}

}  // namespace

bool well_conditioned(const Normal& N, double ratio) {
  const double a00 = N.a[0], a01 = N.a[1], a02 = N.a[2], a11 = N.a[3], a12 = N.a[4], a22 = N.a[5];
  const double tr = a00 + a11 + a22;
  const double det =
      a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02);
  if (tr > 0.0 && 4.0 * det >= 2.0 * ratio * tr * tr * tr) return true;
  return eigen_ratio(N) >= ratio;
}

void keep_smallest(const Lines& L, std::size_t n, std::size_t keep) {
  double* const scratch[3] = {L.tmp, L.tmp2, L.tmp3};
  const double v = select_kth(L.dev, scratch, n, keep - 1);
  std::size_t below = 0;
  for (std::size_t i = 0; i < n; ++i) below += L.dev[i] < v ? 1 : 0;
  std::size_t ties = keep - below;  // lines at exactly v to keep, lowest index first
  for (std::size_t i = 0; i < n; ++i) {
    const double d = L.dev[i];
    bool in = d < v;
    if (d == v && ties > 0) {
      in = true;
      --ties;
    }
    L.m[i] = in ? 1.0 : 0.0;
  }
}

double median_dev(const Lines& L, std::size_t n) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    L.tmp[k] = L.dev[i];
    k += L.m[i] > 0.0 ? 1 : 0;
  }
  if (k == 0) return 0.0;
  double* const scratch[3] = {L.tmp, L.tmp2, L.tmp3};
  return select_kth(L.tmp, scratch, k, (k - 1) / 2);
}

double sandwich_trace(const double a[6], const double b[6]) {
  // Positive definite (Sylvester: leading minors > 0), then the inverse by cofactors.
  const double a00 = a[0], a01 = a[1], a02 = a[2], a11 = a[3], a12 = a[4], a22 = a[5];
  const double c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22,
               c02 = a01 * a12 - a02 * a11;
  const double minor2 = a00 * a11 - a01 * a01, det = a00 * c00 + a01 * c01 + a02 * c02;
  const double inf = std::numeric_limits<double>::infinity();
  if (!(a00 > 0.0) || !(minor2 > 0.0) || !(det > 0.0)) return inf;
  const double m[3][3] = {{c00 / det, c01 / det, c02 / det},
                          {c01 / det, (a00 * a22 - a02 * a02) / det, (a01 * a02 - a00 * a12) / det},
                          {c02 / det, (a01 * a02 - a00 * a12) / det, minor2 / det}};
  const double bm[3][3] = {{b[0], b[1], b[2]}, {b[1], b[3], b[4]}, {b[2], b[4], b[5]}};
  double tr = 0.0;  // sum_ik (M B)_ik M_ki
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t k = 0; k < 3; ++k) {
      double mb = 0.0;
      for (std::size_t j = 0; j < 3; ++j) mb += m[i][j] * bm[j][k];
      tr += mb * m[k][i];
    }
  return std::isfinite(tr) ? tr : inf;
}

}  // namespace peptflow::reconstruct::kernel_detail
