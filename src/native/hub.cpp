// A structured block solved by arms: the body couples independent arm blocks through
// a small system ("hub") whose size does not grow with the number of arms.
//
// Unknowns: the body columns x_b (n_b) and the hard rows' multipliers mu (n_b). Per
// arm block k, with D = J[rows_k, cols_k], E = J[rows_k, body], H_k = H[:, cols_k],
// r = t_k - D x0_k, G = D D^T + damping2 I and lambda_k the task multipliers,
// stationarity gives
//
//     x_k      = x0_k - H_k^T mu - D^T lambda_k,
//     lambda_k = G^-1 (E x_b - D H_k^T mu - r),
//
// and the hard rows and the body's stationarity (its weight is 0) close the system
//
//     [ H_b - sum F^T G^-1 E      -sum (H_k H_k^T - F^T G^-1 F) ] [x_b]   [ h - sum (H_k x0_k + F^T G^-1 r) ]
//     [ sum E^T G^-1 E             H_b^T - sum E^T G^-1 F        ] [mu ] = [ sum E^T G^-1 r                  ]
//
// (its last block is the first one transposed, so it is not accumulated),
// with F = D H_k^T; joint columns no task moves (x = x0 - H_u^T mu) add -H_u H_u^T and
// -H_u x0_u to the first row. A square, undamped block has x_k = D^-1 (t_k - E x_b): its
// terms are those above with G^-1 = D^-T D^-1 and the mu column zero; when every block
// is square and no column is unused, the first row alone gives x_b (n_b unknowns).
//
// Each arm's terms are one pass over its columns: the products D D^T, D H_k^T, H_k H_k^T,
// D x0 and H_k x0 as rank-one updates from one gathered column [H_k; x0; D] per joint
// (fixed sizes for the usual 3 and 6 task rows, so the compiler unrolls them), the
// Cholesky factor of G (what the simplified step factors for the same arm), and one
// triangular solve of the panel [E F r]^T. The work grows with the number of arms, and
// nothing else does.
//
// The nondimensional scalings of the Python Structure (equation.hpp, Scale) are applied
// as the rows and columns are gathered: the hub solves ``diag(r) [H; J] diag(s) y =
// diag(r) [h; t]`` for ``y = x / s`` around ``x0 / s`` (see make_by_arms in solve.cpp for
// when that is the reference's nondimensional problem).
//
// The solution is the dense elimination's (the reduced rows J* = J_m - J_b H_b^-1 H_m
// under the rule), but not its condition estimate, whose matrix (J*, or J* J*^T) this
// algorithm never forms. Instead each step bounds that estimate from above with norms
// the arms' factorizations give (see bound()); when the bound does not prove the
// reference's verdict (the estimate <= the controller's limit), the step is solved
// again by the dense elimination, whose estimate is the reference's. So the verdicts
// are the reference's, and a regular step pays only the arms' work.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "blocks.hpp"

namespace ffct::native {

namespace {


/// LU with partial pivoting (LAPACK xGETF2's pivots and reciprocal scaling) of an
/// N x N matrix in fixed storage, with the factored matrix's 1-norm and upper bounds
/// of its inverse's norms from the factors' comparison matrices (linalg.hpp,
/// comparison_bounds), or, on request, the exact ones.
template <int N>
class SmallLu {
 public:
  /// Factor ``a`` (column-major, leading dimension ``lda``); returns the bound of
  /// cond_1, or, when that is above ``limit``, the exact cond_1 (+inf: singular; NaN:
  /// not finite). ``both``: bound |A^-1|_inf too (else only |A^-1|_1).
  FFCT_CLONES double factor(const double* a, Index lda, double limit, bool both) {
    norms_ = InverseNorms{};
    double anorm = 0.0;
    for (int j = 0; j < N; ++j) {
      double sum = 0.0;
      for (int i = 0; i < N; ++i) {
        const double x = a[i + j * lda];
        lu_[i + j * N] = x;
        sum += std::abs(x);
      }
      anorm = std::isnan(sum) ? sum : std::max(anorm, sum);
    }
    if (!std::isfinite(anorm)) return kNaN;
    for (int k = 0; k < N; ++k) {
      double* ck = lu_ + k * N;
      int p = k;
      double best = std::abs(ck[k]);
      for (int i = k + 1; i < N; ++i)
        if (std::abs(ck[i]) > best) best = std::abs(ck[p = i]);
      piv_[k] = p;
      if (p != k)
        for (int j = 0; j < N; ++j) std::swap(lu_[k + j * N], lu_[p + j * N]);
      if (ck[k] == 0.0) {
        norms_.one = norms_.inf = kInf;
        return kInf;
      }
      const double r = 1.0 / ck[k];
      inv_[k] = r;
      for (int i = k + 1; i < N; ++i) ck[i] *= r;
      for (int j = k + 1; j < N; ++j) {
        double* __restrict__ cj = lu_ + j * N;
        const double f = cj[k];
        for (int i = k + 1; i < N; ++i) cj[i] -= ck[i] * f;
      }
    }
    // |A^-1| <= |U^-1| |L^-1| (P a permutation): |T^-1|_1 from M(T)^-T e, |T^-1|_inf
    // from M(T)^-1 e
    double y[N];
    double l1 = 0.0, u1 = 0.0, linf = kInf, uinf = kInf;
    for (int i = N - 1; i >= 0; --i) {  // M(L)^-T e
      double sum = 1.0;
      for (int k = i + 1; k < N; ++k) sum += std::abs(lu_[k + i * N]) * y[k];
      y[i] = sum;
      l1 = std::max(l1, sum);
    }
    for (int i = 0; i < N; ++i) {  // M(U)^-T e
      double sum = 1.0;
      for (int k = 0; k < i; ++k) sum += std::abs(lu_[k + i * N]) * y[k];
      y[i] = sum * std::abs(inv_[i]);
      u1 = std::max(u1, y[i]);
    }
    if (both) {
      linf = uinf = 0.0;
      for (int i = 0; i < N; ++i) y[i] = 1.0;  // M(L)^-1 e
      for (int k = 0; k < N; ++k)
        for (int i = k + 1; i < N; ++i) y[i] += std::abs(lu_[i + k * N]) * y[k];
      for (int i = 0; i < N; ++i) linf = std::max(linf, y[i]);
      for (int i = 0; i < N; ++i) y[i] = 1.0;  // M(U)^-1 e
      for (int k = N - 1; k >= 0; --k) {
        y[k] *= std::abs(inv_[k]);
        for (int i = 0; i < k; ++i) y[i] += std::abs(lu_[i + k * N]) * y[k];
      }
      for (int i = 0; i < N; ++i) uinf = std::max(uinf, y[i]);
    }
    norms_ = InverseNorms{u1 * l1, uinf * linf, true};
    if (!(anorm * norms_.one <= limit)) exact_inverse_norms();
    return anorm * norms_.one;
  }

