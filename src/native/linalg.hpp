// Dense factorizations of the small systems one control step solves, each with the
// condition estimate the controllers compare with their limit.
//
// Convention (shared with the Python path, ffct/solve/dense.py): a condition estimate is
// a 1-norm condition number |A|_1 |A^-1|_1, with |A^-1|_1 exact for small matrices and
// else the Hager-Higham estimate (LAPACK xLACON, what xGECON/xPOCON use); +inf for an
// exactly singular (or, for Cholesky, not positive definite) matrix; NaN when an input
// was not finite. Every estimate is formed by one function, condition_1(), so that a
// scale-free (equilibrated) condition number is one change there.
//
// A factorization is compared with the controller's limit only: when a certified upper
// bound (from the triangular factors' comparison matrices, two triangular solves)
// already proves the estimate below the limit, that bound is returned and the
// estimate, which costs n solves or an inverse, is not formed. Above the limit (or
// when the bound is too loose to tell) the estimate decides, as on the Python side.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

// ``FFCT_CLONES`` before a hot kernel: it is also compiled for x86-64-v3 (AVX2, FMA) and
// that version chosen at load time where the processor has it (GCC's function
// multiversioning through glibc's ifunc); the baseline version runs everywhere else, so
// the wheel stays portable (no -march flag). Elsewhere: the baseline version only.
#if defined(__x86_64__) && defined(__GLIBC__) && defined(__GNUC__) && !defined(__clang__) && \
    __GNUC__ >= 11
#define FFCT_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define FFCT_CLONES
#endif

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

/// Largest order whose inverse is formed exactly for its 1-norm; above it the
/// Hager-Higham estimate. Up to about this order an exact inverse costs fewer
/// operations than the estimate's few solves (n^3 against ~20 n^2), and the step reuses
/// it. Eigen's own rcond() allocates its vectors at every call, which costs more than a
/// 7 x 7 solve.
inline constexpr Index kExactInverseMax = 16;

// Small dense kernels by plain loops over column-major storage: at these orders
// Eigen's blocked kernels cost more than the arithmetic. Columns are contiguous, so
// each inner loop is an axpy or a dot product between two distinct columns
// (``__restrict__``: they never alias), which the compiler vectorizes.

/// ``y[0:n] -= x[0:n] * f``.
inline void axpy_minus(double* __restrict__ y, const double* __restrict__ x, double f, Index n) {
  for (Index i = 0; i < n; ++i) y[i] -= x[i] * f;
}

/// ``sum x[0:n] * y[0:n]``.
inline double dot(const double* __restrict__ x, const double* __restrict__ y, Index n) {
  double s = 0.0;
  for (Index i = 0; i < n; ++i) s += x[i] * y[i];
  return s;
}

/// ``x <- L^-1 x`` for the lower triangle of ``l`` (unit diagonal if ``Unit``).
template <bool Unit, typename L, typename X>
void solve_lower(const L& l, X& x) {
  const Index n = l.rows(), ld = l.outerStride();
  const double* lp = l.data();
  for (Index c = 0; c < x.cols(); ++c) {
    double* xc = &x.coeffRef(0, c);
    const Index inc = x.innerStride();
    if (inc != 1) {  // a row of a matrix: plain indexing
      for (Index k = 0; k < n; ++k) {
        if (!Unit) xc[k * inc] /= lp[k + k * ld];
        for (Index i = k + 1; i < n; ++i) xc[i * inc] -= lp[i + k * ld] * xc[k * inc];
      }
      continue;
    }
    for (Index k = 0; k < n; ++k) {
      if (!Unit) xc[k] /= lp[k + k * ld];
      axpy_minus(xc + k + 1, lp + k + 1 + k * ld, xc[k], n - k - 1);
    }
  }
}

/// ``x <- U^-1 x`` for the upper triangle of ``u``.
template <typename U, typename X>
void solve_upper(const U& u, X& x) {
  const Index n = u.rows(), ld = u.outerStride();
  const double* up = u.data();
  for (Index c = 0; c < x.cols(); ++c) {
    double* xc = &x.coeffRef(0, c);
    const Index inc = x.innerStride();
    for (Index k = n - 1; k >= 0; --k) {
      xc[k * inc] /= up[k + k * ld];
      if (inc == 1) {
        axpy_minus(xc, up + k * ld, xc[k], k);
      } else {
        for (Index i = 0; i < k; ++i) xc[i * inc] -= up[i + k * ld] * xc[k * inc];
      }
    }
  }
}

