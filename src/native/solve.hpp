// Solvers of the Equation (equation.hpp). The solution rule is CORE_SPEC.md's and the
// Python reference's (ffct/solve/equation.py), independent of the algorithm, per block:
//
// - rows == columns and no damping: the unique solution (LU);
// - unit weights and (no hard rows or no damping): the least-norm solution around x0
//   (damped least squares when damping > 0), one Cholesky factor of the Gram matrix;
// - otherwise: minimize sum_j w_j (x_j - x0_j)^2 + |J x - t|^2 / damping^2 subject to
//   H x = h (and J x = t exactly when damping == 0), one LU of the KKT matrix.
//
// A structured block (full-order, method "structured") first eliminates its leading
// zero-weight columns (the body) through as many leading hard rows (the momentum
// rows' body block, the composite inertia), then applies the rule to the reduced rows
// over the other columns (the generalized Jacobian J* = J_m - J_b H_b^-1 H_m).
//
// Each solver is built once for an Equation's structure and owns its work space, so
// a step allocates nothing. solve() returns the worst condition estimate.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "equation.hpp"

namespace ffct::native {

class Solver {
 public:
  virtual ~Solver() = default;
  /// Solve ``eq`` into ``qdd`` (nv; fixed columns get their given values). The given
  /// accelerations' contribution is subtracted from ``eq.h`` and ``eq.t`` in place.
  virtual double solve(Equation& eq, VectorRef qdd) = 0;
  /// The algorithm of each block ("lu", "least-norm", "kkt", "eliminate/...",
  /// "hub/..."), comma-separated, for tests and benchmarks.
  virtual std::string name() const = 0;
  /// How many steps a hub block handed to the dense elimination (hub.cpp).
  virtual long fallbacks() const = 0;
};

/// How structured blocks are solved: "auto" (by arms when the block's task rows split
/// into two or more independent arms, "hub", else densely, "eliminate"), or
/// either one forced.
/// ``cond_limit`` is the controller's: the hub solver certifies its verdict against it
/// and hands a doubtful step to the dense elimination, whose estimate is the reference's.
std::unique_ptr<Solver> make_solver(const Equation& eq, const std::vector<BlockLayout>& blocks,
                                    const std::vector<Index>& unused, bool structured,
                                    const std::string& method, double cond_limit);

}  // namespace ffct::native
