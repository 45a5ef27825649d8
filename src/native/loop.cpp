// The compiled closed loop on Pinocchio (loop.hpp): a port of Simulator.run
// (ffct/simulation/simulator.py) with the Sensor, JointDisturbance, Tracker, TaskSpacePD,
// HoldPoint/Circle, the plants (FreeFloatingPlant, ClosedChainPlant), the integrators
// (ffct/simulation/integrators.py) and the checks (DivergenceWatch of checks.py, the
// thresholds of watch.py's RunWatch). Each block follows the Python one line by line, in
// the same order of operations where it is cheap to keep, so that the logs agree to
// round-off.
//
// The Python side's pin.Model, RigidConstraintModel and ProximalSettings are read by
// model.cpp (the one unit with Boost.Python).
#include "loop.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/constrained-dynamics.hpp>
#include <pinocchio/algorithm/energy.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/liegroup.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/spatial/explog.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "model.hpp"
#include "step.hpp"
#include "tree.hpp"

namespace ffct::native {

namespace {

using Model = pinocchio::Model;
using Data = pinocchio::Data;
using Vector = Eigen::VectorXd;
using Index = Eigen::Index;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using ConstraintModels = PINOCCHIO_STD_VECTOR_WITH_EIGEN_ALLOCATOR(pinocchio::RigidConstraintModel);
using ConstraintDatas = PINOCCHIO_STD_VECTOR_WITH_EIGEN_ALLOCATOR(pinocchio::RigidConstraintData);

constexpr double kPi = 3.141592653589793;
constexpr auto kLWA = pinocchio::LOCAL_WORLD_ALIGNED;

/// A reference sample (ReferenceSample): rotation present when has_rotation.
struct Sample {
  Vec3 position, velocity, acceleration, angular_velocity, angular_acceleration;
  Mat3 rotation;
  bool has_rotation = false;
};

/// std::pow, as Python's float ** int (libm's pow) in Circle._angle.
inline double pw(double x, double n) { return std::pow(x, n); }

/// DivergenceWatch.update (checks.py), its state and its order of operations.
class Divergence {
 public:
  explicit Divergence(const LoopSpec& s)
      : s_(&s), n_(static_cast<Index>(s.floors.size())), current_(Vector::Zero(n_)),
        envelope_(Vector::Zero(n_)), from_(Vector::Zero(n_)), streak_(n_, 0) {}

  /// The state DivergenceWatch keeps (checks.py), to hand over: per quantity current,
  /// envelope, from and streak, then count, e0 (NaN: none yet), peak, spread, gross, work.
  std::vector<double> state() const {
    std::vector<double> out;
    for (Index i = 0; i < n_; ++i) out.push_back(current_[i]);
    for (Index i = 0; i < n_; ++i) out.push_back(envelope_[i]);
    for (Index i = 0; i < n_; ++i) out.push_back(from_[i]);
    for (Index i = 0; i < n_; ++i) out.push_back(static_cast<double>(streak_[i]));
    out.push_back(static_cast<double>(count_));
    out.push_back(has_e0_ ? e0_ : std::numeric_limits<double>::quiet_NaN());
    out.insert(out.end(), {peak_, spread_, gross_, work_});
    return out;
  }

  /// Whether the sample at time t stops the run.
  bool update(double t, const double* errors, double energy, double work) {
    for (Index i = 0; i < n_; ++i) {
      const double e = errors[i];
      if (!std::isfinite(e)) return true;
      if (e > current_[i]) current_[i] = e;
    }
    if (!std::isfinite(energy)) return true;
    if (s_->energy) {
      if (!has_e0_) {
        e0_ = energy;
        has_e0_ = true;
      }
      gross_ += std::abs(work - work_);
      work_ = work;
      peak_ = std::max(peak_, std::abs(energy));
      spread_ = std::max(spread_, std::abs(energy - e0_));
      const double excess = energy - e0_ - work;
      const double scale = peak_ + spread_ + gross_;
      if (excess > s_->energy_tolerance * scale && excess > s_->energy_floor) return true;
    }
    if (!n_) return false;
    if (++count_ < s_->samples) return false;
    count_ = 0;
    bool found = false;
    const bool counts = t >= s_->start - 1e-9;
    for (Index i = 0; i < n_; ++i) {
      const double cur = current_[i], env = envelope_[i];
      if (counts && env > 0 && cur >= s_->growth * env) {
        if (streak_[i] == 0) from_[i] = env;
        ++streak_[i];
      } else {
        streak_[i] = 0;
      }
      if (streak_[i] >= s_->windows && cur >= s_->floors[i]) found = true;
      envelope_[i] = std::max(env, cur);
      current_[i] = 0.0;
    }
    return found;
  }

