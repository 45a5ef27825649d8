// Solvers of the Equation; see solve.hpp for the rule they all implement.
#include "solve.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

#include "blocks.hpp"

namespace ffct::native {

// ---------------------------------------------------------------- Equation helpers

Equation::Equation(Index nv_, std::vector<RowGroup> hard, std::vector<RowGroup> task,
                   std::vector<Index> fixed_cols, Vector weight_)
    : nv(nv_), hard_groups(std::move(hard)), task_groups(std::move(task)),
      fixed_columns(std::move(fixed_cols)), weight(std::move(weight_)) {
  auto rows = [](const std::vector<RowGroup>& g) {
    Index n = 0;
    for (const auto& r : g) n = std::max(n, r.first + r.count);
    return n;
  };
  H = Matrix::Zero(rows(hard_groups), nv);
  h = Vector::Zero(H.rows());
  J = Matrix::Zero(rows(task_groups), nv);
  t = Vector::Zero(J.rows());
  std::sort(fixed_columns.begin(), fixed_columns.end());
  fixed = Vector::Zero(nv);
  x0 = Vector::Zero(nv);
}

std::vector<Block> decompose(const std::vector<RowGroup>& groups,
                             const std::vector<Index>& split, std::vector<Index>* unused) {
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
      if (!common.empty()) parent[root(i)] = root(j);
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

// ---------------------------------------------------------------- the rule on gathered rows

RowsSolve::RowsSolve(Index nh, Index m, Index n, double damping2, bool unit_weights,
                     double limit, bool weighted)
    : a(nh + m, n), b(nh + m), x0(n), w(n), nh_(nh), n_(n), damping2_(damping2),
      limit_(limit) {
  if (nh + m > n)
    throw std::invalid_argument("over-determined block (" + std::to_string(nh + m) +
                                " rows, " + std::to_string(n) + " columns)");
  if (damping2 == 0.0 && nh + m == n) {
    mode_ = Mode::kSquare;
    lu_ = SquareSolver(n);
  } else if (weighted) {
    if (nh != 0 && damping2 != 0.0)
      throw std::invalid_argument("a metric with damped hard rows is solved on the Python path");
    mode_ = Mode::kWeighted;
    ln_ = LeastNormSolver(nh + m);
    r_ = Vector(nh + m);
    metric = Matrix::Zero(n, n);
    llt_ = Eigen::LLT<Matrix>(n);
    at_ = Matrix(n, nh + m);
    y_ = Vector(n);
  } else if (unit_weights && (nh == 0 || damping2 == 0.0)) {
    mode_ = Mode::kLeastNorm;
    ln_ = LeastNormSolver(nh + m);
    r_ = Vector(nh + m);
  } else {
    mode_ = Mode::kKkt;
    const Index size = n + nh + m;
    kkt_ = Matrix::Zero(size, size);
    for (Index i = n + nh; i < size; ++i) kkt_(i, i) = -damping2;
    rhs_ = Vector(size);
    lu_ = SquareSolver(size);
  }
}

namespace {

Vector as_vector(const std::vector<double>& v) {
  return Eigen::Map<const Vector>(v.data(), static_cast<Index>(v.size()));
}

}  // namespace

void RowsSolve::set_scale(const Scale& scale) {
  const Index rows = a.rows(), n = n_;
  scaled_ = false;
  switch (mode_) {
    case Mode::kSquare:
      if (scale.row.empty()) return;
      if (static_cast<Index>(scale.row.size()) != rows ||
          static_cast<Index>(scale.column.size()) != n)
        throw std::invalid_argument("block scale: wrong number of factors");
      row_ = as_vector(scale.row);
      column_ = as_vector(scale.column);
      break;
    case Mode::kLeastNorm:
    case Mode::kWeighted:
      if (scale.row.empty()) return;
      if (static_cast<Index>(scale.row.size()) != rows)
        throw std::invalid_argument("block scale: wrong number of row factors");
      row_ = as_vector(scale.row);
      gram_diagonal_ = damping2_ * row_.cwiseProduct(row_);
      break;
    default:
      if (scale.kkt.empty()) return;
      if (static_cast<Index>(scale.kkt.size()) != kkt_.rows())
        throw std::invalid_argument("block scale: wrong number of KKT factors");
      kkt_scale_ = as_vector(scale.kkt);
      kkt_factors_ = kkt_scale_ * kkt_scale_.transpose();
  }
  scaled_ = true;
}

const char* RowsSolve::mode() const {
  return mode_ == Mode::kSquare        ? "lu"
         : mode_ == Mode::kLeastNorm   ? "least-norm"
         : mode_ == Mode::kWeighted    ? "weighted-least-norm"
                                       : "kkt";
}

double RowsSolve::solve(VectorRef x) {
  double cond;
  switch (mode_) {
    case Mode::kSquare:
      if (scaled_) {  // diag(r) A diag(s) y = diag(r) b, x = diag(s) y
        a = row_.asDiagonal() * a * column_.asDiagonal();
        b.array() *= row_.array();
      }
      cond = lu_.factor(a, limit_);
      x = b;
      lu_.solve_in_place(x);
      if (scaled_) x.array() *= column_.array();
      break;
    case Mode::kLeastNorm:
      r_ = b;
      r_.noalias() -= a * x0;
      if (scaled_) {  // x = (R A)^T (R A A^T R + damping2 R^2)^-1 R r: the same x
        a = row_.asDiagonal() * a;
        r_.array() *= row_.array();
      }
      cond = ln_.factor(a, damping2_, limit_, scaled_ ? &gram_diagonal_ : nullptr);
      ln_.solve(a, r_, x);
      x += x0;
      break;
    case Mode::kWeighted: {  // the least norm in y = L^T (x - x0), W = L L^T
      r_ = b;
      r_.noalias() -= a * x0;
      llt_.compute(metric);
      if (llt_.info() != Eigen::Success || !metric.allFinite()) {
        x.setConstant(kNaN);
        return metric.allFinite() ? kInf : kNaN;
      }
      at_ = a.transpose();
      llt_.matrixL().solveInPlace(at_);  // L^-1 A^T
      a = at_.transpose();               // A L^-T: its Gram is A W^-1 A^T
      if (scaled_) {
        a = row_.asDiagonal() * a;
        r_.array() *= row_.array();
      }
      cond = ln_.factor(a, damping2_, limit_, scaled_ ? &gram_diagonal_ : nullptr);
      ln_.solve(a, r_, y_);
      llt_.matrixU().solveInPlace(y_);  // L^-T y
      x = x0 + y_;
      break;
    }
    default: {  // [[diag(w), A^T], [A, -damping2 P_task]] [x; multipliers] = [w x0; b]
      const Index rows = a.rows();
      kkt_.topLeftCorner(n_, n_).diagonal() = w;
      kkt_.bottomLeftCorner(rows, n_) = a;
      kkt_.topRightCorner(n_, rows) = a.transpose();
      rhs_.head(n_) = w.cwiseProduct(x0);
      rhs_.tail(rows) = b;
      if (scaled_) {  // S K S (S^-1 z) = S rhs
        for (Index i = n_ + nh_; i < kkt_.rows(); ++i) kkt_(i, i) = -damping2_;
        kkt_.array() *= kkt_factors_.array();
        rhs_.array() *= kkt_scale_.array();
      }
      cond = lu_.factor(kkt_, limit_);
      lu_.solve_in_place(rhs_);
      x = rhs_.head(n_);
      if (scaled_) x.array() *= kkt_scale_.head(n_).array();
    }
  }
  return cond;
}

namespace {

/// One block by the rule: its hard rows and task rows over its columns, densely.
class DenseBlock final : public BlockSolver {
 public:
  DenseBlock(const Equation& eq, const BlockLayout& layout, double limit)
      : layout_(layout), rs_(layout.hard.size(), layout.task.size(), layout.columns.size(),
                             eq.damping2, layout.unit_weights, limit, eq.has_metric),
        x_(layout.columns.size()) {
    for (size_t j = 0; j < layout.columns.size(); ++j) rs_.w[j] = eq.weight[layout.columns[j]];
    rs_.set_scale(layout.scale);
  }

  double solve(const Equation& eq, VectorRef qdd) override {
    const auto& cols = layout_.columns;
    const Index nh = layout_.hard.size(), m = layout_.task.size();
    gather(eq.H, layout_.hard, cols, rs_.a.topRows(nh));
    gather(eq.J, layout_.task, cols, rs_.a.bottomRows(m));
    for (Index i = 0; i < nh; ++i) rs_.b[i] = eq.h[layout_.hard[i]];
    for (Index i = 0; i < m; ++i) rs_.b[nh + i] = eq.t[layout_.task[i]];
    for (size_t j = 0; j < cols.size(); ++j) rs_.x0[j] = eq.x0[cols[j]];
    if (rs_.metric.size()) gather(eq.metric, cols, cols, rs_.metric);
    const double cond = rs_.solve(x_);
    for (size_t j = 0; j < cols.size(); ++j) qdd[cols[j]] = x_[j];
    return cond;
  }

  std::string name() const override { return rs_.mode(); }

 private:
  BlockLayout layout_;
  RowsSolve rs_;
  Vector x_;
};

}  // namespace

// ---------------------------------------------------------------- body elimination

template <int NB>
EliminatingBlock<NB>::EliminatingBlock(const Equation& eq, const BlockLayout& layout,
                                       double limit)
    : layout_(layout), nb_(layout.eliminate), limit_(limit),
      reduced_(layout.hard.size() - layout.eliminate, layout.task.size(),
               layout.columns.size() - layout.eliminate, eq.damping2,
               layout.reduced_unit_weights, limit) {
  const Index n = layout.columns.size(), nh = layout.hard.size(), m = layout.task.size();
  if (nb_ <= 0 || nb_ > nh) throw std::invalid_argument("eliminating solver: no body block");
  body_cols_.assign(layout.columns.begin(), layout.columns.begin() + nb_);
  rest_cols_.assign(layout.columns.begin() + nb_, layout.columns.end());
  body_rows_.assign(layout.hard.begin(), layout.hard.begin() + nb_);
  other_rows_.assign(layout.hard.begin() + nb_, layout.hard.end());
  hb_.resize(nb_, nb_);
  x_.resize(nb_, n - nb_ + 1);
  ab_.resize(nh - nb_ + m, nb_);
  xm_ = Vector(n - nb_);
  lu_ = SquareSolver(nb_);
  for (Index j = 0; j < n - nb_; ++j) reduced_.w[j] = eq.weight[rest_cols_[j]];
  reduced_.set_scale(layout.reduced);
  if (!layout.body.row.empty()) {
    if (static_cast<Index>(layout.body.row.size()) != nb_ ||
        static_cast<Index>(layout.body.column.size()) != nb_)
      throw std::invalid_argument("body scale: wrong number of factors");
    body_scaled_ = true;
    body_row_ = as_vector(layout.body.row);
    body_column_ = as_vector(layout.body.column);
  }
}

template <int NB>
double EliminatingBlock<NB>::solve(const Equation& eq, VectorRef qdd) {
  const Index nr = rest_cols_.size(), no = other_rows_.size(), m = layout_.task.size();
  // X = H_b^-1 [H_m | h_b]: body accelerations per joint acceleration, and at rest
  gather(eq.H, body_rows_, body_cols_, hb_);
  gather(eq.H, body_rows_, rest_cols_, x_.leftCols(nr));
  for (Index i = 0; i < nb_; ++i) x_(i, nr) = eq.h[body_rows_[i]];
  if (body_scaled_) {  // H_b^-1 = diag(s) (diag(r) H_b diag(s))^-1 diag(r)
    hb_ = body_row_.asDiagonal() * hb_ * body_column_.asDiagonal();
    x_ = body_row_.asDiagonal() * x_;
  }
  const double cond_b = lu_.factor(hb_, limit_);
  lu_.solve_in_place(x_);
  if (body_scaled_) x_ = body_column_.asDiagonal() * x_;
  // the generalized Jacobian J* = J_m - J_b X_m (and the other hard rows alike),
  // t* = t - J_b X_h
  Matrix& a = reduced_.a;
  gather(eq.H, other_rows_, rest_cols_, a.topRows(no));
  gather(eq.J, layout_.task, rest_cols_, a.bottomRows(m));
  gather(eq.H, other_rows_, body_cols_, ab_.topRows(no));
  gather(eq.J, layout_.task, body_cols_, ab_.bottomRows(m));
  for (Index i = 0; i < no; ++i) reduced_.b[i] = eq.h[other_rows_[i]];
  for (Index i = 0; i < m; ++i) reduced_.b[no + i] = eq.t[layout_.task[i]];
  a.noalias() -= ab_ * x_.leftCols(nr);
  reduced_.b.noalias() -= ab_ * x_.col(nr);
  for (Index j = 0; j < nr; ++j) reduced_.x0[j] = eq.x0[rest_cols_[j]];
  const double cond = reduced_.solve(xm_);
  // qdd_b = X_h - X_m qdd_m
  for (Index j = 0; j < nr; ++j) qdd[rest_cols_[j]] = xm_[j];
  for (Index i = 0; i < nb_; ++i) qdd[body_cols_[i]] = x_(i, nr) - x_.row(i).head(nr).dot(xm_);
  return worse(cond, cond_b);
}

template <int NB>
std::string EliminatingBlock<NB>::name() const {
  return std::string("eliminate/") + reduced_.mode();
}

std::unique_ptr<BlockSolver> make_eliminating_block(const Equation& eq, const BlockLayout& layout,
                                                    double limit) {
  if (layout.eliminate == 6) return std::make_unique<EliminatingBlock<6>>(eq, layout, limit);
  if (layout.eliminate == 3) return std::make_unique<EliminatingBlock<3>>(eq, layout, limit);
  return std::make_unique<EliminatingBlock<Eigen::Dynamic>>(eq, layout, limit);
}

// ---------------------------------------------------------------- by arms, scaled

namespace {

bool uniform(const std::vector<double>& v, size_t from = 0) {
  for (size_t i = from; i < v.size(); ++i)
    if (v[i] != v[from]) return false;
  return true;
}

/// The block by arms (hub.cpp), on the nondimensional rows and columns where it has
/// them: ``diag(r) [H; J] diag(s)``, solved for ``y = x / s`` around ``x0 / s``. Its body
/// block is then ``diag(r_b) H_b diag(s_b)`` and its reduced rows ``diag(r) J* diag(s_m)``:
/// with uniform joint factors ``s_m`` (the least norm in y is then the one in x) and
/// undamped or unit task factors, the reference's scaled matrices, so the hub's bounds
/// are bounds of the reference's estimates. nullptr when the arms do not split or the
/// scaling would change the solution or the bounds.
std::unique_ptr<BlockSolver> make_by_arms(const Equation& eq, const BlockLayout& layout,
                                          double limit, bool force) {
  if (!layout.body.row.empty() && layout.scale.row.empty())
    throw std::invalid_argument("a body scale without the block's scale");
  if (!layout.scale.row.empty()) {
    const size_t nb = layout.eliminate, nh = layout.hard.size();
    if (!uniform(layout.scale.column, nb)) return nullptr;  // prismatic joints: dense
    if (eq.damping2 != 0.0)
      for (size_t i = nh; i < layout.scale.row.size(); ++i)
        if (layout.scale.row[i] != 1.0) return nullptr;
  }
  return make_hub_block(eq, layout, limit, force);
}

}  // namespace

// ---------------------------------------------------------------- the whole Equation

namespace {

class StepSolver final : public Solver {
 public:
  StepSolver(std::vector<std::unique_ptr<BlockSolver>> blocks, std::vector<Index> unused)
      : blocks_(std::move(blocks)), unused_(std::move(unused)) {}

  double solve(Equation& eq, VectorRef qdd) override {
    for (Index c : eq.fixed_columns) qdd[c] = eq.fixed[c];
    if (!eq.fixed_is_zero) {  // given accelerations enter the right-hand side (Eq. 13)
      for (Index c : eq.fixed_columns) {
        const double given = eq.fixed[c];
        if (eq.n_task()) eq.t.noalias() -= eq.J.col(c) * given;
        if (eq.n_hard()) eq.h.noalias() -= eq.H.col(c) * given;
      }
    }
    double cond = 0.0;
    for (auto& b : blocks_) cond = worse(cond, b->solve(eq, qdd));
    for (Index c : unused_) qdd[c] = eq.x0[c];  // joint columns no row moves follow x0
    if (!qdd.allFinite() && std::isfinite(cond)) cond = kNaN;
    return cond;
  }

  long fallbacks() const override {
    long n = 0;
    for (const auto& b : blocks_) n += b->fallbacks();
    return n;
  }

  std::string name() const override {
    std::string out;
    for (const auto& b : blocks_) out += (out.empty() ? "" : ",") + b->name();
    return out;
  }

 private:
  std::vector<std::unique_ptr<BlockSolver>> blocks_;
  std::vector<Index> unused_;
};

}  // namespace

std::unique_ptr<Solver> make_solver(const Equation& eq, const std::vector<BlockLayout>& blocks,
                                    const std::vector<Index>& unused, bool structured,
                                    const std::string& method, double cond_limit) {
  if (method != "auto" && method != "eliminate" && method != "hub")
    throw std::invalid_argument("unknown structured method '" + method +
                                "'; methods are: auto, eliminate, hub");
  // with damping the reference accepts any finite estimate (Controller._condition_failed)
  const double limit = eq.damping2 > 0.0 ? kInf : cond_limit;
  std::vector<std::unique_ptr<BlockSolver>> out;
  for (const BlockLayout& layout : blocks) {
    for (Index r : layout.hard)
      if (r < 0 || r >= eq.n_hard()) throw std::invalid_argument("block hard row out of range");
    for (Index r : layout.task)
      if (r < 0 || r >= eq.n_task()) throw std::invalid_argument("block task row out of range");
    for (Index c : layout.columns)
      if (c < 0 || c >= eq.nv) throw std::invalid_argument("block column out of range");
    if (structured && layout.eliminate > 0) {
      if (eq.has_metric)
        throw std::invalid_argument("a metric with the structured elimination is solved on "
                                    "the Python path");
      std::unique_ptr<BlockSolver> hub;
      if (method != "eliminate") hub = make_by_arms(eq, layout, limit, method == "hub");
      out.push_back(hub ? std::move(hub) : make_eliminating_block(eq, layout, limit));
    } else {
      out.push_back(std::make_unique<DenseBlock>(eq, layout, limit));
    }
  }
  return std::make_unique<StepSolver>(std::move(out), unused);
}

}  // namespace ffct::native