/// ``x <- L^-T x`` for the lower triangle of ``l`` (unit diagonal if ``Unit``).
template <bool Unit, typename L, typename X>
void solve_lower_transposed(const L& l, X& x) {
  const Index n = l.rows(), ld = l.outerStride();
  const double* lp = l.data();
  for (Index c = 0; c < x.cols(); ++c)
    for (Index i = n - 1; i >= 0; --i) {
      double s = x(i, c);
      for (Index k = i + 1; k < n; ++k) s -= lp[k + i * ld] * x(k, c);
      x(i, c) = Unit ? s : s / lp[i + i * ld];
    }
}

/// ``x <- U^-T x`` for the upper triangle of ``u``.
template <typename U, typename X>
void solve_upper_transposed(const U& u, X& x) {
  const Index n = u.rows(), ld = u.outerStride();
  const double* up = u.data();
  for (Index c = 0; c < x.cols(); ++c)
    for (Index i = 0; i < n; ++i) {
      double s = x(i, c);
      for (Index k = 0; k < i; ++k) s -= up[k + i * ld] * x(k, c);
      x(i, c) = s / up[i + i * ld];
    }
}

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

/// ``|A^-1|_1`` and ``|A^-1|_inf`` of a factored matrix: exact (from the inverse) or
/// upper bounds (``upper``), else the 1-norm estimated (a lower bound) and the
/// infinity norm unknown.
struct InverseNorms {
  double one = kNaN;
  double inf = kInf;
  bool upper = false;
};

/// Upper bounds of ``|T^-1|_1`` and ``|T^-1|_inf`` for the lower (``Lower``) or upper
/// triangle of ``t`` (unit diagonal if ``Unit``): ``|T^-1| <= M(T)^-1`` entrywise for the
/// comparison matrix M(T) (|t_ii| on the diagonal, -|t_ij| off it), whose inverse is
/// nonnegative, so the norms are those of ``M(T)^-T e`` and ``M(T)^-1 e`` (Higham,
/// Accuracy and Stability of Numerical Algorithms, Sec. 8.3).
template <bool Lower, bool Unit>
void comparison_bounds(const Matrix& t, Vector& y, double* one, double* inf) {
  const Index n = t.rows();
  y.resize(n);
  auto diag = [&](Index i) { return Unit ? 1.0 : std::abs(t(i, i)); };
  // M^-1 e: substitution in the triangle's order, by columns
  y.setOnes();
  for (Index s = 0; s < n; ++s) {
    const Index k = Lower ? s : n - 1 - s;
    y[k] /= diag(k);
    const double* col = &t(0, k);
    if (Lower) {
      for (Index i = k + 1; i < n; ++i) y[i] += std::abs(col[i]) * y[k];
    } else {
      for (Index i = 0; i < k; ++i) y[i] += std::abs(col[i]) * y[k];
    }
  }
  *inf = n ? y.maxCoeff() : 0.0;
  // M^-T e: substitution in the other order, by dot products with the columns
  for (Index s = 0; s < n; ++s) {
    const Index i = Lower ? n - 1 - s : s;
    const double* col = &t(0, i);
    double sum = 1.0;
    if (Lower) {
      for (Index k = i + 1; k < n; ++k) sum += std::abs(col[k]) * y[k];
    } else {
      for (Index k = 0; k < i; ++k) sum += std::abs(col[k]) * y[k];
    }
    y[i] = sum / diag(i);
  }
  *one = n ? y.maxCoeff() : 0.0;
}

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
    norms.upper = true;
  } else {
    x.resize(n);
    y.resize(n);
    norms.one = inverse_norm1_estimate(solve, solve_t, x, y);
    norms.inf = kInf;
    norms.upper = false;
  }
  return anorm * norms.one;
}

/// Square solve ``A x = b`` by Gaussian elimination with partial pivoting (LAPACK
/// xGETF2's pivots): the paper's Eqs. (5), (8) and (12).
class SquareSolver {
 public:
  /// ``exact_max``: largest order whose inverse (norms) is exact (kExactInverseMax).
  explicit SquareSolver(Index n = 0, Index exact_max = kExactInverseMax)
      : lu_(n, n), piv_(n), inv_(n, n), x_(n), y_(n), exact_max_(exact_max) {}