  const InverseNorms& inverse_norms() const { return norms_; }

  /// The exact inverse norms in place of the bounds; false if not factored.
  bool exact_inverse_norms() {
    if (!std::isfinite(norms_.one)) return false;
    double rows[N] = {}, col[N];
    double one = 0.0;
    for (int j = 0; j < N; ++j) {
      for (int i = 0; i < N; ++i) col[i] = i == j ? 1.0 : 0.0;
      solve_in_place(col);
      double sum = 0.0;
      for (int i = 0; i < N; ++i) {
        sum += std::abs(col[i]);
        rows[i] += std::abs(col[i]);
      }
      one = std::max(one, sum);
    }
    double inf = 0.0;
    for (int i = 0; i < N; ++i) inf = std::max(inf, rows[i]);
    norms_ = InverseNorms{one, inf, true};
    return true;
  }

  /// ``b <- A^-1 b``.
  void solve_in_place(double* b) const {
    for (int k = 0; k < N; ++k)
      if (piv_[k] != k) std::swap(b[k], b[piv_[k]]);
    for (int k = 0; k < N; ++k) {
      const double bk = b[k];
      const double* ck = lu_ + k * N;
      for (int i = k + 1; i < N; ++i) b[i] -= ck[i] * bk;
    }
    for (int k = N - 1; k >= 0; --k) {
      const double bk = b[k] * inv_[k];
      b[k] = bk;
      const double* ck = lu_ + k * N;
      for (int i = 0; i < k; ++i) b[i] -= ck[i] * bk;
    }
  }

 private:
  alignas(32) double lu_[N * N];
  double inv_[N];
  int piv_[N];
  InverseNorms norms_;
};

/// The norms one arm contributes to the hub's bound (see HubBlock::bound).
template <int NB>
struct ArmNorms {
  using VecB = Eigen::Matrix<double, NB, 1>;
  double d1 = 0, dinf = 0, e1 = 0, einf = 0, h1 = 0, hinf = 0;
  VecB e_colsum = VecB::Zero();  ///< column sums of |E| (the body columns)
  VecB h_rowsum = VecB::Zero();  ///< row sums of |H_k| (the hard rows)
  double ginv = kInf;            ///< an upper bound of |G^-1|_1 (G^-1 = D^-T D^-1 if square)
  // square arms only (the uncoupled bound)
  double dinv1 = kInf;           ///< an upper bound of |D^-1|_1
  VecB p_colsum = VecB::Zero();  ///< column sums of |D^-1 E|
};

/// What the arms add to the hub system [[A, B], [C, A^T]] [x_b; mu] = [top; bottom].
template <int NB>
struct HubSums {
  using MatB = Eigen::Matrix<double, NB, NB>;
  using VecB = Eigen::Matrix<double, NB, 1>;
  MatB a, b, c;
  VecB top, bottom;
};

/// One arm of the hub: its terms of the hub system, its norms, its back substitution.
/// ``rh``: the hard rows' scale factors; ``sb``: the body columns'.
template <int NB>
class HubArm {
 public:
  using VecB = Eigen::Matrix<double, NB, 1>;
  virtual ~HubArm() = default;
  virtual void add(const Equation& eq, HubSums<NB>& sums) = 0;
  virtual const ArmNorms<NB>& norms() const = 0;
  /// The arm's columns of y (the scaled unknowns) from the hub's x_b and mu.
  virtual void back_substitute(const VecB& xb, const VecB& mu, VectorRef y) = 0;
};

/// Where an arm reads its rows and columns, and their scale factors.
struct ArmLayout {
  std::vector<Index> rows, cols, hard, body;
  std::vector<double> rt, s, rh, sb;  ///< task rows', columns', hard rows', body columns' factors
};

/// A redundant (or damped) arm with M task rows (Dynamic: any), least norm through
/// the Cholesky factor of G = D D^T + damping2 I.
template <int NB, int M>
class RedundantArm final : public HubArm<NB> {
  using VecB = Eigen::Matrix<double, NB, 1>;
  static constexpr int K = M == Eigen::Dynamic ? Eigen::Dynamic : NB + 1 + M;
  static constexpr int P = 2 * NB + 1;
  using MatM = Eigen::Matrix<double, M, M>;
  using VecM = Eigen::Matrix<double, M, 1>;

