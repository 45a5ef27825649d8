// The articulated-body algorithm of tree.hpp: Pinocchio's world-convention recursions
// (src/algorithm/aba.hxx, AbaWorldConvention*), one pass each, with only the quantities
// the accelerations need.
#include "tree.hpp"

#include <Eigen/Geometry>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <cmath>
#include <stdexcept>
#include <utility>

namespace ffct::native {

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Kind = TreeJoint::Kind;

inline Mat3 skew(const Vec3& c) {
  Mat3 s;
  s << 0.0, -c[2], c[1], c[2], 0.0, -c[0], -c[1], c[0], 0.0;
  return s;
}

/// a x b of two motions (linear, angular): (w_a x v_b + v_a x w_b, w_a x w_b).
inline Vec6 motion_cross(const Vec6& a, const Vec6& b) {
  Vec6 out;
  out.head<3>() = a.tail<3>().cross(b.head<3>()) + a.head<3>().cross(b.tail<3>());
  out.tail<3>() = a.tail<3>().cross(b.tail<3>());
  return out;
}

/// Rotation about a unit axis by the angle of (cos, sin) (Rodrigues), exact on x, y, z.
inline Mat3 axis_rotation(int aligned, const Vec3& axis, double c, double s) {
  Mat3 r;
  switch (aligned) {
    case 0: r << 1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c; return r;
    case 1: r << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c; return r;
    case 2: r << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0; return r;
    default: break;
  }
  const double t = 1.0 - c;
  r.noalias() = t * axis * axis.transpose();
  r += c * Mat3::Identity() + s * skew(axis);
  return r;
}

struct Node {
  Mat3 R;
  Vec3 p;
  Vec6 s, ov, a, f, U, UD;
  Mat6 Ia;
  double u = 0.0, Dinv = 0.0;
  // joints of several dofs (a root): their motion subspace and factors, k columns used
  Mat6 S, Uk, UDk, Dk;
  Vec6 uk;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

}  // namespace

struct TreeDynamics::Impl {
  TreeModel m;
  std::vector<int> aligned;  // 0, 1, 2: the axis is x, y or z; -1: another
  std::vector<Node, Eigen::aligned_allocator<Node>> nodes;
  Vec6 a0;

  explicit Impl(TreeModel model) : m(std::move(model)) {
    const size_t n = m.joints.size();
    if (n < 2) throw std::invalid_argument("a tree needs at least one joint");
    nodes.resize(n);
    aligned.assign(n, -1);
    for (size_t i = 1; i < n; ++i) {
      const TreeJoint& j = m.joints[i];
      if (j.parent < 0 || static_cast<size_t>(j.parent) >= i)
        throw std::invalid_argument("tree joints must come after their parents");
      for (int k = 0; k < 3; ++k)
        if (j.axis == Vec3::Unit(k)) aligned[i] = k;
    }
    a0 = -Eigen::Map<const Vec6>(m.gravity);
    for (size_t i = 1; i < n; ++i) {  // the shortcut of a free root (see root())
      const TreeJoint& j = m.joints[i];
      if (j.parent == 0 && j.kind == Kind::kFreeFlyer) {
        bool plain = true;
        for (double a : j.armature) plain = plain && a == 0.0;
        int roots = 0;
        for (size_t c = 1; c < n; ++c) roots += m.joints[c].parent == 0;
        if (plain && roots == 1) root_ = static_cast<int>(i), root_shortcut_ = true;
      }
    }
  }

