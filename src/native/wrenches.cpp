// The grasp-wrench distribution; a line-by-line port of WrenchDistribution.__call__.
#include "wrenches.hpp"

#include <cmath>
#include <stdexcept>

namespace ffct::native {

namespace {

/// The wrench (force, moment about ``from``) with its moment taken about ``to``.
Vector6 moved(const Vector6& w, const Vector3& from, const Vector3& to) {
  Vector6 out = w;
  out.tail<3>() += (from - to).cross(w.head<3>());
  return out;
}

}  // namespace

WrenchDistribution::WrenchDistribution(const WrenchSpec& spec, Index nv, double limit)
    : spec_(spec), limit_(limit) {
  if (spec.inertia.size() != 36 || spec.origin.size() != 3 || spec.hand_joints.size() != 2 ||
      spec.hand_points.size() != 6)
    throw std::invalid_argument("wrench distribution: malformed specification");
  for (long r : spec.rows)
    if (r < 0 || r > 5) throw std::invalid_argument("wrench distribution: rows must be in 0..5");
  for (long c : spec.actuated)
    if (c < 0 || c >= nv) throw std::invalid_argument("wrench distribution: bad actuated column");
  for (long c : spec.passive)
    if (c < 0 || c >= nv) throw std::invalid_argument("wrench distribution: bad passive column");
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) inertia_(i, j) = spec.inertia[6 * i + j];
  origin_ = Vector3(spec.origin[0], spec.origin[1], spec.origin[2]);
  wrows_ = spec.planar ? std::vector<long>{0, 1, 5} : std::vector<long>{0, 1, 2, 3, 4, 5};
  const Index c = spec.rows.size(), npas = spec.passive.size(), n = c + npas + 1;
  a_ = Matrix(spec.equal_sharing ? Index(wrows_.size()) : Index(spec.actuated.size()), c);
  b_ = Vector(a_.rows());
  kkt_ = Matrix::Zero(n, n);
  rhs_ = Vector::Zero(n);
  lam_ = Vector(c);
  lu_ = SquareSolver(n);
  if (!spec.scale.empty()) {
    if (static_cast<Index>(spec.scale.size()) != n)
      throw std::invalid_argument("wrench distribution: wrong number of scale factors");
    scale_ = Eigen::Map<const Vector>(spec.scale.data(), n);
    factors_ = scale_ * scale_.transpose();
  }
}

double WrenchDistribution::apply(const WrenchState& s, const ConstMatrixRef& jc, VectorRef force,
                                 double* wrenches, double* squeeze) {
  const std::vector<long>& rows = spec_.rows;
  const Index c = rows.size(), npas = spec_.passive.size(), n = c + npas + 1;
  // the object's inertial wrench (Newton-Euler) about its origin, world axes
  const Vector6 h = inertia_ * s.velocity;
  Vector6 f = inertia_ * s.acceleration;
  const Vector3 lin = s.velocity.head<3>(), ang = s.velocity.tail<3>();
  f.head<3>() += ang.cross(h.head<3>());
  f.tail<3>() += ang.cross(h.tail<3>()) + lin.cross(h.head<3>());
  const Vector3 origin = s.rotation * origin_ + s.translation;
  Vector6 w_obj;
  w_obj.head<3>() = s.rotation * f.head<3>();
  w_obj.tail<3>() = s.rotation * f.tail<3>() + (s.translation - origin).cross(w_obj.head<3>());

  const int carrier = static_cast<int>(spec_.carrier);
  const Vector3 &p0 = s.points[0], &p1 = s.points[1];
  const Vector3 line = p1 - p0;
  const Vector3 u = line / std::sqrt(line.dot(line));
  const Vector3 p_car = carrier == 0 ? p0 : p1, p_cl = carrier == 0 ? p1 : p0;
  const double sign = carrier == 0 ? 1.0 : -1.0;  // f_0 - f_1 = sign (f_carrier - f_closing)
  if (!spec_.equal_sharing) {  // tau = F_act - jc_act^T lambda
    for (size_t i = 0; i < spec_.actuated.size(); ++i) {
      const long col = spec_.actuated[i];
      a_.row(i) = jc.col(col).transpose();
      b_[i] = force[col];
    }
  } else {  // least internal wrench about the midpoint: w_mid + 2 X E lambda
    const Vector3 mid = 0.5 * (p_car + p_cl);
    const Vector3 arm = p_cl - mid;
    Eigen::Matrix<double, 6, Eigen::Dynamic> xe = Eigen::MatrixXd::Zero(6, c);
    for (Index k = 0; k < c; ++k) {
      xe(rows[k], k) = 1.0;
      if (rows[k] < 3) xe.col(k).tail<3>() = arm.cross(Vector3::Unit(rows[k]));
    }
    const Vector6 w_mid = moved(w_obj, origin, mid);
    for (size_t i = 0; i < wrows_.size(); ++i) {
      a_.row(i) = -2.0 * xe.row(wrows_[i]);
      b_[i] = w_mid[wrows_[i]];
    }
  }
  kkt_.setZero();
  rhs_.setZero();
  kkt_.topLeftCorner(c, c).noalias() = a_.transpose() * a_;
  rhs_.head(c).noalias() = a_.transpose() * b_;
  for (Index j = 0; j < npas; ++j) {  // the pin joint stays torque-free
    const long col = spec_.passive[j];
    kkt_.block(c + j, 0, 1, c) = jc.col(col).transpose();
    kkt_.block(0, c + j, c, 1) = jc.col(col);
    rhs_[c + j] = force[col];
  }
  // squeeze: sign u . (f_carrier - f_closing) / 2, f_carrier - f_closing =
  // f_obj + 2 (E lambda)_linear
  for (Index k = 0; k < c; ++k) {
    const double e = rows[k] < 3 ? sign * u[rows[k]] : 0.0;
    kkt_(n - 1, k) = e;
    kkt_(k, n - 1) = e;
  }
  rhs_[n - 1] = spec_.squeeze - sign * 0.5 * u.dot(w_obj.head<3>());
  const bool scaled = scale_.size() > 0;
  if (scaled) {  // S K S (S^-1 z) = S rhs
    kkt_.array() *= factors_.array();
    rhs_.array() *= scale_.array();
  }
  const double cond = lu_.factor(kkt_, limit_);
  lu_.solve_in_place(rhs_);
  if (scaled) rhs_.array() *= scale_.array();
  lam_ = rhs_.head(c);
  force.noalias() -= jc.transpose() * lam_;
  Vector6 w_cl = Vector6::Zero();
  for (Index k = 0; k < c; ++k) w_cl[rows[k]] = -lam_[k];
  const Vector6 w_car = moved(w_obj, origin, p_car) - moved(w_cl, p_cl, p_car);
  Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> out(wrenches);
  out.row(carrier) = w_car.transpose();
  out.row(1 - carrier) = w_cl.transpose();
  if (spec_.planar) out.block(0, 2, 2, 3).setZero();
  *squeeze = 0.5 * u.dot((out.row(0).head<3>() - out.row(1).head<3>()).transpose());
  return cond;
}

}  // namespace ffct::native