 private:
  const LoopSpec* s_;
  Index n_;
  Vector current_, envelope_, from_;
  std::vector<long> streak_;
  long count_ = 0;
  bool has_e0_ = false;
  double e0_ = 0.0, peak_ = 0.0, spread_ = 0.0, gross_ = 0.0, work_ = 0.0;
};

/// The tree of a model for TreeDynamics, or nullptr when a joint is of another kind.
std::unique_ptr<TreeDynamics> make_tree(const Model& model) {
  using Kind = TreeJoint::Kind;
  TreeModel tree;
  tree.nq = model.nq;
  tree.nv = model.nv;
  Eigen::Map<Eigen::Matrix<double, 6, 1>>(tree.gravity) = model.gravity.toVector();
  tree.joints.resize(static_cast<size_t>(model.njoints));
  for (int i = 1; i < model.njoints; ++i) {
    const auto& jm = model.joints[static_cast<size_t>(i)];
    const std::string name = jm.shortname();
    TreeJoint& j = tree.joints[static_cast<size_t>(i)];
    const auto& variant = jm.toVariant();
    if (name == "JointModelFreeFlyer") {
      j.kind = Kind::kFreeFlyer;
    } else if (name == "JointModelPlanar") {
      j.kind = Kind::kPlanar;
    } else if (name == "JointModelRX" || name == "JointModelRY" || name == "JointModelRZ") {
      j.kind = Kind::kRevolute;
      j.axis = Vec3::Unit(name.back() - 'X');
    } else if (name == "JointModelRUBX" || name == "JointModelRUBY" || name == "JointModelRUBZ") {
      j.kind = Kind::kRevoluteUnbounded;
      j.axis = Vec3::Unit(name.back() - 'X');
    } else if (name == "JointModelPX" || name == "JointModelPY" || name == "JointModelPZ") {
      j.kind = Kind::kPrismatic;
      j.axis = Vec3::Unit(name.back() - 'X');
    } else if (name == "JointModelRevoluteUnaligned") {
      j.kind = Kind::kRevolute;
      j.axis = boost::get<pinocchio::JointModelRevoluteUnaligned>(variant).axis;
    } else if (name == "JointModelRevoluteUnboundedUnaligned") {
      j.kind = Kind::kRevoluteUnbounded;
      j.axis = boost::get<pinocchio::JointModelRevoluteUnboundedUnaligned>(variant).axis;
    } else if (name == "JointModelPrismaticUnaligned") {
      j.kind = Kind::kPrismatic;
      j.axis = boost::get<pinocchio::JointModelPrismaticUnaligned>(variant).axis;
    } else {
      return nullptr;
    }
    j.parent = static_cast<int>(model.parents[static_cast<size_t>(i)]);
    j.idx_q = jm.idx_q();
    j.idx_v = jm.idx_v();
    const auto& placement = model.jointPlacements[static_cast<size_t>(i)];
    j.rotation = placement.rotation();
    j.translation = placement.translation();
    const auto& inertia = model.inertias[static_cast<size_t>(i)];
    j.mass = inertia.mass();
    j.com = inertia.lever();
    j.inertia = inertia.inertia().matrix();
    for (int r = 0; r < j.nv(); ++r) j.armature[r] = model.armature[j.idx_v + r];
  }
  return std::make_unique<TreeDynamics>(std::move(tree));
}

}  // namespace

struct Loop::Impl {
  LoopSpec spec;
  Model model, cmodel;  // the plant's (truth) and the controller's
  Data data, log_data, cdata;
  Step& step;
  Step* watch_step;
  Index nq, nv, nb, nj, m;
  bool closed = false, cooperative = false;
  std::unique_ptr<TreeDynamics> tree;  // the fast forward dynamics, when it knows the joints
  ConstraintModels constraints;
  ConstraintDatas constraint_datas;
  pinocchio::ProximalSettings prox;
  enum class Integrator { kCF4, kRKMK4, kEuler } integrator;
  bool disturbed = false, exact_sensor = true;
  // the run
  LoopArrays arrays;
  long k = 0;
  Vector q, v, q0, q_start, v_start, work_state;
  double work = 0.0, watch_condition = -1.0, energy = 0.0, potential = 0.0;
  long logged = 0, capacity = 0;  // rows of the log written, and room for
  Vector q_prev, v_prev;          // the state at the start of the previous step
  // seconds spent in each part when profiling (Loop::profile): control steps (with the
  // log), their log alone, the physics periods, the forward dynamics calls alone
  bool profiling = false;
  double timers[4] = {0.0, 0.0, 0.0, 0.0};
  using Clock = std::chrono::steady_clock;
  static double since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
  }
  bool has_pending = false;
  Vector pending, pending_before, result_tau, tau, commanded;
  std::unique_ptr<Divergence> divergence;
  std::unique_ptr<Divergence> divergence_before;  // its state at the start of the step
  // buffers
  Vector qm, vm, noise, desired, force_out, qdd_out, applied_force, dq, rates[5], stage_q[3],
      theta, vel, s0, s1, qs, qt, k2, k3, k4;
  Eigen::MatrixXd jac;
  double wrenches[12], watch_wrenches[12];
  Vector watch_force, watch_qdd;
  std::vector<Sample> samples;
  std::vector<double> errors;