  void aba(const double* q, const double* v, const double* tau, double* qdd) {
    const int n = static_cast<int>(m.joints.size());
    if (root_shortcut_) tau_root_ = tau + m.joints[root_].idx_v;
    // pass 1: placements, velocities, bias accelerations and forces, inertias (world)
    for (int i = 1; i < n; ++i) {
      const TreeJoint& j = m.joints[i];
      Node& nd = nodes[i];
      const double* qi = q + j.idx_q;
      const double* vi = v + j.idx_v;
      Mat3 rl;  // liMi = placement * M_joint
      Vec3 tl = j.translation;
      const bool revolute = j.kind == Kind::kRevolute || j.kind == Kind::kRevoluteUnbounded;
      if (revolute && aligned[i] >= 0) {  // the placement's columns turned about the axis
        const double c = j.kind == Kind::kRevolute ? std::cos(qi[0]) : qi[0];
        const double sn = j.kind == Kind::kRevolute ? std::sin(qi[0]) : qi[1];
        const int a = aligned[i], b = (a + 1) % 3, e = (a + 2) % 3;
        rl.col(a) = j.rotation.col(a);
        rl.col(b) = c * j.rotation.col(b) + sn * j.rotation.col(e);
        rl.col(e) = c * j.rotation.col(e) - sn * j.rotation.col(b);
      } else {
        Mat3 rj;
        Vec3 tj = Vec3::Zero();
        switch (j.kind) {
          case Kind::kRevolute:
            rj = axis_rotation(-1, j.axis, std::cos(qi[0]), std::sin(qi[0]));
            break;
          case Kind::kRevoluteUnbounded:
            rj = axis_rotation(-1, j.axis, qi[0], qi[1]);
            break;
          case Kind::kPrismatic:
            rj.setIdentity();
            tj = j.axis * qi[0];
            break;
          case Kind::kFreeFlyer:
            rj = Eigen::Quaterniond(qi[6], qi[3], qi[4], qi[5]).toRotationMatrix();
            tj = Vec3(qi[0], qi[1], qi[2]);
            break;
          case Kind::kPlanar:
            rj << qi[2], -qi[3], 0.0, qi[3], qi[2], 0.0, 0.0, 0.0, 1.0;
            tj = Vec3(qi[0], qi[1], 0.0);
            break;
        }
        rl.noalias() = j.rotation * rj;
        tl.noalias() += j.rotation * tj;
      }
      if (j.parent > 0) {
        const Node& pn = nodes[j.parent];
        nd.R.noalias() = pn.R * rl;
        nd.p.noalias() = pn.R * tl;
        nd.p += pn.p;
      } else {
        nd.R = rl;
        nd.p = tl;
      }
      switch (j.kind) {
        case Kind::kRevolute:
        case Kind::kRevoluteUnbounded: {
          const Vec3 w = aligned[i] >= 0 ? Vec3(nd.R.col(aligned[i])) : Vec3(nd.R * j.axis);
          nd.s.head<3>() = nd.p.cross(w);
          nd.s.tail<3>() = w;
          nd.ov = nd.s * vi[0];
          break;
        }
        case Kind::kPrismatic:
          nd.s.head<3>() = nd.R * j.axis;
          nd.s.tail<3>().setZero();
          nd.ov = nd.s * vi[0];
          break;
        case Kind::kFreeFlyer:
          nd.S.topLeftCorner<3, 3>() = nd.R;
          nd.S.topRightCorner<3, 3>().noalias() = skew(nd.p) * nd.R;
          nd.S.bottomLeftCorner<3, 3>().setZero();
          nd.S.bottomRightCorner<3, 3>() = nd.R;
          nd.ov.noalias() = nd.S * Eigen::Map<const Vec6>(vi);
          break;
        case Kind::kPlanar:
          nd.S.setZero();
          nd.S.col(0).head<3>() = nd.R.col(0);
          nd.S.col(1).head<3>() = nd.R.col(1);
          nd.S.col(2).head<3>() = nd.p.cross(nd.R.col(2));
          nd.S.col(2).tail<3>() = nd.R.col(2);
          nd.ov.noalias() = nd.S.leftCols<3>() * Eigen::Map<const Vec3>(vi);
          break;
      }
      if (j.parent > 0) {
        const Node& pn = nodes[j.parent];
        nd.ov += pn.ov;
        nd.a = motion_cross(pn.ov, nd.ov);  // these joints have no bias acceleration
      } else {
        nd.a.setZero();
      }
      // the body's inertia in the world frame (Inertia::act, Inertia::matrix)
      const double mass = j.mass;
      const Vec3 c = nd.R * j.com + nd.p;
      const Mat3 inertia = nd.R * j.inertia * nd.R.transpose();
      const Vec3 mc = mass * c;
      nd.Ia.topLeftCorner<3, 3>() = mass * Mat3::Identity();
      nd.Ia.bottomLeftCorner<3, 3>() = skew(mc);
      nd.Ia.topRightCorner<3, 3>() = -skew(mc);
      // I - m [c]x [c]x = I + m (|c|^2 1 - c c^T)
      nd.Ia.bottomRightCorner<3, 3>() = inertia - mc * c.transpose();
      nd.Ia.bottomRightCorner<3, 3>().diagonal().array() += mc.dot(c);
      // bias force ov x* (Y ov)
      const Vec3 vl = nd.ov.head<3>(), w = nd.ov.tail<3>();
      const Vec3 hl = mass * (vl - c.cross(w));
      const Vec3 ha = inertia * w + c.cross(hl);
      nd.f.head<3>() = w.cross(hl);
      nd.f.tail<3>() = vl.cross(hl) + w.cross(ha);
    }
    // pass 2: articulated inertias and bias forces, leaves to root
    for (int i = n - 1; i > 0; --i) {
      const TreeJoint& j = m.joints[i];
      Node& nd = nodes[i];
      const int k = j.nv();
      if (k == 1) {
        nd.u = tau[j.idx_v] - nd.s.dot(nd.f);
        nd.U.noalias() = nd.Ia * nd.s;
        nd.Dinv = 1.0 / (nd.s.dot(nd.U) + j.armature[0]);
        nd.UD = nd.U * nd.Dinv;
        if (j.parent > 0) {
          Node& pn = nodes[j.parent];
          nd.Ia.noalias() -= nd.UD * nd.U.transpose();
          nd.f.noalias() += nd.Ia * nd.a;
          nd.f += nd.UD * nd.u;
          pn.Ia += nd.Ia;
          pn.f += nd.f;
        }
        continue;
      }
      if (i == root_ && root_shortcut_) continue;  // solved in pass 3 (free root)
      if (k == 6)
        backward<6>(j, nd, tau);
      else
        backward<3>(j, nd, tau);
    }
    // pass 3: accelerations, root to leaves
    for (int i = 1; i < n; ++i) {
      const TreeJoint& j = m.joints[i];
      Node& nd = nodes[i];
      nd.a += j.parent > 0 ? nodes[j.parent].a : a0;
      if (j.nv() == 1) {
        const double acc = nd.Dinv * nd.u - nd.UD.dot(nd.a);
        qdd[j.idx_v] = acc;
        nd.a += nd.s * acc;
        continue;
      }
      if (i == root_ && root_shortcut_) {
        root(j, nd, qdd);
        continue;
      }
      if (j.nv() == 6)
        forward<6>(j, nd, qdd);
      else
        forward<3>(j, nd, qdd);
    }
  }

