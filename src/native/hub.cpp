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
// The solution is the dense elimination's (the reduced rows J* = J_m - J_b H_b^-1 H_m
// under the rule), but not its condition estimate, whose matrix (J*, or J* J*^T) this
// algorithm never forms. Instead each step bounds that estimate from above with norms
// the arms' factorizations give (see bound()); when the bound does not prove the
// reference's verdict (the estimate <= the controller's limit), the step is solved
// again by the dense elimination, whose estimate is the reference's. So the verdicts
// are the reference's, and a regular step pays only the arms' work.
#include <algorithm>
#include <cmath>

#include "blocks.hpp"

namespace ffct::native {

namespace {

double norm_inf(const ConstMatrixRef& a) {
  return a.size() ? a.cwiseAbs().rowwise().sum().maxCoeff() : 0.0;
}

/// The hub solver for a body of NB columns (6: free-flyer, 3: planar): the body
/// dimension of every product is fixed at compile time, so Eigen unrolls it.
template <int NB>
class HubBlock final : public BlockSolver {
  using MatB = Eigen::Matrix<double, NB, NB>;
  using MatXB = Eigen::Matrix<double, Eigen::Dynamic, NB>;  ///< m x NB (E, F)
  using MatBX = Eigen::Matrix<double, NB, Eigen::Dynamic>;  ///< NB x n (H_k)
  using MatS = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 2 * NB, 2 * NB>;
  using VecS = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2 * NB, 1>;
  using VecB = Eigen::Matrix<double, NB, 1>;

 public:
  HubBlock(const Equation& eq, const BlockLayout& layout, std::vector<Block> arms,
           std::vector<Index> unused, double cond_limit)
      : layout_(layout), blocks_(std::move(arms)), unused_(std::move(unused)),
        cond_limit_(cond_limit), damping2_(eq.damping2),
        fallback_(make_eliminating_block(eq, layout, cond_limit)) {
    const Index nb = layout.eliminate;
    body_.assign(layout.columns.begin(), layout.columns.begin() + nb);
    rest_.assign(layout.columns.begin() + nb, layout.columns.end());
    hard_ = layout.hard;
    coupled_ = !unused_.empty() || eq.damping2 != 0.0;
    for (const Block& b : blocks_) {
      const Index m = b.rows.size(), n = b.columns.size();
      arms_.emplace_back(m, n, nb, m == n && eq.damping2 == 0.0);
      coupled_ = coupled_ || !arms_.back().square;
    }
    hu_ = MatBX(nb, unused_.size());
    xu_ = Vector(unused_.size());
    const Index size = coupled_ ? 2 * nb : nb;
    s_ = MatS(size, size);
    rhs_ = VecS(size);
    lu_b_ = SquareSolver(nb);
    lu_ = SquareSolver(size);
  }

  double solve(const Equation& eq, VectorRef qdd) override {
    const Index nb = body_.size();
    gather(eq.H, hard_, body_, hb_);
    const double cond_b = lu_b_.factor(hb_, cond_limit_);
    s_.setZero();
    s_.template topLeftCorner<NB, NB>() = hb_;
    for (Index i = 0; i < nb; ++i) rhs_[i] = eq.h[hard_[i]];
    if (coupled_) rhs_.template tail<NB>().setZero();
    double cond = 0.0;
    for (size_t k = 0; k < blocks_.size(); ++k) cond = worse(cond, add_arm(eq, k));
    if (!unused_.empty()) {  // joints no task moves: x = x0 - H_u^T mu
      gather(eq.H, hard_, unused_, hu_);
      s_.template topRightCorner<NB, NB>().noalias() -= hu_ * hu_.transpose();
      for (size_t j = 0; j < unused_.size(); ++j) xu_[j] = eq.x0[unused_[j]];
      rhs_.template head<NB>().noalias() -= hu_ * xu_;
    }
    // the system is [[A, B], [C, A^T]]: its last block is the first one transposed
    if (coupled_) s_.template bottomRightCorner<NB, NB>() = s_.template topLeftCorner<NB, NB>().transpose();
    lu_.factor(s_);  // only its inverse norms (upper bounds) enter the verdict
    double bound = this->bound(eq);
    if (!(bound <= cond_limit_) && lu_.exact_inverse_norms())  // a second, tighter try
      bound = this->bound(eq);
    if (!(bound <= cond_limit_)) {  // not proven regular: the reference's own estimate
      ++fallbacks_;
      return fallback_->solve(eq, qdd);
    }
    lu_.solve_in_place(rhs_);
    for (Index i = 0; i < nb; ++i) qdd[body_[i]] = rhs_[i];
    for (size_t k = 0; k < blocks_.size(); ++k) back_substitute(k, qdd);
    if (!unused_.empty()) {
      xu_.noalias() -= hu_.transpose() * rhs_.template tail<NB>();
      for (size_t j = 0; j < unused_.size(); ++j) qdd[unused_[j]] = xu_[j];
    }
    (void)cond;  // the arms' estimates enter the bound, not the result
    return worse(cond_b, bound);
  }

