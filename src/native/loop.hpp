// The closed-loop simulation in one call: the sensor, the task-space PD on the
// references, the compiled control step at the control rate (zero-order hold), the
// actuators, the plant's forward dynamics (pinocchio::aba, or Pinocchio's constraint
// dynamics for a closed chain) integrated on the configuration Lie group (CF4, RKMK4 or
// semi-implicit Euler, as ffct/simulation/integrators.py), the joint springs and
// friction, the log, and the run's checks. It mirrors ffct/simulation/simulator.py
// (Simulator.run, the readable reference): the same numbers to round-off
// (tests/test_compiled_loop.py).
//
// The loop never decides how a run ends: at the first control step where one of the
// reference's checks could stop it (the controller's condition number, the run watch's
// thresholds, the divergence criterion, a state that is no longer finite), it stops with
// the state at the start of that step and hands the run to the Python loop, which redoes
// the step and raises its error (or carries on). Random draws come from numpy up front.
//
// This header is free of Pinocchio (loop.cpp holds the implementation).
#pragma once

#include <Python.h>

#include <memory>
#include <string>
#include <vector>

namespace ffct::native {

class Step;

/// A reference trajectory of the PD law and the log (ffct.feedback): "hold" (a
/// HoldPoint), "circle" (a Circle and its ramp) or "table" (any other Reference,
/// sampled by Python at every control instant).
struct ReferenceSpec {
  std::string kind = "hold";
  std::vector<double> position;      ///< hold: the point [m] (3)
  std::vector<double> rotation;      ///< hold, circle: 9 row-major; empty: none
  std::vector<double> center, u, w;  ///< circle: centre [m], the plane's axes (3 each)
  double radius = 0.0, period = 1.0, phase = 0.0, ramp = 0.0;
  /// table: its index among the run's tables, each (steps + 1) x 24 row-major: position,
  /// velocity, acceleration, rotation (9, row-major; NaN: none), angular velocity and
  /// angular acceleration.
  long table = -1;
};

/// A task of the tracker (Tracker + TaskSpacePD): the frame of the controller's model
/// whose state the PD law reads, the rows of its 6D acceleration, its reference.
struct TrackSpec {
  long frame = -1;
  std::vector<long> rows;
  long reference = -1;
};

/// A monitored frame of the plant (Monitor): logged with its reference (-1: none).
struct MonitorSpec {
  long frame = -1;
  long reference = -1;
  std::vector<long> axes;       ///< position axes of its error
  bool watch_rotation = false;  ///< its orientation error is a watched quantity
};

/// Everything of one run but its state (ffct/simulation/compiled.py builds it).
struct LoopSpec {
  // timing
  long steps = 0;  ///< control steps: the log has steps + 1 rows
  long substeps = 1;
  double dt = 1e-3;  ///< physics step [s]
  double control_rate = 60.0;
  std::string integrator = "rk4";  ///< "rk4" (CF4), "rkmk4", "euler"
  // plant
  std::string plant = "free-floating";  ///< or "closed-chain"
  bool tree = true;  ///< a free-floating plant's dynamics by TreeDynamics when it can
  long body_nv = 6;
  long body_joint = 1;
  std::vector<long> zero_torque;  ///< v indices no torque reaches (passive joints, a pin)
  // sensor (Sensor): standard normal draws per row, in the reference's order
  long draws = 0;
  std::vector<long> position_index;  ///< q indices of the body position
  double position_noise = 0.0, angle_noise = 0.0, rate_noise = 0.0;
  std::vector<double> grid_steps, grid_offset;  ///< per position index; empty: no grid
  long angle_body = 0;  ///< body angle draws: 3 (free-flyer), 1 (planar), 0
  long angle_body_start = 0;  ///< their v index
  // joint springs and friction (JointDisturbance)
  double spring = 0.0, viscous = 0.0, coulomb = 0.0;
  std::vector<double> disturbance_mask;  ///< per joint (v index - body_nv)
  long log_every = 1;  ///< log every this many control samples, and the last
  // actuators
  double torque_limit = -1.0;  ///< <= 0: none
  bool delay = false;
  // tracker
  double kp = 100.0, kv = 22.0;
  std::vector<double> extra;  ///< the step's extra input at every step (empty: none)
  std::vector<ReferenceSpec> references;
  std::vector<TrackSpec> tasks;
  std::vector<MonitorSpec> monitors;
  // what stops the compiled loop (the reference then decides)
  double cond_limit = 1e8;
  double damping = 0.0;
  double wrench_cond_limit = -1.0;  ///< < 0: no wrench distribution
  std::vector<double> speed_limits;  ///< per joint [rad/s, m/s]; empty: not watched
  double body_rate_limit = 20.0;     ///< [rad/s]
  // the divergence criterion (DivergenceWatch)
  bool divergence = false;
  long samples = 30;
  double growth = 2.0, start = 1.0, energy_tolerance = 0.1, energy_floor = 1e-6;
  long windows = 3;
  std::vector<double> floors;  ///< per watched quantity
  bool energy = true;
};

/// Where a run writes its log (row-major arrays of ``capacity`` rows, owned by Python;
/// the sensor's draws and the tables have steps + 1 rows).
struct LoopArrays {
  double *t = nullptr, *q = nullptr, *v = nullptr, *tau = nullptr, *tau_commanded = nullptr;
  double *position = nullptr, *rotation = nullptr, *reference_position = nullptr,
         *reference_rotation = nullptr;
  double *body_position = nullptr, *body_rotation = nullptr, *momentum = nullptr;
  double *energy = nullptr, *work = nullptr;
  const double* draws = nullptr;  ///< (steps + 1) x draws standard normals
  std::vector<const double*> tables;
};

/// Why advance() returned.
enum class LoopEvent : int {
  kNone = 0,        ///< reached the step asked for, or the end
  kController = 1,  ///< the control step failed or its condition number is over its limit
  kCondition = 2,   ///< the run watch's condition threshold
  kSpeed = 3,       ///< a joint or the body over its speed limit
  kDivergence = 4,  ///< the divergence criterion
  kNotFinite = 5,   ///< the state is no longer finite after the period
  kFull = 6,        ///< the log's arrays are full (a step that logs is next)
};

/// The forward dynamics of tree.hpp at one state (false: a joint it does not know).
bool tree_aba(PyObject* model, const double* q, const double* v, const double* tau, double* qdd);
/// Mean seconds per forward-dynamics call over n calls in C++: the tree kernel or
/// pinocchio::aba (world convention), for the benchmarks.
double time_forward_dynamics(PyObject* model, const double* q, const double* v,
                             const double* tau, long n, bool use_tree);

class Loop {
 public:
  /// ``plant_model`` and ``controller_model`` are the Python side's pin.Model objects
  /// (copied); ``step`` the controller's compiled step, which the loop calls (not owned:
  /// the binding keeps it alive); ``constraint`` and ``prox`` the closed chain's
  /// pin.RigidConstraintModel and pin.ProximalSettings (nullptr: a free-floating plant).
  /// ``watch`` (optional) is the same step built to always form the condition estimate:
  /// the run watch's threshold is judged by it, as the reference judges by its estimate.
  Loop(PyObject* plant_model, PyObject* controller_model, Step& step, const LoopSpec& spec,
       PyObject* constraint = nullptr, PyObject* prox = nullptr, Step* watch = nullptr);
  ~Loop();
  Loop(const Loop&) = delete;
  Loop& operator=(const Loop&) = delete;

