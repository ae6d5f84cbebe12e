// reconstruct/kernel_select.cpp - the scalar helpers of the Birmingham kernel: exact
// selection (the set of the closest lines, the median distance) and the conditioning test.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstddef>

#include "kernel_passes.hpp"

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

/// The k-th smallest (0-based, k < n) of src[0, n): the value std::nth_element finds, by a
/// three-way quickselect whose partition has no data-dependent branch (the smaller and the
/// larger values are written to the two ends of the other buffer; a and b are scratch of n
/// values, src may be b). Values are finite.
double select_kth(const double* src, double* a, double* b, std::size_t n, std::size_t k) {
  const double* in = src;
  for (int round = 0; n > 32 && round < 24; ++round) {
    const double x = in[0], y = in[n / 2], z = in[n - 1];
    const double pivot = std::max(std::min(x, y), std::min(std::max(x, y), z));
    std::size_t nl = 0, ng = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double v = in[i];
      a[nl] = v;  // both slots are free: nl + ng <= i
      a[n - 1 - ng] = v;
      nl += v < pivot ? 1 : 0;
      ng += v > pivot ? 1 : 0;
    }
    if (k >= nl && k < n - ng) return pivot;
    in = a;
    if (k < nl) {
      n = nl;
    } else {  // the larger values, at the back of a
      k -= n - ng;
      in = a + (n - ng);
      n = ng;
    }
    std::swap(a, b);
  }
  if (in != a) std::copy(in, in + n, a);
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
  const double v = select_kth(L.dev, L.tmp, L.tmp2, n, keep - 1);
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
  return select_kth(L.tmp, L.tmp2, L.tmp, k, (k - 1) / 2);
}

}  // namespace peptflow::reconstruct::kernel_detail
