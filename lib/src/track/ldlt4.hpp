// lib/src/track/ldlt4.hpp - the velocity fit's 4 x 4 normal equations (private): Eigen 3.4's
// LDLT<Matrix4d> and its solve() for a 4 x 3 right-hand side, written out with the same
// pivots and the same floating-point operations in the same order, so the same bits, without
// the generic machinery around them (dynamic blocks, a blocked triangular solver that packs
// its operands for a 4 x 4 system: about 1300 instructions a fit).
//
// Eigen's steps, mirrored one for one (Eigen/src/Cholesky/LDLT.h, ldlt_inplace<Lower>,
// _solve_impl_transposed; TriangularSolverMatrix.h with its panel of 4 >= the size, so the
// substitutions are its scalar loops): at step k the largest remaining diagonal (first on
// ties) is swapped into place in the lower triangle, then with t_j = d_j l_kj (j < k)
// d_k -= sum_j l_kj t_j and l_ik = (a_ik - sum_j l_ij t_j) / d_k for i > k, the sums left to
// right from their first term. solve(): b := P b (swaps k = 0..3), forward substitution with
// the unit L column by column, division by d_i (zero where |d_i| <= DBL_MIN), backward
// substitution with L^T row by row (each sum from 0), b := P^T b (swaps k = 3..0).
// tests/track/ldlt4_test.cpp compares every bit with Eigen on random systems.
//
// Ldlt4x2 factorises and solves two systems at once, one in each lane of a two-double
// vector, with Ldlt4's operations per lane: where both lanes take the same path (the same
// pivots, the same zero tests) it gives Ldlt4's bits in each lane; where they would part,
// it says so and the caller uses Ldlt4 on each (the test compares both ways).
#pragma once

#include <cmath>
#include <limits>
#include <utility>

#include "track/lanes.hpp"

namespace peptflow::track::detail {

// The steps Ldlt4 and Ldlt4x2 share, for T = double (one system) or Lanes2 (two): the same
// operations in the same order either way.

/// Step k's pivoting: rows and columns k and p > k of the lower triangle of m swapped.
template <class T>
void swap_pivot(T (&m)[4][4], int k, int p) {
  for (int j = 0; j < k; ++j) std::swap(m[k][j], m[p][j]);
  for (int i = p + 1; i < 4; ++i) std::swap(m[i][k], m[i][p]);
  std::swap(m[k][k], m[p][p]);
  for (int i = k + 1; i < p; ++i) {
    const T tmp = m[i][k];
    m[i][k] = m[p][i];
    m[p][i] = tmp;
  }
}

/// Step k > 0's update of column k by the columns before it: with t_j = d_j l_kj,
/// d_k -= sum_j l_kj t_j and a_ik -= sum_j l_ij t_j for i > k (sums from their first term).
template <class T>
void eliminate(T (&m)[4][4], int k) {
  T t[3]{};  // (k > 0: t[0] is always set; the zeros keep -Wmaybe-uninitialized quiet)
  for (int j = 0; j < k; ++j) t[j] = m[j][j] * m[k][j];
  T s = m[k][0] * t[0];
  for (int j = 1; j < k; ++j) s += m[k][j] * t[j];
  m[k][k] -= s;
  for (int i = k + 1; i < 4; ++i) {
    T r = m[i][0] * t[0];
    for (int j = 1; j < k; ++j) r += m[i][j] * t[j];
    m[i][k] -= r;
  }
}

/// b := P b (`inverse` false: swaps k = 0..3) or P^T b (true: k = 3..0).
template <class T>
void permute(const int (&tr)[4], T (&b)[4][3], bool inverse) {
  for (int n = 0; n < 4; ++n) {
    const int k = inverse ? 3 - n : n;
    if (tr[k] != k)
      for (int c = 0; c < 3; ++c) std::swap(b[k][c], b[tr[k]][c]);
  }
}

/// Forward substitution with the unit lower triangle of m, column by column.
template <class T>
void forward_substitute(const T (&m)[4][4], T (&b)[4][3]) {
  for (int k = 0; k < 4; ++k)
    for (int c = 0; c < 3; ++c) {
      const T x = b[k][c];
      for (int i = k + 1; i < 4; ++i) b[i][c] -= x * m[i][k];
    }
}

/// Backward substitution with the unit L^T, row by row (each sum from 0).
template <class T>
void back_substitute(const T (&m)[4][4], T (&b)[4][3]) {
  for (int i = 3; i >= 0; --i)
    for (int c = 0; c < 3; ++c) {
      T s{};
      for (int j = i + 1; j < 4; ++j) s += m[j][i] * b[j][c];
      b[i][c] = b[i][c] - s;
    }
}

struct Ldlt4 {
  double m[4][4];  // m[row][col]; after factor(): L strictly below the diagonal, D on it
  int tr[4];       // transposition of step k: rows k and tr[k]