 public:
  RedundantArm(ArmLayout lay, double damping2)
      : lay_(std::move(lay)), m_(lay_.rows.size()), n_(lay_.cols.size()), damping2_(damping2),
        vt_(NB + 1 + m_, n_), g_(m_, m_), dx0_(m_), panel_(P, m_), lam_(m_), work_(m_),
        rowsd_(m_), inv_(m_) {}

  void add(const Equation& eq, HubSums<NB>& sums) override { add_terms(eq, sums); }

  FFCT_CLONES void add_terms(const Equation& eq, HubSums<NB>& sums) {
    // plain loops over fixed trip counts (M, NB): the compiler unrolls and vectorizes
    // them; Eigen's small products would each be a call here
    const Index m = M == Eigen::Dynamic ? m_ : M, n = n_, k = NB + 1 + m;
    ArmNorms<NB>& nm = norms_;
    // one column [H_k; x0; D] per joint, scaled
    for (Index j = 0; j < n; ++j) {
      const Index c = lay_.cols[j];
      const double s = lay_.s[j];
      double* v = vt_.data() + j * k;
      for (int a = 0; a < NB; ++a) v[a] = eq.H(lay_.hard[a], c) * (lay_.rh[a] * s);
      v[NB] = eq.x0[c] / s;
      for (Index i = 0; i < m; ++i) v[NB + 1 + i] = eq.J(lay_.rows[i], c) * (lay_.rt[i] * s);
    }
    // D D^T, H_k D^T, H_k H_k^T, D x0, H_k x0 and the norms of D and H_k, column by column
    double* g = g_.data();
    double* ft = panel_.data();  // column i of the panel: [E_i; F_i; r_i] (F_i = (H_k D^T)[:, i])
    double hh[NB * NB] = {}, hx0[NB] = {}, hrow[NB] = {};
    for (Index i = 0; i < m * m; ++i) g[i] = 0.0;
    for (Index i = 0; i < m; ++i) {
      rowsd_[i] = 0.0;
      dx0_[i] = 0.0;
      for (int a = 0; a < NB; ++a) ft[i * P + NB + a] = 0.0;
    }
    double h1 = 0.0, d1 = 0.0;
    if constexpr (M != Eigen::Dynamic) {
      // one output column at a time, its sums in registers: column b of [F^T; x0^T D^T; G]
      // is sum_j v_j d_j[b] (v_j = [h_j; x0_j; d_j], contiguous), of [H H^T; x0^T H^T]
      // sum_j v_j[0..NB] h_j[b]
      for (int b = 0; b < M; ++b) {
        alignas(32) double acc[K] = {};
        for (Index j = 0; j < n; ++j) {
          const double* __restrict__ v = vt_.data() + j * K;
          const double db = v[NB + 1 + b];
          for (int a = 0; a < K; ++a) acc[a] += v[a] * db;
        }
        for (int a = 0; a < M; ++a) g[a + b * M] = acc[NB + 1 + a];
        for (int a = 0; a < NB; ++a) ft[b * P + NB + a] = acc[a];
        dx0_[b] = acc[NB];
      }
      for (int b = 0; b < NB; ++b) {
        alignas(32) double acc[NB + 1] = {};
        for (Index j = 0; j < n; ++j) {
          const double* __restrict__ v = vt_.data() + j * K;
          const double hb = v[b];
          for (int a = 0; a <= NB; ++a) acc[a] += v[a] * hb;
        }
        for (int a = 0; a < NB; ++a) hh[a + b * NB] = acc[a];
        hx0[b] = acc[NB];
      }
    } else {
      for (Index j = 0; j < n; ++j) {
        const double* v = vt_.data() + j * k;
        const double* h = v;
        const double* d = v + NB + 1;
        const double x0 = v[NB];
        for (Index b = 0; b < m; ++b) {
          const double db = d[b];
          for (Index a = 0; a < m; ++a) g[a + b * m] += d[a] * db;
          double* f = ft + b * P + NB;
          for (int a = 0; a < NB; ++a) f[a] += h[a] * db;
          dx0_[b] += db * x0;
        }
        for (int b = 0; b < NB; ++b) {
          const double hb = h[b];
          for (int a = 0; a < NB; ++a) hh[a + b * NB] += h[a] * hb;
          hx0[b] += hb * x0;
        }
      }
    }
    for (Index j = 0; j < n; ++j) {  // |H_k| and |D|: column sums (h1, d1) and row sums
      const double* v = vt_.data() + j * k;
      double hs = 0.0, ds = 0.0;
      for (int a = 0; a < NB; ++a) {
        hrow[a] += std::abs(v[a]);
        hs += std::abs(v[a]);
      }
      for (Index i = 0; i < m; ++i) {
        rowsd_[i] += std::abs(v[NB + 1 + i]);
        ds += std::abs(v[NB + 1 + i]);
      }
      h1 = std::max(h1, hs);
      d1 = std::max(d1, ds);
    }
    nm.h1 = h1;
    nm.d1 = d1;
    nm.hinf = 0.0;
    for (int a = 0; a < NB; ++a) {
      nm.h_rowsum[a] = hrow[a];
      nm.hinf = std::max(nm.hinf, hrow[a]);
    }
    nm.dinf = 0.0;
    for (Index i = 0; i < m; ++i) nm.dinf = std::max(nm.dinf, rowsd_[i]);
    // the panel's E rows (the body columns of the arm's task rows) and r = t - D x0
    nm.e_colsum.setZero();
    nm.einf = 0.0;
    for (Index i = 0; i < m; ++i) {
      const Index row = lay_.rows[i];
      const double rt = lay_.rt[i];
      double* e = ft + i * P;
      double es = 0.0;
      for (int a = 0; a < NB; ++a) {
        e[a] = eq.J(row, lay_.body[a]) * (rt * lay_.sb[a]);
        nm.e_colsum[a] += std::abs(e[a]);
        es += std::abs(e[a]);
      }
      nm.einf = std::max(nm.einf, es);
      e[2 * NB] = eq.t[row] * rt - dx0_[i];
    }
    nm.e1 = nm.e_colsum.maxCoeff();
    // G = L L^T (lower triangle in place), right-looking; inv_[k] = 1 / L(k, k)
    singular_ = false;
    for (Index kk = 0; kk < m; ++kk) {
      g[kk + kk * m] += damping2_;
      if (!std::isfinite(g[kk + kk * m])) singular_ = true;
    }
    for (Index kk = 0; kk < m && !singular_; ++kk) {
      const double dk = g[kk + kk * m];
      if (!(dk > 0.0) || !std::isfinite(dk)) {
        singular_ = true;
        break;
      }
      const double r = std::sqrt(dk), ri = 1.0 / r;
      g[kk + kk * m] = r;
      inv_[kk] = ri;
      double* col = g + kk * m;
      for (Index i = kk + 1; i < m; ++i) col[i] *= ri;
      for (Index j = kk + 1; j < m; ++j) {
        const double cj = col[j];
        double* gj = g + j * m;
        for (Index i = j; i < m; ++i) gj[i] -= col[i] * cj;
      }
    }
    if (singular_ || !std::isfinite(nm.e1 + nm.d1 + nm.h1)) {  // no bound: the dense path decides
      singular_ = true;
      nm.ginv = kInf;
      return;
    }
    // |G^-1|_1 <= |L^-T|_1 |L^-1|_1 = |L^-1|_inf |L^-1|_1, from L's comparison matrix
    {
      double* y = work_.data();
      for (Index i = 0; i < m; ++i) y[i] = 1.0;
      for (Index kk = 0; kk < m; ++kk) {  // M^-1 e, by columns
        y[kk] *= inv_[kk];
        const double* col = g + kk * m;
        for (Index i = kk + 1; i < m; ++i) y[i] += std::abs(col[i]) * y[kk];
      }
      double inf = 0.0, one = 0.0;
      for (Index i = 0; i < m; ++i) inf = std::max(inf, y[i]);
      for (Index i = m - 1; i >= 0; --i) {  // M^-T e
        const double* col = g + i * m;
        double sum = 1.0;
        for (Index kk = i + 1; kk < m; ++kk) sum += std::abs(col[kk]) * y[kk];
        y[i] = sum * inv_[i];
        one = std::max(one, y[i]);
      }
      nm.ginv = one * inf;
    }
    // whiten: panel <- panel L^-T (each column of the panel is a row of [E F r])
    for (Index i = 0; i < m; ++i) {
      double* pi = ft + i * P;
      for (Index kk = 0; kk < i; ++kk) {
        const double l = g[i + kk * m];
        const double* pk = ft + kk * P;
        for (int a = 0; a < P; ++a) pi[a] -= l * pk[a];
      }
      const double ri = inv_[i];
      for (int a = 0; a < P; ++a) pi[a] *= ri;
    }
    // C += E^T G^-1 E, A -= F^T G^-1 E, B += F^T G^-1 F - H_k H_k^T, and the right side
    double* sa = sums.a.data();
    double* sb = sums.b.data();
    double* sc = sums.c.data();
    for (int b = 0; b < NB; ++b) {  // column b of [C; -A] and of B, its sums in registers
      alignas(32) double acc[2 * NB] = {}, bcc[NB] = {};
      for (Index i = 0; i < m; ++i) {
        const double* __restrict__ e = ft + i * P;
        const double eb = e[b], fb = e[NB + b];
        for (int a = 0; a < 2 * NB; ++a) acc[a] += e[a] * eb;
        for (int a = 0; a < NB; ++a) bcc[a] += e[NB + a] * fb;
      }
      for (int a = 0; a < NB; ++a) {
        sc[a + b * NB] += acc[a];
        sa[a + b * NB] -= acc[NB + a];
        sb[a + b * NB] += bcc[a];
      }
    }
    for (Index i = 0; i < m; ++i) {
      const double* e = ft + i * P;
      const double r = e[2 * NB];
      for (int a = 0; a < NB; ++a) {
        sums.top[a] -= e[NB + a] * r;
        sums.bottom[a] += e[a] * r;
      }
    }
    for (int a = 0; a < NB * NB; ++a) sb[a] -= hh[a];
    for (int a = 0; a < NB; ++a) sums.top[a] -= hx0[a];
  }