  std::string name() const override { return coupled_ ? "hub/least-norm" : "hub/lu"; }
  long fallbacks() const override { return fallbacks_; }

 private:
  struct Arm {
    Arm(Index m, Index n, Index nb, bool square_)
        : square(square_), d(m, n), e(m, nb), hk(nb, n), f(m, nb), r(m), x0(n), x(n), lam(m),
          lu(square_ ? n : 0), ln(square_ ? 0 : m) {}
    bool square;
    Matrix d;  ///< D = J[rows, cols]
    MatXB e;   ///< E = J[rows, body]; whitened (L^-1 E), or P = D^-1 E when square
    MatBX hk;  ///< H_k = H[:, cols]
    MatXB f;   ///< F = D H_k^T, whitened (L^-1 F)
    Vector r;   ///< t - D x0, whitened; a = D^-1 t when square
    Vector x0, x, lam;
    SquareSolver lu;
    LeastNormSolver ln;
    // norms for the bound, taken before the in-place solves
    double d1 = 0, dinf = 0, e1 = 0, einf = 0, h1 = 0, hinf = 0;
  };

  /// Factor arm k and add its terms to the hub system; returns its condition estimate.
  double add_arm(const Equation& eq, size_t k) {
    const Index nb = body_.size();
    const Block& blk = blocks_[k];
    Arm& arm = arms_[k];
    gather(eq.J, blk.rows, blk.columns, arm.d);
    gather(eq.J, blk.rows, body_, arm.e);
    gather(eq.H, hard_, blk.columns, arm.hk);
    for (size_t i = 0; i < blk.rows.size(); ++i) arm.r[i] = eq.t[blk.rows[i]];
    for (size_t j = 0; j < blk.columns.size(); ++j) arm.x0[j] = eq.x0[blk.columns[j]];
    arm.d1 = norm1(arm.d);
    arm.dinf = norm_inf(arm.d);
    arm.e1 = norm1(arm.e);
    arm.einf = norm_inf(arm.e);
    arm.h1 = norm1(arm.hk);
    arm.hinf = norm_inf(arm.hk);
    auto top_left = s_.template topLeftCorner<NB, NB>();
    auto top = rhs_.template head<NB>();
    if (arm.square) {  // x_k = a - P x_b with a = D^-1 t, P = D^-1 E
      const double cond = arm.lu.factor(arm.d);  // bounds: see bound()
      arm.lu.solve_in_place(arm.e);
      arm.lu.solve_in_place(arm.r);
      top_left.noalias() -= arm.hk * arm.e;
      top.noalias() -= arm.hk * arm.r;
      if (coupled_) {  // G^-1 = D^-T D^-1, F = D H_k^T, D^-1 r = a - x0
        s_.template bottomLeftCorner<NB, NB>().noalias() += arm.e.transpose() * arm.e;
        arm.x = arm.r - arm.x0;
        rhs_.template tail<NB>().noalias() += arm.e.transpose() * arm.x;
      }
      return cond;
    }
    // redundant or damped: G = D D^T + damping2 I = L L^T; whiten E, F and r by L^-1
    const double cond = arm.ln.factor(arm.d, eq.damping2);
    arm.r.noalias() -= arm.d * arm.x0;
    arm.f.noalias() = arm.d * arm.hk.transpose();
    const GramSolver& g = arm.ln.gram();
    g.whiten_in_place(arm.e);
    g.whiten_in_place(arm.f);
    g.whiten_in_place(arm.r);
    auto top_right = s_.template topRightCorner<NB, NB>();
    top_left.noalias() -= arm.f.transpose() * arm.e;
    top_right.noalias() -= arm.hk * arm.hk.transpose();
    top_right.noalias() += arm.f.transpose() * arm.f;
    top.noalias() -= arm.hk * arm.x0;
    top.noalias() -= arm.f.transpose() * arm.r;
    s_.template bottomLeftCorner<NB, NB>().noalias() += arm.e.transpose() * arm.e;
    rhs_.template tail<NB>().noalias() += arm.e.transpose() * arm.r;
    return cond;
  }

