// Dense factorizations of the small systems one control step solves, each with the
// condition estimate the controllers compare with their limit.
//
// Convention (shared with the Python path): a condition estimate is a 1-norm condition
// number, exact for small matrices, else LAPACK xGECON's Hager-Higham estimate; +inf
// for an exactly singular matrix; NaN when an input was not finite.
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

/// 1-norm of a matrix (largest absolute column sum).
inline double norm1(const ConstMatrixRef& a) {
  return a.size() ? a.cwiseAbs().colwise().sum().maxCoeff() : 0.0;
}

/// Largest order whose inverse is formed exactly for its 1-norm (an arm block); above
/// it (the hub system, dense systems) the Hager-Higham estimate (LAPACK xLACON), a
/// few solves instead of n. Eigen's own rcond() allocates its vectors at every call,
/// which costs more than a 7 x 7 solve.
inline constexpr Index kExactInverseMax = 8;

/// Hager's estimate of ``|A^-1|_1`` as refined by Higham (LAPACK xLACON), from
/// ``solve(x)`` (x <- A^-1 x) and ``solve_t(x)`` (x <- A^-T x); x and y are n-vectors
/// of work space.
template <typename Solve, typename SolveT>
double inverse_norm1_estimate(Solve&& solve, SolveT&& solve_t, Vector& x, Vector& y) {
  const Index n = x.size();
  x.setConstant(1.0 / static_cast<double>(n));
  double est = 0.0;
  Index last = -1;
  for (int it = 0; it < 5; ++it) {
    y = x;
    solve(y);
    est = y.lpNorm<1>();
    for (Index i = 0; i < n; ++i) x[i] = y[i] >= 0.0 ? 1.0 : -1.0;
    solve_t(x);
    Index j = 0;
    const double zmax = x.cwiseAbs().maxCoeff(&j);
    if (it > 0 && (j == last || zmax <= est)) break;
    last = j;
    x.setZero();
    x[j] = 1.0;
  }
  // Higham's alternative vector guards against the estimator's rare failures
  const double step = 1.0 / static_cast<double>(std::max<Index>(n - 1, 1));
  for (Index i = 0; i < n; ++i) y[i] = (i % 2 == 0 ? 1.0 : -1.0) * (1.0 + i * step);
  solve(y);
  return std::max(est, 2.0 * y.lpNorm<1>() / (3.0 * static_cast<double>(n)));
}

/// Square solve ``A x = b`` by Gaussian elimination with partial pivoting: the
/// paper's Eqs. (5), (8) and (12).
class SquareSolver {
 public:
  explicit SquareSolver(Index n = 0) : lu_(n), inv_(n, n), x_(n), y_(n) {}

  /// Factor ``a`` (n x n); returns its condition estimate.
  double factor(const ConstMatrixRef& a) {
    if (!a.allFinite()) return kNaN;
    const double anorm = norm1(a);
    lu_.compute(a);
    if ((lu_.matrixLU().diagonal().array() == 0.0).any()) return kInf;
    return anorm * inverse_norm1();
  }

  /// ``b <- A^-1 b`` for one or several right-hand sides (columns of b).
  template <typename Rhs>
  void solve_in_place(Rhs&& b) const {
    b = lu_.permutationP() * b;
    lu_.matrixLU().template triangularView<Eigen::UnitLower>().solveInPlace(b);
    lu_.matrixLU().template triangularView<Eigen::Upper>().solveInPlace(b);
  }

  /// ``b <- A^-T b``.
  template <typename Rhs>
  void solve_transposed_in_place(Rhs&& b) const {
    lu_.matrixLU().template triangularView<Eigen::Upper>().transpose().solveInPlace(b);
    lu_.matrixLU().template triangularView<Eigen::UnitLower>().transpose().solveInPlace(b);
    b = lu_.permutationP().transpose() * b;
  }

 private:
  double inverse_norm1() {
    if (lu_.rows() <= kExactInverseMax) {
      inv_.setIdentity();
      solve_in_place(inv_);
      return norm1(inv_);
    }
    return inverse_norm1_estimate([this](Vector& v) { solve_in_place(v); },
                                  [this](Vector& v) { solve_transposed_in_place(v); }, x_, y_);
  }

  Eigen::PartialPivLU<Matrix> lu_;
  Matrix inv_;
  Vector x_, y_;
};

/// Least-norm (``damping2 = 0``) or damped least-squares solve for a wide ``A`` (m <= n):
/// ``x = A^T (A A^T + damping2 I)^-1 r``, the smallest ``x`` with ``A x = r`` (exactly
/// when undamped). One Cholesky factor ``L L^T`` of the Gram matrix ``G``.
class LeastNormSolver {
 public:
  explicit LeastNormSolver(Index m = 0) : gram_(m, m), llt_(m), inv_(m, m), x_(m), y_(m) {}

  /// Factor ``G = A A^T + damping2 I``; returns the square root of cond_1(G), which
  /// approximates cond(A) (exactly so in the 2-norm).
  double factor(const ConstMatrixRef& a, double damping2) {
    if (!a.allFinite()) return kNaN;
    gram_.noalias() = a * a.transpose();
    gram_.diagonal().array() += damping2;
    const double gnorm = norm1(gram_);
    llt_.compute(gram_);
    if (llt_.info() != Eigen::Success) return kInf;
    return std::sqrt(gnorm * inverse_norm1());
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
  /// ``|G^-1|_1``: exactly from ``X = L^-1`` as ``|X^T X|_1`` for small m, else estimated.
  double inverse_norm1() {
    if (gram_.rows() <= kExactInverseMax) {
      inv_.setIdentity();
      llt_.matrixL().solveInPlace(inv_);
      gram_.noalias() = inv_.transpose() * inv_;  // G^-1 (the Gram matrix is not needed now)
      return norm1(gram_);
    }
    auto solve = [this](Vector& v) { llt_.solveInPlace(v); };
    return inverse_norm1_estimate(solve, solve, x_, y_);
  }

  Matrix gram_;
  Eigen::LLT<Matrix, Eigen::Lower> llt_;
  Matrix inv_;
  Vector x_, y_;
};

}  // namespace ffct::native