  const ArmNorms<NB>& norms() const override { return norms_; }

  void back_substitute(const VecB& xb, const VecB& mu, VectorRef y) override {
    // lambda = L^-T (L^-1 E x_b - L^-1 F mu - L^-1 r); x = x0 - H_k^T mu - D^T lambda
    const Index m = M == Eigen::Dynamic ? m_ : M, k = NB + 1 + m;
    const double* g = g_.data();
    double* lam = lam_.data();
    for (Index i = 0; i < m; ++i) {
      const double* e = panel_.data() + i * P;
      double s = -e[2 * NB];
      for (int a = 0; a < NB; ++a) s += e[a] * xb[a] - e[NB + a] * mu[a];
      lam[i] = s;
    }
    for (Index i = m - 1; i >= 0; --i) {
      const double* col = g + i * m;
      double s = lam[i];
      for (Index kk = i + 1; kk < m; ++kk) s -= col[kk] * lam[kk];
      lam[i] = s * inv_[i];
    }
    for (Index j = 0; j < n_; ++j) {
      const double* v = vt_.data() + j * k;
      double x = v[NB];
      for (int a = 0; a < NB; ++a) x -= v[a] * mu[a];
      for (Index i = 0; i < m; ++i) x -= v[NB + 1 + i] * lam[i];
      y[lay_.cols[j]] = x;
    }
  }