  Impl(PyObject* plant_model, PyObject* controller_model, Step& s, const LoopSpec& ls,
       PyObject* constraint, PyObject* prox_settings, Step* watch)
      : spec(ls), model(python_model(plant_model)),
        cmodel(python_model(controller_model)), data(model),
        log_data(model), cdata(cmodel), step(s), watch_step(watch) {
    nq = model.nq;
    nv = model.nv;
    nb = spec.body_nv;
    if (nb < 0 || nb > nv) throw std::invalid_argument("body_nv out of range");
    nj = nv - nb;
    if (step.nq() != cmodel.nq || step.nv() != cmodel.nv || cmodel.nv != nv)
      throw std::invalid_argument("the controller's model does not match the plant's sizes");
    m = step.task_dim();
    if (watch_step && (watch_step->nq() != step.nq() || watch_step->task_dim() != m ||
                       watch_step->cooperative() != step.cooperative()))
      throw std::invalid_argument("the watch step is not the controller's");
    cooperative = step.cooperative();
    closed = spec.plant == "closed-chain";
    if (closed) {
      if (!constraint || !prox_settings)
        throw std::invalid_argument("a closed-chain plant needs its constraint and settings");
      constraints.push_back(
          python_constraint(constraint));
      constraint_datas.push_back(pinocchio::RigidConstraintData(constraints.back()));
      prox = python_proximal_settings(prox_settings);
      pinocchio::initConstraintDynamics(model, data, constraints, constraint_datas);
    } else if (spec.plant != "free-floating") {
      throw std::invalid_argument("unknown plant '" + spec.plant + "'");
    } else if (spec.tree) {
      tree = make_tree(model);
    }
    if (spec.integrator == "rk4")
      integrator = Integrator::kCF4;
    else if (spec.integrator == "rkmk4")
      integrator = Integrator::kRKMK4;
    else if (spec.integrator == "euler")
      integrator = Integrator::kEuler;
    else
      throw std::invalid_argument("unknown integrator '" + spec.integrator + "'");
    if (spec.steps < 0 || spec.substeps < 1 || !(spec.dt > 0) || spec.log_every < 1)
      throw std::invalid_argument("bad timing");
    long tdim = 0;
    for (const auto& t : spec.tasks) {
      check_frame(cmodel, t.frame);
      check_reference(t.reference);
      tdim += static_cast<long>(t.rows.size());
      for (long r : t.rows)
        if (r < 0 || r > 5) throw std::invalid_argument("task rows must be in 0..5");
    }
    if (tdim != m) throw std::invalid_argument("the tasks' rows do not match the step's");
    if (!spec.extra.empty() && static_cast<long>(spec.extra.size()) != step.extra_dim())
      throw std::invalid_argument("extra: the step's extra input has another size");
    long watched = 0;
    for (const auto& mon : spec.monitors) {
      check_frame(model, mon.frame);
      if (mon.reference >= 0) {
        check_reference(mon.reference);
        watched += mon.watch_rotation ? 2 : 1;
      }
      for (long a : mon.axes)
        if (a < 0 || a > 2) throw std::invalid_argument("monitor axes must be in 0..2");
    }
    if (spec.divergence && static_cast<long>(spec.floors.size()) != watched)
      throw std::invalid_argument("one floor per watched quantity");
    errors.assign(static_cast<size_t>(watched), 0.0);
    for (const auto& r : spec.references) {
      const size_t rot = r.rotation.size();
      if (r.kind == "hold") {
        if (r.position.size() != 3 || (rot != 0 && rot != 9))
          throw std::invalid_argument("hold: a position (3) and a rotation (9 or none)");
      } else if (r.kind == "circle") {
        if (r.center.size() != 3 || r.u.size() != 3 || r.w.size() != 3 || (rot != 0 && rot != 9))
          throw std::invalid_argument("circle: centre, u, w (3 each), rotation (9 or none)");
      } else if (r.kind != "table" || r.table < 0) {
        throw std::invalid_argument("unknown reference '" + r.kind + "'");
      }
    }
    samples.resize(spec.references.size());
    for (long i : spec.zero_torque)
      if (i < 0 || i >= nv) throw std::invalid_argument("zero_torque out of range");
    for (long i : spec.position_index)
      if (i < 0 || i >= nq) throw std::invalid_argument("position_index out of range");
    const size_t np = spec.position_index.size();
    if ((!spec.grid_steps.empty() && spec.grid_steps.size() != np) ||
        spec.grid_offset.size() != spec.grid_steps.size())
      throw std::invalid_argument("grid: one step and offset per position index");
    const long draws = (spec.position_noise > 0 ? static_cast<long>(np) : 0) +
                       (spec.angle_noise > 0 ? nj + spec.angle_body : 0) +
                       (spec.rate_noise > 0 ? nv : 0);
    if (draws != spec.draws) throw std::invalid_argument("draws per row do not match the noise");
    if (spec.angle_body && (spec.angle_body_start < 0 || spec.angle_body_start + spec.angle_body > nb))
      throw std::invalid_argument("body angle noise out of range");
    exact_sensor = !(np && (spec.position_noise > 0 || !spec.grid_steps.empty())) &&
                   !(spec.angle_noise > 0) && !(spec.rate_noise > 0);
    disturbed = spec.spring != 0.0 || spec.viscous != 0.0 || spec.coulomb != 0.0;
    if (static_cast<Index>(spec.disturbance_mask.size()) != nj)
      throw std::invalid_argument("disturbance_mask: one entry per joint");
    if (!spec.speed_limits.empty() && static_cast<Index>(spec.speed_limits.size()) != nj)
      throw std::invalid_argument("speed_limits: one entry per joint");
    if (spec.body_joint < 0 || spec.body_joint >= model.njoints)
      throw std::invalid_argument("body_joint out of range");
    // buffers
    for (auto* b : {&q, &q0, &q_start, &qm, &qs, &qt, &q_prev}) b->setZero(nq);
    for (auto& b : stage_q) b.setZero(nq);
    for (auto* b : {&v, &v_start, &v_prev, &vm, &noise, &force_out, &qdd_out, &applied_force, &dq, &theta,
                    &vel, &s0, &s1, &k2, &k3, &k4})
      b->setZero(nv);
    for (auto& r : rates) r.setZero(nv);
    for (auto* b : {&pending, &pending_before, &result_tau, &tau, &commanded}) b->setZero(nj);
    desired.setZero(m);
    watch_force.setZero(nv);
    watch_qdd.setZero(nv);
    jac.setZero(nv, nv);
  }

