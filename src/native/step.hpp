// One control step in one call: kinematics, rows, solve, RNEA (DESIGN.md: "a function
// that builds rows, a function that solves, a call to RNEA"). This header is free of
// Pinocchio so that the bindings compile fast; step.cpp holds the implementation.
#pragma once

#include <Python.h>

#include <memory>
#include <string>
#include <vector>

namespace ffct::native {

/// An endpoint task: a frame and the rows of its LOCAL_WORLD_ALIGNED 6D motion.
struct TaskSpec {
  long frame_id = 0;
  std::vector<long> rows;
};

/// Which rows and which columns (CORE_SPEC.md, "Controllers").
struct StepSpec {
  /// "simplified" (Eqs. 9-13: task rows over the joint columns, the body's fixed at
  /// its assumed acceleration) or "full-order" (Eqs. 6-8: momentum rows + task rows
  /// over all columns).
  std::string controller = "simplified";
  /// Full-order: "augmented" (one dense system, Eq. 8) or "structured" (body columns
  /// eliminated through the momentum rows; by arm blocks when they are independent)
  /// or "eliminate" (the same, always dense). Simplified: "blocks".
  std::string method = "blocks";
  long body_nv = 6;
  std::vector<TaskSpec> tasks;
  std::vector<long> momentum_rows;  ///< rows of the 6D momentum rate kept (full-order)
  double damping = 0.0;
  double kp = 0.0;  ///< posture stiffness [1/s^2]; 0 without q_ref
  double kv = 2.0;  ///< posture velocity damping [1/s]
  std::vector<double> q_ref;  ///< posture reference (nq) or empty
  bool split_arms = true;     ///< simplified: independent arms solved apart
  bool neglect_body_velocity = false;  ///< ablation: drift and RNEA see the body at rest
};

class Step {
 public:
  /// ``model`` is the Python side's pin.Model object; the step copies it.
  Step(PyObject* model, const StepSpec& spec);
  ~Step();
  Step(const Step&) = delete;
  Step& operator=(const Step&) = delete;

  long nq() const;
  long nv() const;
  long task_dim() const;
  /// The solver the step uses ("blocks", "dense-lu", "dense-kkt", "eliminate", "hub").
  std::string solver() const;

  /// One control step. ``extra`` is the body acceleration (simplified; nullptr: zero)
  /// or the momentum rate (full-order; nullptr: zero). Writes force (nv: RNEA at the
  /// planned accelerations) and qdd (nv); returns the condition estimate.
  double compute(const double* q, const double* v, const double* desired, const double* extra,
                 double* force, double* qdd);

  // Benchmarks: mean seconds per call over n calls, timed in C++ (no Python in between).
  double time_compute(const double* q, const double* v, const double* desired,
                      const double* extra, long n);
  /// The Pinocchio calls of a step alone: "numba-simplified" (the numba controllers'
  /// computeJointJacobiansTimeVariation, frame Jacobians and their time variation,
  /// rnea), "numba-full-order" (computeCentroidalMapTimeVariation, ...), or "step" (the
  /// calls this step makes: its kinematics pass, frame rows, rnea).
  double time_floor(const std::string& which, const double* q, const double* v, long n);

  // The step's own model, for checks that it is the Python side's.
  void rnea(const double* q, const double* v, const double* a, double* tau) const;
  void crba(const double* q, double* mass) const;  ///< upper triangle filled both ways
  /// Per joint: mass, lever (3), rotational inertia (9, row-major), placement (12:
  /// rotation row-major then translation).
  std::vector<double> inertias_and_placements() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ffct::native