 private:
  ArmLayout lay_;
  Index m_, n_;
  double damping2_;
  Eigen::Matrix<double, K, Eigen::Dynamic> vt_;  ///< per joint: [H_k; x0; D] (scaled)
  MatM g_;                                       ///< G, then its Cholesky factor (lower)
  VecM dx0_;
  Eigen::Matrix<double, P, M> panel_;  ///< [E F r]^T, whitened: [E F r]^T L^-T
  VecM lam_, work_, rowsd_, inv_;
  ArmNorms<NB> norms_;
  bool singular_ = false;
};

/// A square, undamped arm: x_k = a - P x_b with a = D^-1 t, P = D^-1 E (LU of D).
template <int NB>
class SquareArm final : public HubArm<NB> {
  using VecB = Eigen::Matrix<double, NB, 1>;
  using MatXB = Eigen::Matrix<double, Eigen::Dynamic, NB>;
  using MatBX = Eigen::Matrix<double, NB, Eigen::Dynamic>;

 public:
  SquareArm(ArmLayout lay, bool coupled)
      : lay_(std::move(lay)), n_(lay_.cols.size()), coupled_(coupled), d_(n_, n_), p_(n_, NB),
        hk_(NB, n_), a_(n_), x0_(n_), lu_(n_) {}

  void add(const Equation& eq, HubSums<NB>& sums) override {
    const Index n = n_;
    for (Index j = 0; j < n; ++j) {
      const Index c = lay_.cols[j];
      const double s = lay_.s[j];
      for (Index i = 0; i < n; ++i) d_(i, j) = eq.J(lay_.rows[i], c) * (lay_.rt[i] * s);
      for (int b = 0; b < NB; ++b) hk_(b, j) = eq.H(lay_.hard[b], c) * (lay_.rh[b] * s);
      x0_[j] = eq.x0[c] / s;
    }
    for (Index i = 0; i < n; ++i) {
      const Index row = lay_.rows[i];
      for (int b = 0; b < NB; ++b) p_(i, b) = eq.J(row, lay_.body[b]) * (lay_.rt[i] * lay_.sb[b]);
      a_[i] = eq.t[row] * lay_.rt[i];
    }
    ArmNorms<NB>& nm = norms_;
    nm.d1 = norm1(d_);
    nm.dinf = d_.cwiseAbs().rowwise().sum().maxCoeff();
    nm.e_colsum = p_.cwiseAbs().colwise().sum().transpose();
    nm.e1 = nm.e_colsum.maxCoeff();
    nm.einf = p_.cwiseAbs().rowwise().sum().maxCoeff();
    nm.h_rowsum = hk_.cwiseAbs().rowwise().sum();
    nm.h1 = hk_.cwiseAbs().colwise().sum().maxCoeff();
    nm.hinf = nm.h_rowsum.maxCoeff();
    lu_.factor(d_);  // bounds: see HubBlock::bound()
    const InverseNorms& inv = lu_.inverse_norms();
    nm.dinv1 = inv.upper ? inv.one : kInf;
    nm.ginv = inv.upper ? inv.inf * inv.one : kInf;  // |D^-T D^-1|_1 <= |D^-1|_inf |D^-1|_1
    lu_.solve_in_place(p_);
    lu_.solve_in_place(a_);
    nm.p_colsum = p_.cwiseAbs().colwise().sum().transpose();
    sums.a.noalias() -= hk_ * p_;
    sums.top.noalias() -= hk_ * a_;
    if (coupled_) {  // G^-1 = D^-T D^-1, F = D H_k^T, D^-1 r = a - x0
      sums.c.noalias() += p_.transpose() * p_;
      x0_ = a_ - x0_;
      sums.bottom.noalias() += p_.transpose() * x0_;
    }
  }

