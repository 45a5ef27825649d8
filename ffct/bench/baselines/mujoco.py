"""The full-order baseline on MuJoCo's kernels (optional extra ``mujoco``).

The same robot loaded into MuJoCo (:func:`mujoco_model`: free joint or
slide-slide-hinge root, zero gravity, no contacts, one site per task frame),
MuJoCo's kernels for the mass matrix (``mj_crb``, ``mj_fullM``), bias forces
(``mj_rne``), site Jacobians (``mj_jacSite``, ``mj_jacDot``) and inverse dynamics
(``mj_inverse``), and the paper's augmented system (body rows of the equations of
motion stacked on the task rows) solved with numpy. MuJoCo's free joint uses
world-frame linear and body-frame angular velocity, so its body accelerations differ
from Pinocchio's by coordinates; the joint torques are the same physical quantity
and are compared.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from ffct.bench.baselines.base import BaselineResult, free_floating
from ffct.errors import ConfigurationError, FfctError, TaskError
from ffct.robot import Robot
from ffct.tasks import EndpointTask, bind_tasks

__all__ = ["MujocoFullOrderBaseline", "MujocoUnavailableError", "available", "mujoco_model",
           "mujoco_state"]


class MujocoUnavailableError(FfctError, ImportError):
    """The optional MuJoCo baseline needs the ``mujoco`` package (extra ``mujoco``)."""

    def __init__(self) -> None:
        super().__init__("the MuJoCo baseline needs the 'mujoco' package: "
                         "pip install 'ffct[mujoco]'")


def available() -> bool:
    """Whether the optional MuJoCo baseline can run."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


def _import_mujoco():  # noqa: ANN202 - the module, typed only when installed
    try:
        import mujoco
    except ImportError:
        raise MujocoUnavailableError() from None
    return mujoco


def _xyz(x: np.ndarray) -> str:
    return " ".join(f"{float(c):.17g}" for c in x)


def _quat_wxyz(rot: np.ndarray) -> str:
    quat = pin.Quaternion(rot)
    return _xyz(np.array([quat.w, quat.x, quat.y, quat.z]))


def _axis(joint: pin.JointModel) -> np.ndarray:
    name = joint.shortname()
    if name.startswith("JointModelRevoluteUnaligned"):
        return np.asarray(joint.axis, dtype=float)
    for letter, axis in zip("XYZ", np.eye(3), strict=True):
        if name == f"JointModelR{letter}":
            return axis
    raise TaskError(f"the MuJoCo baseline handles revolute arm joints only, got {name}")


def mujoco_model(robot: Robot, frames: Sequence[str] = ()) -> tuple[object, dict[str, int]]:
    """The robot as a MuJoCo model: same bodies, inertias and joints, zero gravity.

    One MuJoCo body per Pinocchio joint (Pinocchio has already merged the links fixed
    to it), its inertial about the same centre of mass, the root a free joint
    (free-flyer) or slide x, slide y and hinge z (planar), and a site at every frame
    in ``frames``. Contacts are disabled.

    Args:
        robot: A free-floating robot with revolute arm joints.
        frames: Frame names that get a site (the task frames).

    Returns:
        The ``mujoco.MjModel`` and the site id of each frame.

    Raises:
        MujocoUnavailableError: ``mujoco`` is not installed.
        BaseKindError: A fixed-base robot.
        TaskError: A joint type other than revolute.
    """
    mujoco = _import_mujoco()
    free_floating(robot, "MuJoCo")
    model = robot.model
    sites: dict[int, list[str]] = {}
    for name in frames:
        fid = robot.frame_id(name)
        f = model.frames[fid]
        sites.setdefault(f.parentJoint, []).append(
            f'<site name="{name}" pos="{_xyz(f.placement.translation)}" '
            f'quat="{_quat_wxyz(f.placement.rotation)}"/>')
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(model.parents[j], []).append(j)

    def body(j: int, indent: str) -> str:
        placement = model.jointPlacements[j]
        inertia = model.inertias[j]
        i3 = inertia.inertia
        lines = [f'{indent}<body name="{model.names[j]}" pos="{_xyz(placement.translation)}" '
                 f'quat="{_quat_wxyz(placement.rotation)}">']
        if j == robot.body_joint_id:
            if robot.base == "free-flyer":
                lines.append(f"{indent}  <freejoint/>")
            else:
                lines += [f'{indent}  <joint name="root_x" type="slide" axis="1 0 0"/>',
                          f'{indent}  <joint name="root_y" type="slide" axis="0 1 0"/>',
                          f'{indent}  <joint name="root_theta" type="hinge" axis="0 0 1"/>']
        else:
            lines.append(f'{indent}  <joint name="{model.names[j]}" type="hinge" '
                         f'axis="{_xyz(_axis(model.joints[j]))}"/>')
        full = np.array([i3[0, 0], i3[1, 1], i3[2, 2], i3[0, 1], i3[0, 2], i3[1, 2]])
        lines.append(f'{indent}  <inertial pos="{_xyz(inertia.lever)}" '
                     f'mass="{inertia.mass:.17g}" fullinertia="{_xyz(full)}"/>')
        lines += [indent + "  " + s for s in sites.get(j, [])]
        lines += [body(c, indent + "  ") for c in children.get(j, [])]
        lines.append(f"{indent}</body>")
        return "\n".join(lines)

    xml = (f'<mujoco model="{robot.name}">\n'
           '  <compiler angle="radian" inertiafromgeom="false" balanceinertia="false"/>\n'
           '  <option gravity="0 0 0"><flag contact="disable" gravity="disable"/></option>\n'
           "  <worldbody>\n" + body(robot.body_joint_id, "    ") + "\n  </worldbody>\n"
           "</mujoco>\n")
    mj = mujoco.MjModel.from_xml_string(xml)
    ids = {name: mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, name) for name in frames}
    return mj, ids


