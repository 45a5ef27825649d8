// Row sources: each writes its rows of the Equation (Jacobian and drift) from the
// step's pinocchio::Data after one kinematics pass shared by all sources
// (CORE_SPEC.md, "Rows"). Drift is the rows' acceleration at zero generalized
// acceleration with the state's velocity, a = J qdd + drift: for a frame its
// *classical* acceleration after forwardKinematics(q, v, 0), so no J-dot matrix is
// ever formed. Only the support columns are written; the rest stay zero.
//
// A new kind of rows (centre of mass, relative pose, closure, ...) is one class here
// plus the pass it needs in Pass.
#pragma once

#include <pinocchio/multibody.hpp>

#include <vector>

#include "linalg.hpp"

namespace ffct::native {

using Model = pinocchio::Model;
using Data = pinocchio::Data;

/// What the shared kinematics pass must leave in Data for a source.
struct Pass {
  bool frames = false;      ///< oMi, v, a at qdd = 0 and the joint Jacobians data.J
  bool centroidal = false;  ///< + data.Ag and data.dhg (centroidal momentum rate at qdd = 0)
  Pass& operator|=(const Pass& o) {
    frames = frames || o.frames;
    centroidal = centroidal || o.centroidal;
    return *this;
  }
};

class RowSource {
 public:
  virtual ~RowSource() = default;
  /// Number of rows.
  virtual Index dim() const = 0;
  /// Sorted v columns the rows can be nonzero in.
  virtual std::vector<Index> support(const Model& model) const = 0;
  virtual Pass pass() const = 0;
  /// Write the rows (dim x nv; support columns only) and their drift (dim).
  virtual void write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) = 0;
};

/// Rows of a frame's 6D motion, LOCAL_WORLD_ALIGNED (linear x, y, z then angular):
/// the endpoint task of Eqs. (1)-(3) and (10)-(11). ``select`` picks the task kind's
/// rows (xy: 0 1; position: 0 1 2; pose: 0..5; planar xytheta: 0 1 5).
class FrameRows final : public RowSource {
 public:
  FrameRows(const Model& model, pinocchio::FrameIndex frame, std::vector<Index> select);
  Index dim() const override { return static_cast<Index>(select_.size()); }
  std::vector<Index> support(const Model& model) const override;
  Pass pass() const override { return Pass{true, false}; }
  void write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) override;

 private:
  pinocchio::FrameIndex frame_;
  std::vector<Index> select_;
  std::vector<Index> support_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian_;  ///< 6 x nv, zero outside the support
};

/// The system's centroidal momentum rate rows, Eq. (7): world axes, about the centre
/// of mass, linear then angular (``select`` keeps 0 1 5 on a planar robot). Jacobian
/// A_g (Pinocchio's centroidal map); drift A_g-dot v, the momentum rate at qdd = 0.
class MomentumRows final : public RowSource {
 public:
  explicit MomentumRows(std::vector<Index> select) : select_(std::move(select)) {}
  Index dim() const override { return static_cast<Index>(select_.size()); }
  std::vector<Index> support(const Model& model) const override;
  Pass pass() const override { return Pass{true, true}; }
  void write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) override;

 private:
  std::vector<Index> select_;
};

}  // namespace ffct::native