  static void check_frame(const Model& mdl, long f) {
    if (f < 0 || f >= static_cast<long>(mdl.frames.size()))
      throw std::invalid_argument("frame id " + std::to_string(f) + " out of range");
  }

  void check_reference(long r) const {
    if (r < 0 || r >= static_cast<long>(spec.references.size()))
      throw std::invalid_argument("reference index out of range");
  }

  // ------------------------------------------------------------ references (feedback.py)
  void evaluate(const ReferenceSpec& r, double t, long row, Sample& s) const {
    s.angular_velocity.setZero();
    s.angular_acceleration.setZero();
    if (r.kind == "hold") {
      s.position = Vec3(r.position[0], r.position[1], r.position[2]);
      s.velocity.setZero();
      s.acceleration.setZero();
      s.has_rotation = !r.rotation.empty();
      if (s.has_rotation) s.rotation = Eigen::Map<const RowMat3>(r.rotation.data());
      return;
    }
    if (r.kind == "circle") {  // Circle._angle and Circle.__call__
      const double rate = 2.0 * kPi / r.period;
      double phi, dphi, ddphi;
      if (r.ramp != 0.0 && t < r.ramp) {
        const double x = std::max(t, 0.0) / r.ramp;
        const double blend = 10 * pw(x, 3) - 15 * pw(x, 4) + 6 * pw(x, 5);
        const double dblend = (30 * pw(x, 2) - 60 * pw(x, 3) + 30 * pw(x, 4)) / r.ramp;
        const double integral = r.ramp * (2.5 * pw(x, 4) - 3 * pw(x, 5) + pw(x, 6));
        phi = r.phase + rate * integral;
        dphi = rate * blend;
        ddphi = rate * dblend;
      } else {
        const double offset = r.ramp != 0.0 ? r.ramp / 2.0 : 0.0;
        phi = r.phase + rate * (t - offset);
        dphi = rate;
        ddphi = 0.0;
      }
      const double c = std::cos(phi), sn = std::sin(phi), rad = r.radius;
      for (int i = 0; i < 3; ++i) {
        const double radial = c * r.u[i] + sn * r.w[i];
        const double tangent = -sn * r.u[i] + c * r.w[i];
        s.position[i] = r.center[i] + rad * radial;
        s.velocity[i] = rad * dphi * tangent;
        s.acceleration[i] = rad * ddphi * tangent - rad * pw(dphi, 2) * radial;
      }
      s.has_rotation = !r.rotation.empty();
      if (s.has_rotation) s.rotation = Eigen::Map<const RowMat3>(r.rotation.data());
      return;
    }
    const double* p = arrays.tables[static_cast<size_t>(r.table)] + 24 * row;  // a table
    s.position = Vec3(p[0], p[1], p[2]);
    s.velocity = Vec3(p[3], p[4], p[5]);
    s.acceleration = Vec3(p[6], p[7], p[8]);
    s.has_rotation = !std::isnan(p[9]);
    if (s.has_rotation) s.rotation = Eigen::Map<const RowMat3>(p + 9);
    s.angular_velocity = Vec3(p[18], p[19], p[20]);
    s.angular_acceleration = Vec3(p[21], p[22], p[23]);
  }

  // ------------------------------------------------------------ the sensor (Sensor.measure)
  void measure(const double* z) {
    qm = q;
    vm = v;
    if (exact_sensor) return;
    const LoopSpec& s = spec;
    long d = 0;
    if (!s.position_index.empty()) {
      const size_t np = s.position_index.size();
      for (size_t i = 0; i < np; ++i) {
        double p = qm[s.position_index[i]];
        if (s.position_noise > 0) p = p + s.position_noise * z[d + static_cast<long>(i)];
        if (!s.grid_steps.empty())  // np.round: half to even, as nearbyint
          p = std::nearbyint((p - s.grid_offset[i]) / s.grid_steps[i]) * s.grid_steps[i] +
              s.grid_offset[i];
        qm[s.position_index[i]] = p;
      }
      if (s.position_noise > 0) d += static_cast<long>(np);
    }
    if (s.angle_noise > 0) {
      noise.setZero();
      for (Index i = 0; i < nj; ++i) noise[nb + i] = s.angle_noise * z[d + i];
      d += nj;
      for (long i = 0; i < s.angle_body; ++i) noise[s.angle_body_start + i] = s.angle_noise * z[d + i];
      d += s.angle_body;
      qs = qm;
      pinocchio::integrate(model, qs, noise, qm);
    }
    if (s.rate_noise > 0)
      for (Index i = 0; i < nv; ++i) vm[i] += s.rate_noise * z[d + i];
  }

