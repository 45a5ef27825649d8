// Dense factorizations of the small systems one control step solves, each with the
// condition estimate the controllers compare with their limit.
//
// Convention (shared with the Python path): a condition estimate is a 1-norm condition
// number (LAPACK xGECON's Hager-Higham estimator, Eigen's rcond()); +inf for an exactly
// singular matrix; NaN when an input was not finite.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ffct::native {

using Index = Eigen::Index;
using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;
using MatrixRef = Eigen::Ref<Matrix>;
using VectorRef = Eigen::Ref<Vector>;
using ConstMatrixRef = Eigen::Ref<const Matrix>;
using ConstVectorRef = Eigen::Ref<const Vector>;

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The worse of two condition estimates; NaN (a non-finite input) wins.
inline double worse(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return kNaN;
  return std::max(a, b);
}

/// Square solve ``A x = b`` by Gaussian elimination with partial pivoting: the
/// paper's Eqs. (5), (8) and (12).
class SquareSolver {
 public:
  explicit SquareSolver(Index n = 0) : lu_(n) {}

  /// Factor ``a`` (n x n); returns its condition estimate.
  double factor(const ConstMatrixRef& a) {
    if (!a.allFinite()) return kNaN;
    lu_.compute(a);
    if ((lu_.matrixLU().diagonal().array() == 0.0).any()) return kInf;
    const double rc = lu_.rcond();
    return rc > 0.0 ? 1.0 / rc : kInf;
  }

  /// ``b <- A^-1 b`` for one or several right-hand sides (columns of b).
  template <typename Rhs>
  void solve_in_place(Rhs&& b) const {
    b = lu_.permutationP() * b;
    lu_.matrixLU().template triangularView<Eigen::UnitLower>().solveInPlace(b);
    lu_.matrixLU().template triangularView<Eigen::Upper>().solveInPlace(b);
  }

 private:
  Eigen::PartialPivLU<Matrix> lu_;
};

/// Least-norm (``damping2 = 0``) or damped least-squares solve for a wide ``A`` (m <= n):
/// ``x = A^T (A A^T + damping2 I)^-1 r``, the smallest ``x`` with ``A x = r`` (exactly
/// when undamped). One Cholesky factor ``L L^T`` of the Gram matrix ``G``.
class LeastNormSolver {
 public:
  explicit LeastNormSolver(Index m = 0) : gram_(m, m), llt_(m), y_(m) {}

  /// Factor ``G = A A^T + damping2 I``; returns the square root of cond_1(G), which
  /// approximates cond(A) (exactly so in the 2-norm).
  double factor(const ConstMatrixRef& a, double damping2) {
    if (!a.allFinite()) return kNaN;
    gram_.setZero();
    gram_.diagonal().setConstant(damping2);
    gram_.selfadjointView<Eigen::Lower>().rankUpdate(a);
    llt_.compute(gram_);
    if (llt_.info() != Eigen::Success) return kInf;
    const double rc = llt_.rcond();
    return rc > 0.0 ? std::sqrt(1.0 / rc) : kInf;
  }

  /// ``x = A^T G^-1 r`` with the factor of :func:`factor`.
  void solve(const ConstMatrixRef& a, const ConstVectorRef& r, VectorRef x) {
    y_ = r;
    llt_.solveInPlace(y_);
    x.noalias() = a.transpose() * y_;
  }

  /// ``b <- L^-1 b``: whitened rows, so that ``B^T G^-1 C = (L^-1 B)^T (L^-1 C)``.
  template <typename Rhs>
  void whiten_in_place(Rhs&& b) const {
    llt_.matrixL().solveInPlace(b);
  }

  /// ``b <- L^-T b``, the second half of a solve with G.
  template <typename Rhs>
  void unwhiten_in_place(Rhs&& b) const {
    llt_.matrixU().solveInPlace(b);
  }

 private:
  Matrix gram_;
  Eigen::LLT<Matrix, Eigen::Lower> llt_;
  Vector y_;
};

}  // namespace ffct::native
