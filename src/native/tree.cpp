// The articulated-body algorithm of tree.hpp: Pinocchio's world-convention recursions
// (src/algorithm/aba.hxx, AbaWorldConvention*), one pass each, with only the quantities
// the accelerations need.
#include "tree.hpp"

#include "linalg.hpp"  // FFCT_CLONES

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <array>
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

// The kernel's small products are written as loops over fixed trip counts on plain
// column-major arrays, in helpers forced inline: the compiler unrolls and vectorizes them
// inside TreeDynamics::Impl::aba, which is also built for x86-64-v3 (FFCT_CLONES, chosen
// at load time). Eigen's fixed-size products were out-of-line calls there, compiled for
// the baseline only, and half of the kernel's time.
// The kernel itself is built for x86-64-v4 too (AVX-512: a column of six doubles in one
// masked register, not a 4 + 2 pair), where the step's kernels stop at v3
// (linalg.hpp's FFCT_CLONES): about a tenth faster on AVX-512 processors.
#if defined(__x86_64__) && defined(__GLIBC__) && defined(__GNUC__) && !defined(__clang__) && \
    __GNUC__ >= 11
#define FFCT_TREE_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define FFCT_TREE_CLONES FFCT_CLONES
#endif

#if defined(__GNUC__)
#define FFCT_INLINE inline __attribute__((always_inline))
#else
#define FFCT_INLINE inline
#endif

constexpr double kIdentity3[9] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};

/// out = a b (3 x 3, column-major).
FFCT_INLINE void mul3(const double* a, const double* b, double* out) {
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      out[3 * c + r] = a[r] * b[3 * c] + a[3 + r] * b[3 * c + 1] + a[6 + r] * b[3 * c + 2];
}

/// out = a x + y (3 x 3 column-major a).
FFCT_INLINE void mul3v_add(const double* a, const double* x, const double* y, double* out) {
  for (int r = 0; r < 3; ++r) out[r] = a[r] * x[0] + a[3 + r] * x[1] + a[6 + r] * x[2] + y[r];
}

FFCT_INLINE void cross(const double* a, const double* b, double* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

FFCT_INLINE double dot6(const double* a, const double* b) {
  // pairwise: three levels of dependent operations, not six (the passes are chains)
  return (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]) + (a[4] * b[4] + a[5] * b[5]);
}

/// The inverse of a symmetric positive definite 3 x 3 matrix (column-major) by its
/// cofactors: one division, short chains of operations.
FFCT_INLINE void inverse3_spd(const double* a, double* out) {
  const double c00 = a[4] * a[8] - a[5] * a[7], c01 = a[5] * a[6] - a[3] * a[8],
               c02 = a[3] * a[7] - a[4] * a[6];
  const double inv = 1.0 / (a[0] * c00 + a[1] * c01 + a[2] * c02);
  out[0] = c00 * inv, out[1] = out[3] = c01 * inv, out[2] = out[6] = c02 * inv;
  out[4] = (a[0] * a[8] - a[2] * a[6]) * inv;
  out[5] = out[7] = (a[2] * a[3] - a[0] * a[5]) * inv;
  out[8] = (a[0] * a[4] - a[1] * a[3]) * inv;
}