  // ------------------------------------------------------------ the plant
  /// Accelerations at (qx, vx) under the held torque, springs and friction included.
  void dynamics(const Vector& qx, const Vector& vx, Vector& out) {
    Clock::time_point t0;
    if (profiling) t0 = Clock::now();
    forward(qx, vx, out);
    if (profiling) timers[3] += since(t0);
  }

  void forward(const Vector& qx, const Vector& vx, Vector& out) {
    applied_force.head(nb).setZero();
    if (disturbed) {  // JointDisturbance.torque, about the run's initial angles
      pinocchio::difference(model, q0, qx, dq);
      const double kk = spec.spring, c = spec.viscous, f = spec.coulomb;
      for (Index i = 0; i < nj; ++i) {
        const double w = vx[nb + i];
        applied_force[nb + i] =
            tau[i] + spec.disturbance_mask[i] * (-kk * dq[nb + i] - c * w - f * std::tanh(w / 0.01));
      }
    } else {
      applied_force.tail(nj) = tau;
    }
    for (long i : spec.zero_torque) applied_force[i] = 0.0;
    if (closed)
      out = pinocchio::constraintDynamics(model, data, qx, vx, applied_force, constraints,
                                          constraint_datas, prox);
    else if (tree)
      tree->aba(qx.data(), vx.data(), applied_force.data(), out.data());
    else
      out = pinocchio::aba(model, data, qx, vx, applied_force, pinocchio::Convention::WORLD);
  }

  /// pinocchio::integrate(model, qx, dv, out) (out not qx): on a tree, each joint's Lie
  /// group operation, the one pinocchio::integrate's visitor picks, called directly.
  void integrate(const Vector& qx, const Vector& dv, Vector& out) const {
    if (!tree) {
      pinocchio::integrate(model, qx, dv, out);
      return;
    }
    using Kind = TreeJoint::Kind;
    const auto& joints = tree->model().joints;
    for (size_t i = 1; i < joints.size(); ++i) {
      const Index iq = joints[i].idx_q, iv = joints[i].idx_v;
      switch (joints[i].kind) {
        case Kind::kFreeFlyer:
          pinocchio::SpecialEuclideanOperationTpl<3, double>().integrate(
              qx.segment<7>(iq), dv.segment<6>(iv), out.segment<7>(iq));
          break;
        case Kind::kPlanar:
          pinocchio::SpecialEuclideanOperationTpl<2, double>().integrate(
              qx.segment<4>(iq), dv.segment<3>(iv), out.segment<4>(iq));
          break;
        case Kind::kRevoluteUnbounded:
          pinocchio::SpecialOrthogonalOperationTpl<2, double>().integrate(
              qx.segment<2>(iq), dv.segment<1>(iv), out.segment<2>(iq));
          break;
        case Kind::kRevolute:
        case Kind::kPrismatic:  // a vector space
          out[iq] = qx[iq] + dv[iv];
          break;
      }
    }
  }

  /// CommutatorFree4.step
  void cf4(double h) {
    Vector &a1 = rates[1], &a2 = rates[2], &a3 = rates[3], &a4 = rates[4];
    dynamics(q, v, a1);
    theta = (h / 2) * v;
    vel = v + (h / 2) * a1;
    integrate(q, theta, stage_q[0]);  // q2
    dynamics(stage_q[0], vel, a2);
    theta = (h / 2) * v + (h * h / 4) * a1;  // h/2 V2
    vel = v + (h / 2) * a2;
    integrate(q, theta, stage_q[1]);
    dynamics(stage_q[1], vel, a3);
    theta = (h / 2) * v + (h * h / 2) * a2;  // from Q2: h V3 - h/2 V1
    vel = v + h * a3;
    integrate(stage_q[0], theta, stage_q[2]);
    dynamics(stage_q[2], vel, a4);
    const double c = h / 12;
    s0 = (6 * c) * v + (c * h) * a1 + (c * h) * a2 - (c * h) * a3;
    s1 = (6 * c) * v + (c * h) * a1 + (c * h) * a2 + (3 * c * h) * a3;
    v = v + (h / 6) * a1 + (h / 3) * a2 + (h / 3) * a3 + (h / 6) * a4;
    integrate(q, s0, qt);
    integrate(qt, s1, q);
  }

  /// RKMK4._rate: dexp^-1(theta) v_stage, the body block solved
  void rate(const Vector& qx, const Vector& th, const Vector& vs, Vector& out) {
    out = vs;
    if (!nb) return;
    pinocchio::dIntegrate(model, qx, th, jac, pinocchio::ARG1);
    out.head(nb) = jac.topLeftCorner(nb, nb).partialPivLu().solve(vs.head(nb));
  }

