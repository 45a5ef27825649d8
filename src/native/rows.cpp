// The row sources of rows.hpp on Pinocchio: frame Jacobians and classical accelerations
// (LOCAL_WORLD_ALIGNED), the centre of mass, relative and closure rows, the momentum
// rows that the step's kinematics pass leaves in Data. A translation unit of its own, so
// that no one unit instantiates all of the step (src/native/README.md, "Build").
#include "rows.hpp"

#include <pinocchio/algorithm/frames.hpp>

#include <algorithm>
#include <stdexcept>

namespace ffct::native {

namespace {

constexpr auto kLWA = pinocchio::LOCAL_WORLD_ALIGNED;

/// The v columns that move joint ``joint``: those of its supporting joints, sorted.
std::vector<Index> joint_support(const Model& model, pinocchio::JointIndex joint) {
  std::vector<Index> cols;
  for (const auto j : model.supports[joint])
    for (int k = 0; k < model.nvs[j]; ++k) cols.push_back(model.idx_vs[j] + k);
  std::sort(cols.begin(), cols.end());
  return cols;
}

std::vector<Index> frame_support(const Model& model, pinocchio::FrameIndex frame) {
  return joint_support(model, model.frames[frame].parentJoint);
}

std::vector<Index> merged(std::vector<Index> a, const std::vector<Index>& b) {
  a.insert(a.end(), b.begin(), b.end());
  std::sort(a.begin(), a.end());
  a.erase(std::unique(a.begin(), a.end()), a.end());
  return a;
}

std::vector<Index> all_columns(const Model& model) {
  std::vector<Index> cols(model.nv);
  for (Index c = 0; c < model.nv; ++c) cols[c] = c;
  return cols;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& r) {
  Eigen::Matrix3d s;
  s << 0.0, -r[2], r[1], r[2], 0.0, -r[0], -r[1], r[0], 0.0;
  return s;
}

}  // namespace

// ---------------------------------------------------------------- row sources

FrameRows::FrameRows(const Model& model, pinocchio::FrameIndex frame, std::vector<Index> select)
    : RowSource(std::move(select)), frame_(frame), jacobian_(Matrix6x::Zero(6, model.nv)) {
  support_ = frame_support(model, frame);
}

void FrameRows::write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) {
  // LWA Jacobian over the supporting joints (Eq. 1); the other columns stay zero
  pinocchio::getFrameJacobian(model, data, frame_, kLWA, jacobian_);
  // Eq. (3)'s J-dot u: the classical acceleration at zero generalized acceleration
  const auto acc = pinocchio::getFrameClassicalAcceleration(model, data, frame_, kLWA).toVector();
  for (size_t i = 0; i < select_.size(); ++i) {
    for (Index c : support_) rows(i, c) = jacobian_(select_[i], c);
    drift[i] = acc[select_[i]];
  }
}

double FrameRows::library_calls(const Model& model, Data& data) {
  pinocchio::getFrameJacobian(model, data, frame_, kLWA, jacobian_);
  return jacobian_(0, support_.back()) +
         pinocchio::getFrameClassicalAcceleration(model, data, frame_, kLWA).linear()[0];
}

CenterOfMassRows::CenterOfMassRows(const Model& model, std::vector<Index> select)
    : RowSource(std::move(select)) {
  support_ = all_columns(model);
}

void CenterOfMassRows::write(const Model&, Data& data, MatrixRef rows, VectorRef drift) {
  for (size_t i = 0; i < select_.size(); ++i) {
    rows.row(i) = data.Jcom.row(select_[i]);
    drift[i] = data.acom[0][select_[i]];
  }
}

RelativeRows::RelativeRows(const Model& model, pinocchio::FrameIndex frame,
                           pinocchio::FrameIndex reference, std::vector<Index> select)
    : RowSource(std::move(select)), frame_(frame), reference_(reference),
      jf_(Matrix6x::Zero(6, model.nv)), jr_(Matrix6x::Zero(6, model.nv)),
      rel_(Matrix6x::Zero(6, model.nv)) {
  support_ = merged(frame_support(model, frame), frame_support(model, reference));
}

void RelativeRows::write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) {
  const auto& ref = pinocchio::updateFramePlacement(model, data, reference_);
  const auto& frm = pinocchio::updateFramePlacement(model, data, frame_);
  const auto v_ref = pinocchio::getFrameVelocity(model, data, reference_, kLWA);
  const auto v_f = pinocchio::getFrameVelocity(model, data, frame_, kLWA);
  pinocchio::getFrameJacobian(model, data, frame_, kLWA, jf_);
  pinocchio::getFrameJacobian(model, data, reference_, kLWA, jr_);
  const auto a_f = pinocchio::getFrameClassicalAcceleration(model, data, frame_, kLWA);
  const auto a_ref = pinocchio::getFrameClassicalAcceleration(model, data, reference_, kLWA);
  const Eigen::Matrix3d rt = ref.rotation().transpose();
  const Eigen::Vector3d r = frm.translation() - ref.translation();
  const Eigen::Vector3d w = v_ref.angular();
  const Eigen::Matrix3d rx = skew(r);
  for (Index c : support_) {
    const Eigen::Vector3d lin =
        jf_.col(c).head<3>() - jr_.col(c).head<3>() + rx * jr_.col(c).tail<3>();
    const Eigen::Vector3d ang = jf_.col(c).tail<3>() - jr_.col(c).tail<3>();
    rel_.col(c).head<3>() = rt * lin;
    rel_.col(c).tail<3>() = rt * ang;
  }
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = rt * (a_f.linear() - a_ref.linear() + r.cross(a_ref.angular()) -
                      2.0 * w.cross(v_f.linear() - v_ref.linear()) + w.cross(w.cross(r)));
  d.tail<3>() = rt * (a_f.angular() - a_ref.angular() - w.cross(v_f.angular()));
  for (size_t i = 0; i < select_.size(); ++i) {
    for (Index c : support_) rows(i, c) = rel_(select_[i], c);
    drift[i] = d[select_[i]];
  }
}