  /// Factorises the symmetric `a` (its lower triangle is read, as Eigen does). Returns true if
  /// every pivot d_k is > 0 (then Eigen's info() is Success and its vectorD() is d).
  bool factor(const double (&a)[4][4]) {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m[r][c] = a[r][c];
    bool positive = true;
    for (int k = 0; k < 4; ++k) {
      int p = k;
      double big = std::abs(m[k][k]);
      for (int i = k + 1; i < 4; ++i)
        if (std::abs(m[i][i]) > big) {
          big = std::abs(m[i][i]);
          p = i;
        }
      tr[k] = p;
      if (p != k) swap_pivot(m, k, p);
      if (k > 0) eliminate(m, k);
      const double d = m[k][k];
      positive = positive && d > 0.0;
      if (std::abs(d) > 0.0)
        for (int i = k + 1; i < 4; ++i) m[i][k] /= d;
    }
    return positive;
  }

  double d(int k) const { return m[k][k]; }

  /// b := A^-1 b for the 4 x 3 right-hand side b[row][col] (after factor() returned true).
  void solve(double (&b)[4][3]) const {
    permute(tr, b, false);
    forward_substitute(m, b);
    for (int i = 0; i < 4; ++i) {
      const double di = m[i][i];
      for (int c = 0; c < 3; ++c) {
        if (std::abs(di) > std::numeric_limits<double>::min())
          b[i][c] /= di;
        else
          b[i][c] = 0.0;
      }
    }
    back_substitute(m, b);
    permute(tr, b, true);
  }
};

struct Ldlt4x2 {
  Lanes2 m[4][4];  // Ldlt4::m of system j in lane j
  int tr[4];       // the transpositions, the same for both systems

  /// Ldlt4::factor of a[0] and a[1]. Returns false if the two would pivot differently or
  /// only one has a zero pivot (nothing usable then); else positive[j] is what
  /// Ldlt4::factor(a[j]) returns and d(k)[j] its d(k).
  bool factor(const double (&a)[2][4][4], bool (&positive)[2]) {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m[r][c] = Lanes2{a[0][r][c], a[1][r][c]};
    positive[0] = positive[1] = true;
    for (int k = 0; k < 4; ++k) {
      int p[2];
      for (int j = 0; j < 2; ++j) {
        p[j] = k;
        double big = std::abs(m[k][k][j]);
        for (int i = k + 1; i < 4; ++i)
          if (std::abs(m[i][i][j]) > big) {
            big = std::abs(m[i][i][j]);
            p[j] = i;
          }
      }
      if (p[0] != p[1]) return false;
      const int q = p[0];
      tr[k] = q;
      if (q != k) swap_pivot(m, k, q);
      if (k > 0) eliminate(m, k);
      const Lanes2 d = m[k][k];
      positive[0] = positive[0] && d[0] > 0.0;
      positive[1] = positive[1] && d[1] > 0.0;
      const bool nonzero = std::abs(d[0]) > 0.0;
      if (nonzero != (std::abs(d[1]) > 0.0)) return false;
      if (nonzero)
        for (int i = k + 1; i < 4; ++i) m[i][k] /= d;
    }
    return true;
  }

  Lanes2 d(int k) const { return m[k][k]; }

  /// Ldlt4::solve of b[j] in lane j (after factor() returned true, both positive). Returns
  /// false, b untouched, if only one lane has a pivot at most DBL_MIN (Ldlt4 zeroes it).
  bool solve(double (&b)[2][4][3]) const {
    Lanes2 x[4][3];
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 3; ++c) x[r][c] = Lanes2{b[0][r][c], b[1][r][c]};
    bool divide[4];
    for (int i = 0; i < 4; ++i) {
      divide[i] = std::abs(m[i][i][0]) > std::numeric_limits<double>::min();
      if (divide[i] != (std::abs(m[i][i][1]) > std::numeric_limits<double>::min())) return false;
    }
    permute(tr, x, false);
    forward_substitute(m, x);
    for (int i = 0; i < 4; ++i)
      for (int c = 0; c < 3; ++c) {
        if (divide[i])
          x[i][c] /= m[i][i];
        else
          x[i][c] = Lanes2{0.0, 0.0};
      }
    back_substitute(m, x);
    permute(tr, x, true);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 3; ++c) {
        b[0][r][c] = x[r][c][0];
        b[1][r][c] = x[r][c][1];
      }
    return true;
  }
};

}  // namespace peptflow::track::detail
