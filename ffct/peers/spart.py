"""SPART (``spartpy``, its Python port) as a peer: full-order control as a SPART user writes it.

SPART's robot is built from the URDF ffct loaded (SPART's own parser, after adding a
massless ``<inertial>`` to links that have none, which SPART requires and urdfdom
does not). One control step is SPART's pipeline: ``kinematics``,
``diff_kinematics``, ``velocities``, ``i_i`` and ``accelerations`` (compiled C), the
generalized inertia matrix from SPART's matrices (:func:`mcb` and :func:`gim`,
ports of SPART's ``MCB.m`` and ``GIM.m``, which SPARTpy does not ship), the bias
forces from ``inverse_dynamics`` at zero accelerations (as SPART's ``FD.m`` does),
the point Jacobians (:func:`jacob`, a port of ``Jacob.m``) and drifts from the link
twist rates, the generalized Jacobian ``J* = J_m - J_b H_0^-1 H_0m``, and
``inverse_dynamics`` for the torques.

Conventions (SPART's ``Kinematics.m``, ``Velocities.m``, ``ID.m`` and SPARTpy's
docstrings), against Pinocchio's (ffct's):

- Every SPART link frame sits at the link's centre of mass, turned by the URDF
  ``<inertial><origin rpy>``; the base link is id 0; links, joints and joint
  variables (``q_id``) are numbered depth-first from the base in URDF order.
  ffct's v order is Pinocchio's; both are mapped by joint name.
- ``R0`` rotates the base-link frame to the inertial frame (``R0_body2I``), ``r0`` is
  the base link's centre of mass; Pinocchio's ``q[:7]`` is the body link frame's
  origin and its quaternion (x, y, z, w), world from body.
- ``u0 = [omega; r0_dot]``: angular velocity in the base-link frame *first*, then the
  centre-of-mass velocity in the inertial frame; Pinocchio's ``v[:6] = [v; omega]``
  is the body twist in the body frame, linear first. Twists ``t = [omega; r_dot]``
  are inertial and angular first; ffct's task rows are LOCAL_WORLD_ALIGNED, linear
  first, so ffct row ``r`` is SPART row ``(r + 3) % 6``.
- Base generalized force ``tau0 = [n (base-link frame); f (inertial)]``; no gravity.

With ``R`` (world from body), ``c`` the base centre of mass and ``R_c`` its inertial
frame's rotation, both in the body frame (:meth:`SpartModel.state`)::

    R0 = R R_c,   r0 = p + R c,   u0 = T v_b,   T = [[0, R_c^T], [R, -R [c]x]]
    u0_dot = T v_b_dot + [0; R (omega x (v + omega x c))]

and generalized forces map back as ``f_pinocchio = T^T f_spart``.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffct.peers.base import (
    PeerModelError,
    PeerResult,
    PeerUnavailableError,
    check_same_robot,
    generalized_jacobian_solve,
    robot_urdf,
)
from ffct.robot import Robot
from ffct.tasks import EndpointTask, bind_tasks

__all__ = [
    "SpartFullOrderController",
    "SpartKinematics",
    "SpartModel",
    "SpartState",
    "gim",
    "jacob",
    "mcb",
    "spart_urdf",
]

_EYE3 = np.eye(3)


def _import_spartpy():  # noqa: ANN202 - the module, typed only when installed
    try:
        import SPARTpy
        from SPARTpy import SPARTpy as module
    except ImportError:
        raise PeerUnavailableError("spartpy") from None
    return SPARTpy, module


def spart_urdf() -> Path:
    """Path of SPART's bundled robot, ``SPARTpy/urdf/floating_7dof_manipulator.urdf``.

    Raises:
        PeerUnavailableError: ``spartpy`` is not installed.
    """
    spartpy, _ = _import_spartpy()
    return Path(spartpy.__file__).parent / "urdf" / "floating_7dof_manipulator.urdf"


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` for 3-vectors (``np.cross`` costs ~10 us a call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _shift(r: np.ndarray) -> np.ndarray:
    """SPART's twist-propagation block ``[[I, 0], [skew(r), I]]``."""
    b = np.eye(6)
    b[3:, :3] = _skew(r)
    return b


def _rotation_xyzw(quat: np.ndarray) -> np.ndarray:
    x, y, z, w = quat
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


# ------------------------------------------------------------------ SPART's MATLAB, ported