  const ArmNorms<NB>& norms() const override { return norms_; }

  void back_substitute(const VecB& xb, const VecB&, VectorRef y) override {
    a_.noalias() -= p_ * xb;
    for (Index j = 0; j < n_; ++j) y[lay_.cols[j]] = a_[j];
  }

 private:
  ArmLayout lay_;
  Index n_;
  bool coupled_;
  Matrix d_;
  MatXB p_;  ///< E, then P = D^-1 E
  MatBX hk_;
  Vector a_, x0_;
  SquareSolver lu_;
  ArmNorms<NB> norms_;
};

template <int NB>
std::unique_ptr<HubArm<NB>> make_arm(ArmLayout lay, double damping2, bool coupled) {
  const size_t m = lay.rows.size(), n = lay.cols.size();
  if (m == n && damping2 == 0.0) return std::make_unique<SquareArm<NB>>(std::move(lay), coupled);
  if (m == 6) return std::make_unique<RedundantArm<NB, 6>>(std::move(lay), damping2);
  if (m == 3) return std::make_unique<RedundantArm<NB, 3>>(std::move(lay), damping2);
  return std::make_unique<RedundantArm<NB, Eigen::Dynamic>>(std::move(lay), damping2);
}

/// The hub solver for a body of NB columns (6: free-flyer, 3: planar): the body
/// dimension of every product is fixed at compile time, so Eigen unrolls it.
template <int NB>
class HubBlock final : public BlockSolver {
  using MatB = Eigen::Matrix<double, NB, NB>;
  using MatBX = Eigen::Matrix<double, NB, Eigen::Dynamic>;
  using MatS = Eigen::Matrix<double, 2 * NB, 2 * NB>;
  using VecS = Eigen::Matrix<double, 2 * NB, 1>;
  using VecB = Eigen::Matrix<double, NB, 1>;

 public:
  HubBlock(const Equation& eq, const BlockLayout& layout, const std::vector<Block>& arms,
           std::vector<Index> unused, double cond_limit)
      : unused_(std::move(unused)), cond_limit_(cond_limit), damping2_(eq.damping2),
        fallback_(make_eliminating_block(eq, layout, cond_limit)) {
    const Index nb = layout.eliminate, nh = layout.hard.size();
    // the scale factor of every row and column the block reads (ones: unscaled)
    const bool scaled = !layout.scale.row.empty();
    std::vector<double> row_h(eq.n_hard(), 1.0), row_t(eq.n_task(), 1.0), column(eq.nv, 1.0);
    if (scaled) {
      for (Index i = 0; i < nh; ++i) row_h[layout.hard[i]] = layout.scale.row[i];
      for (size_t i = 0; i < layout.task.size(); ++i)
        row_t[layout.task[i]] = layout.scale.row[nh + i];
      for (size_t j = 0; j < layout.columns.size(); ++j)
        column[layout.columns[j]] = layout.scale.column[j];
    }
    body_.assign(layout.columns.begin(), layout.columns.begin() + nb);
    hard_ = layout.hard;
    rest_.assign(layout.columns.begin() + nb, layout.columns.end());
    for (Index i = 0; i < nb; ++i) {
      rh_[i] = row_h[hard_[i]];
      sb_[i] = column[body_[i]];
    }
    coupled_ = !unused_.empty() || eq.damping2 != 0.0;
    for (const Block& b : arms) coupled_ = coupled_ || b.rows.size() != b.columns.size();
    for (const Block& b : arms) {
      ArmLayout lay{b.rows, b.columns, hard_, body_, {}, {}, {}, {}};
      for (Index r : b.rows) lay.rt.push_back(row_t[r]);
      for (Index c : b.columns) lay.s.push_back(column[c]);
      lay.rh.assign(rh_.data(), rh_.data() + nb);
      lay.sb.assign(sb_.data(), sb_.data() + nb);
      arms_.push_back(make_arm<NB>(std::move(lay), eq.damping2, coupled_));
    }
    for (Index c : unused_) su_.push_back(column[c]);
    for (Index c : rest_) s_rest_.push_back(column[c]);
    hu_ = MatBX(nb, unused_.size());
    xu_ = Vector(unused_.size());
    s_.setZero();
    rhs_.setZero();
    y_ = Vector::Zero(eq.nv);
  }

