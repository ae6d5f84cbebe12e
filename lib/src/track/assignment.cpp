// Minimum-cost assignment by shortest augmenting paths with potentials (the O(n^3)
// Hungarian method as formulated by Jonker & Volgenant / e-maxx).
#include "track/assignment.hpp"

#include <algorithm>
#include <limits>

namespace peptflow::track::detail {

namespace {

/// solve_assignment into w.col, with w's arrays as its working memory.
void solve_square(const double* cost, int n, AssignScratch& w) {
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based arrays; p[j] = row matched to column j (0: none), u/v the potentials.
  auto& u = w.u;
  auto& v = w.v;
  auto& minv = w.minv;
  auto& p = w.p;
  auto& way = w.way;
  auto& used = w.used;
  u.assign(n + 1, 0.0);
  v.assign(n + 1, 0.0);
  minv.assign(n + 1, 0.0);
  p.assign(n + 1, 0);
  way.assign(n + 1, 0);
  used.assign(n + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = cost[static_cast<std::size_t>(i0 - 1) * n + (j - 1)] - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  auto& col_of_row = w.col;
  col_of_row.assign(n, -1);
  for (int j = 1; j <= n; ++j)
    if (p[j] > 0) col_of_row[p[j] - 1] = j - 1;
}

}  // namespace

std::vector<int> solve_assignment(const std::vector<double>& cost, int n) {
  AssignScratch w;
  solve_square(cost.data(), n, w);
  return w.col;
}

std::vector<int> assign_with_dummies(const std::vector<double>& cost, int rows, int cols,
                                     double row_unmatched, double col_unmatched, double forbidden) {
  AssignScratch w;
  return assign_with_dummies(cost.data(), rows, cols, row_unmatched, col_unmatched, forbidden, w);
}

const std::vector<int>& assign_with_dummies(const double* cost, int rows, int cols,
                                            double row_unmatched, double col_unmatched,
                                            double forbidden, AssignScratch& w) {
  std::vector<int>& match = w.match;
  match.assign(rows, -1);
  if (rows == 0 || cols == 0) return match;
  // Fast exact path (the usual frame: each tracer's location is nearest its own track).
  // If rows <= cols and every row's cheapest column is allowed and distinct, matching each
  // row to it is optimal: no solution matches more than `rows` pairs, and each row's cost
  // is at least its minimum. Likewise by columns when cols < rows.
  {
    const bool by_rows = rows <= cols;
    const int n_outer = by_rows ? rows : cols, n_inner = by_rows ? cols : rows;
    std::vector<int>& best = w.best;
    std::vector<char>& taken = w.taken;
    best.assign(n_outer, -1);
    taken.assign(n_inner, 0);
    bool ok = true;
    for (int a = 0; a < n_outer && ok; ++a) {
      double lo = forbidden;
      for (int b = 0; b < n_inner; ++b) {
        const double x = by_rows ? cost[static_cast<std::size_t>(a) * cols + b]
                                 : cost[static_cast<std::size_t>(b) * cols + a];
        if (x < lo) {
          lo = x;
          best[a] = b;
        }
      }
      ok = best[a] >= 0 && !taken[best[a]] && lo < col_unmatched + row_unmatched;
      if (ok) taken[best[a]] = 1;
    }
    if (ok) {
      for (int a = 0; a < n_outer; ++a) {
        if (by_rows)
          match[a] = best[a];
        else
          match[best[a]] = a;
      }
      return match;
    }
  }
  // Square matrix of size rows + cols: [real pairs | row -> its own dummy column]
  //                                    [dummy row -> its own column | dummy-dummy 0].
  const int n = rows + cols;
  // "Forbidden" must stay finite for the potentials; any value above the cost of leaving
  // everything unmatched can never be part of an optimum.
  const double big = 1.0 + (row_unmatched + col_unmatched) * n + forbidden;
  std::vector<double>& sq = w.square;
  sq.assign(static_cast<std::size_t>(n) * n, 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double c = 0.0;
      if (i < rows && j < cols) {
        const double x = cost[static_cast<std::size_t>(i) * cols + j];
        c = x >= forbidden ? big : x;
      } else if (i < rows) {
        c = (j - cols == i) ? row_unmatched : big;
      } else if (j < cols) {
        c = (i - rows == j) ? col_unmatched : big;
      }
      sq[static_cast<std::size_t>(i) * n + j] = c;
    }
  solve_square(sq.data(), n, w);
  const std::vector<int>& col = w.col;
  for (int i = 0; i < rows; ++i)
    if (col[i] < cols) {
      const double x = cost[static_cast<std::size_t>(i) * cols + col[i]];
      if (x < forbidden) match[i] = col[i];
    }
  return match;
}

}  // namespace peptflow::track::detail
