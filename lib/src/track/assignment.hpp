// lib/src/track/assignment.hpp - minimum-cost assignment (Hungarian method), private.
#pragma once

#include <vector>

namespace peptflow::track::detail {

/// Solves the square assignment problem on the n x n row-major matrix `cost` (finite
/// values): returns col_of_row with sum cost[i][col_of_row[i]] minimal. O(n^3), with
/// potentials (Kuhn-Munkres / Jonker-Volgenant shortest augmenting paths). Deterministic:
/// ties go to the lowest column index.
std::vector<int> solve_assignment(const std::vector<double>& cost, int n);

/// Rectangular assignment with the option of leaving rows and columns unassigned:
/// rows (tracks) x cols (points), cost[i * cols + j] >= 0, or a value >= `forbidden` if the
/// pair may not be matched. An unmatched row costs `row_unmatched`, an unmatched column
/// `col_unmatched`. Returns, for each row, the matched column or -1.
std::vector<int> assign_with_dummies(const std::vector<double>& cost, int rows, int cols,
                                     double row_unmatched, double col_unmatched, double forbidden);

/// Working memory of the assignment, reused across calls (the tracker solves one small
/// problem per frame: a million heap allocations otherwise).
struct AssignScratch {
  std::vector<int> match, best, p, way, col;
  std::vector<char> taken, used;
  std::vector<double> square, u, v, minv;
};

/// assign_with_dummies on cost[0 .. rows * cols) into scratch.match (returned), the same
/// result, allocating nothing once the scratch is large enough.
const std::vector<int>& assign_with_dummies(const double* cost, int rows, int cols,
                                            double row_unmatched, double col_unmatched,
                                            double forbidden, AssignScratch& scratch);

}  // namespace peptflow::track::detail
