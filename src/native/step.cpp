// The compiled control step on Pinocchio: the only translation unit that includes it.
// Boost.Python reads the Python side's pin.Model. With Pinocchio's
// BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS, MPL's numeric operators must be expanded at the
// top level before Boost.Python's own preprocessor iterations include them (otherwise:
// "BOOST_PP_ITERATION_02 was not declared").
// clang-format off
#include <boost/mpl/plus.hpp>
#include <boost/mpl/minus.hpp>
#include <boost/mpl/times.hpp>
#include <boost/mpl/divides.hpp>
#include <boost/mpl/modulus.hpp>
#include <boost/mpl/negate.hpp>
#include <boost/mpl/equal_to.hpp>
#include <boost/mpl/not_equal_to.hpp>
#include <boost/mpl/less.hpp>
#include <boost/mpl/greater.hpp>
#include <boost/mpl/less_equal.hpp>
#include <boost/mpl/greater_equal.hpp>
#include <boost/mpl/bitand.hpp>
#include <boost/mpl/bitor.hpp>
#include <boost/mpl/bitxor.hpp>
#include <boost/mpl/shift_left.hpp>
#include <boost/mpl/shift_right.hpp>
// clang-format on
#include <boost/python/extract.hpp>

#include "step.hpp"

#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "rows.hpp"
#include "solve.hpp"

namespace ffct::native {

// ---------------------------------------------------------------- row sources

FrameRows::FrameRows(const Model& model, pinocchio::FrameIndex frame, std::vector<Index> select)
    : frame_(frame), select_(std::move(select)), jacobian_(6, model.nv) {
  jacobian_.setZero();
  support_ = support(model);
}

std::vector<Index> FrameRows::support(const Model& model) const {
  std::vector<Index> cols;
  const auto joint = model.frames[frame_].parentJoint;
  for (const auto j : model.supports[joint])
    for (int k = 0; k < model.nvs[j]; ++k) cols.push_back(model.idx_vs[j] + k);
  std::sort(cols.begin(), cols.end());
  return cols;
}

void FrameRows::write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) {
  // LWA Jacobian over the supporting joints (Eq. 1); the other columns stay zero
  pinocchio::getFrameJacobian(model, data, frame_, pinocchio::LOCAL_WORLD_ALIGNED, jacobian_);
  // Eq. (3)'s J-dot u: the classical acceleration at zero generalized acceleration
  const auto acc = pinocchio::getFrameClassicalAcceleration(model, data, frame_,
                                                            pinocchio::LOCAL_WORLD_ALIGNED)
                       .toVector();
  for (size_t i = 0; i < select_.size(); ++i) {
    for (Index c : support_) rows(i, c) = jacobian_(select_[i], c);
    drift[i] = acc[select_[i]];
  }
}

std::vector<Index> MomentumRows::support(const Model& model) const {
  std::vector<Index> cols(model.nv);
  for (Index c = 0; c < model.nv; ++c) cols[c] = c;
  return cols;
}

void MomentumRows::write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) {
  const auto dhg = data.dhg.toVector();  // A_g-dot v: the momentum rate at qdd = 0
  for (size_t i = 0; i < select_.size(); ++i) {
    rows.row(i) = data.Ag.row(select_[i]);
    drift[i] = dhg[select_[i]];
  }
  (void)model;
}

// ---------------------------------------------------------------- the step

namespace {

const Model& python_model(PyObject* obj) {
  boost::python::extract<const Model&> model(obj);
  if (!model.check())
    throw std::invalid_argument("expected a pinocchio.Model (the same pin as ffct was built "
                                "against, " FFCT_PINOCCHIO_VERSION ")");
  return model();
}

std::vector<Index> as_index(const std::vector<long>& v) { return {v.begin(), v.end()}; }

}  // namespace

struct Step::Impl {
  Model model;
  Data data, spare;
  StepSpec spec;
  bool full_order;
  Index nb;
  std::vector<std::unique_ptr<RowSource>> hard, task;
  Pass pass;
  std::unique_ptr<Equation> eq;
  std::unique_ptr<Solver> solver;
  Vector q, v, v_model, zero, x_ref, qdd, drift;
  Eigen::Map<const Vector> map(const double* p, Index n) const { return {p, n}; }