  /// RKMK4.step
  void rkmk4(double dt) {
    Vector &a1 = rates[1], &a2 = rates[2], &a3 = rates[3], &a4 = rates[4];
    const double half = 0.5 * dt;
    dynamics(q, v, a1);
    theta = half * v;
    vel = v + half * a1;
    integrate(q, theta, qs);
    dynamics(qs, vel, a2);
    rate(q, theta, vel, k2);
    theta = half * k2;
    vel = v + half * a2;
    integrate(q, theta, qs);
    dynamics(qs, vel, a3);
    rate(q, theta, vel, k3);
    theta = dt * k3;
    vel = v + dt * a3;
    integrate(q, theta, qs);
    dynamics(qs, vel, a4);
    rate(q, theta, vel, k4);
    const double c = dt / 6.0;
    theta = c * (v + 2.0 * (k2 + k3) + k4);
    v = v + c * (a1 + 2.0 * (a2 + a3) + a4);
    qs = q;
    integrate(qs, theta, q);
  }

  /// SemiImplicitEuler.step
  void euler(double dt) {
    dynamics(q, v, rates[1]);
    v = v + dt * rates[1];
    theta = dt * v;
    qs = q;
    integrate(qs, theta, q);
  }

  // ------------------------------------------------------------ one control step
  /// The tracker's desired task accelerations (Tracker.desired, TaskSpacePD.full).
  void track(double t, long row) {
    for (size_t i = 0; i < spec.references.size(); ++i) evaluate(spec.references[i], t, row, samples[i]);
    pinocchio::forwardKinematics(cmodel, cdata, qm, vm);  // state_kinematics
    Index r0 = 0;
    for (const TrackSpec& task : spec.tasks) {
      const auto frame = static_cast<pinocchio::FrameIndex>(task.frame);
      const auto& placement = pinocchio::updateFramePlacement(cmodel, cdata, frame);
      const auto twist = pinocchio::getFrameVelocity(cmodel, cdata, frame, kLWA);
      const Sample& ref = samples[static_cast<size_t>(task.reference)];
      Eigen::Matrix<double, 6, 1> full;
      full.head<3>() = ref.acceleration + spec.kv * (ref.velocity - twist.linear()) +
                       spec.kp * (ref.position - placement.translation());
      if (!ref.has_rotation) {
        full.tail<3>() = -spec.kv * twist.angular();
      } else {
        const Mat3 err = ref.rotation * placement.rotation().transpose();
        full.tail<3>() = ref.angular_acceleration +
                         spec.kv * (ref.angular_velocity - twist.angular()) +
                         spec.kp * pinocchio::log3(err);
      }
      for (long r : task.rows) desired[r0++] = full[r];
    }
  }

  /// The sample at t (Simulator._log): the watched errors and the energy, and when
  /// ``keep`` the log's next row (the plant's frames, references, body, momentum, energy).
  void sample(double t, bool keep) {
    const LoopArrays& a = arrays;
    const long row = logged;
    // one kinematics pass with the rates for the frames, both energies and the momentum
    // (their (q, v) overloads would each run it again: the same numbers)
    pinocchio::forwardKinematics(model, log_data, q, v);
    pinocchio::updateFramePlacements(model, log_data);
    const long nmon = static_cast<long>(spec.monitors.size());
    size_t e = 0;
    for (long i = 0; i < nmon; ++i) {
      const MonitorSpec& mon = spec.monitors[static_cast<size_t>(i)];
      const auto& placement = log_data.oMf[static_cast<size_t>(mon.frame)];
      const long base = (row * nmon + i) * 3;
      const Vec3 p = placement.translation();
      if (keep) {
        const Vec3 rot = pinocchio::log3(placement.rotation());
        for (int c = 0; c < 3; ++c) {
          a.position[base + c] = p[c];
          a.rotation[base + c] = rot[c];
        }
      }
      if (mon.reference < 0) {
        if (keep)
          for (int c = 0; c < 3; ++c)
            a.reference_position[base + c] = a.reference_rotation[base + c] = kNaN;
        continue;
      }
      const Sample& ref = samples[static_cast<size_t>(mon.reference)];
      double sq[3] = {0.0, 0.0, 0.0};
      if (keep)
        for (int c = 0; c < 3; ++c) a.reference_position[base + c] = kNaN;
      for (long ax : mon.axes) {
        if (keep) a.reference_position[base + ax] = ref.position[ax];
        sq[ax] = p[ax] - ref.position[ax];
      }
      errors[e++] = mon.axes.size() == 3 ? std::hypot(sq[0], sq[1], sq[2])
                                         : std::hypot(sq[mon.axes[0]],
                                                      mon.axes.size() > 1 ? sq[mon.axes[1]] : 0.0);
      if (keep) {
        if (ref.has_rotation) {
          const Vec3 rr = pinocchio::log3(ref.rotation);
          for (int c = 0; c < 3; ++c) a.reference_rotation[base + c] = rr[c];
        } else {
          for (int c = 0; c < 3; ++c) a.reference_rotation[base + c] = kNaN;
        }
      }
      if (mon.watch_rotation) {
        if (!ref.has_rotation) {
          errors[e++] = 0.0;
        } else {
          const Mat3 rel = placement.rotation() * ref.rotation.transpose();
          const Vec3 w = pinocchio::log3(rel);
          errors[e++] = std::hypot(w[0], w[1], w[2]);
        }
      }
    }
    const double kinetic = pinocchio::computeKineticEnergy(model, log_data);
    energy = kinetic + pinocchio::computePotentialEnergy(model, log_data);
    potential = 0.0;  // JointDisturbance.potential
    if (spec.spring != 0.0) {
      pinocchio::difference(model, q0, q, dq);
      double sum = 0.0;
      for (Index i = 0; i < nj; ++i) sum += spec.disturbance_mask[i] * (dq[nb + i] * dq[nb + i]);
      potential = 0.5 * spec.spring * sum;
    }
    if (!keep) return;
    const auto& body = log_data.oMi[static_cast<size_t>(spec.body_joint)];
    const Vec3 bp = body.translation();
    const Vec3 br = pinocchio::log3(body.rotation());
    for (int c = 0; c < 3; ++c) {
      a.body_position[row * 3 + c] = bp[c];
      a.body_rotation[row * 3 + c] = br[c];
    }
    a.t[row] = t;
    Eigen::Map<Vector>(a.q + row * nq, nq) = q;
    Eigen::Map<Vector>(a.v + row * nv, nv) = v;
    Eigen::Map<Vector>(a.tau + row * nj, nj) = tau;
    Eigen::Map<Vector>(a.tau_commanded + row * nj, nj) = commanded;
    const auto& hg = pinocchio::computeCentroidalMomentum(model, log_data);  // its pass
    Eigen::Map<Eigen::Matrix<double, 6, 1>>(a.momentum + row * 6) = hg.toVector();
    a.energy[row] = energy;
    a.work[row] = work;
    ++logged;
  }

