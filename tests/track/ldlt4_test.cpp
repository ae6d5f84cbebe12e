// The velocity fit's written-out 4 x 4 LDLT (lib/src/track/ldlt4.hpp) against Eigen's
// LDLT<Matrix4d>: the same pivots, factors and solutions in every bit, on the systems the fit
// builds (power sums of scaled times, unused degrees padded with the identity) and on
// general symmetric positive definite matrices; and the two-lane Ldlt4x2 against Ldlt4.
#include "track/ldlt4.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <cstring>
#include <random>

using peptflow::track::detail::Ldlt4;
using peptflow::track::detail::Ldlt4x2;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Compares one system with Eigen; returns the number of differing values (0 expected).
int compare(const Eigen::Matrix4d& a, const Eigen::Matrix<double, 4, 3>& b) {
  double am[4][4], bm[4][3];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) am[r][c] = a(r, c);
    for (int c = 0; c < 3; ++c) bm[r][c] = b(r, c);
  }
  Ldlt4 mine;
  if (!mine.factor(am)) return 0;  // the fit then falls back to Eigen itself
  const Eigen::LDLT<Eigen::Matrix4d> ref(a);
  int bad = ref.info() == Eigen::Success ? 0 : 1;
  for (int k = 0; k < 4; ++k) {
    bad += !same_bits(mine.d(k), ref.vectorD()(k));
    bad += mine.tr[k] != ref.transpositionsP().indices()(k);
  }
  const Eigen::Matrix<double, 4, 3> x = ref.solve(b);
  mine.solve(bm);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 3; ++c) bad += !same_bits(bm[r][c], x(r, c));
  return bad;
}

}  // namespace

TEST_CASE("ldlt4: the fit's power-sum systems solve to Eigen's bits", "[track][velocity]") {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int bad = 0, cases = 0;
  for (int degree = 1; degree <= 3; ++degree)
    for (int trial = 0; trial < 20000; ++trial) {
      // A window of n points at irregular times, centred anywhere (one-sided at the ends).
      const int n = degree + 2 + static_cast<int>(u(rng) * 30);
      std::vector<double> tau(n);
      for (auto& x : tau) x = u(rng);
      const double shift = u(rng) < 0.3 ? (u(rng) < 0.5 ? 0.0 : 1.0) : u(rng);
      double pw[7] = {0, 0, 0, 0, 0, 0, 0};
      Eigen::Matrix<double, 4, 3> b = Eigen::Matrix<double, 4, 3>::Zero();
      const bool weighted = trial % 3 == 0;
      for (int k = 0; k < n; ++k) {
        const double t = 2.0 * (tau[k] - shift) / (1.0 + std::abs(1.0 - 2.0 * shift));
        double tp = weighted ? 0.1 + 10.0 * u(rng) : 1.0;
        const double x = 100.0 * u(rng) - 50.0, y = 100.0 * u(rng) - 50.0, z = u(rng) - 0.5;
        for (int e = 0; e <= 2 * degree; ++e) {
          pw[e] += tp;
          if (e <= degree) {
            b(e, 0) += tp * x;
            b(e, 1) += tp * y;
            b(e, 2) += tp * z;
          }
          tp *= t;
        }
      }
      Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
      for (int r = 0; r <= degree; ++r)
        for (int c = 0; c <= degree; ++c) a(r, c) = pw[r + c];
      bad += compare(a, b);
      ++cases;
    }
  INFO(cases << " systems");
  CHECK(bad == 0);
}

TEST_CASE("ldlt4: general SPD and degenerate systems solve to Eigen's bits", "[track][velocity]") {
  std::mt19937_64 rng(1722);
  std::normal_distribution<double> g(0.0, 1.0);
  int bad = 0, factored = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = g(rng);
    if (trial % 4 == 1) m.col(trial % 3).setZero();  // rank deficient: zero pivots
    if (trial % 4 == 2) m.row(3) *= 1e-7;            // badly scaled
    Eigen::Matrix4d a = m * m.transpose();
    if (trial % 4 == 3) a += 5.0 * Eigen::Matrix4d::Identity();
    Eigen::Matrix<double, 4, 3> b;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 3; ++c) b(r, c) = trial % 5 == 0 && r == 2 ? 0.0 : g(rng);
    double am[4][4];
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) am[r][c] = a(r, c);
    Ldlt4 probe;
    factored += probe.factor(am);
    bad += compare(a, b);
  }
  INFO(factored << " of 20000 systems factored with positive pivots");
  CHECK(factored > 10000);
  CHECK(bad == 0);
}