def mcb(i0: np.ndarray, im: np.ndarray, bij: np.ndarray, bi0: np.ndarray,
        spart_robot: object) -> tuple[np.ndarray, np.ndarray]:
    """SPART's ``MCB.m``: composite body matrices ``M0_tilde`` (6, 6), ``Mm_tilde`` (n, 6, 6)."""
    n = spart_robot.n_links_joints
    child, child_base = spart_robot.con_child, spart_robot.con_child_base
    mm = np.zeros((n, 6, 6))
    for i in range(n - 1, -1, -1):
        mm[i, :3, :3] = im[i]
        mm[i, 3:, 3:] = spart_robot.links[i].mass * _EYE3
        for j in np.flatnonzero(child[:, i]):
            mm[i] += bij[j, i].T @ mm[j] @ bij[j, i]
    m0 = np.zeros((6, 6))
    m0[:3, :3] = i0
    m0[3:, 3:] = spart_robot.base_link_mass * _EYE3
    for j in np.flatnonzero(child_base):
        m0 += bi0[j].T @ mm[j] @ bi0[j]
    return m0, mm


def gim(m0: np.ndarray, mm: np.ndarray, bij: np.ndarray, bi0: np.ndarray, p0: np.ndarray,
        pm: np.ndarray, spart_robot: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """SPART's ``GIM.m``: generalized inertia blocks ``H0`` (6, 6), ``H0m`` (6, n_q), ``Hm``.

    ``GIM.m``'s double loop ``Hm(i, j) = pm_i' Mm_i Bij pm_j`` (i >= j), vectorized:
    ``Bij`` is zero unless link j is link i or one of its ancestors, which have
    lower ids, so the full product is lower triangular.
    """
    moving = [i for i, jt in enumerate(spart_robot.joints) if jt.type != 0]
    order = np.argsort([spart_robot.joints[i].q_id for i in moving])
    moving = np.asarray(moving)[order]  # links of q_id 1..n_q
    row = np.einsum("ai,iab->ib", pm, mm)  # pm_i' Mm_i, (n, 6)
    low = np.einsum("ib,ijbc,cj->ij", row, bij, pm)[np.ix_(moving, moving)]
    hm = low + low.T - np.diag(np.diag(low))
    h0m = np.einsum("ib,ibc->ic", row[moving], bi0[moving]) @ p0
    return p0.T @ m0 @ p0, h0m.T, hm


def jacob(rp: np.ndarray, r0: np.ndarray, rl: np.ndarray, p0: np.ndarray, pm: np.ndarray,
          i: int, spart_robot: object) -> tuple[np.ndarray, np.ndarray]:
    """SPART's ``Jacob.m``: geometric Jacobian (J0 (6, 6), Jm (6, n_q)) of a point on link ``i``.

    ``i`` is SPART's 1-based link id (0: the base link). Rows are ``[omega; r_dot]``.
    """
    j0 = _shift(r0 - rp) @ p0
    jm = np.zeros((6, spart_robot.n_q))
    for j in range(i):
        jt = spart_robot.joints[j]
        if jt.type != 0 and spart_robot.con_branch[i - 1, j] == 1:
            jm[:, int(jt.q_id) - 1] = _shift(rl[:, j] - rp) @ pm[:, j]
    return j0, jm


# ------------------------------------------------------------------ ffct <-> SPART


@dataclass(frozen=True)
class SpartState:
    """An ffct state in SPART's inputs (see the module docstring for the mapping).

    Attributes:
        R0: Base-link frame to inertial frame rotation (3, 3).
        r0: Base-link centre of mass, inertial frame [m] (3,).
        qm: Joint variables in SPART's q_id order [rad or m] (n_q,).
        u0: ``[omega (base-link frame) [rad/s]; r0_dot (inertial) [m/s]]`` (6,).
        um: Joint rates in SPART's q_id order (n_q,).
    """

    R0: np.ndarray  # noqa: N815 - SPART's name
    r0: np.ndarray
    qm: np.ndarray
    u0: np.ndarray
    um: np.ndarray


@dataclass(frozen=True)
class SpartKinematics:
    """One pass of SPART's kinematics at a state (the outputs of its C functions)."""

    state: SpartState
    RL: np.ndarray  # noqa: N815 - SPART's name
    rL: np.ndarray  # noqa: N815
    Bij: np.ndarray  # noqa: N815
    Bi0: np.ndarray  # noqa: N815
    P0: np.ndarray  # noqa: N815
    pm: np.ndarray
    t0: np.ndarray
    tL: np.ndarray  # noqa: N815
    I0: np.ndarray  # noqa: N815
    Im: np.ndarray  # noqa: N815


def _with_inertials(path: Path, directory: str) -> Path:
    """``path``, or a copy in ``directory`` giving links without ``<inertial>`` a massless one."""
    tree = ET.parse(path)
    bare = [link for link in tree.getroot().iter("link") if link.find("inertial") is None]
    if not bare:
        return path
    for link in bare:
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "mass", value="0")
        ET.SubElement(inertial, "inertia", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0",
                      izz="0")
    out = Path(directory) / path.name
    tree.write(out)
    return out