  /// Factor ``a`` (n x n); returns its condition estimate, or a bound of it when the
  /// bound is at most ``limit``.
  double factor(const ConstMatrixRef& a, double limit = kInf) {
    norms_ = InverseNorms{};
    if (!a.allFinite()) return kNaN;
    anorm_ = norm1(a);
    lu_ = a;
    const Index n = a.rows();
    bool singular = false;
    for (Index k = 0; k < n; ++k) {  // right-looking, column-oriented
      Index p = k;
      double best = std::abs(lu_(k, k));
      for (Index i = k + 1; i < n; ++i)
        if (std::abs(lu_(i, k)) > best) best = std::abs(lu_(p = i, k));
      piv_[k] = p;
      if (p != k) lu_.row(k).swap(lu_.row(p));
      const double d = lu_(k, k);
      if (d == 0.0) {
        singular = true;
        continue;
      }
      double* col = &lu_(0, k);
      for (Index i = k + 1; i < n; ++i) col[i] /= d;
      for (Index j = k + 1; j < n; ++j) {
        double* cj = &lu_(0, j);
        if (cj[k] != 0.0) axpy_minus(cj + k + 1, col + k + 1, cj[k], n - k - 1);
      }
    }
    if (singular) {
      norms_.one = norms_.inf = kInf;
      return kInf;
    }
    double l1, linf, u1, uinf;  // |A^-1| <= |U^-1| |L^-1| (P a permutation)
    comparison_bounds<true, true>(lu_, x_, &l1, &linf);
    comparison_bounds<false, false>(lu_, x_, &u1, &uinf);
    if (anorm_ * u1 * l1 <= limit) {
      norms_ = InverseNorms{u1 * l1, uinf * linf, true};
      return anorm_ * norms_.one;
    }
    return condition_1(
        anorm_, n, exact_max_,
        [this](Matrix& m) {
          m.setIdentity();
          permute(m);
          solve_lower<true>(lu_, m);
          solve_upper(lu_, m);
        },
        [this](Vector& v) { solve_in_place(v); },
        [this](Vector& v) { solve_transposed_in_place(v); }, inv_, x_, y_, norms_);
  }

  /// The factored matrix's inverse norms and 1-norm (after factor()).
  const InverseNorms& inverse_norms() const { return norms_; }
  double norm() const { return anorm_; }

  /// The exact inverse norms in place of the bounds (up to ``exact_max``); false if not.
  bool exact_inverse_norms() {
    const Index n = lu_.rows();
    if (n > exact_max_ || !std::isfinite(norms_.one)) return false;
    inv_.setIdentity(n, n);
    permute(inv_);
    solve_lower<true>(lu_, inv_);
    solve_upper(lu_, inv_);
    norms_ = InverseNorms{norm1(inv_), n ? inv_.cwiseAbs().rowwise().sum().maxCoeff() : 0.0,
                          true};
    return true;
  }

  /// ``b <- A^-1 b`` for one or several right-hand sides (columns of b).
  template <typename Rhs>
  void solve_in_place(Rhs& b) const {
    permute(b);
    solve_lower<true>(lu_, b);
    solve_upper(lu_, b);
  }

  /// ``b <- A^-T b``.
  template <typename Rhs>
  void solve_transposed_in_place(Rhs& b) const {
    solve_upper_transposed(lu_, b);
    solve_lower_transposed<true>(lu_, b);
    for (Index k = lu_.rows() - 1; k >= 0; --k)
      if (piv_[k] != k) b.row(k).swap(b.row(piv_[k]));
  }

 private:
  template <typename Rhs>
  void permute(Rhs& b) const {
    for (Index k = 0; k < lu_.rows(); ++k)
      if (piv_[k] != k) b.row(k).swap(b.row(piv_[k]));
  }

  Matrix lu_;
  Eigen::Matrix<Index, Eigen::Dynamic, 1> piv_;
  Matrix inv_;
  Vector x_, y_;
  Index exact_max_;
  InverseNorms norms_;
  double anorm_ = kNaN;
};

/// Cholesky factor ``G = L L^T`` of a symmetric positive definite matrix (LAPACK
/// xPOTF2's), with ``sqrt(cond_1(G))`` (the least-norm solves' condition estimate,
/// which approximates cond(A) for G = A A^T, exactly so in the 2-norm).
class GramSolver {
 public:
  explicit GramSolver(Index m = 0) : l_(m, m), linv_(m, m), inv_(m, m), x_(m), y_(m) {}