/// x <- M^-1 x for a symmetric positive definite 6 x 6 M = [A B; B^T C] (column-major,
/// 3 x 3 blocks) by its blocks: the inverse of A, the Schur complement S = C - B^T A^-1 B
/// and its inverse (two divisions and short chains; a 6 x 6 Cholesky is a chain of six
/// square roots and divisions, the latency of the free root's step).
FFCT_INLINE void block_solve6(const double* M, double* x) {
  double A[9], B[9], C[9], Ai[9], W[9], S[9], Si[9];
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) {
      A[3 * c + r] = M[6 * c + r];
      B[3 * c + r] = M[6 * (c + 3) + r];
      C[3 * c + r] = M[6 * (c + 3) + r + 3];
    }
  inverse3_spd(A, Ai);
  mul3(Ai, B, W);  // A^-1 B
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      S[3 * c + r] = C[3 * c + r] - (B[3 * r] * W[3 * c] + B[3 * r + 1] * W[3 * c + 1] +
                                     B[3 * r + 2] * W[3 * c + 2]);
  S[1] = S[3] = 0.5 * (S[1] + S[3]);  // exactly symmetric
  S[2] = S[6] = 0.5 * (S[2] + S[6]);
  S[5] = S[7] = 0.5 * (S[5] + S[7]);
  inverse3_spd(S, Si);
  double y[3], r2[3], x2[3];
  const double zero[3] = {0.0, 0.0, 0.0};
  mul3v_add(Ai, x, zero, y);  // A^-1 r1
  for (int r = 0; r < 3; ++r)
    r2[r] = x[3 + r] - (B[3 * r] * y[0] + B[3 * r + 1] * y[1] + B[3 * r + 2] * y[2]);
  mul3v_add(Si, r2, zero, x2);
  for (int r = 0; r < 3; ++r) {
    x[r] = y[r] - (W[r] * x2[0] + W[3 + r] * x2[1] + W[6 + r] * x2[2]);
    x[3 + r] = x2[r];
  }
}

/// A body of the tree: its world placement and the ABA's quantities in the world frame.
struct Node {
  double Ia[36];  ///< articulated inertia, column-major
  double R[9];    ///< world rotation, column-major
  double p[3];    ///< world position of the joint frame
  double s[6];    ///< motion subspace (1-dof joints), linear then angular
  double ov[6], a[6], f[6], UD[6];
  double u = 0.0, Dinv = 0.0, acc0 = 0.0;  ///< acc0: D^-1 u - UD^T a (a: the bias c)
};

/// The factors of a joint of several dofs (a root), k columns used.
struct Multi {
  Mat6 S, Uk, UDk, Dk;
  Vec6 uk;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

}  // namespace

struct TreeDynamics::Impl {
  TreeModel m;
  std::vector<int> aligned;  // 0, 1, 2: the axis is x, y or z; -1: another
  std::vector<int> multi;    // index in multis_ of a joint of several dofs, else -1
  std::vector<int> plain_;   // the axis of an aligned revolute joint placed without rotation
  std::vector<Node> nodes;
  std::vector<Multi, Eigen::aligned_allocator<Multi>> multis_;
  // the body's constants in plain arrays (column-major): placement rotation, inertia
  std::vector<std::array<double, 9>> rot_, inertia_;
  double a0[6];

