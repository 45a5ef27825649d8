// The compiled control step on Pinocchio: the model copy, the shared kinematics pass,
// the rows into the Equation, the body motion, the posture, the solve and RNEA, and the
// benchmark timers. Boost.Python (reading the Python side's pin.Model) is in model.cpp
// and the row sources in rows.cpp: each translation unit instantiates a part of
// Pinocchio only (src/native/README.md, "Build").
#include "step.hpp"

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <chrono>
#include <stdexcept>

#include "model.hpp"
#include "rows.hpp"
#include "solve.hpp"

namespace ffct::native {
// ---------------------------------------------------------------- the step

namespace {

std::vector<Index> as_index(const std::vector<long>& v) { return {v.begin(), v.end()}; }

}  // namespace

struct Step::Impl {
  Model model;
  Data data, spare;
  StepSpec spec;
  Index nb;
  std::vector<std::unique_ptr<RowSource>> hard, task;
  Pass pass;
  std::unique_ptr<Equation> eq;
  std::unique_ptr<Solver> solver;
  std::unique_ptr<WrenchDistribution> wrench;
  Index n_momentum = 0, extra_dim = 0;
  bool rate_input = false, accel_input = false;  ///< what the extra input is
  enum class BodyMotion { kConstantTwist, kZero, kFreeDrift, kGiven } motion;
  Vector q, v, v_model, zero, x_ref, qdd, drift, q_ref;
  Eigen::Matrix<double, 6, 6> body_inertia;
  Eigen::Matrix<double, 6, 6> ratio_weights;  ///< K of the arm-inertia ratio
  bool has_ratio = false;
  double last_ratio = kNaN;
  Eigen::Map<const Vector> map(const double* p, Index n) const { return {p, n}; }