double RelativeRows::library_calls(const Model& model, Data& data) {
  double sink = pinocchio::updateFramePlacement(model, data, reference_).translation()[0];
  sink += pinocchio::updateFramePlacement(model, data, frame_).translation()[0];
  sink += pinocchio::getFrameVelocity(model, data, reference_, kLWA).linear()[0];
  sink += pinocchio::getFrameVelocity(model, data, frame_, kLWA).linear()[0];
  pinocchio::getFrameJacobian(model, data, frame_, kLWA, jf_);
  pinocchio::getFrameJacobian(model, data, reference_, kLWA, jr_);
  sink += pinocchio::getFrameClassicalAcceleration(model, data, frame_, kLWA).linear()[0];
  sink += pinocchio::getFrameClassicalAcceleration(model, data, reference_, kLWA).linear()[0];
  return sink + jf_(0, support_.back()) + jr_(0, support_.back());
}

ClosureRows::ClosureRows(const Model& model, pinocchio::FrameIndex hand,
                         pinocchio::FrameIndex site, std::vector<Index> select)
    : RowSource(std::move(select)), hand_(hand), site_(site), jh_(Matrix6x::Zero(6, model.nv)),
      js_(Matrix6x::Zero(6, model.nv)) {
  support_ = merged(frame_support(model, hand), frame_support(model, site));
}

void ClosureRows::write(const Model& model, Data& data, MatrixRef rows, VectorRef drift) {
  pinocchio::getFrameJacobian(model, data, hand_, kLWA, jh_);
  pinocchio::getFrameJacobian(model, data, site_, kLWA, js_);
  const auto d = (pinocchio::getFrameClassicalAcceleration(model, data, hand_, kLWA).toVector() -
                  pinocchio::getFrameClassicalAcceleration(model, data, site_, kLWA).toVector())
                     .eval();
  for (size_t i = 0; i < select_.size(); ++i) {
    for (Index c : support_) rows(i, c) = jh_(select_[i], c) - js_(select_[i], c);
    drift[i] = d[select_[i]];
  }
}

double ClosureRows::library_calls(const Model& model, Data& data) {
  pinocchio::getFrameJacobian(model, data, hand_, kLWA, jh_);
  pinocchio::getFrameJacobian(model, data, site_, kLWA, js_);
  return jh_(0, support_.back()) + js_(0, support_.back()) +
         pinocchio::getFrameClassicalAcceleration(model, data, hand_, kLWA).linear()[0] +
         pinocchio::getFrameClassicalAcceleration(model, data, site_, kLWA).linear()[0];
}

MomentumRows::MomentumRows(const Model& model, std::vector<Index> select)
    : RowSource(std::move(select)) {
  support_ = all_columns(model);
}

void MomentumRows::write(const Model&, Data& data, MatrixRef rows, VectorRef drift) {
  const auto dhg = data.dhg.toVector();  // A_g-dot v: the momentum rate at qdd = 0
  for (size_t i = 0; i < select_.size(); ++i) {
    rows.row(i) = data.Ag.row(select_[i]);
    drift[i] = dhg[select_[i]];
  }
}

std::unique_ptr<RowSource> make_rows(const Model& model, const std::string& kind, long frame,
                                     long reference, const std::vector<long>& select) {
  const long limit = kind == "com" ? 2 : 5;
  for (long r : select)
    if (r < 0 || r > limit)
      throw std::invalid_argument(kind + " rows must be in 0.." + std::to_string(limit));
  const std::vector<Index> rows(select.begin(), select.end());
  auto check = [&](long id) {
    if (id < 0 || id >= static_cast<long>(model.nframes))
      throw std::invalid_argument("frame id " + std::to_string(id) + " out of range");
    return static_cast<pinocchio::FrameIndex>(id);
  };
  if (kind == "frame") return std::make_unique<FrameRows>(model, check(frame), rows);
  if (kind == "com") return std::make_unique<CenterOfMassRows>(model, rows);
  if (kind == "relative")
    return std::make_unique<RelativeRows>(model, check(frame), check(reference), rows);
  if (kind == "closure")
    return std::make_unique<ClosureRows>(model, check(frame), check(reference), rows);
  if (kind == "momentum") return std::make_unique<MomentumRows>(model, rows);
  throw std::invalid_argument("unknown row source '" + kind +
                              "'; sources are: frame, com, relative, closure, momentum");
}

}  // namespace ffct::native