  explicit Impl(TreeModel model) : m(std::move(model)) {
    const size_t n = m.joints.size();
    if (n < 2) throw std::invalid_argument("a tree needs at least one joint");
    nodes.resize(n);
    aligned.assign(n, -1);
    multi.assign(n, -1);
    plain_.assign(n, -1);
    rot_.resize(n);
    inertia_.resize(n);
    for (size_t i = 1; i < n; ++i) {
      const TreeJoint& j = m.joints[i];
      if (j.parent < 0 || static_cast<size_t>(j.parent) >= i)
        throw std::invalid_argument("tree joints must come after their parents");
      for (int k = 0; k < 3; ++k)
        if (j.axis == Vec3::Unit(k)) aligned[i] = k;
      const bool revolute = j.kind == Kind::kRevolute || j.kind == Kind::kRevoluteUnbounded;
      if (revolute && aligned[i] >= 0 && j.rotation == Mat3::Identity()) plain_[i] = aligned[i];
      if (j.nv() > 1) {
        multi[i] = static_cast<int>(multis_.size());
        multis_.emplace_back();
      }
      Eigen::Map<Mat3>(rot_[i].data()) = j.rotation;
      Eigen::Map<Mat3>(inertia_[i].data()) = j.inertia;
    }
    for (int k = 0; k < 6; ++k) a0[k] = -m.gravity[k];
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

  /// rl = pr R_a(angle) of the rotation R_a about axis A by the angle of (c, sn).
  template <int A>
  static FFCT_INLINE void turn(const double* pr, double c, double sn, double* rl) {
    constexpr int b = (A + 1) % 3, e = (A + 2) % 3;
    for (int r = 0; r < 3; ++r) {
      rl[3 * A + r] = pr[3 * A + r];
      rl[3 * b + r] = c * pr[3 * b + r] + sn * pr[3 * e + r];
      rl[3 * e + r] = c * pr[3 * e + r] - sn * pr[3 * b + r];
    }
  }

  /// The joint's placement in its parent's frame at q (liMi = placement * M_joint):
  /// rotation ``rl`` (column-major) and translation ``tl``.
  FFCT_INLINE void placement(int i, const TreeJoint& j, const double* qi, double* rl,
                             double* tl) const {
    const double* pr = rot_[static_cast<size_t>(i)].data();
    for (int k = 0; k < 3; ++k) tl[k] = j.translation[k];
    const bool revolute = j.kind == Kind::kRevolute || j.kind == Kind::kRevoluteUnbounded;
    if (revolute && aligned[i] >= 0) {  // the placement's columns turned about the axis
      const double c = j.kind == Kind::kRevolute ? std::cos(qi[0]) : qi[0];
      const double sn = j.kind == Kind::kRevolute ? std::sin(qi[0]) : qi[1];
      switch (aligned[i]) {  // the axis a compile-time index: stores the loads can forward
        case 0: turn<0>(pr, c, sn, rl); break;
        case 1: turn<1>(pr, c, sn, rl); break;
        default: turn<2>(pr, c, sn, rl); break;
      }
      return;
    }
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
    mul3(pr, rj.data(), rl);
    mul3v_add(pr, tj.data(), tl, tl);
  }

  FFCT_TREE_CLONES void aba(const double* q, const double* v, const double* tau, double* qdd) {
    const int n = static_cast<int>(m.joints.size());
    if (root_shortcut_) tau_root_ = tau + m.joints[root_].idx_v;
    // pass 1: placements, velocities, bias accelerations and forces, inertias (world)
    for (int i = 1; i < n; ++i) {
      const TreeJoint& j = m.joints[i];
      Node& nd = nodes[i];
      const double* qi = q + j.idx_q;
      const double* vi = v + j.idx_v;
      double rl[9], tl[3];
      if (plain_[i] >= 0) {  // R = R_parent R_a(q), the placement's rotation the identity
        const double* pr = j.parent > 0 ? nodes[j.parent].R : kIdentity3;
        const double c = j.kind == Kind::kRevolute ? std::cos(qi[0]) : qi[0];
        const double sn = j.kind == Kind::kRevolute ? std::sin(qi[0]) : qi[1];
        switch (plain_[i]) {
          case 0: turn<0>(pr, c, sn, nd.R); break;
          case 1: turn<1>(pr, c, sn, nd.R); break;
          default: turn<2>(pr, c, sn, nd.R); break;
        }
        if (j.parent > 0)
          mul3v_add(pr, j.translation.data(), nodes[j.parent].p, nd.p);
        else
          for (int k = 0; k < 3; ++k) nd.p[k] = j.translation[k];
      } else if ((placement(i, j, qi, rl, tl), j.parent > 0)) {
        const Node& pn = nodes[j.parent];
        mul3(pn.R, rl, nd.R);
        mul3v_add(pn.R, tl, pn.p, nd.p);
      } else {
        for (int k = 0; k < 9; ++k) nd.R[k] = rl[k];
        for (int k = 0; k < 3; ++k) nd.p[k] = tl[k];
      }
      const double* pov = j.parent > 0 ? nodes[j.parent].ov : nullptr;
      switch (j.kind) {
        case Kind::kRevolute:
        case Kind::kRevoluteUnbounded:
        case Kind::kPrismatic: {
          double* w = nd.s + 3;
          if (aligned[i] >= 0) {
            for (int k = 0; k < 3; ++k) w[k] = nd.R[3 * aligned[i] + k];
          } else {
            const double zero[3] = {0.0, 0.0, 0.0};
            mul3v_add(nd.R, j.axis.data(), zero, w);
          }
          if (j.kind == Kind::kPrismatic) {
            for (int k = 0; k < 3; ++k) nd.s[k] = w[k], w[k] = 0.0;
          } else {
            cross(nd.p, w, nd.s);
          }
          // a = ov_parent x (s qd): these joints have no bias acceleration
          const double qd = vi[0];
          if (pov != nullptr) {
            double sv[6];
            for (int k = 0; k < 6; ++k) sv[k] = nd.s[k] * qd, nd.ov[k] = pov[k] + sv[k];
            double t0[3], t1[3];
            cross(pov + 3, sv, t0);
            cross(pov, sv + 3, t1);
            for (int k = 0; k < 3; ++k) nd.a[k] = t0[k] + t1[k];
            cross(pov + 3, sv + 3, nd.a + 3);
          } else {
            for (int k = 0; k < 6; ++k) nd.ov[k] = nd.s[k] * qd, nd.a[k] = 0.0;
          }
          break;
        }
        case Kind::kFreeFlyer:
        case Kind::kPlanar: {
          Multi& mu = multis_[static_cast<size_t>(multi[i])];
          const Eigen::Map<const Mat3> R(nd.R);
          const Eigen::Map<const Vec3> p(nd.p);
          Eigen::Map<Vec6> ov(nd.ov);
          if (j.kind == Kind::kFreeFlyer) {
            mu.S.topLeftCorner<3, 3>() = R;
            mu.S.topRightCorner<3, 3>().noalias() = skew(p) * R;
            mu.S.bottomLeftCorner<3, 3>().setZero();
            mu.S.bottomRightCorner<3, 3>() = R;
            ov.noalias() = mu.S * Eigen::Map<const Vec6>(vi);
          } else {
            mu.S.setZero();
            mu.S.col(0).head<3>() = R.col(0);
            mu.S.col(1).head<3>() = R.col(1);
            mu.S.col(2).head<3>() = p.cross(R.col(2));
            mu.S.col(2).tail<3>() = R.col(2);
            ov.noalias() = mu.S.leftCols<3>() * Eigen::Map<const Vec3>(vi);
          }
          if (pov != nullptr) {
            for (int k = 0; k < 6; ++k) nd.ov[k] += pov[k];
            Eigen::Map<Vec6>(nd.a) = motion_cross(Eigen::Map<const Vec6>(pov), ov);
          } else {
            for (int k = 0; k < 6; ++k) nd.a[k] = 0.0;
          }
          break;
        }
      }
      body(i, j, nd);
    }
    // pass 2: articulated inertias and bias forces, leaves to root
    for (int i = n - 1; i > 0; --i) {
      const TreeJoint& j = m.joints[i];
      Node& nd = nodes[i];
      const int k = j.nv();
      if (k == 1) {
        backward1(j, nd, tau);
        continue;
      }
      if (i == root_ && root_shortcut_) continue;  // solved in pass 3 (free root)
      Multi& mu = multis_[static_cast<size_t>(multi[i])];
      if (k == 6)
        backward<6>(j, nd, mu, tau);
      else
        backward<3>(j, nd, mu, tau);
    }
    // pass 3: accelerations, root to leaves
    for (int i = 1; i < n; ++i) {
      const TreeJoint& j = m.joints[i];
      Node& nd = nodes[i];
      const double* pa = j.parent > 0 ? nodes[j.parent].a : a0;
      if (j.nv() == 1) {  // D^-1 u - UD^T (a_parent + c), its part in c from pass 2
        const double acc = nd.acc0 - dot6(nd.UD, pa);
        qdd[j.idx_v] = acc;
        for (int k = 0; k < 6; ++k) nd.a[k] += pa[k] + nd.s[k] * acc;
        continue;
      }
      for (int k = 0; k < 6; ++k) nd.a[k] += pa[k];
      if (i == root_ && root_shortcut_) {
        root(j, nd, qdd);
        continue;
      }
      Multi& mu = multis_[static_cast<size_t>(multi[i])];
      if (j.nv() == 6)
        forward<6>(j, nd, mu, qdd);
      else
        forward<3>(j, nd, mu, qdd);
    }
  }

  /// The body's spatial inertia in the world frame (Inertia::act, Inertia::matrix) into
  /// Ia, and its bias force ov x* (Y ov) into f.
  FFCT_INLINE void body(int i, const TreeJoint& j, Node& nd) const {
    const double mass = j.mass;
    const double* R = nd.R;
    double c[3], A[9], I[9];
    mul3v_add(R, j.com.data(), nd.p, c);
    mul3(R, inertia_[static_cast<size_t>(i)].data(), A);  // R I, then (R I) R^T
    for (int col = 0; col < 3; ++col)
      for (int r = 0; r <= col; ++r)
        I[3 * col + r] = A[r] * R[col] + A[3 + r] * R[3 + col] + A[6 + r] * R[6 + col];
    I[1] = I[3], I[2] = I[6], I[5] = I[7];
    const double mc[3] = {mass * c[0], mass * c[1], mass * c[2]};
    double* Ia = nd.Ia;
    // top left m 1, bottom left [mc]x, top right -[mc]x (column-major: Ia[6 col + row])
    for (int col = 0; col < 3; ++col)
      for (int r = 0; r < 3; ++r) Ia[6 * col + r] = r == col ? mass : 0.0;
    Ia[3] = 0.0, Ia[4] = mc[2], Ia[5] = -mc[1];
    Ia[9] = -mc[2], Ia[10] = 0.0, Ia[11] = mc[0];
    Ia[15] = mc[1], Ia[16] = -mc[0], Ia[17] = 0.0;
    for (int col = 0; col < 3; ++col)
      for (int r = 0; r < 3; ++r) Ia[6 * (col + 3) + r] = Ia[6 * r + col + 3];
    // bottom right: I - m [c]x [c]x = I + m (|c|^2 1 - c c^T)
    const double mcc = mc[0] * c[0] + mc[1] * c[1] + mc[2] * c[2];
    for (int col = 0; col < 3; ++col)
      for (int r = 0; r < 3; ++r)
        Ia[6 * (col + 3) + r + 3] = I[3 * col + r] - mc[r] * c[col] + (r == col ? mcc : 0.0);
    // bias force
    const double* vl = nd.ov;
    const double* w = nd.ov + 3;
    double cw[3], hl[3], ha[3], t[3];
    cross(c, w, cw);
    for (int k = 0; k < 3; ++k) hl[k] = mass * (vl[k] - cw[k]);
    cross(c, hl, t);
    for (int r = 0; r < 3; ++r) ha[r] = I[r] * w[0] + I[3 + r] * w[1] + I[6 + r] * w[2] + t[r];
    cross(w, hl, nd.f);
    double t2[3];
    cross(vl, hl, t);
    cross(w, ha, t2);
    for (int k = 0; k < 3; ++k) nd.f[3 + k] = t[k] + t2[k];
  }

  /// Pass 2 of a joint of one dof: its factors, and its articulated inertia and bias
  /// force added to its parent's in one sweep over Ia's columns.
  FFCT_INLINE void backward1(const TreeJoint& j, Node& nd, const double* tau) {
    const double* Ia = nd.Ia;
    const double* s = nd.s;
    nd.u = tau[j.idx_v] - dot6(s, nd.f);
    double U[6], V[6];  // U = Ia s, the even and odd columns summed apart (shorter chains)
    for (int r = 0; r < 6; ++r) U[r] = Ia[r] * s[0], V[r] = Ia[6 + r] * s[1];
    for (int c = 2; c < 6; c += 2)
      for (int r = 0; r < 6; ++r) U[r] += Ia[6 * c + r] * s[c], V[r] += Ia[6 * c + 6 + r] * s[c + 1];
    for (int r = 0; r < 6; ++r) U[r] += V[r];
    nd.Dinv = 1.0 / (dot6(s, U) + j.armature[0]);
    for (int r = 0; r < 6; ++r) nd.UD[r] = U[r] * nd.Dinv;
    nd.acc0 = nd.Dinv * nd.u - dot6(nd.UD, nd.a);  // off pass 3's chain of dependencies
    if (j.parent == 0) return;
    Node& pn = nodes[j.parent];
    // Ia - UD U^T, its product with a, and the parent's sums
    double f[6], g[6];  // f + UD u + (Ia - UD U^T) a, even and odd columns apart
    for (int r = 0; r < 6; ++r) f[r] = nd.f[r] + nd.UD[r] * nd.u, g[r] = 0.0;
    for (int c = 0; c < 6; c += 2) {
      const double ac = nd.a[c], uc = U[c], ad = nd.a[c + 1], ud = U[c + 1];
      for (int r = 0; r < 6; ++r) {
        const double x = Ia[6 * c + r] - nd.UD[r] * uc;
        const double y = Ia[6 * c + 6 + r] - nd.UD[r] * ud;
        f[r] += x * ac;
        g[r] += y * ad;
        pn.Ia[6 * c + r] += x;
        pn.Ia[6 * c + 6 + r] += y;
      }
    }
    for (int r = 0; r < 6; ++r) pn.f[r] += f[r] + g[r];
  }

  /// Pass 2 of a joint of K dofs.
  template <int K>
  void backward(const TreeJoint& j, Node& nd, Multi& mu, const double* tau) {
    using MatK = Eigen::Matrix<double, K, K>;
    Eigen::Map<Mat6> Ia(nd.Ia);
    Eigen::Map<Vec6> f(nd.f);
    const auto S = mu.S.template leftCols<K>();
    auto U = mu.Uk.template leftCols<K>();
    auto u = mu.uk.template head<K>();
    u = Eigen::Map<const Eigen::Matrix<double, K, 1>>(tau + j.idx_v);
    u.noalias() -= S.transpose() * f;
    U.noalias() = Ia * S;
    MatK d;
    d.noalias() = S.transpose() * U;
    for (int r = 0; r < K; ++r) d(r, r) += j.armature[r];
    mu.Dk.template topLeftCorner<K, K>() = d.inverse();
    mu.UDk.template leftCols<K>().noalias() = U * mu.Dk.template topLeftCorner<K, K>();
    if (j.parent > 0) {
      Node& pn = nodes[j.parent];
      Ia.noalias() -= mu.UDk.template leftCols<K>() * U.transpose();
      f.noalias() += Ia * Eigen::Map<const Vec6>(nd.a);
      f.noalias() += mu.UDk.template leftCols<K>() * u;
      Eigen::Map<Mat6>(pn.Ia) += Ia;
      Eigen::Map<Vec6>(pn.f) += f;
    }
  }

  /// Pass 3 of a joint of K dofs (its acceleration a already has its parent's).
  template <int K>
  void forward(const TreeJoint& j, Node& nd, Multi& mu, double* qdd) {
    Eigen::Map<Eigen::Matrix<double, K, 1>> out(qdd + j.idx_v);
    Eigen::Map<Vec6> a(nd.a);
    out.noalias() = mu.Dk.template topLeftCorner<K, K>() * mu.uk.template head<K>();
    out.noalias() -= mu.UDk.template leftCols<K>().transpose() * a;
    a.noalias() += mu.S.template leftCols<K>() * out;
  }

  /// A free-flyer root without armature: with S = Ad(oMi) invertible, pass 2's
  /// D^-1 (u - U^T a0) is S^-1 (Ia^-1 (S^-T tau - f) - a0): one 6 x 6 solve.
  FFCT_INLINE void root(const TreeJoint& j, Node& nd, double* qdd) {
    const Eigen::Map<const Vec6> tau_local(tau_root_);
    const Eigen::Map<const Mat3> R(nd.R);
    const Eigen::Map<const Vec3> p(nd.p);
    Vec6 force;  // the root's joint force in the world frame (oMi.act)
    force.head<3>().noalias() = R * tau_local.head<3>();
    force.tail<3>().noalias() = R * tau_local.tail<3>();
    force.tail<3>() += p.cross(force.head<3>());
    Vec6 accel = force - Eigen::Map<const Vec6>(nd.f);
    block_solve6(nd.Ia, accel.data());  // the root's spatial acceleration
    const Vec6 rel = accel - Eigen::Map<const Vec6>(a0);
    Eigen::Map<Vec6> out(qdd + j.idx_v);
    out.tail<3>().noalias() = R.transpose() * rel.tail<3>();
    out.head<3>().noalias() = R.transpose() * (rel.head<3>() - p.cross(rel.tail<3>()));
    Eigen::Map<Vec6>(nd.a) = accel;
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