  Impl(const Model& m, const StepSpec& s)
      : model(m), data(model), spare(model), spec(s), nb(s.body_nv) {
    if (nb < 0 || nb > model.nv) throw std::invalid_argument("body_nv out of range");
    for (const RowSpec& r : s.hard) {
      if (r.kind == "momentum") {
        if (!hard.empty()) throw std::invalid_argument("momentum rows must come first");
        n_momentum = r.rows.size();
      }
      hard.push_back(make_rows(model, r.kind, r.frame, r.reference, r.rows));
    }
    for (const RowSpec& r : s.tasks) {
      if (r.kind == "momentum" || r.kind == "closure")
        throw std::invalid_argument(r.kind + " rows are hard rows, not task rows");
      task.push_back(make_rows(model, r.kind, r.frame, r.reference, r.rows));
    }
    if (task.empty()) throw std::invalid_argument("a step needs at least one task");
    for (const auto& src : hard) pass |= src->pass();
    for (const auto& src : task) pass |= src->pass();

    if (static_cast<Index>(s.weights.size()) != model.nv)
      throw std::invalid_argument("weights must have nv entries");
    for (long c : s.fixed)
      if (c < 0 || c >= model.nv) throw std::invalid_argument("fixed column out of range");
    for (long c : s.unused)
      if (c < 0 || c >= model.nv) throw std::invalid_argument("unused column out of range");
    eq = std::make_unique<Equation>(model.nv, groups(hard), groups(task), as_index(s.fixed),
                                    Eigen::Map<const Vector>(s.weights.data(), model.nv));
    eq->damping2 = s.damping * s.damping;
    std::vector<BlockLayout> layouts;
    for (const BlockSpec& b : s.blocks)
      layouts.push_back(BlockLayout{as_index(b.hard), as_index(b.task), as_index(b.columns),
                                    b.eliminate, b.unit_weights, b.reduced_unit_weights,
                                    Scale{b.row_scale, b.column_scale, b.kkt_scale},
                                    Scale{b.body_row_scale, b.body_column_scale, {}},
                                    Scale{b.reduced_row_scale, b.reduced_column_scale,
                                          b.reduced_kkt_scale}});
    solver = make_solver(*eq, layouts, as_index(s.unused), s.structured, s.method, s.cond_limit);

    if (s.body_motion == "constant-twist") motion = BodyMotion::kConstantTwist;
    else if (s.body_motion == "zero") motion = BodyMotion::kZero;
    else if (s.body_motion == "free-drift") motion = BodyMotion::kFreeDrift;
    else if (s.body_motion == "given") motion = BodyMotion::kGiven;
    else
      throw std::invalid_argument("unknown body motion '" + s.body_motion +
                                  "'; motions are: constant-twist, zero, free-drift, given");
    if (motion != BodyMotion::kConstantTwist && nb != 0 && nb != 6 && nb != 3)
      throw std::invalid_argument("body motion '" + s.body_motion + "' needs a free-flyer or "
                                  "planar body");
    if (motion == BodyMotion::kFreeDrift) {
      if (s.body_joint <= 0 || s.body_joint >= static_cast<long>(model.njoints))
        throw std::invalid_argument("body_joint out of range");
      body_inertia = model.inertias[s.body_joint].matrix();
    }
    if (s.unit_blocks.size() % 2)
      throw std::invalid_argument("unit_blocks: (start, stop) pairs");
    for (long i : s.unit_blocks)
      if (i < 0 || i > static_cast<long>(model.nq))
        throw std::invalid_argument("unit_blocks out of range");
    if (!s.ratio_weights.empty()) {
      if (s.ratio_weights.size() != 36) throw std::invalid_argument("ratio_weights: 6x6");
      if (s.body_joint <= 0 || s.body_joint >= static_cast<long>(model.njoints))
        throw std::invalid_argument("body_joint out of range");
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) ratio_weights(i, j) = s.ratio_weights[6 * i + j];
      has_ratio = true;
    }
    rate_input = s.extra == "momentum_rate";
    accel_input = s.extra == "body_accel";
    if (rate_input) extra_dim = n_momentum;
    else if (accel_input) extra_dim = nb;
    else if (s.extra != "none")
      throw std::invalid_argument("unknown extra input '" + s.extra +
                                  "'; inputs are: none, momentum_rate, body_accel");
    if (s.extra == "momentum_rate" && n_momentum == 0)
      throw std::invalid_argument("a momentum_rate input needs momentum rows");
    if (s.wrench.enabled) {
      if (hard.size() < 1 + (n_momentum ? 1 : 0))
        throw std::invalid_argument("a wrench distribution needs closure rows");
      wrench = std::make_unique<WrenchDistribution>(s.wrench, model.nv, s.cond_limit);
      for (long j : s.wrench.hand_joints)
        if (j < 0 || j >= static_cast<long>(model.njoints))
          throw std::invalid_argument("wrench distribution: bad hand joint");
      if (s.wrench.object_joint <= 0 || s.wrench.object_joint >= static_cast<long>(model.njoints))
        throw std::invalid_argument("wrench distribution: bad object joint");
    }
    if (!s.q_ref.empty() && static_cast<Index>(s.q_ref.size()) != model.nq)
      throw std::invalid_argument("q_ref must have nq entries");
    q_ref = s.q_ref.empty() ? Vector::Zero(model.nq) : map(s.q_ref.data(), model.nq).eval();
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
      out.push_back(RowGroup{first, src->dim(), src->support()});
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
      if (model.nvExtended == model.nv) {
        momentum();
      } else {  // mimic joints: data.J has extra columns; let Pinocchio map them
        pinocchio::computeCentroidalMomentumTimeVariation(model, data);
        pinocchio::computeCentroidalMap(model, data, q_);
      }
    }
    if (pass.center_of_mass) {
      pinocchio::centerOfMass(model, data, pinocchio::KinematicLevel::ACCELERATION, true);
      // the overload with q is the one libpinocchio instantiates (one more placement pass);
      // the one without would instantiate its backward pass over every joint type here
      pinocchio::jacobianCenterOfMass(model, data, q_, false);
    }
  }

  /// The momentum rows from the placements, velocities, accelerations at qdd = 0 and
  /// joint Jacobians already in data, in one pass over the joints: A_g (Eq. 6), each
  /// subtree's composite inertia (world frame) acting on its joint's columns, and its
  /// drift A_g-dot v, the sum of the bodies' momentum rates at qdd = 0; both moved to
  /// the centre of mass. Pinocchio's computeCentroidalMap and
  /// computeCentroidalMomentumTimeVariation compute the same with a kinematics pass and
  /// a backward pass of their own.
  void momentum() {
    pinocchio::Force rate = pinocchio::Force::Zero();  // world axes, about the origin
    data.oYcrb[0].setZero();
    for (pinocchio::JointIndex i = 1; i < static_cast<pinocchio::JointIndex>(model.njoints); ++i) {
      const auto& inertia = model.inertias[i];
      const pinocchio::Force h = inertia * data.v[i];
      rate += data.oMi[i].act(inertia * data.a[i] + data.v[i].cross(h));
      data.oYcrb[i] = data.oMi[i].act(inertia);
    }
    for (pinocchio::JointIndex i = model.njoints - 1; i > 0; --i) {
      const auto& composite = data.oYcrb[i];
      for (int k = 0; k < model.nvs[i]; ++k) {
        const Index c = model.idx_vs[i] + k;
        data.Ag.col(c) = (composite * pinocchio::Motion(data.J.col(c))).toVector();
      }
      data.oYcrb[model.parents[i]] += composite;
    }
    const Eigen::Vector3d com = data.oYcrb[0].lever();
    for (Index c = 0; c < model.nv; ++c) {
      const Eigen::Vector3d linear = data.Ag.col(c).head<3>();
      data.Ag.col(c).tail<3>() += linear.cross(com);
    }
    data.dhg = rate;
    data.dhg.angular() += rate.linear().cross(com);
  }

  /// Rows of every source into the Equation: hard h = target - drift, task t = a_des - drift.
  void write_rows(const double* desired, const double* rate) {
    Index first = 0;
    for (const auto& src : hard) {
      const Index m = src->dim();
      src->write(model, data, eq->H.middleRows(first, m), drift.head(m));
      for (Index i = 0; i < m; ++i) {
        const Index row = first + i;
        eq->h[row] = (rate && row < n_momentum ? rate[row] : 0.0) - drift[i];
      }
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

  /// The fixed (body) columns' accelerations: the assumed body motion, or given.
  void body_motion(const Vector& v_, const double* given) {
    eq->fixed_is_zero = false;
    if (given) {
      for (Index c = 0; c < nb; ++c) eq->fixed[c] = given[c];
      return;
    }
    switch (motion) {
      case BodyMotion::kZero:  // the body frame's origin does not accelerate, nor does it turn
        if (nb == 6) {
          const Eigen::Vector3d lin = v_.head<3>(), ang = v_.segment<3>(3);
          eq->fixed.head<3>() = -ang.cross(lin);
          eq->fixed.segment<3>(3).setZero();
        } else {  // planar (vx, vy, w), body frame
          eq->fixed[0] = v_[2] * v_[1];
          eq->fixed[1] = -v_[2] * v_[0];
          eq->fixed[2] = 0.0;
        }
        break;
      case BodyMotion::kFreeDrift: {  // torque-free: (S^T I S) a = -S^T (v x* (I v)), v = S v_b
        Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6> s =
            Eigen::Matrix<double, 6, 6>::Identity().leftCols(nb);
        if (nb == 3) {
          s.setZero(6, 3);
          s(0, 0) = s(1, 1) = s(5, 2) = 1.0;
        }
        const Eigen::Matrix<double, 6, 1> vb = s * v_.head(nb);
        const Eigen::Matrix<double, 6, 1> h = body_inertia * vb;
        Eigen::Matrix<double, 6, 1> bias;  // v x* h: (w x h_lin, v x h_lin + w x h_ang)
        bias.head<3>() = vb.tail<3>().cross(h.head<3>());
        bias.tail<3>() = vb.head<3>().cross(h.head<3>()) + vb.tail<3>().cross(h.tail<3>());
        const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6> inertia =
            s.transpose() * body_inertia * s;
        eq->fixed.head(nb) = inertia.partialPivLu().solve(-(s.transpose() * bias));
        break;
      }
      case BodyMotion::kGiven:
        throw std::invalid_argument("body_accel: this step needs the body acceleration");
      default:
        eq->fixed.head(nb).setZero();
        eq->fixed_is_zero = true;
    }
  }

  /// ``<K, Y_b> - body_nv``, ``Y_b`` the composite inertia of the body joint's subtree
  /// (everything it carries locked rigid) about the body frame, from the placements.
  double arm_inertia_ratio() const {
    const auto joint = static_cast<pinocchio::JointIndex>(spec.body_joint);
    pinocchio::Inertia world = pinocchio::Inertia::Zero();  // summed in world axes, moved once
    for (pinocchio::JointIndex i : model.subtrees[joint])
      world += data.oMi[i].act(model.inertias[i]);
    const pinocchio::Inertia composite = data.oMi[joint].actInv(world);
    return (ratio_weights.array() * composite.matrix().array()).sum() -
           static_cast<double>(nb);
  }

  /// Posture objective on the joint columns, x0 = kp difference(q, q_ref) - kv v.
  void posture(const Vector& q_, const Vector& vm) {
    eq->x0 = vm * -spec.kv;
    if (spec.kp != 0.0 && !spec.q_ref.empty()) {
      pinocchio::difference(model, q_, q_ref, x_ref);
      eq->x0 += spec.kp * x_ref;
    }
    eq->x0.head(nb).setZero();
  }

  /// ``stages`` (benchmarks; null: not timed) accumulates the seconds of the kinematics
  /// pass, the rows, the solve, RNEA and the wrench distribution.
  double compute(const double* q_, const double* v_, const double* desired, const double* extra,
                 double* force, double* qdd_out, double* wrenches, double* squeeze,
                 double* wrench_cond, double* stages = nullptr) {
    using Clock = std::chrono::steady_clock;
    Clock::time_point t0;
    auto lap = [&](int k) {
      if (!stages) return;
      const auto t = Clock::now();
      if (k >= 0) stages[k] += std::chrono::duration<double>(t - t0).count();
      t0 = t;
    };
    lap(-1);
    q = map(q_, model.nq);
    v = map(v_, model.nv);
    // a NaN or inf configuration: refused before the kinematics, which it would crash
    // (Python names the entries); a non-finite v or acceleration gives a NaN condition
    if (!q.allFinite()) throw std::invalid_argument("q: entries are NaN or infinite");
    // a non-unit quaternion or (cos, sin) pair silently scales the rotation it stands for
    for (size_t k = 0; k < spec.unit_blocks.size(); k += 2) {
      const Index start = spec.unit_blocks[k], size = spec.unit_blocks[k + 1] - start;
      if (!(std::abs(q.segment(start, size).norm() - 1.0) <= spec.unit_tol))
        throw std::invalid_argument("q: a unit-norm block is not of unit norm");
    }
    const Vector* vm = &v;
    if (spec.neglect_body_velocity) {  // the ablation: the body taken at rest
      v_model = v;
      v_model.head(nb).setZero();
      vm = &v_model;
    }
    kinematics(q, *vm);
    if (has_ratio) last_ratio = arm_inertia_ratio();
    lap(0);
    write_rows(desired, rate_input ? extra : nullptr);
    if (!eq->fixed_columns.empty())  // Eq. (9) an assumed body acceleration, Eq. (13) a known one
      body_motion(*vm, accel_input ? extra : nullptr);  // the model's velocity
    posture(q, *vm);
    lap(1);
    const double cond = solver->solve(*eq, qdd);
    lap(2);
    // inverse dynamics at the planned accelerations, full state (Eq. 12's last step)
    pinocchio::rnea(model, data, q, *vm, qdd);
    lap(3);
    Eigen::Map<Vector> f(force, model.nv);
    f = data.tau;
    Eigen::Map<Vector>(qdd_out, model.nv) = qdd;
    if (wrench) {
      const WrenchSpec& ws = spec.wrench;
      WrenchState state;
      const auto& placement = data.oMi[ws.object_joint];
      state.rotation = placement.rotation();
      state.translation = placement.translation();
      state.velocity = data.v[ws.object_joint].toVector();
      state.acceleration = data.a_gf[ws.object_joint].toVector();
      for (int k = 0; k < 2; ++k)
        state.points[k] = data.oMi[ws.hand_joints[k]].act(
            Eigen::Vector3d(ws.hand_points[3 * k], ws.hand_points[3 * k + 1],
                            ws.hand_points[3 * k + 2]));
      const Index c = hard.back()->dim();
      *wrench_cond = wrench->apply(state, eq->H.middleRows(n_momentum, c), f, wrenches, squeeze);
      lap(4);
    }
    return cond;
  }
};

Step::Step(PyObject* model, const StepSpec& spec)
    : impl_(std::make_unique<Impl>(python_model(model), spec)) {}
Step::~Step() = default;

long Step::nq() const { return impl_->model.nq; }
long Step::nv() const { return impl_->model.nv; }
long Step::task_dim() const { return impl_->eq->n_task(); }
long Step::extra_dim() const { return impl_->extra_dim; }
bool Step::cooperative() const { return impl_->wrench != nullptr; }
std::string Step::solver() const { return impl_->solver->name(); }
long Step::fallbacks() const { return impl_->solver->fallbacks(); }
double Step::ratio() const { return impl_->last_ratio; }

double Step::compute(const double* q, const double* v, const double* desired, const double* extra,
                     double* force, double* qdd, double* wrenches, double* squeeze,
                     double* wrench_cond) {
  return impl_->compute(q, v, desired, extra, force, qdd, wrenches, squeeze, wrench_cond);
}

double Step::time_compute(const double* q, const double* v, const double* desired,
                          const double* extra, long n) {
  const Index nv = impl_->model.nv;
  Vector force(nv), qdd(nv);
  double wrenches[12], squeeze, wcond;
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < n; ++i)
    impl_->compute(q, v, desired, extra, force.data(), qdd.data(), wrenches, &squeeze, &wcond);
  const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
  return dt.count() / static_cast<double>(n);
}