  Impl(const Model& m, const StepSpec& s)
      : model(m), data(model), spare(model), spec(s), full_order(s.controller == "full-order"),
        nb(s.body_nv) {
    if (!full_order && s.controller != "simplified")
      throw std::invalid_argument("unknown controller '" + s.controller +
                                  "'; controllers are: simplified, full-order");
    if (nb < 0 || nb > model.nv) throw std::invalid_argument("body_nv out of range");
    if (full_order) hard.push_back(std::make_unique<MomentumRows>(as_index(s.momentum_rows)));
    for (const TaskSpec& t : s.tasks) {
      if (t.frame_id < 0 || t.frame_id >= static_cast<long>(model.nframes))
        throw std::invalid_argument("frame id " + std::to_string(t.frame_id) + " out of range");
      for (long r : t.rows)
        if (r < 0 || r > 5) throw std::invalid_argument("task rows must be in 0..5");
      task.push_back(std::make_unique<FrameRows>(model, t.frame_id, as_index(t.rows)));
    }
    if (task.empty()) throw std::invalid_argument("a step needs at least one task");
    for (const auto& src : hard) pass |= src->pass();
    for (const auto& src : task) pass |= src->pass();

    // columns: all free for the full-order controller; the joints for the simplified
    // one, whose body columns are fixed at the assumed body acceleration (Eq. 9)
    std::vector<Index> free;
    for (Index c = full_order ? 0 : nb; c < model.nv; ++c) free.push_back(c);
    // weights: 1 on joints; the body's are 0 when the momentum rows determine it
    Vector weight = Vector::Ones(model.nv);
    if (full_order) weight.head(nb).setZero();
    eq = std::make_unique<Equation>(model.nv, groups(hard), groups(task), free, weight);
    eq->damping2 = s.damping * s.damping;

    const std::string& method = s.method;
    if (!full_order) {
      if (method != "blocks") throw std::invalid_argument("simplified method must be 'blocks'");
      solver = make_block_solver(*eq, s.split_arms);
    } else if (method == "augmented") {
      solver = make_dense_solver(*eq);
    } else if (method == "structured" || method == "eliminate") {
      if (method == "structured") solver = make_hub_solver(*eq);
      if (!solver) solver = make_eliminating_solver(*eq);
    } else {
      throw std::invalid_argument("unknown full-order method '" + method +
                                  "'; methods are: augmented, structured, eliminate");
    }
    if (!s.q_ref.empty() && static_cast<Index>(s.q_ref.size()) != model.nq)
      throw std::invalid_argument("q_ref must have nq entries");
    x_ref = Vector::Zero(model.nv);
    v_model = Vector::Zero(model.nv);
    zero = Vector::Zero(model.nv);
    qdd = Vector::Zero(model.nv);
    drift = Vector::Zero(6);
  }

  std::vector<RowGroup> groups(const std::vector<std::unique_ptr<RowSource>>& sources) const {
    std::vector<RowGroup> out;
    Index first = 0;
    for (const auto& src : sources) {
      out.push_back(RowGroup{first, src->dim(), src->support(model)});
      first += src->dim();
    }
    return out;
  }

  /// The shared kinematics pass: everything the row sources read, at qdd = 0.
  void kinematics(const Vector& q_, const Vector& v_) {
    // placements, velocities and accelerations at qdd = 0 (the frames' drift, Eq. 3),
    // then the joint Jacobians (the frames' rows)
    pinocchio::forwardKinematics(model, data, q_, v_, zero);
    pinocchio::computeJointJacobians(model, data);
    if (pass.centroidal) {
      pinocchio::computeCentroidalMomentumTimeVariation(model, data);  // dhg at qdd = 0
      if (model.nvExtended == model.nv) {
        centroidal_map();
      } else {  // mimic joints: data.J has extra columns; let Pinocchio map them
        pinocchio::computeCentroidalMap(model, data, q_);
      }
    }
  }