  /// An upper bound of the reduced system's condition estimate (the reference's):
  /// cond_1(J*) for square arms, sqrt(cond_1(J* J*^T + damping2 I)) else. From
  /// J* = D - E X with X = H_b^-1 H_m (D the arms' blocks, E the body columns), and
  /// J*^-1 = D^-1 + P S^-1 H_m D^-1 (P = D^-1 E; S the hub system) or, for the Gram
  /// matrix, G^-1 = B^-1 - V M^-1 V'^T (B the arms' Gram matrices, V and V' their
  /// inverses applied to [E, F], M the hub system): norms of products bounded by
  /// products of norms (every factor's inverse norms are upper bounds here: the factors
  /// are given no limit). +inf when a norm is only estimated (never proven).
  double bound(const Equation& eq) const {
    const Index nb = body_.size();
    const InverseNorms& hb_inv = lu_b_.inverse_norms();
    const InverseNorms& s_inv = lu_.inverse_norms();
    if (!hb_inv.upper || !s_inv.upper) return kInf;
    double hm1 = 0.0, hminf = 0.0, e1 = 0.0, einf = 0.0, d1 = 0.0, dinf = 0.0;
    for (Index j : rest_) {  // |H_m|_1 over all joint columns of the block
      double sum = 0.0;
      for (Index i : hard_) sum += std::abs(eq.H(i, j));
      hm1 = std::max(hm1, sum);
    }
    for (Index i : hard_) {
      double sum = 0.0;
      for (Index j : rest_) sum += std::abs(eq.H(i, j));
      hminf = std::max(hminf, sum);
    }
    for (Index c = 0; c < nb; ++c) {  // |E|_1 over all the block's task rows
      double sum = 0.0;
      for (Index i : layout_.task) sum += std::abs(eq.J(i, body_[c]));
      e1 = std::max(e1, sum);
    }
    for (const Arm& arm : arms_) {
      einf = std::max(einf, arm.einf);
      d1 = std::max(d1, arm.d1);
      dinf = std::max(dinf, arm.dinf);
    }
    const double x1 = hb_inv.one * hm1, xinf = hb_inv.inf * hminf;
    const double js1 = d1 + e1 * x1;  // |J*|_1
    if (!coupled_) {
      double dinv1 = 0.0, hd = 0.0;
      VecB colsum = VecB::Zero();
      for (const Arm& arm : arms_) {
        const InverseNorms& inv = arm.lu.inverse_norms();
        if (!inv.upper) return kInf;
        dinv1 = std::max(dinv1, inv.one);
        hd = std::max(hd, arm.h1 * inv.one);
        colsum += arm.e.cwiseAbs().colwise().sum().transpose();  // e holds P = D^-1 E
      }
      const double p1 = colsum.maxCoeff();
      return js1 * (dinv1 + p1 * s_inv.one * hd);
    }
    const double jsinf = dinf + einf * xinf;  // |J*|_inf
    const double g1 = js1 * jsinf + damping2_;
    double binv = 0.0, v1 = 0.0, vinf = 0.0;
    for (const Arm& arm : arms_) {
      double ginv;
      if (arm.square) {  // G^-1 = D^-T D^-1
        const InverseNorms& inv = arm.lu.inverse_norms();
        if (!inv.upper) return kInf;
        ginv = inv.inf * inv.one;
      } else {
        const InverseNorms& inv = arm.ln.gram().inverse_norms();
        if (!inv.upper) return kInf;
        ginv = inv.one;
      }
      const double u1 = std::max(arm.e1, arm.d1 * arm.hinf);  // |[E, F]|_1, F = D H_k^T
      const double uinf = arm.einf + arm.dinf * arm.h1;       // |[E, F]|_inf
      binv = std::max(binv, ginv);
      v1 += ginv * u1;
      vinf = std::max(vinf, ginv * uinf);
    }
    return std::sqrt(g1 * (binv + v1 * s_inv.one * vinf));
  }

  /// Arm k's accelerations from the hub unknowns (x_b, mu).
  void back_substitute(size_t k, VectorRef qdd) {
    const Index nb = body_.size();
    Arm& arm = arms_[k];
    const auto xb = rhs_.template head<NB>();
    if (arm.square) {
      arm.x = arm.r;
      arm.x.noalias() -= arm.e * xb;
    } else {  // lambda = L^-T (L^-1 E x_b - L^-1 F mu - L^-1 r); x = x0 - H_k^T mu - D^T lambda
      const auto mu = rhs_.template tail<NB>();
      arm.lam.noalias() = arm.e * xb;
      arm.lam.noalias() -= arm.f * mu;
      arm.lam -= arm.r;
      arm.ln.gram().unwhiten_in_place(arm.lam);
      arm.x = arm.x0;
      arm.x.noalias() -= arm.hk.transpose() * mu;
      arm.x.noalias() -= arm.d.transpose() * arm.lam;
    }
    const std::vector<Index>& cols = blocks_[k].columns;
    for (size_t j = 0; j < cols.size(); ++j) qdd[cols[j]] = arm.x[j];
  }

  BlockLayout layout_;
  std::vector<Block> blocks_;
  std::vector<Index> unused_, body_, rest_, hard_;
  std::vector<Arm> arms_;
  double cond_limit_, damping2_;
  MatB hb_;
  MatBX hu_;
  MatS s_;
  Vector xu_;
  VecS rhs_;
  SquareSolver lu_b_, lu_;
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
  // below about this many task rows the dense elimination costs less (benchmarks/bench_native.py)
  constexpr size_t kDenseRowsMax = 18;
  if (!force && (arms.size() < 2 || rows.size() <= kDenseRowsMax)) return nullptr;
  if (nb == 6)
    return std::make_unique<HubBlock<6>>(eq, layout, std::move(arms), std::move(unused),
                                         cond_limit);
  if (nb == 3)
    return std::make_unique<HubBlock<3>>(eq, layout, std::move(arms), std::move(unused),
                                         cond_limit);
  return nullptr;
}

}  // namespace ffct::native