  double solve(const Equation& eq, VectorRef qdd) override {
    MatB hb;
    for (int j = 0; j < NB; ++j)
      for (int i = 0; i < NB; ++i) hb(i, j) = eq.H(hard_[i], body_[j]) * (rh_[i] * sb_[j]);
    const double cond_b = lu_b_.factor(hb.data(), NB, cond_limit_, true);
    sums_.a = hb;
    sums_.b.setZero();
    sums_.c.setZero();
    for (int i = 0; i < NB; ++i) sums_.top[i] = eq.h[hard_[i]] * rh_[i];
    sums_.bottom.setZero();
    for (auto& arm : arms_) arm->add(eq, sums_);
    if (!unused_.empty()) {  // joints no task moves: x = x0 - H_u^T mu
      for (size_t j = 0; j < unused_.size(); ++j) {
        const Index c = unused_[j];
        for (int i = 0; i < NB; ++i) hu_(i, j) = eq.H(hard_[i], c) * (rh_[i] * su_[j]);
        xu_[j] = eq.x0[c] / su_[j];
      }
      sums_.b.noalias() -= hu_ * hu_.transpose();
      sums_.top.noalias() -= hu_ * xu_;
    }
    // the system is [[A, B], [C, A^T]]: its last block is the first one transposed;
    // only the factors' inverse norms (upper bounds) enter the verdict
    rhs_.template head<NB>() = sums_.top;
    if (coupled_) {
      s_.template topLeftCorner<NB, NB>() = sums_.a;
      s_.template topRightCorner<NB, NB>() = sums_.b;
      s_.template bottomLeftCorner<NB, NB>() = sums_.c;
      s_.template bottomRightCorner<NB, NB>() = sums_.a.transpose();
      rhs_.template tail<NB>() = sums_.bottom;
      lu_.factor(s_.data(), 2 * NB, kInf, false);
    } else {
      lu_square_.factor(sums_.a.data(), NB, kInf, false);
    }
    double bound = this->bound();
    if (!(bound <= cond_limit_) && (coupled_ ? lu_.exact_inverse_norms()
                                             : lu_square_.exact_inverse_norms()))
      bound = this->bound();  // a second, tighter try
    if (!(bound <= cond_limit_)) {  // not proven regular: the reference's own estimate
      ++fallbacks_;
      return fallback_->solve(eq, qdd);
    }
    if (coupled_)
      lu_.solve_in_place(rhs_.data());
    else
      lu_square_.solve_in_place(rhs_.data());
    const VecB xb = rhs_.template head<NB>();
    const VecB mu = coupled_ ? VecB(rhs_.template tail<NB>()) : VecB::Zero();
    for (int i = 0; i < NB; ++i) qdd[body_[i]] = sb_[i] * xb[i];
    for (auto& arm : arms_) arm->back_substitute(xb, mu, y_);
    if (!unused_.empty()) {
      xu_.noalias() -= hu_.transpose() * mu;
      for (size_t j = 0; j < unused_.size(); ++j) y_[unused_[j]] = xu_[j];
    }
    for (size_t j = 0; j < rest_.size(); ++j) qdd[rest_[j]] = s_rest_[j] * y_[rest_[j]];
    return worse(cond_b, bound);
  }

  std::string name() const override { return coupled_ ? "hub/least-norm" : "hub/lu"; }
  long fallbacks() const override { return fallbacks_; }