def mujoco_state(robot: Robot, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's (q, v) as MuJoCo's (qpos, qvel) for a :func:`mujoco_model` model.

    Free-flyer: quaternion (x, y, z, w) to (w, x, y, z) and body-frame linear velocity
    to world frame (MuJoCo's free joint); planar: (x, y, cos, sin) to (x, y, theta)
    and body-frame (vx, vy) to world frame. Arm coordinates are unchanged.

    Raises:
        ConfigurationError: Wrong sizes.
    """
    q = robot.check_q(q)
    v = robot.check_v(v)
    nb = robot.body_nv
    if robot.base == "free-flyer":
        quat = q[3:7]
        rot = pin.Quaternion(quat[3], quat[0], quat[1], quat[2]).toRotationMatrix()
        qpos = np.concatenate([q[:3], [quat[3], *quat[:3]], q[7:]])
        qvel = np.concatenate([rot @ v[:3], v[3:6], v[nb:]])
    else:
        c, s = q[2], q[3]
        rot2 = np.array([[c, -s], [s, c]])
        qpos = np.concatenate([q[:2], [np.arctan2(s, c)], q[4:]])
        qvel = np.concatenate([rot2 @ v[:2], v[2:3], v[nb:]])
    return qpos, qvel


class MujocoFullOrderBaseline:
    """A full-order controller on MuJoCo's kernels (optional extra ``mujoco``).

    Per step: ``mj_kinematics``, ``mj_comPos``, ``mj_crb`` and ``mj_fullM`` (mass
    matrix), ``mj_comVel`` and ``mj_rne`` (bias), ``mj_jacSite`` and ``mj_jacDot``
    per task, the augmented system ``[M_b; J] qacc = [-c_b; a_des - J-dot qvel]``
    solved with numpy (KKT with the posture objective when redundant), and
    ``mj_inverse`` for the torques. Takes Pinocchio's (q, v) and converts them with
    :func:`mujoco_state` (that conversion is inside the timed step).

    Args:
        robot: A free-floating robot with revolute arm joints.
        tasks: Endpoint tasks.
        kv: Joint velocity damping of the posture objective [1/s].

    Raises:
        MujocoUnavailableError: ``mujoco`` is not installed.
        BaseKindError, TaskError: As :func:`mujoco_model`, or too many task rows.
    """

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask,
                 kv: float = 2.0) -> None:
        self._mj = _import_mujoco()
        self.robot = robot
        self.tasks = bind_tasks(robot, tasks)
        self.model, ids = mujoco_model(robot, [t.task.frame for t in self.tasks])
        self.data = self._mj.MjData(self.model)
        self.nb = robot.body_nv
        self.nv = robot.nv
        self.task_dim = sum(t.dim for t in self.tasks)
        if self.task_dim > self.nv - self.nb:
            raise TaskError(f"MuJoCo full-order: {self.task_dim} task rows for "
                            f"{self.nv - self.nb} joint columns")
        if self.model.nv != self.nv:
            raise ConfigurationError("mujoco model", f"nv {self.model.nv} != {self.nv}")
        self._sites = [(ids[t.task.frame], np.asarray(t.rows)) for t in self.tasks]
        self._bodies = [int(self.model.site_bodyid[s]) for s, _ in self._sites]
        self.kv = float(kv)
        self._mass = np.zeros((self.nv, self.nv))
        self._bias = np.zeros(self.nv)
        self._jac = np.zeros((6, self.nv))
        self._djac = np.zeros((6, self.nv))

    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray) -> BaselineResult:
        """One control step (zero body force, desired task accelerations)."""
        a, b = self.rows(q, v, desired_accel)
        d = self.data
        d.qacc[:] = self.solve(a, b)
        self._mj.mj_inverse(self.model, d)
        return BaselineResult(d.qfrc_inverse[self.nb:].copy(), d.qacc.copy())

    def rows(self, q: np.ndarray, v: np.ndarray,
             desired_accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The MuJoCo calls: ``[M_b; J]`` and ``[-c_b; a_des - J-dot qvel]``."""
        mj, m, d, nb = self._mj, self.model, self.data, self.nb
        d.qpos[:], d.qvel[:] = mujoco_state(self.robot, q, v)
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_crb(m, d)
        mj.mj_fullM(m, d, self._mass)
        mj.mj_comVel(m, d)
        mj.mj_rne(m, d, 0, self._bias)
        rows, rhs = [self._mass[:nb]], [-self._bias[:nb]]  # body rows: M_b qacc + c_b = 0
        jac, djac, offset = self._jac, self._djac, 0
        for (site, sel), body in zip(self._sites, self._bodies, strict=True):
            mj.mj_jacSite(m, d, jac[:3], jac[3:], site)
            mj.mj_jacDot(m, d, djac[:3], djac[3:], d.site_xpos[site], body)
            rows.append(jac[sel])
            rhs.append(desired_accel[offset: offset + sel.size] - djac[sel] @ d.qvel)
            offset += sel.size
        return np.vstack(rows), np.concatenate(rhs)

    def solve(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The Jacobian-solve stage: the augmented system, KKT when redundant."""
        if a.shape[0] == a.shape[1]:
            return np.linalg.solve(a, b)  # the paper's augmented solve, Eq. (8)
        nb, n, k = self.nb, self.nv, a.shape[0]  # closest to the posture acceleration
        kkt = np.zeros((n + k, n + k))
        kkt[nb:n, nb:n] = np.eye(n - nb)
        kkt[:n, n:] = a.T
        kkt[n:, :n] = a
        x0 = np.concatenate([np.zeros(nb), -self.kv * self.data.qvel[nb:]])
        return np.linalg.solve(kkt, np.concatenate([x0, b]))[:n]

    def stage(self, q: np.ndarray, v: np.ndarray,
              desired_accel: np.ndarray) -> Callable[[], np.ndarray]:
        """The Jacobian-solve stage alone, on the augmented system built once."""
        rows = self.rows(q, v, desired_accel)
        return lambda: self.solve(*rows)

    def floor(self, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
        """A callable making exactly the MuJoCo calls of :meth:`compute` (at its last state)."""
        mj, m, d = self._mj, self.model, self.data
        mass, bias = np.zeros((m.nv, m.nv)), np.zeros(m.nv)
        jac, djac = np.zeros((6, m.nv)), np.zeros((6, m.nv))
        sites = [(s, int(m.site_bodyid[s])) for s, _ in self._sites]

        def floor() -> None:
            mj.mj_kinematics(m, d)
            mj.mj_comPos(m, d)
            mj.mj_crb(m, d)
            mj.mj_fullM(m, d, mass)
            mj.mj_comVel(m, d)
            mj.mj_rne(m, d, 0, bias)
            for site, body in sites:
                mj.mj_jacSite(m, d, jac[:3], jac[3:], site)
                mj.mj_jacDot(m, d, djac[:3], djac[3:], d.site_xpos[site], body)
            mj.mj_inverse(m, d)

        return floor