  /// Factor ``g`` (only its lower triangle is read); returns ``sqrt(cond_1(g))``, or a
  /// bound of it when the bound is at most ``limit``.
  double factor(const ConstMatrixRef& g, double limit = kInf) {
    norms_ = InverseNorms{};
    gnorm_ = symmetric_norm1(g);  // NaN or inf unless the lower triangle is finite
    if (!std::isfinite(gnorm_)) return kNaN;
    const Index n = g.rows();
    l_ = g;
    for (Index k = 0; k < n; ++k) {  // right-looking, column-oriented, lower triangle
      const double d = l_(k, k);
      if (!(d > 0.0)) {
        norms_.one = norms_.inf = kInf;
        return kInf;
      }
      const double r = std::sqrt(d);
      double* col = &l_(0, k);
      col[k] = r;
      for (Index i = k + 1; i < n; ++i) col[i] /= r;
      for (Index j = k + 1; j < n; ++j) axpy_minus(&l_(j, j), col + j, col[j], n - j);
    }
    double one, inf;  // |G^-1|_1 <= |L^-T|_1 |L^-1|_1 = |L^-1|_inf |L^-1|_1
    comparison_bounds<true, false>(l_, x_, &one, &inf);
    if (gnorm_ * one * inf <= limit * limit) {
      norms_ = InverseNorms{one * inf, one * inf, true};
      return std::sqrt(gnorm_ * norms_.one);
    }
    auto solve = [this](Vector& v) { solve_in_place(v); };
    return std::sqrt(condition_1(
        gnorm_, n, kExactInverseMax,
        [this, n](Matrix& m) {  // the lower triangle of G^-1 = L^-T L^-1, mirrored
          linv_.setZero();
          for (Index j = 0; j < n; ++j) {  // column j of L^-1: L x = e_j from row j on
            double* x = &linv_(0, j);
            x[j] = 1.0;
            for (Index k = j; k < n; ++k) {
              x[k] /= l_(k, k);
              axpy_minus(x + k + 1, &l_(k + 1 < n ? k + 1 : k, k), x[k], n - k - 1);
            }
          }
          for (Index j = 0; j < n; ++j)
            for (Index i = j; i < n; ++i)
              m(i, j) = m(j, i) = dot(&linv_(i, i), &linv_(i, j), n - i);
        },
        solve, solve, inv_, x_, y_, norms_));
  }

  /// ``|G^-1|`` (after factor()) and ``|G|_1``.
  const InverseNorms& inverse_norms() const { return norms_; }
  double norm() const { return gnorm_; }

  template <typename Rhs>
  void solve_in_place(Rhs& b) const {
    solve_lower<false>(l_, b);
    solve_lower_transposed<false>(l_, b);
  }
  /// ``b <- L^-1 b``: whitened rows, so that ``B^T G^-1 C = (L^-1 B)^T (L^-1 C)``.
  template <typename Rhs>
  void whiten_in_place(Rhs& b) const {
    solve_lower<false>(l_, b);
  }
  /// ``b <- L^-T b``, the second half of a solve with G.
  template <typename Rhs>
  void unwhiten_in_place(Rhs& b) const {
    solve_lower_transposed<false>(l_, b);
  }

 private:
  Matrix l_, linv_, inv_;
  Vector x_, y_;
  InverseNorms norms_;
  double gnorm_ = kNaN;
};

/// Least-norm (``damping2 = 0``) or damped least-squares solve for a wide ``A`` (m <= n):
/// ``x = A^T (A A^T + damping2 I)^-1 r``, the smallest ``x`` with ``A x = r`` (exactly
/// when undamped). One Cholesky factor of the Gram matrix ``G``.
class LeastNormSolver {
 public:
  explicit LeastNormSolver(Index m = 0) : gram_(Matrix::Zero(m, m)), chol_(m), y_(m) {}

  /// Factor ``G = A A^T + damping2 I`` (``+ diag(diagonal)`` instead when given); returns ``sqrt(cond_1(G))`` (or a bound of it
  /// at most ``limit``, see GramSolver).
  double factor(const ConstMatrixRef& a, double damping2, double limit = kInf,
                const Vector* diagonal = nullptr) {
    if (!a.allFinite()) return kNaN;
    const Index m = a.rows(), n = a.cols();  // the lower triangle of A A^T + damping2 I
    for (Index j = 0; j < m; ++j)
      for (Index i = j; i < m; ++i)
        gram_(i, j) = i == j ? (diagonal ? (*diagonal)[i] : damping2) : 0.0;
    for (Index k = 0; k < n; ++k) {
      const double* ak = a.data() + k * a.outerStride();
      for (Index j = 0; j < m; ++j) axpy_minus(&gram_(j, j), ak + j, -ak[j], m - j);
    }
    return chol_.factor(gram_, limit);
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