class SpartModel:
    """ffct's robot as SPART's robot, with the state and force conversions.

    Args:
        robot: A free-flyer robot loaded from a URDF file, unchanged by ffct
            (no payloads, locked joints or scaled masses).
        urdf: The URDF to give SPART; default ``robot.source``.

    Raises:
        PeerUnavailableError: ``spartpy`` is not installed.
        PeerModelError: Another base kind, no URDF file, a URDF SPART rejects, or a
            SPART model with other joints or mass than ffct's.
    """

    def __init__(self, robot: Robot, urdf: str | os.PathLike[str] | None = None) -> None:
        spartpy, module = _import_spartpy()
        path = robot_urdf(robot, urdf, "SPART")
        with tempfile.TemporaryDirectory() as tmp:
            try:
                # SPARTpy.load_robot drops the name maps that its parser returns
                sp_robot, keys = module._parse_urdf(str(_with_inertials(path, tmp)))
            except (ValueError, KeyError, ET.ParseError) as exc:
                raise PeerModelError(f"SPART cannot read '{path}': {exc}") from None
        self.robot = robot
        self.urdf = path
        self.sp_robot = sp_robot
        self.n = n = sp_robot.n_links_joints
        self.n_q = sp_robot.n_q
        for jt in sp_robot.joints:
            if jt.parent_link not in (0, jt.child_link - 1):
                raise PeerModelError(
                    f"SPART's velocities propagate each link's twist from the base or from "
                    f"the link numbered before it; link {int(jt.child_link)} of '{path}' "
                    f"hangs from link {int(jt.parent_link)} (a branching arm)")
        # SPARTpy 1.1.3's compiled ID_C (and FD_C, which calls it for the bias) adds the
        # inertial wrenches of links 1..n_q only, not 1..n (its ID_C.m loops over
        # `n_active`), so every link numbered past n_q (a fixed end-effector, a second
        # arm's tip) drops out. Declaring n_q = n makes it add them all; the moving
        # joints' entries are the first n_q (q_id <= n_q), the rest stay zero.
        self.spart = spartpy.SPART(spartpy.RobotModel(
            sp_robot.name, n, n, sp_robot.joints, sp_robot.links, sp_robot.con_branch,
            sp_robot.con_child, sp_robot.con_child_base, sp_robot.base_link_mass,
            sp_robot.base_link_inertia))
        total = sp_robot.base_link_mass + sum(link.mass for link in sp_robot.links)
        check_same_robot(robot, "SPART", total, set(keys["q_id"]))
        model = robot.model
        by_q = sorted(keys["q_id"], key=keys["q_id"].get)
        ids = [model.getJointId(name) for name in by_q]
        self.q_index = np.array([model.idx_qs[j] for j in ids])
        self.v_index = np.array([model.idx_vs[j] for j in ids])
        # Pinocchio's continuous joint has q = (cos, sin); SPART's, one angle
        self.continuous = np.array([model.nqs[j] == 2 for j in ids])
        self.tau_index = self.v_index - robot.body_nv
        self.link_id: dict[str, int] = dict(keys["link_id"])
        self.joint_link = {name: int(sp_robot.joints[jid - 1].child_link)
                           for name, jid in keys["joint_id"].items()}
        base = [name for name, lid in self.link_id.items() if lid == 0][0]
        origin = ET.parse(path).getroot().find(f"link[@name='{base}']/inertial/origin")
        t_c = module._get_transform_from_origin(origin)  # identity without <origin>
        self.base_rotation = t_c[:3, :3].copy()  # R_c: base inertial frame in the body frame
        self.base_com = t_c[:3, 3].copy()  # c: base centre of mass in the body frame [m]

    # -------------------------------------------------------------- conversions
    def state(self, q: np.ndarray, v: np.ndarray) -> SpartState:
        """The state (q, v) of ffct as SPART's (R0, r0, qm, u0, um)."""
        rot = _rotation_xyzw(q[3:7])
        c, omega = self.base_com, v[3:6]
        qm = q[self.q_index]
        if self.continuous.any():
            k = self.q_index[self.continuous]
            qm[self.continuous] = np.arctan2(q[k + 1], q[k])
        return SpartState(rot @ self.base_rotation, q[:3] + rot @ c, qm,
                          np.concatenate([self.base_rotation.T @ omega,
                                          rot @ (v[:3] + _cross(omega, c))]),
                          v[self.v_index])

    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """``T`` (nv, nv) with ``[u0; um] = T v``: the base block and the joint permutation."""
        rot = _rotation_xyzw(q[3:7])
        nv = self.robot.nv
        t = np.zeros((nv, nv))
        t[:3, 3:6] = self.base_rotation.T
        t[3:6, :3] = rot
        t[3:6, 3:6] = -rot @ _skew(self.base_com)
        t[6 + np.arange(self.n_q), self.v_index] = 1.0
        return t

    def acceleration_offset(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``T-dot v`` (nv,): ``[u0dot; umdot] = T qdd + T-dot v``."""
        omega = v[3:6]
        out = np.zeros(self.robot.nv)
        out[3:6] = _rotation_xyzw(q[3:7]) @ _cross(omega, v[:3] + _cross(omega, self.base_com))
        return out

    def point(self, frame: str) -> tuple[int, np.ndarray]:
        """SPART link id of ffct frame ``frame`` and its origin in that link's frame [m].

        Raises:
            PeerModelError: ``frame`` is neither a link nor a joint of the URDF.
        """
        if frame in self.link_id:
            lid = self.link_id[frame]
        elif frame in self.joint_link:  # a joint frame is its child link's frame
            lid = self.joint_link[frame]
        else:
            raise PeerModelError(f"frame '{frame}' is no link or joint of '{self.urdf}'; "
                                 f"links are: {', '.join(sorted(self.link_id))}")
        if lid == 0:
            return 0, -self.base_rotation.T @ self.base_com
        t_link = self.sp_robot.links[lid - 1].T  # the link's CoM frame in its URDF frame
        return lid, -t_link[:3, :3].T @ t_link[:3, 3]

    # -------------------------------------------------------------- SPART's kernels
    def kinematics(self, s: SpartState) -> SpartKinematics:
        """SPART's kinematics, differential kinematics, velocities and inertias at ``s``."""
        sp = self.spart
        _, rl_rot, _, rl, e, g = sp.kinematics(s.R0, s.r0, s.qm)
        bij, bi0, p0, pm = sp.diff_kinematics(s.R0, s.r0, rl, e, g)
        t0, tl = sp.velocities(bij, bi0, p0, pm, s.u0, s.um)
        i0, im = sp.i_i(s.R0, rl_rot)
        return SpartKinematics(s, rl_rot, rl, bij, bi0, p0, pm, t0, tl, i0, im)

    def accelerations(self, k: SpartKinematics, u0dot: np.ndarray, umdot: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
        """SPART's twist rates ``t0dot`` (6,), ``tLdot`` (6, n) at the given accelerations."""
        return self.spart.accelerations(k.t0, k.tL, k.P0, k.pm, k.Bi0, k.Bij, k.state.u0,
                                        k.state.um, u0dot, umdot)

    def inverse_dynamics(self, k: SpartKinematics, t0dot: np.ndarray, tldot: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
        """SPART's inverse dynamics without external wrenches: ``tau0`` (6,), ``taum`` (n_q,)."""
        tau0, taum = self.spart.inverse_dynamics(np.zeros(6), np.zeros((6, self.n)), k.t0,
                                                 k.tL, t0dot, tldot, k.P0, k.pm, k.I0, k.Im,
                                                 k.Bij, k.Bi0)
        return tau0, taum[:self.n_q]

    def forward_dynamics(self, k: SpartKinematics, tau0: np.ndarray, taum: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
        """SPART's forward dynamics without external wrenches: ``u0dot``, ``umdot``."""
        padded = np.zeros(self.n)  # sized for the declared n_q = n (see __init__)
        padded[:self.n_q] = taum
        u0dot, umdot = self.spart.forward_dynamics(tau0, padded, np.zeros(6),
                                                   np.zeros((6, self.n)), k.t0, k.tL, k.P0,
                                                   k.pm, k.I0, k.Im, k.Bij, k.Bi0,
                                                   k.state.u0, k.state.um)
        return u0dot, umdot[:self.n_q]

    def mass_matrix(self, k: SpartKinematics) -> np.ndarray:
        """SPART's generalized inertia ``H = [[H0, H0m], [H0m^T, Hm]]`` (6 + n_q square)."""
        m0, mm = mcb(k.I0, k.Im, k.Bij, k.Bi0, self.sp_robot)
        h0, h0m, hm = gim(m0, mm, k.Bij, k.Bi0, k.P0, k.pm, self.sp_robot)
        return np.block([[h0, h0m], [h0m.T, hm]])

    def point_motion(self, k: SpartKinematics, lid: int, offset: np.ndarray,
                     t0dot: np.ndarray, tldot: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and twist rate ``[omega_dot; r_ddot]`` (6,) of a point of link ``lid``."""
        if lid == 0:
            rot, r, tw, twd = k.state.R0, k.state.r0, k.t0, t0dot
        else:
            rot, r, tw, twd = k.RL[:, 3 * lid - 3:3 * lid], k.rL[:, lid - 1], \
                k.tL[:, lid - 1], tldot[:, lid - 1]
        d = rot @ offset
        w = tw[:3]
        acc = twd[3:] + _cross(twd[:3], d) + _cross(w, _cross(w, d))
        return r + d, np.concatenate([twd[:3], acc])


class SpartFullOrderController:
    """ffct's full-order controller on SPART's kernels (optional extra ``peers``).

    Same semantics as :class:`~ffct.controllers.FullOrderController` with the
    default posture: no body wrench (zero momentum rate), the desired endpoint
    accelerations, and for a redundant task set the joint accelerations closest to
    ``-kv`` times the joint rates. Each :meth:`compute` converts ffct's state
    (:meth:`SpartModel.state`, part of the step) and runs SPART's pipeline (module
    docstring).

    Args:
        robot: A free-flyer robot loaded from a URDF (see :class:`SpartModel`).
        tasks: Endpoint tasks; ``desired_accel`` stacks their LOCAL_WORLD_ALIGNED rows.
        urdf: The URDF to give SPART; default ``robot.source``.
        kv: Joint velocity damping of the redundancy resolution [1/s].

    Raises:
        PeerUnavailableError, PeerModelError: See :class:`SpartModel`; also a task
            frame SPART has no link for, or more task rows than joints.
    """

    name = "spartpy"

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask, *,
                 urdf: str | os.PathLike[str] | None = None, kv: float = 2.0) -> None:
        self.model = SpartModel(robot, urdf)
        self.robot = robot
        bound = bind_tasks(robot, tasks)
        self.task_dim = sum(t.dim for t in bound)
        if self.task_dim > self.model.n_q:
            raise PeerModelError(f"SPART full-order: {self.task_dim} task rows for "
                                 f"{self.model.n_q} joints")
        # ffct's LWA rows (linear first) are SPART's twist rows (angular first) + 3 mod 6
        self._points = [(*self.model.point(t.task.frame),
                         np.array([(r + 3) % 6 for r in t.rows])) for t in bound]
        self.kv = float(kv)

    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray) -> PeerResult:
        """One control step: ffct's (q, v) and task accelerations to joint torques."""
        m = self.model
        k = m.kinematics(m.state(q, v))
        h = m.mass_matrix(k)
        zero0, zerom = np.zeros(6), np.zeros(m.n_q)
        t0dot, tldot = m.accelerations(k, zero0, zerom)  # twist rates at zero acceleration
        c0, _ = m.inverse_dynamics(k, t0dot, tldot)  # bias forces (body rows)
        j0, jm, drift = [], [], []
        for lid, offset, rows in self._points:
            rp, acc = m.point_motion(k, lid, offset, t0dot, tldot)
            a, b = jacob(rp, k.state.r0, k.rL, k.P0, k.pm, lid, m.sp_robot)
            j0.append(a[rows])
            jm.append(b[rows])
            drift.append(acc[rows])
        u0dot, umdot = generalized_jacobian_solve(
            h[:6, :6], h[:6, 6:], c0, np.vstack(j0), np.vstack(jm),
            desired_accel - np.concatenate(drift), -self.kv * k.state.um)
        tau0, taum = m.inverse_dynamics(k, *m.accelerations(k, u0dot, umdot))
        tau = np.empty(m.n_q)
        tau[m.tau_index] = taum
        return PeerResult(tau, np.concatenate([u0dot, umdot]), tau0)