std::vector<double> Step::time_stages(const double* q, const double* v, const double* desired,
                                      const double* extra, long n) {
  const Index nv = impl_->model.nv;
  Vector force(nv), qdd(nv);
  double wrenches[12], squeeze, wcond;
  std::vector<double> stages(5, 0.0);
  for (long i = 0; i < n; ++i)
    impl_->compute(q, v, desired, extra, force.data(), qdd.data(), wrenches, &squeeze, &wcond,
                   stages.data());
  for (double& s : stages) s /= static_cast<double>(n);
  return stages;
}

double Step::time_floor(const double* q_, const double* v_, long n) {
  Impl& s = *impl_;
  const Model& m = s.model;
  Data& d = s.spare;
  const Vector q = s.map(q_, m.nq);
  Vector v = s.map(v_, m.nv);
  if (s.spec.neglect_body_velocity) v.head(s.nb).setZero();
  const Vector a = Vector::Zero(m.nv);
  const bool momentum = s.n_momentum > 0, posture = s.spec.kp != 0.0 && !s.spec.q_ref.empty();
  Vector dq(m.nv);
  double sink = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < n; ++i) {  // the Python reference's calls (Controller._kinematics, ...)
    pinocchio::forwardKinematics(m, d, q, v, a);
    // the same calls as ffct.bench.pinocchio_floor (the simplified controllers' indicator
    // is the step's own work: the Python reference reads it from computeCentroidalMap,
    // the compiled step sums the composite inertia itself)
    if (momentum) {
      pinocchio::computeCentroidalMap(m, d, q);
      pinocchio::computeCentroidalMomentumTimeVariation(m, d);
    } else {
      pinocchio::computeJointJacobians(m, d);
    }
    if (s.pass.center_of_mass) {
      pinocchio::centerOfMass(m, d, pinocchio::KinematicLevel::ACCELERATION, true);
      pinocchio::jacobianCenterOfMass(m, d, q, false);
    }
    for (auto& src : s.hard) sink += src->library_calls(m, d);
    for (auto& src : s.task) sink += src->library_calls(m, d);
    if (posture) pinocchio::difference(m, q, s.q_ref, dq);
    pinocchio::rnea(m, d, q, v, a);
    sink += d.tau[0];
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
  const ConstRef qr = impl_->map(q, m.nq);  // the instantiated crba (rows.hpp, ConstRef)
  pinocchio::crba(m, d, qr);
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