  /// Pass 2 of a joint of K dofs.
  template <int K>
  void backward(const TreeJoint& j, Node& nd, const double* tau) {
    using MatK = Eigen::Matrix<double, K, K>;
    const auto S = nd.S.template leftCols<K>();
    auto U = nd.Uk.template leftCols<K>();
    auto u = nd.uk.template head<K>();
    u = Eigen::Map<const Eigen::Matrix<double, K, 1>>(tau + j.idx_v);
    u.noalias() -= S.transpose() * nd.f;
    U.noalias() = nd.Ia * S;
    MatK d;
    d.noalias() = S.transpose() * U;
    for (int r = 0; r < K; ++r) d(r, r) += j.armature[r];
    nd.Dk.template topLeftCorner<K, K>() = d.inverse();
    nd.UDk.template leftCols<K>().noalias() = U * nd.Dk.template topLeftCorner<K, K>();
    if (j.parent > 0) {
      Node& pn = nodes[j.parent];
      nd.Ia.noalias() -= nd.UDk.template leftCols<K>() * U.transpose();
      nd.f.noalias() += nd.Ia * nd.a;
      nd.f.noalias() += nd.UDk.template leftCols<K>() * u;
      pn.Ia += nd.Ia;
      pn.f += nd.f;
    }
  }

  /// Pass 3 of a joint of K dofs (its acceleration a already has its parent's).
  template <int K>
  void forward(const TreeJoint& j, Node& nd, double* qdd) {
    Eigen::Map<Eigen::Matrix<double, K, 1>> out(qdd + j.idx_v);
    out.noalias() = nd.Dk.template topLeftCorner<K, K>() * nd.uk.template head<K>();
    out.noalias() -= nd.UDk.template leftCols<K>().transpose() * nd.a;
    nd.a.noalias() += nd.S.template leftCols<K>() * out;
  }

  /// A free-flyer root without armature: with S = Ad(oMi) invertible, pass 2's
  /// D^-1 (u - U^T a0) is S^-1 (Ia^-1 (S^-T tau - f) - a0): one 6 x 6 solve.
  void root(const TreeJoint& j, Node& nd, double* qdd) {
    const Eigen::Map<const Vec6> tau_local(tau_root_);
    Vec6 force;  // the root's joint force in the world frame (oMi.act)
    force.head<3>().noalias() = nd.R * tau_local.head<3>();
    force.tail<3>().noalias() = nd.R * tau_local.tail<3>();
    force.tail<3>() += nd.p.cross(force.head<3>());
    const Vec6 accel = nd.Ia.llt().solve(force - nd.f);  // the root's spatial acceleration
    const Vec6 rel = accel - a0;
    Eigen::Map<Vec6> out(qdd + j.idx_v);
    out.tail<3>().noalias() = nd.R.transpose() * rel.tail<3>();
    out.head<3>().noalias() = nd.R.transpose() * (rel.head<3>() - nd.p.cross(rel.tail<3>()));
    nd.a = accel;
  }

  int root_ = 0;
  bool root_shortcut_ = false;
  const double* tau_root_ = nullptr;
};

TreeDynamics::TreeDynamics(TreeModel model) : impl_(std::make_unique<Impl>(std::move(model))) {}
TreeDynamics::~TreeDynamics() = default;

void TreeDynamics::aba(const double* q, const double* v, const double* tau, double* qdd) {
  impl_->aba(q, v, tau, qdd);
}

const TreeModel& TreeDynamics::model() const { return impl_->m; }

}  // namespace ffct::native