  double body_rate(const Vector& x) const {
    if (nb == 6) return x.segment<3>(3).norm();
    return nb == 3 ? std::abs(x[2]) : 0.0;
  }

  LoopEvent control_step(long row, double t) {
    measure(arrays.draws ? arrays.draws + row * spec.draws : nullptr);
    track(t, row);
    double cond, squeeze = 0.0, wcond = 0.0;
    const double* extra = spec.extra.empty() ? nullptr : spec.extra.data();
    try {
      cond = cooperative ? step.compute(qm.data(), vm.data(), desired.data(), extra,
                                        force_out.data(), qdd_out.data(), wrenches, &squeeze,
                                        &wcond)
                         : step.compute(qm.data(), vm.data(), desired.data(), extra,
                                        force_out.data(), qdd_out.data());
    } catch (const std::exception&) {
      return LoopEvent::kController;
    }
    // Controller._compute_native, _condition_failed and ClosedChain._finish_native
    if (!(cond <= spec.cond_limit) && !(spec.damping != 0.0 && std::isfinite(cond)))
      return LoopEvent::kController;
    if (cooperative && spec.wrench_cond_limit >= 0 && !(wcond <= spec.wrench_cond_limit))
      return LoopEvent::kController;
    // RunWatch.check's thresholds
    // (RunWatch.check: above the threshold, the reference's estimate decides)
    if (watch_condition >= 0 && cond > watch_condition) {
      if (!watch_step) return LoopEvent::kCondition;
      double estimate;
      try {
        estimate = cooperative
                       ? watch_step->compute(qm.data(), vm.data(), desired.data(), extra,
                                             watch_force.data(), watch_qdd.data(), watch_wrenches,
                                             &squeeze, &wcond)
                       : watch_step->compute(qm.data(), vm.data(), desired.data(), extra,
                                             watch_force.data(), watch_qdd.data());
      } catch (const std::exception&) {
        return LoopEvent::kCondition;
      }
      if (!(estimate <= watch_condition)) return LoopEvent::kCondition;
    }
    if (!spec.speed_limits.empty()) {
      bool over = body_rate(v) > spec.body_rate_limit;
      for (Index i = 0; i < nj && !over; ++i) over = std::abs(v[nb + i]) > spec.speed_limits[i];
      if (over) return LoopEvent::kSpeed;
    }
    result_tau = force_out.tail(nj);
    if (spec.delay) {
      commanded = has_pending ? pending : result_tau;
      pending = result_tau;
      has_pending = true;
    } else {
      commanded = result_tau;
    }
    tau = commanded;
    if (spec.torque_limit > 0) tau = tau.cwiseMax(-spec.torque_limit).cwiseMin(spec.torque_limit);
    Clock::time_point t0;
    if (profiling) t0 = Clock::now();
    const bool keep = row % spec.log_every == 0 || row == spec.steps;
    if (keep && logged >= capacity) return LoopEvent::kFull;
    sample(t, keep);
    if (profiling) timers[1] += since(t0);
    if (divergence && divergence->update(t, errors.data(), energy + potential, work))
      return LoopEvent::kDivergence;
    return LoopEvent::kNone;
  }

