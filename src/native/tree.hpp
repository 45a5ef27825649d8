// The plant's forward dynamics in the compiled loop: the articulated-body algorithm in
// the world convention (Pinocchio's ``aba(..., Convention::WORLD)``, the same recursions
// in the same frames, so the same accelerations to round-off), specialized for the joints
// of free-floating robots: a free-flyer or planar root and revolute (bounded or not) and
// prismatic joints, each axis a unit vector. It computes only what the accelerations
// need (no Jacobian, no output forces, no joint-data visitors), solves a free-flyer
// root in one 6 x 6 solve by 3 x 3 blocks, and does it in inlined fixed-size loops on
// plain arrays, also built for x86-64-v4 and -v3 (chosen at load time): about 2.8 times
// as fast as pinocchio::aba on these trees (cpp_tree/cpp_aba in
// benchmarks/results/loop.json; tests/test_native_tree.py checks it against
// pinocchio.aba; loop.cpp falls back to Pinocchio for other joints).
//
// Free of Pinocchio (loop.cpp builds the TreeModel from a pinocchio::Model): Eigen only.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace ffct::native {

/// One joint of a tree, its placement in its parent's frame and its body's inertia.
struct TreeJoint {
  enum class Kind { kFreeFlyer, kPlanar, kRevolute, kRevoluteUnbounded, kPrismatic };
  Kind kind = Kind::kRevolute;
  int parent = 0;  ///< 0: the universe
  int idx_q = 0, idx_v = 0;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit, joint frame (1-dof joints)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< placement in the parent
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  ///< body frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< about the com, body frame
  double armature[6] = {0, 0, 0, 0, 0, 0};

  int nv() const {
    return kind == Kind::kFreeFlyer ? 6 : kind == Kind::kPlanar ? 3 : 1;
  }
};

struct TreeModel {
  std::vector<TreeJoint> joints;  ///< joints[0] is the universe (unused)
  int nq = 0, nv = 0;
  double gravity[6] = {0, 0, 0, 0, 0, 0};  ///< linear, angular (no vectorizable member: the
                                          ///< kernel may be compiled for other SIMD widths)
};

class TreeDynamics {
 public:
  explicit TreeDynamics(TreeModel model);
  ~TreeDynamics();
  TreeDynamics(const TreeDynamics&) = delete;
  TreeDynamics& operator=(const TreeDynamics&) = delete;

  /// Generalized accelerations (nv) for joint forces tau (nv) at (q, v).
  void aba(const double* q, const double* v, const double* tau, double* qdd);
  const TreeModel& model() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ffct::native
