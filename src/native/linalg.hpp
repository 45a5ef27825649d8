// Dense factorizations of the small systems one control step solves, each with the
// condition estimate the controllers compare with their limit.
//
// Convention (shared with the Python path, ffct/solve/dense.py): a condition estimate is
// a 1-norm condition number |A|_1 |A^-1|_1, with |A^-1|_1 exact for small matrices and
// else the Hager-Higham estimate (LAPACK xLACON, what xGECON/xPOCON use); +inf for an
// exactly singular (or, for Cholesky, not positive definite) matrix; NaN when an input
// was not finite. Every estimate is formed by one function, condition_1(), so that a
// scale-free (equilibrated) condition number is one change there.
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

/// 1-norm of a symmetric matrix from its lower triangle.
inline double symmetric_norm1(const ConstMatrixRef& g) {
  double best = 0.0;
  for (Index j = 0; j < g.cols(); ++j) {
    double sum = 0.0;
    for (Index i = 0; i < j; ++i) sum += std::abs(g(j, i));
    for (Index i = j; i < g.rows(); ++i) sum += std::abs(g(i, j));
    best = std::max(best, sum);
  }
  return best;
}

/// Largest order whose inverse is formed exactly for its 1-norm (an arm block); above
/// it the Hager-Higham estimate, a few solves instead of n. Eigen's own rcond()
/// allocates its vectors at every call, which costs more than a 7 x 7 solve.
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

/// ``|A^-1|_1`` and ``|A^-1|_inf`` of a factored matrix: exact (from the inverse) up to
/// an order, else the 1-norm estimated (a lower bound) and the infinity norm unknown.
struct InverseNorms {
  double one = kNaN;
  double inf = kInf;
  bool exact = false;
};

/// The one place a factorization becomes a condition estimate: ``|A|_1 |A^-1|_1``.
/// ``inverse(X)`` overwrites an n x n identity with ``A^-1`` (n <= exact_max), ``solve``
/// and ``solve_t`` apply ``A^-1`` and ``A^-T`` to a vector (the estimate, larger n). The
/// work space: ``inv`` (n x n, small n only), ``x`` and ``y`` (n). ``norms`` receives
/// the inverse's norms (for the bounds of hub.cpp).
template <typename Inverse, typename Solve, typename SolveT>
double condition_1(double anorm, Index n, Index exact_max, Inverse&& inverse, Solve&& solve,
                   SolveT&& solve_t, Matrix& inv, Vector& x, Vector& y, InverseNorms& norms) {
  if (n <= exact_max) {
    inv.setIdentity(n, n);
    inverse(inv);
    norms.one = norm1(inv);
    norms.inf = n ? inv.cwiseAbs().rowwise().sum().maxCoeff() : 0.0;
    norms.exact = true;
  } else {
    x.resize(n);
    y.resize(n);
    norms.one = inverse_norm1_estimate(solve, solve_t, x, y);
    norms.inf = kInf;
    norms.exact = false;
  }
  return anorm * norms.one;
}

/// Square solve ``A x = b`` by Gaussian elimination with partial pivoting: the
/// paper's Eqs. (5), (8) and (12).
class SquareSolver {
 public:
  /// ``exact_max``: largest order whose inverse norm is exact (kExactInverseMax).
  explicit SquareSolver(Index n = 0, Index exact_max = kExactInverseMax)
      : lu_(n), inv_(n, n), x_(n), y_(n), exact_max_(exact_max) {}

  /// Factor ``a`` (n x n); returns its condition estimate.
  double factor(const ConstMatrixRef& a) {
    norms_ = InverseNorms{};
    if (!a.allFinite()) return kNaN;
    anorm_ = norm1(a);
    lu_.compute(a);
    if ((lu_.matrixLU().diagonal().array() == 0.0).any()) {
      norms_.one = norms_.inf = kInf;
      return kInf;
    }
    return condition_1(
        anorm_, a.rows(), exact_max_, [this](Matrix& m) { solve_in_place(m); },
        [this](Vector& v) { solve_in_place(v); },
        [this](Vector& v) { solve_transposed_in_place(v); }, inv_, x_, y_, norms_);
  }

  /// The factored matrix's inverse norms and 1-norm (after factor()).
  const InverseNorms& inverse_norms() const { return norms_; }
  double norm() const { return anorm_; }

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
  Eigen::PartialPivLU<Matrix> lu_;
  Matrix inv_;
  Vector x_, y_;
  Index exact_max_;
  InverseNorms norms_;
  double anorm_ = kNaN;
};

/// Cholesky factor ``G = L L^T`` of a symmetric positive definite matrix, with
/// ``sqrt(cond_1(G))`` (the least-norm solves' condition estimate, which approximates
/// cond(A) for G = A A^T, exactly so in the 2-norm).
class GramSolver {
 public:
  explicit GramSolver(Index m = 0) : llt_(m), inv_(m, m), x_(m), y_(m) {}

  /// Factor ``g`` (only its lower triangle is read); returns ``sqrt(cond_1(g))``.
  double factor(const ConstMatrixRef& g) {
    norms_ = InverseNorms{};
    if (!g.allFinite()) return kNaN;
    gnorm_ = symmetric_norm1(g);
    llt_.compute(g);
    if (llt_.info() != Eigen::Success) {
      norms_.one = norms_.inf = kInf;
      return kInf;
    }
    auto solve = [this](Vector& v) { llt_.solveInPlace(v); };
    return std::sqrt(condition_1(
        gnorm_, g.rows(), kExactInverseMax,
        [this](Matrix& m) {  // G^-1 = L^-T L^-1
          llt_.matrixL().solveInPlace(m);
          llt_.matrixU().solveInPlace(m);
        },
        solve, solve, inv_, x_, y_, norms_));
  }

  /// ``|G^-1|`` (after factor()) and ``|G|_1``.
  const InverseNorms& inverse_norms() const { return norms_; }
  double norm() const { return gnorm_; }

  template <typename Rhs>
  void solve_in_place(Rhs&& b) const {
    llt_.solveInPlace(b);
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
  Eigen::LLT<Matrix, Eigen::Lower> llt_;
  Matrix inv_;
  Vector x_, y_;
  InverseNorms norms_;
  double gnorm_ = kNaN;
};

/// Least-norm (``damping2 = 0``) or damped least-squares solve for a wide ``A`` (m <= n):
/// ``x = A^T (A A^T + damping2 I)^-1 r``, the smallest ``x`` with ``A x = r`` (exactly
/// when undamped). One Cholesky factor of the Gram matrix ``G``.
class LeastNormSolver {
 public:
  explicit LeastNormSolver(Index m = 0) : gram_(m, m), chol_(m), y_(m) {}

  /// Factor ``G = A A^T + damping2 I``; returns ``sqrt(cond_1(G))``.
  double factor(const ConstMatrixRef& a, double damping2) {
    if (!a.allFinite()) return kNaN;
    gram_.setZero();
    gram_.selfadjointView<Eigen::Lower>().rankUpdate(a);
    gram_.diagonal().array() += damping2;
    return chol_.factor(gram_);
  }

  /// ``x = A^T G^-1 r`` with the factor of factor().
  void solve(const ConstMatrixRef& a, const ConstVectorRef& r, VectorRef x) {
    y_ = r;
    chol_.solve_in_place(y_);
    x.noalias() = a.transpose() * y_;
  }

  const GramSolver& gram() const { return chol_; }

 private:
  Matrix gram_;
  GramSolver chol_;
  Vector y_;
};

}  // namespace ffct::native
