// The grasp-wrench distribution of a cooperative plan (ffct/controllers/wrenches.py):
// RNEA on the closed chain's system model gives F = M qdd + h; the generalized force is
// F - J_c^T lambda for any closure wrench lambda, chosen by one KKT solve (pin joint
// torque-free, squeeze at its setpoint, the rest by the load-sharing rule).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

#include "linalg.hpp"

namespace ffct::native {

using Vector3 = Eigen::Vector3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix3 = Eigen::Matrix3d;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

/// What does not change between steps (WrenchDistribution's attributes).
struct WrenchSpec {
  bool enabled = false;
  std::vector<long> rows;      ///< closure rows of the 6D motion (system.closure_rows)
  std::vector<long> actuated;  ///< v indices of the robot's joints
  std::vector<long> passive;   ///< v indices of the object's pin joint (point grasps)
  long carrier = 0;            ///< the hand the object rides on (0 or 1)
  bool planar = false;
  long object_joint = 0;
  std::vector<double> inertia;  ///< object's spatial inertia in its joint frame, 36 row-major
  std::vector<double> origin;   ///< object frame origin in its joint frame (3)
  std::vector<long> hand_joints;     ///< parent joint of each hand's grasp point (2)
  std::vector<double> hand_points;   ///< each grasp point in its joint frame (2 x 3)
  bool equal_sharing = false;        ///< "equal" (else "min-torque")
  double squeeze = 0.0;              ///< squeeze setpoint [N]
  /// The KKT matrix's symmetric nondimensional scaling (empty: none), the Python
  /// side's WrenchDistribution._scaling factors: the condition estimate is S K S's.
  std::vector<double> scale;
};

/// This step's kinematics the distribution reads (world frame; the object joint's
/// velocity and acceleration in its own frame, as pinocchio::Data holds them).
struct WrenchState {
  Matrix3 rotation;     ///< object joint: world from joint
  Vector3 translation;  ///< object joint origin, world
  Vector6 velocity, acceleration;
  Vector3 points[2];    ///< the grasp points, world
};

class WrenchDistribution {
 public:
  /// ``limit``: the controller's condition limit (the KKT matrix's verdict).
  WrenchDistribution(const WrenchSpec& spec, Index nv, double limit);
  /// Subtract ``J_c^T lambda`` from ``force``; writes the grasp wrenches (2 x 6,
  /// row-major) and the squeeze; returns the KKT matrix's condition estimate.
  double apply(const WrenchState& state, const ConstMatrixRef& closure, VectorRef force,
               double* wrenches, double* squeeze);

 private:
  WrenchSpec spec_;
  Matrix6 inertia_;
  Vector3 origin_;
  std::vector<long> wrows_;
  Matrix a_, kkt_;
  Vector b_, rhs_, lam_;
  SquareSolver lu_;
  Vector scale_;     ///< empty: unscaled
  Matrix factors_;   ///< outer(scale, scale)
  double limit_;
};

}  // namespace ffct::native
