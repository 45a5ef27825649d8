// Row sources: each writes its rows of the Equation (Jacobian and drift) from the
// step's pinocchio::Data after one kinematics pass shared by all sources
// (CORE_SPEC.md, "Rows"; the Python tasks in ffct/tasks/). Drift is the rows'
// acceleration at zero generalized acceleration with the state's velocity,
// a = J qdd + drift: for a frame its *classical* acceleration after
// forwardKinematics(q, v, 0), so no J-dot matrix is ever formed. Only the support
// columns are written; the rest stay zero.
//
// A new kind of rows is one class here (implemented in step.cpp) plus the pass it
// needs in Pass and a name in make_rows().
#pragma once

#include <pinocchio/multibody.hpp>

#include <memory>
#include <string>
#include <vector>

#include "linalg.hpp"

namespace ffct::native {

using Model = pinocchio::Model;
using Data = pinocchio::Data;
using Matrix6x = Eigen::Matrix<double, 6, Eigen::Dynamic>;
/// The vector type of the algorithms that libpinocchio instantiates explicitly: a call
/// with any other type (an Eigen::Map) instantiates the whole algorithm, over every
/// joint type, in the calling translation unit.
using ConstRef = Eigen::Ref<const Vector>;

/// What the shared kinematics pass must leave in Data beyond placements, velocities
/// and accelerations at qdd = 0 and the joint Jacobians (always computed).
struct Pass {
  bool centroidal = false;      ///< data.Ag and data.dhg (momentum rate at qdd = 0)
  bool center_of_mass = false;  ///< data.Jcom and data.acom[0] (at qdd = 0)
  Pass& operator|=(const Pass& o) {
    centroidal = centroidal || o.centroidal;
    center_of_mass = center_of_mass || o.center_of_mass;
    return *this;
  }
};

class RowSource {
 public:
  virtual ~RowSource() = default;
  /// Number of rows.
  Index dim() const { return static_cast<Index>(select_.size()); }
  /// Sorted v columns the rows can be nonzero in.
  const std::vector<Index>& support() const { return support_; }
  virtual Pass pass() const { return {}; }
  /// Write the rows (dim x nv; support columns only) and their drift (dim).
  virtual void write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) = 0;
  /// The Pinocchio calls the Python task makes beyond the shared pass, for the
  /// benchmark floor; returns a number that depends on their results.
  virtual double library_calls(const Model& model, Data& data) = 0;

 protected:
  explicit RowSource(std::vector<Index> select) : select_(std::move(select)) {}
  std::vector<Index> select_;   ///< rows of the source's 6D (or 3D) quantity
  std::vector<Index> support_;  ///< set by the constructor
};

/// Rows of a frame's 6D motion, LOCAL_WORLD_ALIGNED (linear x, y, z then angular): an
/// endpoint or body task (EndpointTask, BodyTask), Eqs. (1)-(3) and (10)-(11).
class FrameRows final : public RowSource {
 public:
  FrameRows(const Model& model, pinocchio::FrameIndex frame, std::vector<Index> select);
  void write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) override;
  double library_calls(const Model& model, Data& data) override;

 private:
  pinocchio::FrameIndex frame_;
  Matrix6x jacobian_;  ///< 6 x nv, zero outside the support
};

/// The system centre of mass, world axes (CenterOfMassTask): Jacobian
/// jacobianCenterOfMass, drift the CoM acceleration at qdd = 0.
class CenterOfMassRows final : public RowSource {
 public:
  CenterOfMassRows(const Model& model, std::vector<Index> select);
  Pass pass() const override { return Pass{false, true}; }
  void write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) override;
  double library_calls(const Model&, Data&) override { return 0.0; }
};

/// The motion of ``frame`` relative to ``reference``, in the reference's axes, at the
/// frame's origin (RelativePoseTask; the formulas in ffct/tasks/relative.py).
class RelativeRows final : public RowSource {
 public:
  RelativeRows(const Model& model, pinocchio::FrameIndex frame,
               pinocchio::FrameIndex reference, std::vector<Index> select);
  void write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) override;
  double library_calls(const Model& model, Data& data) override;

 private:
  pinocchio::FrameIndex frame_, reference_;
  Matrix6x jf_, jr_, rel_;
};

/// Closure rows of a closed chain: the closing hand relative to its grasp site,
/// ``J_hand - J_site`` and the classical acceleration difference, LOCAL_WORLD_ALIGNED.
class ClosureRows final : public RowSource {
 public:
  ClosureRows(const Model& model, pinocchio::FrameIndex hand, pinocchio::FrameIndex site,
              std::vector<Index> select);
  void write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) override;
  double library_calls(const Model& model, Data& data) override;

 private:
  pinocchio::FrameIndex hand_, site_;
  Matrix6x jh_, js_;
};

/// The system's centroidal momentum rate rows, Eq. (7): world axes, about the centre
/// of mass, linear then angular (``select`` keeps 0 1 5 on a planar robot). Jacobian
/// A_g (Pinocchio's centroidal map); drift A_g-dot v, the momentum rate at qdd = 0.
class MomentumRows final : public RowSource {
 public:
  MomentumRows(const Model& model, std::vector<Index> select);
  Pass pass() const override { return Pass{true, false}; }
  void write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) override;
  double library_calls(const Model&, Data&) override { return 0.0; }
};

/// The source called ``kind`` ("frame", "com", "relative", "closure", "momentum");
/// throws std::invalid_argument for an unknown kind or bad indices.
std::unique_ptr<RowSource> make_rows(const Model& model, const std::string& kind, long frame,
                                     long reference, const std::vector<long>& select);

}  // namespace ffct::native