 private:
  /// An upper bound of the reduced system's condition estimate (the reference's):
  /// cond_1(J*) for square arms, sqrt(cond_1(J* J*^T + damping2 I)) else. From
  /// J* = D - E X with X = H_b^-1 H_m (D the arms' blocks, E the body columns), and
  /// J*^-1 = D^-1 + P S^-1 H_m D^-1 (P = D^-1 E; S the hub system) or, for the Gram
  /// matrix, G^-1 = B^-1 - V M^-1 V'^T (B the arms' Gram matrices, V and V' their
  /// inverses applied to [E, F], M the hub system): norms of products bounded by
  /// products of norms (every factor's inverse norms are upper bounds here: the factors
  /// are given no limit). +inf when a norm is only estimated (never proven).
  double bound() const {
    const InverseNorms& hb_inv = lu_b_.inverse_norms();
    const InverseNorms& s_inv = coupled_ ? lu_.inverse_norms() : lu_square_.inverse_norms();
    if (!hb_inv.upper || !s_inv.upper) return kInf;
    // |H_m|_1, |H_m|_inf over all joint columns of the block; |E|_1 over all its task rows
    double hm1 = 0.0, einf = 0.0, d1 = 0.0, dinf = 0.0;
    VecB h_rowsum = VecB::Zero(), e_colsum = VecB::Zero();
    for (const auto& arm : arms_) {
      const ArmNorms<NB>& nm = arm->norms();
      hm1 = std::max(hm1, nm.h1);
      h_rowsum += nm.h_rowsum;
      e_colsum += nm.e_colsum;
      einf = std::max(einf, nm.einf);
      d1 = std::max(d1, nm.d1);
      dinf = std::max(dinf, nm.dinf);
    }
    for (size_t j = 0; j < unused_.size(); ++j) {
      const auto col = hu_.col(j).cwiseAbs();
      h_rowsum += col;
      hm1 = std::max(hm1, col.sum());
    }
    const double hminf = h_rowsum.maxCoeff(), e1 = e_colsum.maxCoeff();
    const double x1 = hb_inv.one * hm1, xinf = hb_inv.inf * hminf;
    const double js1 = d1 + e1 * x1;  // |J*|_1
    if (!coupled_) {
      double dinv1 = 0.0, hd = 0.0;
      VecB colsum = VecB::Zero();
      for (const auto& arm : arms_) {
        const ArmNorms<NB>& nm = arm->norms();
        if (!(nm.dinv1 < kInf)) return kInf;
        dinv1 = std::max(dinv1, nm.dinv1);
        hd = std::max(hd, nm.h1 * nm.dinv1);
        colsum += nm.p_colsum;
      }
      const double p1 = colsum.maxCoeff();
      return js1 * (dinv1 + p1 * s_inv.one * hd);
    }
    const double jsinf = dinf + einf * xinf;  // |J*|_inf
    const double g1 = js1 * jsinf + damping2_;
    double binv = 0.0, v1 = 0.0, vinf = 0.0;
    for (const auto& arm : arms_) {
      const ArmNorms<NB>& nm = arm->norms();
      const double ginv = nm.ginv;
      if (!(ginv < kInf)) return kInf;
      const double u1 = std::max(nm.e1, nm.d1 * nm.hinf);  // |[E, F]|_1, F = D H_k^T
      const double uinf = nm.einf + nm.dinf * nm.h1;       // |[E, F]|_inf
      binv = std::max(binv, ginv);
      v1 += ginv * u1;
      vinf = std::max(vinf, ginv * uinf);
    }
    return std::sqrt(g1 * (binv + v1 * s_inv.one * vinf));
  }

  std::vector<Index> unused_, body_, rest_, hard_;
  std::vector<double> su_, s_rest_;
  VecB rh_, sb_;
  std::vector<std::unique_ptr<HubArm<NB>>> arms_;
  double cond_limit_, damping2_;
  HubSums<NB> sums_;
  MatBX hu_;
  MatS s_;
  Vector xu_, y_;
  VecS rhs_;
  SmallLu<NB> lu_b_, lu_square_;  ///< H_b; the hub system when every arm is square
  SmallLu<2 * NB> lu_;             ///< the hub system
  bool coupled_ = false;
  long fallbacks_ = 0;
  std::unique_ptr<BlockSolver> fallback_;
};

}  // namespace

std::unique_ptr<BlockSolver> make_hub_block(const Equation& eq, const BlockLayout& layout,
                                            double cond_limit, bool force) {
  const Index nb = layout.eliminate;
  // the hub eliminates exactly the momentum rows' body block, with unit joint weights
  if (static_cast<Index>(layout.hard.size()) != nb || !layout.reduced_unit_weights)
    return nullptr;
  if (!layout.scale.row.empty() &&
      (layout.scale.row.size() != layout.hard.size() + layout.task.size() ||
       layout.scale.column.size() != layout.columns.size()))
    throw std::invalid_argument("block scale: wrong number of factors");
  std::vector<Index> rest(layout.columns.begin() + nb, layout.columns.end());
  std::vector<Index> rows(layout.task);
  std::sort(rows.begin(), rows.end());
  std::sort(rest.begin(), rest.end());
  std::vector<RowGroup> groups;
  for (const RowGroup& g : eq.task_groups)
    if (std::binary_search(rows.begin(), rows.end(), g.first)) groups.push_back(g);
  std::vector<Index> unused;
  std::vector<Block> arms = decompose(groups, rest, &unused);
  for (const Block& b : arms)
    if (b.rows.size() > b.columns.size() || b.columns.empty()) return nullptr;
  // one arm: the dense elimination costs as much (benchmarks/bench_native.py); two or
  // more: the hub costs less, from two 3-row arms on
  if (!force && arms.size() < 2) return nullptr;
  if (nb == 6) return std::make_unique<HubBlock<6>>(eq, layout, arms, std::move(unused), cond_limit);
  if (nb == 3) return std::make_unique<HubBlock<3>>(eq, layout, arms, std::move(unused), cond_limit);
  return nullptr;
}

}  // namespace ffct::native
