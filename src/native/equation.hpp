// The Equation one control step solves (CORE_SPEC.md, "Equation"):
//
//     hard rows:  H qdd = h        (exact: momentum rows, later closure rows)
//     task rows:  J qdd = t        (t = a_des - drift)
//     columns:    qdd[free] solved; qdd[fixed] = given values
//
// Which rows and which columns is all a controller decides; the row sources fill H,
// h, J, t each step and a solver (solve.hpp) turns the Equation into qdd.
#pragma once

#include <vector>

#include "linalg.hpp"

namespace ffct::native {

/// Consecutive rows of H or J that one row source writes, and where they can be nonzero.
struct RowGroup {
  Index first = 0;             ///< first row in H (hard groups) or J (task groups)
  Index count = 0;             ///< number of rows
  std::vector<Index> support;  ///< sorted v columns the rows may be nonzero in
};

struct Equation {
  Equation(Index nv, std::vector<RowGroup> hard, std::vector<RowGroup> task,
           std::vector<Index> free_columns, Vector weight);

  Index nv;
  Matrix H;  ///< hard rows (n_hard x nv), zero outside their groups' supports
  Vector h;
  Matrix J;  ///< task rows (n_task x nv), zero outside their groups' supports
  Vector t;
  std::vector<RowGroup> hard_groups, task_groups;
  std::vector<Index> free_columns;   ///< solved for, sorted
  std::vector<Index> fixed_columns;  ///< the others, sorted
  Vector fixed;                      ///< qdd of the fixed columns (nv; entries of free ones unused)
  bool fixed_is_zero = true;         ///< lets solvers skip the fixed columns' contribution
  Vector x0;                         ///< preferred qdd of the free columns (posture), nv
  Vector weight;                     ///< objective weight of each column, nv
  double damping2 = 0.0;             ///< task rows soft with weight 1/damping2 when > 0

  Index n_hard() const { return H.rows(); }
  Index n_task() const { return J.rows(); }
};

/// Task groups solved together over their columns (a connected component).
struct Block {
  std::vector<Index> rows;     ///< rows of J
  std::vector<Index> columns;  ///< free columns this block solves, sorted
};

/// Split the task groups into blocks: two groups belong to one block when their
/// supports share a column of ``split`` (e.g. the joints of one arm). Columns of
/// ``split`` that no group touches are returned in ``unused``. Blocks come in the
/// order of their first group.
std::vector<Block> decompose(const std::vector<RowGroup>& groups,
                             const std::vector<Index>& split, bool merge_all,
                             std::vector<Index>* unused);

/// ``out = src[rows, cols]``.
void gather(const Matrix& src, const std::vector<Index>& rows, const std::vector<Index>& cols,
            MatrixRef out);

}  // namespace ffct::native