namespace {

/// A power-sum system of the fit (as in the first test): n points, degree, weighted or not.
void power_sum_system(std::mt19937_64& rng, int degree, double (&a)[4][4], double (&b)[4][3]) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = degree + 2 + static_cast<int>(u(rng) * 30);
  const double shift = u(rng) < 0.3 ? (u(rng) < 0.5 ? 0.0 : 1.0) : u(rng);
  const bool weighted = u(rng) < 0.3;
  double pw[7] = {0, 0, 0, 0, 0, 0, 0};
  for (auto& row : b)
    for (auto& x : row) x = 0.0;
  for (int k = 0; k < n; ++k) {
    const double t = 2.0 * (u(rng) - shift) / (1.0 + std::abs(1.0 - 2.0 * shift));
    double tp = weighted ? 0.1 + 10.0 * u(rng) : 1.0;
    const double x = 100.0 * u(rng) - 50.0, y = 100.0 * u(rng) - 50.0, z = u(rng) - 0.5;
    for (int e = 0; e <= 2 * degree; ++e) {
      pw[e] += tp;
      if (e <= degree) {
        b[e][0] += tp * x;
        b[e][1] += tp * y;
        b[e][2] += tp * z;
      }
      tp *= t;
    }
  }
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a[r][c] = r <= degree && c <= degree ? pw[r + c] : r == c;
}

/// Ldlt4x2 on the pair against Ldlt4 on each: the number of differing values (0 expected);
/// `paired` counts the pairs the lanes took through factor and solve.
int compare_pair(const double (&a)[2][4][4], const double (&b)[2][4][3], int& paired) {
  Ldlt4x2 two;
  bool positive[2];
  if (!two.factor(a, positive)) return 0;  // the lanes part: the fit uses Ldlt4 on each
  int bad = 0;
  Ldlt4 one[2];
  for (int j = 0; j < 2; ++j) {
    bad += one[j].factor(a[j]) != positive[j];
    for (int k = 0; k < 4; ++k) {
      bad += one[j].tr[k] != two.tr[k];
      for (int c = 0; c < 4; ++c) bad += !same_bits(one[j].m[k][c], two.m[k][c][j]);
    }
  }
  if (!positive[0] || !positive[1]) return bad;
  double x[2][4][3];
  std::memcpy(x, b, sizeof x);
  if (!two.solve(x)) return bad;
  ++paired;
  for (int j = 0; j < 2; ++j) {
    double y[4][3];
    std::memcpy(y, b[j], sizeof y);
    one[j].solve(y);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 3; ++c) bad += !same_bits(x[j][r][c], y[r][c]);
  }
  return bad;
}

}  // namespace

TEST_CASE("ldlt4x2: two systems in lanes give Ldlt4's bits in each", "[track][velocity]") {
  std::mt19937_64 rng(1723);
  std::normal_distribution<double> g(0.0, 1.0);
  int bad = 0, paired = 0, cases = 0;
  double a[2][4][4], b[2][4][3];
  // The fit's systems (consecutive windows: alike, as the fit pairs them).
  for (int degree = 1; degree <= 3; ++degree)
    for (int trial = 0; trial < 10000; ++trial, ++cases) {
      for (int j = 0; j < 2; ++j) power_sum_system(rng, degree, a[j], b[j]);
      bad += compare_pair(a, b, paired);
    }
  const int fit_paired = paired;
  // General SPD, rank-deficient and badly scaled pairs: lanes that part must be refused.
  for (int trial = 0; trial < 20000; ++trial, ++cases) {
    for (int j = 0; j < 2; ++j) {
      Eigen::Matrix4d m;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = g(rng);
      if ((trial + j) % 4 == 1) m.col(trial % 3).setZero();
      if ((trial + j) % 4 == 2) m.row(3) *= 1e-7;
      const Eigen::Matrix4d s = m * m.transpose();
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) a[j][r][c] = s(r, c);
        for (int c = 0; c < 3; ++c) b[j][r][c] = g(rng);
      }
    }
    bad += compare_pair(a, b, paired);
  }
  INFO(cases << " pairs, " << fit_paired << " of the fit's 30000 and " << paired - fit_paired
             << " of 20000 others solved in lanes");
  CHECK(fit_paired > 10000);         // the lane path is taken (pivots often agree)
  CHECK(paired - fit_paired > 200);  // and compared on general systems too
  CHECK(bad == 0);
}
