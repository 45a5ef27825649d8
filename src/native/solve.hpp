// Solvers of the Equation (equation.hpp). The solution rule is CORE_SPEC.md's and
// independent of the algorithm:
//
// - rows == free columns and no damping: the unique solution;
// - otherwise: minimize sum_j w_j (x_j - x0_j)^2 + |J x - t|^2 / damping^2 subject to
//   H x = h (and J x = t exactly when damping == 0).
//
// Each solver is built once for an Equation's structure (sizes, supports) and owns its
// work space, so a step allocates nothing. solve() returns the condition estimate.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "equation.hpp"

namespace ffct::native {

class Solver {
 public:
  virtual ~Solver() = default;
  /// Solve ``eq`` into ``qdd`` (nv; fixed columns get their given values).
  virtual double solve(const Equation& eq, VectorRef qdd) = 0;
  /// Name of the algorithm, for tests and benchmarks.
  virtual std::string name() const = 0;
};

/// Independent blocks of task rows, no hard rows (the simplified controller, Eq. 12):
/// each block is the fixed-base Jacobian of one arm over its joint columns. Free
/// columns no task moves take x0.
std::unique_ptr<Solver> make_block_solver(const Equation& eq, bool split);

/// One system over all free columns (the paper's augmented Jacobian, Eq. 8): LU when
/// square, else the KKT system of the rule above.
std::unique_ptr<Solver> make_dense_solver(const Equation& eq);

/// Hard rows H = [H_b H_m] with H_b square over the zero-weight free columns (the body
/// block of the momentum rows: the composite inertia) eliminate those columns; the
/// generalized Jacobian ``J* = J_m - J_b H_b^-1 H_m`` is then solved densely.
std::unique_ptr<Solver> make_eliminating_solver(const Equation& eq);

/// The eliminating solver's answer computed by blocks: when every task group touches
/// one arm's columns (plus the body's), each arm block is factored alone, as in the
/// simplified controller, and the body couples them through a small system of
/// 2 x n_body unknowns (body accelerations and momentum multipliers). Linear in the
/// number of arms. Returns nullptr when the structure does not allow it.
std::unique_ptr<Solver> make_hub_solver(const Equation& eq);

}  // namespace ffct::native