  /// A_g (Eq. 6's momentum rows) from the placements and joint Jacobians already in
  /// data: each subtree's composite inertia (world frame) acting on its joint's
  /// columns, then moved to the centre of mass. pinocchio::computeCentroidalMap
  /// computes the same after a kinematics pass of its own, which this one reuses.
  void centroidal_map() {
    data.oYcrb[0].setZero();
    for (pinocchio::JointIndex i = 1; i < static_cast<pinocchio::JointIndex>(model.njoints); ++i)
      data.oYcrb[i] = data.oMi[i].act(model.inertias[i]);
    for (pinocchio::JointIndex i = model.njoints - 1; i > 0; --i) {
      const Index first = model.idx_vs[i], count = model.nvs[i];
      data.Ag.middleCols(first, count).noalias() =
          data.oYcrb[i].matrix() * data.J.middleCols(first, count);
      data.oYcrb[model.parents[i]] += data.oYcrb[i];
    }
    const Eigen::Vector3d com = data.oYcrb[0].lever();
    for (Index c = 0; c < model.nv; ++c) {
      const Eigen::Vector3d linear = data.Ag.col(c).head<3>();
      data.Ag.col(c).tail<3>() += linear.cross(com);
    }
  }

  /// Rows of every source into the Equation: hard h = rate - drift, task t = a_des - drift.
  void write_rows(const double* desired, const double* rate) {
    Index first = 0;
    for (const auto& src : hard) {
      const Index m = src->dim();
      src->write(model, data, eq->H.middleRows(first, m), drift.head(m));
      for (Index i = 0; i < m; ++i) eq->h[first + i] = (rate ? rate[first + i] : 0.0) - drift[i];
      first += m;
    }
    first = 0;
    for (const auto& src : task) {
      const Index m = src->dim();
      src->write(model, data, eq->J.middleRows(first, m), drift.head(m));
      for (Index i = 0; i < m; ++i) eq->t[first + i] = desired[first + i] - drift[i];
      first += m;
    }
  }

  /// Posture objective on the joint columns, x0 = kp difference(q, q_ref) - kv v.
  void posture(const Vector& q_, const Vector& v_) {
    if (spec.kp != 0.0 && !spec.q_ref.empty()) {
      pinocchio::difference(model, q_, map(spec.q_ref.data(), model.nq), x_ref);
      eq->x0.tail(model.nv - nb) = spec.kp * x_ref.tail(model.nv - nb);
    } else {
      eq->x0.tail(model.nv - nb).setZero();
    }
    eq->x0.tail(model.nv - nb) -= spec.kv * v_.tail(model.nv - nb);
  }

  double compute(const double* q_, const double* v_, const double* desired, const double* extra,
                 double* force, double* qdd_out) {
    q = map(q_, model.nq);
    v = map(v_, model.nv);
    const Vector* vm = &v;
    if (spec.neglect_body_velocity) {  // the ablation: the body taken at rest
      v_model = v;
      v_model.head(nb).setZero();
      vm = &v_model;
    }
    kinematics(q, *vm);
    write_rows(desired, full_order ? extra : nullptr);
    posture(q, v);
    if (!full_order) {  // Eq. (9) zero body acceleration, or Eq. (13) a known one
      eq->fixed_is_zero = extra == nullptr;
      for (Index c = 0; c < nb; ++c) eq->fixed[c] = extra ? extra[c] : 0.0;
    }
    const double cond = solver->solve(*eq, qdd);
    // inverse dynamics at the planned accelerations, full state (Eq. 12's last step)
    pinocchio::rnea(model, data, q, *vm, qdd);
    Eigen::Map<Vector>(force, model.nv) = data.tau;
    Eigen::Map<Vector>(qdd_out, model.nv) = qdd;
    if (std::isnan(cond) || qdd.allFinite()) return cond;
    return kNaN;  // finite estimate but non-finite result: an input was not finite
  }
};

Step::Step(PyObject* model, const StepSpec& spec)
    : impl_(std::make_unique<Impl>(python_model(model), spec)) {}
Step::~Step() = default;

