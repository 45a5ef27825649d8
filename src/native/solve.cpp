// Solvers of the Equation; see solve.hpp for the rule they all implement.
#include "solve.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace ffct::native {

// ---------------------------------------------------------------- Equation helpers

Equation::Equation(Index nv_, std::vector<RowGroup> hard, std::vector<RowGroup> task,
                   std::vector<Index> free_cols, Vector weight_)
    : nv(nv_), hard_groups(std::move(hard)), task_groups(std::move(task)),
      free_columns(std::move(free_cols)), weight(std::move(weight_)) {
  auto rows = [](const std::vector<RowGroup>& g) {
    Index n = 0;
    for (const auto& r : g) n = std::max(n, r.first + r.count);
    return n;
  };
  H = Matrix::Zero(rows(hard_groups), nv);
  h = Vector::Zero(H.rows());
  J = Matrix::Zero(rows(task_groups), nv);
  t = Vector::Zero(J.rows());
  std::sort(free_columns.begin(), free_columns.end());
  for (Index c = 0; c < nv; ++c)
    if (!std::binary_search(free_columns.begin(), free_columns.end(), c))
      fixed_columns.push_back(c);
  fixed = Vector::Zero(nv);
  x0 = Vector::Zero(nv);
}

std::vector<Block> decompose(const std::vector<RowGroup>& groups,
                             const std::vector<Index>& split, bool merge_all,
                             std::vector<Index>* unused) {
  auto split_columns = [&](const RowGroup& g) {
    std::vector<Index> out;
    std::set_intersection(g.support.begin(), g.support.end(), split.begin(), split.end(),
                          std::back_inserter(out));
    return out;
  };
  // union-find over groups, joined through shared split columns
  std::vector<Index> parent(groups.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](Index i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  std::vector<std::vector<Index>> cols(groups.size());
  for (size_t i = 0; i < groups.size(); ++i) cols[i] = split_columns(groups[i]);
  for (size_t i = 0; i < groups.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      std::vector<Index> common;
      std::set_intersection(cols[i].begin(), cols[i].end(), cols[j].begin(), cols[j].end(),
                            std::back_inserter(common));
      if (merge_all || !common.empty()) parent[root(i)] = root(j);
    }
  std::vector<Block> blocks;
  std::vector<Index> block_of(groups.size(), -1);
  for (size_t i = 0; i < groups.size(); ++i) {
    const Index r = root(i);
    if (block_of[r] < 0) {
      block_of[r] = static_cast<Index>(blocks.size());
      blocks.emplace_back();
    }
    Block& b = blocks[block_of[r]];
    for (Index k = 0; k < groups[i].count; ++k) b.rows.push_back(groups[i].first + k);
    b.columns.insert(b.columns.end(), cols[i].begin(), cols[i].end());
  }
  std::vector<Index> used;
  for (Block& b : blocks) {
    std::sort(b.columns.begin(), b.columns.end());
    b.columns.erase(std::unique(b.columns.begin(), b.columns.end()), b.columns.end());
    used.insert(used.end(), b.columns.begin(), b.columns.end());
  }
  std::sort(used.begin(), used.end());
  if (unused) {
    unused->clear();
    std::set_difference(split.begin(), split.end(), used.begin(), used.end(),
                        std::back_inserter(*unused));
  }
  return blocks;
}

void gather(const Matrix& src, const std::vector<Index>& rows, const std::vector<Index>& cols,
            MatrixRef out) {
  for (size_t j = 0; j < cols.size(); ++j)
    for (size_t i = 0; i < rows.size(); ++i) out(i, j) = src(rows[i], cols[j]);
}

namespace {

/// ``b[i] -= sum over fixed columns c of A[rows[i], c] fixed[c]`` (Eq. 13's constant).
void subtract_fixed(const Equation& eq, const Matrix& a, const std::vector<Index>& rows,
                    VectorRef b) {
  if (eq.fixed_is_zero) return;
  for (size_t i = 0; i < rows.size(); ++i)
    for (Index c : eq.fixed_columns) b[i] -= a(rows[i], c) * eq.fixed[c];
}

void copy_fixed(const Equation& eq, VectorRef qdd) {
  for (Index c : eq.fixed_columns) qdd[c] = eq.fixed[c];
}

std::vector<Index> range(Index n) {
  std::vector<Index> r(n);
  std::iota(r.begin(), r.end(), 0);
  return r;
}

/// Solve one block ``A x = b`` over ``cols``: LU if square and undamped, else the
/// least-norm (damped) solution closest to x0 (Eq. 12, or its redundant form).
class BlockSolve {
 public:
  BlockSolve(Index m, Index n, bool square)
      : square_(square), a_(m, n), b_(m), x_(n), x0_(n), lu_(square ? n : 0),
        ln_(square ? 0 : m) {}

  bool square() const { return square_; }
  Matrix& a() { return a_; }
  Vector& b() { return b_; }

  /// Factor and solve; writes x into qdd[cols].
  double solve(const Equation& eq, const std::vector<Index>& cols, VectorRef qdd) {
    double cond;
    if (square_) {
      cond = lu_.factor(a_);
      lu_.solve_in_place(b_);
      for (size_t k = 0; k < cols.size(); ++k) qdd[cols[k]] = b_[k];
    } else {
      for (size_t k = 0; k < cols.size(); ++k) x0_[k] = eq.x0[cols[k]];
      b_.noalias() -= a_ * x0_;
      cond = ln_.factor(a_, eq.damping2);
      ln_.solve(a_, b_, x_);
      for (size_t k = 0; k < cols.size(); ++k) qdd[cols[k]] = x_[k] + x0_[k];
    }
    return cond;
  }

 private:
  bool square_;
  Matrix a_;
  Vector b_, x_, x0_;
  SquareSolver lu_;
  LeastNormSolver ln_;
};

// ---------------------------------------------------------------- blocks (simplified)

class BlockSolver final : public Solver {
 public:
  BlockSolver(const Equation& eq, bool split) {
    if (eq.n_hard() != 0) throw std::invalid_argument("block solver: the equation has hard rows");
    blocks_ = decompose(eq.task_groups, eq.free_columns, !split, &unused_);
    for (const Block& b : blocks_) {
      const Index m = b.rows.size(), n = b.columns.size();
      if (m > n)
        throw std::invalid_argument("block solver: over-determined block (" + std::to_string(m) +
                                    " rows, " + std::to_string(n) + " columns)");
      solves_.emplace_back(m, n, m == n && eq.damping2 == 0.0);
    }
  }

  double solve(const Equation& eq, VectorRef qdd) override {
    copy_fixed(eq, qdd);
    for (Index c : unused_) qdd[c] = eq.x0[c];  // joints no task moves follow the posture
    double cond = 0.0;
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const Block& blk = blocks_[k];
      BlockSolve& s = solves_[k];
      gather(eq.J, blk.rows, blk.columns, s.a());
      for (size_t i = 0; i < blk.rows.size(); ++i) s.b()[i] = eq.t[blk.rows[i]];
      subtract_fixed(eq, eq.J, blk.rows, s.b());  // Eq. (13): a known body acceleration
      cond = worse(cond, s.solve(eq, blk.columns, qdd));
    }
    return cond;
  }

  std::string name() const override { return "blocks"; }

 private:
  std::vector<Block> blocks_;
  std::vector<Index> unused_;
  std::vector<BlockSolve> solves_;
};

// ---------------------------------------------------------------- dense (augmented)

class DenseSolver final : public Solver {
 public:
  explicit DenseSolver(const Equation& eq)
      : n_(eq.free_columns.size()), mh_(eq.n_hard()), mt_(eq.n_task()) {
    const Index m = mh_ + mt_;
    if (m > n_) throw std::invalid_argument("dense solver: more rows than free columns");
    square_ = m == n_ && eq.damping2 == 0.0;
    const Index size = square_ ? n_ : n_ + m;
    k_ = Matrix::Zero(size, size);
    rhs_ = Vector::Zero(size);
    lu_ = SquareSolver(size);
    hard_rows_ = range(mh_);
    task_rows_ = range(mt_);
  }

  double solve(const Equation& eq, VectorRef qdd) override {
    const auto& free = eq.free_columns;
    // rows [H; J] over the free columns: the whole matrix when square, else the
    // constraint block of the KKT matrix [[W, A^T], [A, -damping2 P_task]]
    const Index off = square_ ? 0 : n_;
    gather(eq.H, hard_rows_, free, k_.block(off, 0, mh_, n_));
    gather(eq.J, task_rows_, free, k_.block(off + mh_, 0, mt_, n_));
    rhs_.segment(off, mh_) = eq.h;
    rhs_.segment(off + mh_, mt_) = eq.t;
    subtract_fixed(eq, eq.H, hard_rows_, rhs_.segment(off, mh_));
    subtract_fixed(eq, eq.J, task_rows_, rhs_.segment(off + mh_, mt_));
    if (!square_) {
      k_.topRightCorner(n_, mh_ + mt_) = k_.bottomLeftCorner(mh_ + mt_, n_).transpose();
      for (Index j = 0; j < n_; ++j) {
        k_(j, j) = eq.weight[free[j]];
        rhs_[j] = eq.weight[free[j]] * eq.x0[free[j]];
      }
      for (Index i = 0; i < mt_; ++i) k_(n_ + mh_ + i, n_ + mh_ + i) = -eq.damping2;
    }
    const double cond = lu_.factor(k_);
    lu_.solve_in_place(rhs_);
    copy_fixed(eq, qdd);
    for (Index j = 0; j < n_; ++j) qdd[free[j]] = rhs_[j];
    return cond;
  }

  std::string name() const override { return square_ ? "dense-lu" : "dense-kkt"; }

 private:
  Index n_, mh_, mt_;
  bool square_;
  Matrix k_;
  Vector rhs_;
  SquareSolver lu_;
  std::vector<Index> hard_rows_, task_rows_;
};

// ---------------------------------------------------------------- body elimination

/// The free columns with zero weight (the body, determined by the hard rows) and the others.
void split_hub(const Equation& eq, std::vector<Index>* hub, std::vector<Index>* rest) {
  for (Index c : eq.free_columns) (eq.weight[c] == 0.0 ? hub : rest)->push_back(c);
  if (static_cast<Index>(hub->size()) != eq.n_hard())
    throw std::invalid_argument("eliminating solver: needs as many hard rows as zero-weight "
                                "(body) columns");
}

class EliminatingSolver final : public Solver {
 public:
  explicit EliminatingSolver(const Equation& eq) {
    split_hub(eq, &hub_, &rest_);
    const Index nb = hub_.size(), nm = rest_.size(), mt = eq.n_task();
    if (mt > nm) throw std::invalid_argument("eliminating solver: more task rows than joints");
    hard_rows_ = range(eq.n_hard());
    task_rows_ = range(mt);
    hb_ = Matrix(nb, nb);
    x_ = Matrix(nb, nm + 1);
    jb_ = Matrix(mt, nb);
    xm_ = Vector(nm);
    xb_ = Vector(nb);
    hub_lu_ = SquareSolver(nb);
    block_ = std::make_unique<BlockSolve>(mt, nm, mt == nm && eq.damping2 == 0.0);
  }

  double solve(const Equation& eq, VectorRef qdd) override {
    const Index nb = hub_.size(), nm = rest_.size();
    copy_fixed(eq, qdd);
    // X = H_b^-1 [H_m | h]: body accelerations per joint acceleration, and at rest
    gather(eq.H, hard_rows_, hub_, hb_);
    gather(eq.H, hard_rows_, rest_, x_.leftCols(nm));
    x_.col(nm) = eq.h;
    subtract_fixed(eq, eq.H, hard_rows_, x_.col(nm));
    const double cond_b = hub_lu_.factor(hb_);
    hub_lu_.solve_in_place(x_);
    // J* = J_m - J_b X_m (the generalized Jacobian), t* = t - J_b X_h
    gather(eq.J, task_rows_, hub_, jb_);
    gather(eq.J, task_rows_, rest_, block_->a());
    block_->a().noalias() -= jb_ * x_.leftCols(nm);
    block_->b() = eq.t;
    subtract_fixed(eq, eq.J, task_rows_, block_->b());
    block_->b().noalias() -= jb_ * x_.col(nm);
    const double cond = block_->solve(eq, rest_, qdd);
    // qdd_b = X_h - X_m qdd_m
    for (Index j = 0; j < nm; ++j) xm_[j] = qdd[rest_[j]];
    xb_ = x_.col(nm);
    xb_.noalias() -= x_.leftCols(nm) * xm_;
    for (Index i = 0; i < nb; ++i) qdd[hub_[i]] = xb_[i];
    return worse(cond, cond_b);
  }

  std::string name() const override { return "eliminate"; }

 private:
  std::vector<Index> hub_, rest_, hard_rows_, task_rows_;
  Matrix hb_, x_, jb_;
  Vector xm_, xb_;
  SquareSolver hub_lu_;
  std::unique_ptr<BlockSolve> block_;
};

// ---------------------------------------------------------------- blocks + hub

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
// with F = D H_k^T. A square, undamped block has x_k = D^-1 (t_k - E x_b): its terms
// are those above with G^-1 = D^-T D^-1 and the mu column exactly zero; when every
// block is square the first row alone gives x_b (n_b unknowns).
class HubSolver final : public Solver {
 public:
  HubSolver(const Equation& eq, std::vector<Block> blocks, std::vector<Index> unused,
            std::vector<Index> hub)
      : blocks_(std::move(blocks)), unused_(std::move(unused)), hub_(std::move(hub)),
        hard_rows_(range(eq.n_hard())), fallback_(eq) {
    const Index nb = hub_.size(), mh = eq.n_hard();
    coupled_ = !unused_.empty();
    for (const Block& b : blocks_) {
      const Index m = b.rows.size(), n = b.columns.size();
      if (m > n) throw std::invalid_argument("hub solver: over-determined block");
      arms_.emplace_back(m, n, nb, mh, m == n && eq.damping2 == 0.0);
      coupled_ = coupled_ || !arms_.back().square;
    }
    hu_ = Matrix(mh, unused_.size());
    xu_ = Vector(unused_.size());
    const Index size = coupled_ ? 2 * nb : nb;
    s_ = Matrix(size, size);
    rhs_ = Vector(size);
    lu_ = SquareSolver(size);
  }

  double solve(const Equation& eq, VectorRef qdd) override {
    const Index nb = hub_.size();
    s_.setZero();
    gather(eq.H, hard_rows_, hub_, s_.topLeftCorner(nb, nb));
    rhs_.head(nb) = eq.h;
    subtract_fixed(eq, eq.H, hard_rows_, rhs_.head(nb));
    if (coupled_) {
      s_.bottomRightCorner(nb, nb) = s_.topLeftCorner(nb, nb).transpose();
      rhs_.tail(nb).setZero();
    }
    double cond = 0.0;
    for (size_t k = 0; k < blocks_.size(); ++k) cond = worse(cond, add_arm(eq, k));
    if (!(cond <= kArmCondLimit) && !std::isnan(cond))
      return fallback_.solve(eq, qdd);  // a singular arm block: J* itself may be regular
    if (!unused_.empty()) {  // joints no task moves: x = x0 - H_u^T mu
      gather(eq.H, hard_rows_, unused_, hu_);
      s_.topRightCorner(nb, nb).noalias() -= hu_ * hu_.transpose();
      for (size_t j = 0; j < unused_.size(); ++j) xu_[j] = eq.x0[unused_[j]];
      rhs_.head(nb).noalias() -= hu_ * xu_;
    }
    cond = worse(cond, lu_.factor(s_));
    lu_.solve_in_place(rhs_);
    copy_fixed(eq, qdd);
    for (Index i = 0; i < nb; ++i) qdd[hub_[i]] = rhs_[i];
    for (size_t k = 0; k < blocks_.size(); ++k) back_substitute(k, qdd);
    if (!unused_.empty()) {
      xu_.noalias() -= hu_.transpose() * rhs_.tail(nb);
      for (size_t j = 0; j < unused_.size(); ++j) qdd[unused_[j]] = xu_[j];
    }
    return cond;
  }

  std::string name() const override { return "hub"; }

 private:
  /// Above this an arm block is treated as singular and the eliminating solver decides.
  static constexpr double kArmCondLimit = 1e10;

  struct Arm {
    Arm(Index m, Index n, Index nb, Index mh, bool square_)
        : square(square_), d(m, n), e(m, nb), hk(mh, n), f(m, mh), r(m), x0(n), x(n),
          lam(m), lu(square_ ? n : 0), ln(square_ ? 0 : m) {}
    bool square;
    Matrix d;   ///< D = J[rows, cols]
    Matrix e;   ///< E = J[rows, body]; whitened (L^-1 E), or P = D^-1 E when square
    Matrix hk;  ///< H_k = H[:, cols]
    Matrix f;   ///< F = D H_k^T, whitened (L^-1 F)
    Vector r;   ///< t - D x0, whitened; a = D^-1 t when square
    Vector x0, x, lam;
    SquareSolver lu;
    LeastNormSolver ln;
  };

  /// Factor arm k and add its terms to the hub system; returns its condition estimate.
  double add_arm(const Equation& eq, size_t k) {
    const Index nb = hub_.size();
    const Block& blk = blocks_[k];
    Arm& arm = arms_[k];
    gather(eq.J, blk.rows, blk.columns, arm.d);
    gather(eq.J, blk.rows, hub_, arm.e);
    gather(eq.H, hard_rows_, blk.columns, arm.hk);
    for (size_t i = 0; i < blk.rows.size(); ++i) arm.r[i] = eq.t[blk.rows[i]];
    subtract_fixed(eq, eq.J, blk.rows, arm.r);
    for (size_t j = 0; j < blk.columns.size(); ++j) arm.x0[j] = eq.x0[blk.columns[j]];
    auto top_left = s_.topLeftCorner(nb, nb);
    auto top = rhs_.head(nb);
    if (arm.square) {  // x_k = a - P x_b with a = D^-1 t, P = D^-1 E
      const double cond = arm.lu.factor(arm.d);
      arm.lu.solve_in_place(arm.e);
      arm.lu.solve_in_place(arm.r);
      top_left.noalias() -= arm.hk * arm.e;
      top.noalias() -= arm.hk * arm.r;
      if (coupled_) {  // G^-1 = D^-T D^-1, F = D H_k^T, D^-1 r = a - x0
        s_.bottomLeftCorner(nb, nb).noalias() += arm.e.transpose() * arm.e;
        s_.bottomRightCorner(nb, nb).noalias() -= arm.e.transpose() * arm.hk.transpose();
        arm.x = arm.r - arm.x0;
        rhs_.tail(nb).noalias() += arm.e.transpose() * arm.x;
      }
      return cond;
    }
    // redundant or damped: G = D D^T + damping2 I = L L^T; whiten E, F and r by L^-1
    const double cond = arm.ln.factor(arm.d, eq.damping2);
    arm.r.noalias() -= arm.d * arm.x0;
    arm.f.noalias() = arm.d * arm.hk.transpose();
    arm.ln.whiten_in_place(arm.e);
    arm.ln.whiten_in_place(arm.f);
    arm.ln.whiten_in_place(arm.r);
    auto top_right = s_.topRightCorner(nb, nb);
    top_left.noalias() -= arm.f.transpose() * arm.e;
    top_right.noalias() -= arm.hk * arm.hk.transpose();
    top_right.noalias() += arm.f.transpose() * arm.f;
    top.noalias() -= arm.hk * arm.x0;
    top.noalias() -= arm.f.transpose() * arm.r;
    s_.bottomLeftCorner(nb, nb).noalias() += arm.e.transpose() * arm.e;
    s_.bottomRightCorner(nb, nb).noalias() -= arm.e.transpose() * arm.f;
    rhs_.tail(nb).noalias() += arm.e.transpose() * arm.r;
    return cond;
  }

  /// Arm k's accelerations from the hub unknowns (x_b, mu).
  void back_substitute(size_t k, VectorRef qdd) {
    const Index nb = hub_.size();
    Arm& arm = arms_[k];
    const auto xb = rhs_.head(nb);
    if (arm.square) {
      arm.x = arm.r;
      arm.x.noalias() -= arm.e * xb;
    } else {  // lambda = L^-T (L^-1 E x_b - L^-1 F mu - L^-1 r); x = x0 - H_k^T mu - D^T lambda
      const auto mu = rhs_.tail(nb);
      arm.lam.noalias() = arm.e * xb;
      arm.lam.noalias() -= arm.f * mu;
      arm.lam -= arm.r;
      arm.ln.unwhiten_in_place(arm.lam);
      arm.x = arm.x0;
      arm.x.noalias() -= arm.hk.transpose() * mu;
      arm.x.noalias() -= arm.d.transpose() * arm.lam;
    }
    const std::vector<Index>& cols = blocks_[k].columns;
    for (size_t j = 0; j < cols.size(); ++j) qdd[cols[j]] = arm.x[j];
  }

  std::vector<Block> blocks_;
  std::vector<Index> unused_, hub_, hard_rows_;
  std::vector<Arm> arms_;
  Matrix hu_, s_;
  Vector xu_, rhs_;
  SquareSolver lu_;
  bool coupled_ = false;
  EliminatingSolver fallback_;
};

}  // namespace

std::unique_ptr<Solver> make_block_solver(const Equation& eq, bool split) {
  return std::make_unique<BlockSolver>(eq, split);
}

std::unique_ptr<Solver> make_dense_solver(const Equation& eq) {
  return std::make_unique<DenseSolver>(eq);
}

std::unique_ptr<Solver> make_eliminating_solver(const Equation& eq) {
  return std::make_unique<EliminatingSolver>(eq);
}

std::unique_ptr<Solver> make_hub_solver(const Equation& eq) {
  std::vector<Index> hub, rest;
  split_hub(eq, &hub, &rest);
  std::vector<Index> unused;
  std::vector<Block> blocks = decompose(eq.task_groups, rest, false, &unused);
  // every task group must reach at most one block's columns besides the hub: true by
  // construction of the decomposition; a block spanning all joints gains nothing
  if (blocks.size() < 2 && unused.empty()) return nullptr;
  return std::make_unique<HubSolver>(eq, std::move(blocks), std::move(unused), std::move(hub));
}

}  // namespace ffct::native