  long nq() const;
  long nv() const;
  long task_dim() const;
  const LoopSpec& spec() const;

  /// Starts a run at (q0, v0) (the joint springs' rest angles too), logging into arrays;
  /// ``watch_condition`` is the run watch's condition threshold (< 0: none); the arrays
  /// have room for ``capacity`` rows.
  void start(const double* q0, const double* v0, const LoopArrays& arrays,
             double watch_condition, long capacity);
  /// Runs control steps until step ``until`` (exclusive) or an event.
  LoopEvent advance(long until);
  /// The next control step (steps + 1 when the run is complete).
  long next() const;
  /// The state at the start of next(): configuration, velocity, the actuators' work.
  void state(double* q, double* v, double* work) const;
  /// The delayed torque waiting at the start of next() (false: none).
  bool pending(double* tau) const;
  /// Rows of the log written so far.
  long logged() const;
  /// The state at the start of the step before next() (the sensor's last input).
  void previous(double* q, double* v) const;
  /// The divergence criterion's state (see Divergence::state in loop.cpp; empty: none).
  std::vector<double> watch_state() const;
  /// The compiled step this loop calls.
  Step& step();
  /// Times the parts of the run from now on (on) or not (the benchmarks), timers reset.
  void profile(bool on);
  /// Seconds spent so far in: control steps (with their log), the log alone, physics
  /// periods (integration and work), the forward-dynamics calls alone.
  std::vector<double> timings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ffct::native