long Step::nq() const { return impl_->model.nq; }
long Step::nv() const { return impl_->model.nv; }
long Step::task_dim() const { return impl_->eq->n_task(); }
std::string Step::solver() const { return impl_->solver->name(); }

double Step::compute(const double* q, const double* v, const double* desired, const double* extra,
                     double* force, double* qdd) {
  return impl_->compute(q, v, desired, extra, force, qdd);
}

double Step::time_compute(const double* q, const double* v, const double* desired,
                          const double* extra, long n) {
  const Index nv = impl_->model.nv;
  Vector force(nv), qdd(nv);
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < n; ++i) impl_->compute(q, v, desired, extra, force.data(), qdd.data());
  const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
  return dt.count() / static_cast<double>(n);
}

double Step::time_floor(const std::string& which, const double* q_, const double* v_, long n) {
  Impl& s = *impl_;
  const Model& m = s.model;
  Data& d = s.spare;
  const Vector q = s.map(q_, m.nq), v = s.map(v_, m.nv), a = Vector::Zero(m.nv);
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac = Eigen::MatrixXd::Zero(6, m.nv), djac = jac;
  const auto lwa = pinocchio::LOCAL_WORLD_ALIGNED;
  std::vector<pinocchio::FrameIndex> frames;
  for (const TaskSpec& t : s.spec.tasks) frames.push_back(t.frame_id);
  double sink = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  if (which == "numba-simplified" || which == "numba-full-order") {
    const bool full = which == "numba-full-order";
    for (long i = 0; i < n; ++i) {
      if (full) pinocchio::computeCentroidalMapTimeVariation(m, d, q, v);
      else pinocchio::computeJointJacobiansTimeVariation(m, d, q, v);
      for (auto f : frames) {
        pinocchio::getFrameJacobian(m, d, f, lwa, jac);
        pinocchio::getFrameJacobianTimeVariation(m, d, f, lwa, djac);
      }
      pinocchio::rnea(m, d, q, v, a);
      sink += d.tau[0];
    }
  } else if (which == "step") {
    for (long i = 0; i < n; ++i) {
      s.kinematics(q, v);
      for (auto f : frames) {
        pinocchio::getFrameJacobian(m, s.data, f, lwa, jac);
        sink += pinocchio::getFrameClassicalAcceleration(m, s.data, f, lwa).linear()[0];
      }
      pinocchio::rnea(m, s.data, q, v, a);
      sink += s.data.tau[0];
    }
  } else {
    throw std::invalid_argument("unknown floor '" + which +
                                "'; floors are: numba-simplified, numba-full-order, step");
  }
  const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
  if (std::isnan(sink)) d.tau.setZero();  // keeps the loop's results observable
  return dt.count() / static_cast<double>(n);
}

void Step::rnea(const double* q, const double* v, const double* a, double* tau) const {
  const Model& m = impl_->model;
  Data& d = impl_->spare;
  pinocchio::rnea(m, d, impl_->map(q, m.nq), impl_->map(v, m.nv), impl_->map(a, m.nv));
  Eigen::Map<Vector>(tau, m.nv) = d.tau;
}

void Step::crba(const double* q, double* mass) const {
  const Model& m = impl_->model;
  Data& d = impl_->spare;
  pinocchio::crba(m, d, impl_->map(q, m.nq));
  d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose();
  Eigen::Map<Matrix>(mass, m.nv, m.nv) = d.M;
}

std::vector<double> Step::inertias_and_placements() const {
  const Model& m = impl_->model;
  std::vector<double> out;
  for (pinocchio::JointIndex j = 0; j < static_cast<pinocchio::JointIndex>(m.njoints); ++j) {
    const auto& y = m.inertias[j];
    out.push_back(y.mass());
    for (int i = 0; i < 3; ++i) out.push_back(y.lever()[i]);
    const Eigen::Matrix3d inertia = y.inertia().matrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out.push_back(inertia(r, c));
    const auto& p = m.jointPlacements[j];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out.push_back(p.rotation()(r, c));
    for (int i = 0; i < 3; ++i) out.push_back(p.translation()[i]);
  }
  return out;
}

}  // namespace ffct::native