  LoopEvent advance(long until) {
    until = std::min(until, spec.steps + 1);
    while (k < until) {
      const double t = static_cast<double>(k) / spec.control_rate;
      // the pending torque of the step's start, to hand back if it stops here
      const bool had_pending = has_pending;
      const long logged_before = logged;  // a step handed over is logged by the Python loop
      pending_before = pending;
      if (divergence) *divergence_before = *divergence;
      Clock::time_point t0;
      if (profiling) t0 = Clock::now();
      const LoopEvent event = control_step(k, t);
      if (profiling) timers[0] += since(t0);
      if (event != LoopEvent::kNone) {
        has_pending = had_pending;
        pending = pending_before;
        logged = logged_before;
        if (divergence) *divergence = *divergence_before;
        return event;
      }
      if (k == spec.steps) {
        ++k;
        break;
      }
      q_start = q;
      v_start = v;
      if (profiling) t0 = Clock::now();
      for (long sub = 0; sub < spec.substeps; ++sub) {
        switch (integrator) {
          case Integrator::kCF4: cf4(spec.dt); break;
          case Integrator::kRKMK4: rkmk4(spec.dt); break;
          case Integrator::kEuler: euler(spec.dt); break;
        }
      }
      if (!(v.allFinite() && q.allFinite())) {
        q = q_start;
        v = v_start;
        has_pending = had_pending;
        pending = pending_before;
        logged = logged_before;
        if (divergence) *divergence = *divergence_before;
        return LoopEvent::kNotFinite;
      }
      pinocchio::difference(model, q_start, q, dq);  // the held torque's exact work
      work += tau.dot(dq.tail(nj));
      if (profiling) timers[2] += since(t0);
      q_prev = q_start;
      v_prev = v_start;
      ++k;
    }
    return LoopEvent::kNone;
  }
};

Loop::Loop(PyObject* plant_model, PyObject* controller_model, Step& step, const LoopSpec& spec,
           PyObject* constraint, PyObject* prox, Step* watch)
    : impl_(std::make_unique<Impl>(plant_model, controller_model, step, spec, constraint, prox,
                                   watch)) {}
Loop::~Loop() = default;

long Loop::nq() const { return impl_->nq; }
long Loop::nv() const { return impl_->nv; }
long Loop::task_dim() const { return impl_->m; }
const LoopSpec& Loop::spec() const { return impl_->spec; }
Step& Loop::step() { return impl_->step; }

void Loop::profile(bool on) {
  impl_->profiling = on;
  for (double& t : impl_->timers) t = 0.0;
}

std::vector<double> Loop::timings() const {
  return {impl_->timers, impl_->timers + 4};
}

void Loop::start(const double* q0, const double* v0, const LoopArrays& arrays,
                 double watch_condition, long capacity) {
  Impl& s = *impl_;
  s.watch_condition = watch_condition;
  if (arrays.tables.size() < s.spec.references.size()) {
    for (const auto& r : s.spec.references)
      if (r.kind == "table" && r.table >= static_cast<long>(arrays.tables.size()))
        throw std::invalid_argument("a table reference without its table");
  }
  if (s.spec.draws && !arrays.draws) throw std::invalid_argument("the sensor needs its draws");
  s.arrays = arrays;
  s.q = Eigen::Map<const Vector>(q0, s.nq);
  s.v = Eigen::Map<const Vector>(v0, s.nv);
  s.q0 = s.q;
  s.k = 0;
  s.work = 0.0;
  s.logged = 0;
  s.capacity = capacity;
  s.has_pending = false;
  s.pending.setZero();
  s.divergence = s.spec.divergence ? std::make_unique<Divergence>(s.spec) : nullptr;
  s.divergence_before = s.spec.divergence ? std::make_unique<Divergence>(s.spec) : nullptr;
}

LoopEvent Loop::advance(long until) { return impl_->advance(until); }
long Loop::next() const { return impl_->k; }

void Loop::state(double* q, double* v, double* work) const {
  Eigen::Map<Vector>(q, impl_->nq) = impl_->q;
  Eigen::Map<Vector>(v, impl_->nv) = impl_->v;
  *work = impl_->work;
}

long Loop::logged() const { return impl_->logged; }

void Loop::previous(double* q, double* v) const {
  Eigen::Map<Vector>(q, impl_->nq) = impl_->q_prev;
  Eigen::Map<Vector>(v, impl_->nv) = impl_->v_prev;
}

std::vector<double> Loop::watch_state() const {
  return impl_->divergence ? impl_->divergence->state() : std::vector<double>{};
}

bool Loop::pending(double* tau) const {
  if (impl_->has_pending) Eigen::Map<Vector>(tau, impl_->nj) = impl_->pending;
  return impl_->has_pending;
}

bool tree_aba(PyObject* model, const double* q, const double* v, const double* tau,
              double* qdd) {
  const Model& m = python_model(model);
  auto tree = make_tree(m);
  if (!tree) return false;
  tree->aba(q, v, tau, qdd);
  return true;
}

double time_forward_dynamics(PyObject* model, const double* q, const double* v,
                             const double* tau, long n, bool use_tree) {
  const Model& m = python_model(model);
  auto tree = use_tree ? make_tree(m) : nullptr;
  if (use_tree && !tree) throw std::invalid_argument("the tree kernel does not know a joint");
  Data data(m);
  const Eigen::Map<const Vector> qm(q, m.nq), vm(v, m.nv), tm(tau, m.nv);
  Vector out(m.nv);
  double sink = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < n; ++i) {
    if (tree)
      tree->aba(q, v, tau, out.data());
    else
      out = pinocchio::aba(m, data, qm, vm, tm, pinocchio::Convention::WORLD);
    sink += out[0];
  }
  const auto t1 = std::chrono::steady_clock::now();
  if (sink == 1.2345e300) std::abort();  // keeps the loop
  return std::chrono::duration<double>(t1 - t0).count() / static_cast<double>(n);
}

}  // namespace ffct::native
