"""A robot compiled into MuJoCo, and the one map between MuJoCo's state and Pinocchio's.

:func:`compile_robot` builds the ``mujoco.MjModel`` of a :class:`~ffct.robot.Robot`:

- **from its file** when it has one: a URDF goes through MuJoCo's own URDF importer
  (the description ffct checked and repaired, so without visuals, collisions and
  ``package://`` meshes; ``<compiler fusestatic="false">`` so that the root link is not
  fused into the world), an MJCF through MuJoCo's parser;
- **from its Pinocchio model** otherwise (a robot composed in Python, a payload
  attached, scaled masses): one MuJoCo body per Pinocchio joint, its inertial the
  joint's.

Then, with MuJoCo's model editor (``mujoco.MjSpec``): a free joint on the root body
(slide x, slide y and hinge z for a planar robot), the joints ffct locked (grippers)
removed with the body turned to the locked value, links without joints fused into
their parents (``fusestatic``, as Pinocchio merges them), no joint damping, friction
loss, springs or limits (Pinocchio's ``aba`` has none: ffct's imperfections add
springs and friction themselves), the armature Pinocchio's model has, no actuators,
tendons or equality constraints (Pinocchio does not read them), no contacts, the
robot's gravity (zero unless it was loaded with gravity), MuJoCo's RK4 integrator.

The result is checked when it is built (:func:`compare_models`): total mass, each
body's mass, the mass matrix at a random state (mapped by :class:`StateMap`) and
the placement of every joint must equal Pinocchio's to :data:`MODEL_RTOL`, else
:class:`~ffct.errors.MujocoModelError`. A massless moving link, which MuJoCo refuses
(mass and inertia below ``mjMINVAL`` = 1e-15), gets :data:`MIN_INERTIAL` with a note.

**State conventions.** MuJoCo's free joint is ``qpos = [p_world, quat (w, x, y, z)]``,
``qvel = [v_world, omega_body]``; Pinocchio's free-flyer is ``q = [p, quat (x, y, z,
w)]``, ``v = [v_local, omega_local]`` at the root joint frame. A planar root is
``qpos = (x, y, theta)``, ``qvel = (x-dot, y-dot, theta-dot)`` in MuJoCo and ``q = (x,
y, cos theta, sin theta)``, ``v = (v_local, omega)`` in Pinocchio. Hinge and slide
joints map by name, a continuous joint's angle to Pinocchio's (cos, sin).
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError, MissingExtraError, MujocoModelError
from ffct.robot import Robot

__all__ = ["MIN_INERTIAL", "MODEL_RTOL", "ModelComparison", "MujocoRobot", "StateMap",
           "compare_models", "compile_robot", "import_mujoco", "joint_bodies", "model_source",
           "random_state", "robot_mjcf", "root_dof"]

#: Relative agreement of masses, mass matrix and placements required of a compiled model.
MODEL_RTOL = 1e-9
#: Mass [kg] and principal inertia [kg m^2] given to a massless moving link (MuJoCo
#: refuses bodies with dofs and no mass); negligible next to any real link.
MIN_INERTIAL = 1e-10
#: Where a model can come from (:func:`compile_robot`).
SOURCES = ("auto", "file", "pinocchio")

#: What a URDF link named "world" is called in MuJoCo (its own world body is "world").
_WORLD_LINK = "world_link"


def import_mujoco(feature: str = "the MuJoCo plant") -> ModuleType:
    """The ``mujoco`` module.

    Raises:
        MissingExtraError: It is not installed (``pip install 'ffct[mujoco]'``).
    """
    try:
        import mujoco
    except ImportError:
        raise MissingExtraError(feature, "mujoco", "mujoco") from None
    return mujoco


# ---------------------------------------------------------------------- the state map
@dataclass(frozen=True)
class _Joint:
    """One arm joint in both models: Pinocchio's q, v indices and MuJoCo's."""

    name: str
    q: int          # Pinocchio idx_q
    v: int          # Pinocchio idx_v
    unbounded: bool  # Pinocchio stores (cos, sin)
    qpos: int       # MuJoCo qposadr
    dof: int        # MuJoCo dofadr


class StateMap:
    """MuJoCo's ``(qpos, qvel)`` and Pinocchio's ``(q, v)`` of one robot, both ways.

    Built from joint names: every Pinocchio joint but the root has a MuJoCo joint of
    the same name (hinge or slide), and MuJoCo has no other joint. The root body's
    joints (a free joint, or slide x, slide y, hinge z) stand for Pinocchio's root
    joint, whose placement in the world (``model.jointPlacements[1]``, the identity
    for a URDF) is composed in.

    Args:
        robot: The Pinocchio side.
        model: The ``mujoco.MjModel`` (from :func:`compile_robot`, or a user's).
        root_dofs: MuJoCo dof address of the root joint(s) (0 for the first body).
        others: Allow MuJoCo joints that are not the robot's (other bodies of a user's
            scene); their entries are left alone by :meth:`to_mujoco` given ``out``.

    Raises:
        MujocoModelError: A joint missing on either side, or joints of other kinds.
    """

    def __init__(self, robot: Robot, model: object, root_dofs: int = 0,
                 others: bool = False) -> None:
        mujoco = import_mujoco()
        pm = robot.model
        self.robot = robot
        self.base = robot.base
        self.nb = robot.body_nv
        self.nq, self.nv = pm.nq, pm.nv
        self.mj_nq, self.mj_nv = int(model.nq), int(model.nv)  # type: ignore[attr-defined]
        self.root_qpos = root_dofs if self.base == "fixed" else int(
            model.jnt_qposadr[model.dof_jntid[root_dofs]])  # type: ignore[attr-defined]
        self.root_dof = root_dofs
        self._root_placement = (pm.jointPlacements[1] if self.base != "fixed"
                                else pin.SE3.Identity())
        self._root_identity = self._root_placement.isIdentity(1e-15)
        joints, used = [], set()
        body = robot.body_joint_id
        for j in range(body + 1, pm.njoints):
            name = pm.names[j]
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise MujocoModelError(robot.name, f"joint '{name}' of the Pinocchio model has "
                                       "no MuJoCo joint of that name")
            if pm.nvs[j] != 1 or int(model.jnt_type[jid]) not in (  # type: ignore[attr-defined]
                    int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
                raise MujocoModelError(robot.name, f"joint '{name}' ({pm.joints[j].shortname()})"
                                       ": only revolute, continuous and prismatic arm joints "
                                       "map to MuJoCo")
            joints.append(_Joint(name, int(pm.idx_qs[j]), int(pm.idx_vs[j]), pm.nqs[j] == 2,
                                 int(model.jnt_qposadr[jid]),  # type: ignore[attr-defined]
                                 int(model.jnt_dofadr[jid])))  # type: ignore[attr-defined]
            used.add(jid)
        root_joints = {int(model.dof_jntid[d]) for d in  # type: ignore[attr-defined]
                       range(root_dofs, root_dofs + self.nb)}
        extra = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
                 for j in range(int(model.njnt))  # type: ignore[attr-defined]
                 if j not in used and j not in root_joints]
        if not others and (extra or self.mj_nv != self.nv):
            raise MujocoModelError(robot.name, f"MuJoCo joints without a Pinocchio joint: "
                                   f"{', '.join(extra) or '(none)'} (nv {self.mj_nv}, "
                                   f"Pinocchio's {self.nv})")
        self.joints = tuple(joints)
        self.robot_dofs = np.array(sorted({*range(root_dofs, root_dofs + self.nb),
                                           *(jt.dof for jt in joints)}), dtype=np.intp)
        self._pq = np.array([jt.q for jt in joints if not jt.unbounded], dtype=np.intp)
        self._mq = np.array([jt.qpos for jt in joints if not jt.unbounded], dtype=np.intp)
        self._uq = np.array([jt.q for jt in joints if jt.unbounded], dtype=np.intp)
        self._umq = np.array([jt.qpos for jt in joints if jt.unbounded], dtype=np.intp)
        self.pin_v = np.array([jt.v for jt in joints], dtype=np.intp)
        self.mj_dof = np.array([jt.dof for jt in joints], dtype=np.intp)

    # -- the one conversion each way -------------------------------------------------
    def to_pinocchio(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio's ``(q, v)`` of MuJoCo's ``(qpos, qvel)`` (module docstring).

        Args:
            qpos: MuJoCo positions (``model.nq``,).
            qvel: MuJoCo velocities (``model.nv``,).
        """
        q, v = np.empty(self.nq), np.empty(self.nv)
        r, d = self.root_qpos, self.root_dof
        if self.base == "free-flyer":
            w, x, y, z = qpos[r + 3: r + 7]
            rot = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
            placement = pin.SE3(rot, np.array(qpos[r: r + 3], dtype=float))
            omega = np.array(qvel[d + 3: d + 6], dtype=float)
            if not self._root_identity:  # the root joint frame is placed in the world
                placement = self._root_placement.actInv(placement)
            q[:7] = pin.SE3ToXYZQUAT(placement)
            v[:3] = rot.T @ qvel[d: d + 3]  # world -> body axes
            v[3:6] = omega
        elif self.base == "planar":
            theta = float(qpos[r + 2])
            c, s = math.cos(theta), math.sin(theta)
            q[:4] = qpos[r], qpos[r + 1], c, s
            xd, yd = qvel[d], qvel[d + 1]
            v[:3] = c * xd + s * yd, -s * xd + c * yd, qvel[d + 2]
        q[self._pq] = qpos[self._mq]
        angles = qpos[self._umq]
        q[self._uq] = np.cos(angles)
        q[self._uq + 1] = np.sin(angles)
        v[self.pin_v] = qvel[self.mj_dof]
        return q, v

    def to_mujoco(self, q: np.ndarray, v: np.ndarray,
                  out: tuple[np.ndarray, np.ndarray] | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's ``(qpos, qvel)`` of Pinocchio's ``(q, v)``: the inverse of :meth:`to_pinocchio`.

        Args:
            q: Pinocchio configuration (nq,).
            v: Pinocchio velocity (nv,).
            out: Arrays to fill (``data.qpos``, ``data.qvel``); default new ones
                (MuJoCo entries that are not the robot's are then zero).
        """
        qpos, qvel = out if out is not None else (np.zeros(self.mj_nq), np.zeros(self.mj_nv))
        r, d = self.root_qpos, self.root_dof
        if self.base == "free-flyer":
            placement = pin.XYZQUATToSE3(q[:7])
            if not self._root_identity:
                placement = self._root_placement * placement
            quat = pin.Quaternion(placement.rotation)
            qpos[r: r + 3] = placement.translation
            qpos[r + 3: r + 7] = quat.w, quat.x, quat.y, quat.z
            qvel[d: d + 3] = placement.rotation @ v[:3]
            qvel[d + 3: d + 6] = v[3:6]
        elif self.base == "planar":
            c, s = q[2], q[3]
            qpos[r: r + 3] = q[0], q[1], math.atan2(s, c)
            qvel[d: d + 3] = c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]
        qpos[self._mq] = q[self._pq]
        qpos[self._umq] = np.arctan2(q[self._uq + 1], q[self._uq])
        qvel[self.mj_dof] = v[self.pin_v]
        return qpos, qvel

    def acceleration_to_pinocchio(self, q: np.ndarray, v: np.ndarray,
                                  qacc: np.ndarray) -> np.ndarray:
        """Pinocchio's acceleration (nv,) of MuJoCo's ``qacc`` at the state ``(q, v)``.

        MuJoCo's free-joint linear velocity is in world axes, Pinocchio's in body
        axes: ``qvel_lin = R v_lin``, so ``v-dot_lin = R^T qacc_lin - omega x v_lin``.
        """
        a = np.empty(self.nv)
        d = self.root_dof
        if self.base == "free-flyer":
            rot = self._rotation(q)
            a[:3] = rot.T @ qacc[d: d + 3] - np.cross(v[3:6], v[:3])
            a[3:6] = qacc[d + 3: d + 6]
        elif self.base == "planar":
            c, s = q[2], q[3]
            ax, ay = qacc[d], qacc[d + 1]
            a[:3] = (c * ax + s * ay + v[2] * v[1], -s * ax + c * ay - v[2] * v[0],
                     qacc[d + 2])
        a[self.pin_v] = qacc[self.mj_dof]
        return a

    def _rotation(self, q: np.ndarray) -> np.ndarray:
        """World rotation of the root body at Pinocchio's ``q`` (free-flyer)."""
        rot = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().toRotationMatrix()
        return rot if self._root_identity else self._root_placement.rotation @ rot

    def velocity_matrix(self, q: np.ndarray) -> np.ndarray:
        """``T`` with ``qvel = T v`` at ``q`` (robot columns; other MuJoCo rows zero)."""
        t = np.zeros((self.mj_nv, self.nv))
        d = self.root_dof
        if self.base == "free-flyer":
            t[d: d + 3, :3] = self._rotation(q)
            t[d + 3: d + 6, 3:6] = np.eye(3)
        elif self.base == "planar":
            c, s = q[2], q[3]
            t[d: d + 3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        t[self.mj_dof, self.pin_v] = 1.0
        return t

    def generalized_force(self, q: np.ndarray, tau: np.ndarray,
                          body_wrench: np.ndarray | None = None,
                          out: np.ndarray | None = None) -> np.ndarray:
        """MuJoCo's ``qfrc_applied`` for joint torques and a body wrench (dual of ``T``).

        Args:
            q: Pinocchio configuration (the body's orientation turns a body-frame force
                into MuJoCo's world-frame free-joint force).
            tau: Joint torques (n_joints,), Pinocchio's v order.
            body_wrench: Body wrench, body frame, linear then angular, (6,); (3,)
                (fx, fy, mz) for a planar body.
            out: Array to fill (``data.qfrc_applied``); default a new one.
        """
        qfrc = out if out is not None else np.zeros(self.mj_nv)
        qfrc[self.mj_dof] = tau[self.pin_v - self.nb]  # other bodies' entries left alone
        if self.nb:
            d = self.root_dof
            if body_wrench is None:
                qfrc[d: d + self.nb] = 0.0
            elif self.base == "free-flyer":
                qfrc[d: d + 3] = self._rotation(q) @ body_wrench[:3]
                qfrc[d + 3: d + 6] = body_wrench[3:6]
            else:
                c, s = q[2], q[3]
                fx, fy, mz = body_wrench
                qfrc[d: d + 3] = c * fx - s * fy, s * fx + c * fy, mz
        return qfrc


# ---------------------------------------------------------------------- comparing
@dataclass(frozen=True)
class ModelComparison:
    """How a compiled MuJoCo model agrees with the robot's Pinocchio model.

    Attributes:
        total_mass: MuJoCo's and Pinocchio's total moving mass [kg] (a fixed base's
            excluded).
        body_mass_error: Largest difference of one body's mass [kg] (bodies by joint).
        mass_matrix_error: ``max |T^T M_mujoco T - M_pinocchio| / max |M_pinocchio|`` at
            a random state.
        placement_error: Largest distance between a joint's origin in the two models
            at that state [m].
    """

    total_mass: tuple[float, float]
    body_mass_error: float
    mass_matrix_error: float
    placement_error: float

    def agrees(self, rtol: float = MODEL_RTOL, total: bool = True) -> bool:
        """Whether every difference is within ``rtol`` (relative to the robot's scale).

        Args:
            rtol: Relative tolerance (placements: [m]).
            total: Compare the total masses too (not in a scene with other bodies).
        """
        m_mj, m_pin = self.total_mass
        return ((not total or abs(m_mj - m_pin) <= rtol * m_pin)
                and self.body_mass_error <= rtol * m_pin
                and self.mass_matrix_error <= rtol and self.placement_error <= rtol)

    def describe(self) -> str:
        """One line: the four differences."""
        return (f"total mass {self.total_mass[0]:.12g} kg vs {self.total_mass[1]:.12g} kg, "
                f"body masses within {self.body_mass_error:.2g} kg, mass matrix within "
                f"{self.mass_matrix_error:.2g} (relative), joint origins within "
                f"{self.placement_error:.2g} m")


def random_state(robot: Robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A random configuration (joints in [-pi, pi]) and velocity of ``robot``."""
    q = pin.neutral(robot.model)
    nb, nq = robot.body_nv, robot.body_nq
    if robot.base == "free-flyer":
        q[:3] = rng.uniform(-1, 1, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
    elif robot.base == "planar":
        theta = rng.uniform(-math.pi, math.pi)
        q[:4] = *rng.uniform(-1, 1, 2), math.cos(theta), math.sin(theta)
    dq = np.zeros(robot.nv)
    dq[nb:] = rng.uniform(-math.pi, math.pi, robot.nv - nb)
    q = pin.integrate(robot.model, q, dq) if nq < robot.nq else q
    return q, rng.normal(size=robot.nv)


def compare_models(robot: Robot, model: object, state: StateMap, seed: int = 0,
                   bodies: Sequence[int] | None = None) -> ModelComparison:
    """Compare a MuJoCo model with the robot's Pinocchio model (see :class:`ModelComparison`).

    Args:
        robot: The robot.
        model: Its ``mujoco.MjModel``.
        state: The map between the two.
        seed: Seed of the random state.
        bodies: MuJoCo body of each Pinocchio joint from the body joint on; default
            the body of the joint of the same name (the root body for the root).
    """
    mujoco = import_mujoco()
    pm, pd = robot.model, robot.model.createData()
    q, v = random_state(robot, np.random.default_rng(seed))
    data = mujoco.MjData(model)
    state.to_mujoco(q, v, (data.qpos, data.qvel))
    mujoco.mj_forward(model, data)
    mass_mj = np.zeros((state.mj_nv, state.mj_nv))
    try:
        mujoco.mj_fullM(model, data, mass_mj)  # MuJoCo 4: (m, d, dst)
    except TypeError:
        mujoco.mj_fullM(model, mass_mj, data.qM)  # MuJoCo 3: (m, dst, M)
    t = state.velocity_matrix(q)
    mass_pin = pin.crba(pm, pd, q)
    mass_pin = np.triu(mass_pin) + np.triu(mass_pin, 1).T
    scale = float(np.abs(mass_pin).max())
    matrix_error = float(np.abs(t.T @ mass_mj @ t - mass_pin).max()) / scale
    pin.forwardKinematics(pm, pd, q)
    if bodies is None:
        bodies = joint_bodies(model, robot, state)
    mass_error, place_error = 0.0, 0.0
    first = max(1, robot.body_joint_id)
    for j, b in zip(range(first, pm.njoints), bodies, strict=True):
        mass_error = max(mass_error, abs(float(model.body_mass[b])  # type: ignore[attr-defined]
                                         - pm.inertias[j].mass))
        if j == robot.body_joint_id:  # the free joint is at the body's origin
            origin = data.xpos[b]
        else:  # a hinge may sit off its body's origin (MJCF joint pos)
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, pm.names[j])
            origin = data.xanchor[jid]  # before the joint moves: a slide's anchor slides
            if int(model.jnt_type[jid]) == int(  # type: ignore[attr-defined]
                    mujoco.mjtJoint.mjJNT_SLIDE):
                adr = int(model.jnt_qposadr[jid])  # type: ignore[attr-defined]
                travel = data.qpos[adr] - model.qpos0[adr]  # type: ignore[attr-defined]
                origin = origin + data.xaxis[jid] * travel
        place_error = max(place_error, float(np.linalg.norm(origin - pd.oMi[j].translation)))
    # what moves: a fixed base's mass is the world's (Pinocchio's universe inertia)
    moving = np.asarray(model.body_weldid) != 0  # type: ignore[attr-defined]
    total_mj = float(np.sum(np.asarray(model.body_mass)[moving]))  # type: ignore[attr-defined]
    total_pin = float(sum(i.mass for i in pm.inertias[1:]))
    return ModelComparison((total_mj, total_pin), mass_error, matrix_error, place_error)


def root_dof(model: object, robot: Robot) -> int:
    """MuJoCo dof address of the robot's root joint in a model (a user's scene too).

    The free joint (planar: the first of the slide, slide, hinge) on the body named
    after the robot's root link, else on the only body with a free joint.

    Raises:
        MujocoModelError: No such joint, or several candidates.
    """
    mujoco = import_mujoco()
    if robot.base == "fixed":
        return 0
    links = {f.name for f in robot.model.frames
             if f.type == pin.FrameType.BODY and f.parentJoint == robot.body_joint_id}
    if robot.base == "free-flyer":
        kinds = [int(mujoco.mjtJoint.mjJNT_FREE)]
    else:
        kinds = [int(mujoco.mjtJoint.mjJNT_SLIDE)]
    found = []
    for j in range(int(model.njnt)):  # type: ignore[attr-defined]
        if int(model.jnt_type[j]) not in kinds:  # type: ignore[attr-defined]
            continue
        body = int(model.jnt_bodyid[j])  # type: ignore[attr-defined]
        if robot.base == "planar" and int(model.body_jntadr[body]) != j:  # type: ignore[attr-defined]
            continue  # the slide x, not the slide y
        found.append((mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) in links,
                      int(model.jnt_dofadr[j])))  # type: ignore[attr-defined]
    named = [d for by_name, d in found if by_name]
    if len(named) == 1 or (not named and len(found) == 1):
        return named[0] if named else found[0][1]
    what = "free joint" if robot.base == "free-flyer" else "slide x, slide y, hinge z root"
    raise MujocoModelError(robot.name, f"{len(found)} bodies have a {what}; the robot's body "
                           f"must be named like its root link ({', '.join(sorted(links))})"
                           if found else f"the MuJoCo model has no {what} for the robot's "
                           "body")


def joint_bodies(model: object, robot: Robot, state: StateMap) -> list[int]:
    """The MuJoCo body moved by each Pinocchio joint, from joint 1 (the root body first)."""
    mujoco = import_mujoco()
    out = []
    if robot.base != "fixed":
        jid = int(model.dof_jntid[state.root_dof])  # type: ignore[attr-defined]
        out.append(int(model.jnt_bodyid[jid]))  # type: ignore[attr-defined]
    for j in range(robot.body_joint_id + 1, robot.model.njoints):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, robot.model.names[j])
        out.append(int(model.jnt_bodyid[jid]))  # type: ignore[attr-defined]
    return out


# ---------------------------------------------------------------------- compiling
@dataclass(frozen=True)
class MujocoRobot:
    """A robot compiled into MuJoCo.

    Attributes:
        robot: The robot (Pinocchio's side).
        model: The ``mujoco.MjModel``.
        state: The map between the two states.
        source: What MuJoCo compiled: ``"urdf <path>"``, ``"mjcf <path>"`` or
            ``"pinocchio model"``.
        comparison: The check made when it was built.
        notes: What was decided (the source, a massless link given mass), one line each.
    """

    robot: Robot
    model: object
    state: StateMap
    source: str
    comparison: ModelComparison
    notes: tuple[str, ...] = ()


def model_source(robot: Robot) -> tuple[str, Path | None]:
    """What :func:`compile_robot` reads by default: ``(kind, path)``.

    ``kind`` is "urdf", "mjcf" or "pinocchio" (its path ``None``).

    A robot's own file is read when it has one (``robot.source``, a ``.urdf`` or an
    ``.xml``/``.mjcf`` file) and carries no payload; otherwise its Pinocchio model.
    """
    path = Path(robot.source) if robot.source else None
    if path is None or robot.payloads or not path.is_file():
        return "pinocchio", None
    suffix = path.suffix.lower()
    if suffix == ".urdf":
        return "urdf", path
    if suffix in (".xml", ".mjcf"):
        return "mjcf", path
    return "pinocchio", None


def compile_robot(robot: Robot, *, source: str = "auto", timestep: float = 1e-3,
                  sites: Sequence[str] = (), seed: int = 0,
                  edit: Callable[[object], None] | None = None) -> MujocoRobot:
    """The robot as a checked MuJoCo model (module docstring).

    Args:
        robot: A free-floating (or fixed-base) robot.
        source: ``"auto"`` (its file, else its Pinocchio model; when the file's masses
            differ from the robot's, e.g. scaled, its Pinocchio model, with a note),
            ``"file"`` or ``"pinocchio"``.
        timestep: MuJoCo's ``opt.timestep`` [s] (the physics step).
        sites: Frames of the robot that get a MuJoCo site of the same name (placed
            on the body of the frame's joint).
        seed: Seed of the random state of the check.
        edit: ``edit(spec)`` changes the ``mujoco.MjSpec`` before it is compiled (an
            equality constraint added).

    Raises:
        MissingExtraError: ``mujoco`` is not installed.
        ConfigurationError: An unknown ``source``, or ``"file"`` for a robot without
            one.
        MujocoModelError: MuJoCo cannot compile it, or the compiled model's masses,
            mass matrix or joint placements differ from Pinocchio's.
    """
    mujoco = import_mujoco()
    if source not in SOURCES:
        raise ConfigurationError("source", f"unknown '{source}'; choose one of: "
                                 f"{', '.join(SOURCES)}")
    kind, path = model_source(robot)
    if source == "file" and path is None:
        raise ConfigurationError("source", f"robot '{robot.name}' has no URDF or MJCF file "
                                 f"({robot.source or 'built in Python'}"
                                 f"{', with payloads' if robot.payloads else ''}); use "
                                 "source='pinocchio'")
    if source == "pinocchio":
        kind, path = "pinocchio", None
    notes: list[str] = []
    try:
        built = _build(mujoco, robot, kind, path, timestep, sites, seed, notes, edit)
    except MujocoModelError as exc:
        if source != "auto" or kind == "pinocchio":
            raise
        notes = [f"MuJoCo model built from the Pinocchio model: the {kind.upper()} file "
                 f"does not give the robot's ({exc.reason})"]
        built = _build(mujoco, robot, "pinocchio", None, timestep, sites, seed, notes, edit)
    return built


def _build(mujoco: ModuleType, robot: Robot, kind: str, path: Path | None, timestep: float,
           sites: Sequence[str], seed: int, notes: list[str],
           edit: Callable[[object], None] | None) -> MujocoRobot:
    if kind == "urdf":
        spec = _urdf_spec(mujoco, robot, path)  # type: ignore[arg-type]
        origin = f"urdf {path}"
    elif kind == "mjcf":
        spec = _mjcf_spec(mujoco, robot, path, notes)  # type: ignore[arg-type]
        origin = f"mjcf {path}"
    else:
        spec = mujoco.MjSpec.from_string(robot_mjcf(robot, timestep))
        origin = "pinocchio model"
    root = _prepare(mujoco, spec, robot, timestep, kind != "pinocchio")
    _add_sites(spec, robot, sites)
    if edit is not None:
        edit(spec)
    model, refused = _compile(mujoco, spec, robot, notes)
    state = StateMap(robot, model, _root_dof(mujoco, model, root))
    _set_armature(model, robot, state)
    if refused:
        _write_inertias(mujoco, model, robot, state)
    comparison = compare_models(robot, model, state, seed)
    if not comparison.agrees():
        raise MujocoModelError(robot.name, comparison.describe())
    return MujocoRobot(robot, model, state, origin, comparison,
                       (f"MuJoCo plant compiled from the {origin}; {comparison.describe()}",
                        *notes))


def _root_dof(mujoco: ModuleType, model: object, root: str | None) -> int:
    if root is None:
        return 0
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root)
    return int(model.body_dofadr[bid])  # type: ignore[attr-defined]


def _urdf_spec(mujoco: ModuleType, robot: Robot, path: Path) -> object:
    """MuJoCo's import of the URDF as ffct read it (checked, repaired, no visuals)."""
    from ffct.robot.urdf import describe_urdf

    with warnings.catch_warnings():  # the repairs were announced when the robot loaded
        warnings.simplefilter("ignore")
        description = describe_urdf(path, robot.base)
    root = ET.fromstring(description.xml)
    for el in root.iter():  # MuJoCo's importer takes a link named "world" for its world
        if el.tag == "link" and el.get("name") == "world":
            el.set("name", _WORLD_LINK)
        elif el.tag in ("parent", "child") and el.get("link") == "world":
            el.set("link", _WORLD_LINK)
    extra = ET.SubElement(root, "mujoco")
    # keep the root link (and massless links) as bodies; fused after the free joint
    ET.SubElement(extra, "compiler", {"fusestatic": "false", "discardvisual": "true",
                                      "inertiafromgeom": "false", "balanceinertia": "false"})
    try:
        return mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    except ValueError as exc:
        raise MujocoModelError(robot.name, f"MuJoCo cannot import {path}: {exc}") from None


def _mjcf_spec(mujoco: ModuleType, robot: Robot, path: Path, notes: list[str]) -> object:
    """MuJoCo's parse of the MJCF file, stripped of what Pinocchio does not model."""
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise MujocoModelError(robot.name, f"MuJoCo cannot read {path}: {exc}") from None
    dropped = []
    for what, items in (("actuators", spec.actuators), ("tendons", spec.tendons),
                        ("equality constraints", spec.equalities), ("keyframes", spec.keys)):
        items = list(items)
        for item in items:
            spec.delete(item)
        if items and what != "keyframes":
            dropped.append(f"{len(items)} {what}")
    if dropped:
        notes.append(f"MuJoCo plant without the MJCF's {', '.join(dropped)} (ffct applies "
                     "joint torques, as Pinocchio's model has them)")
    return spec


def _prepare(mujoco: ModuleType, spec: object, robot: Robot, timestep: float,
             from_file: bool) -> str | None:
    """Root joint, locked joints, joint properties and options on a spec; the root body."""
    tops = _children(spec.worldbody)  # type: ignore[attr-defined]
    if len(tops) != 1:
        raise MujocoModelError(robot.name, f"the model has {len(tops)} top-level bodies "
                               f"({', '.join(b.name for b in tops)}); ffct needs one robot "
                               "body under the world")
    root = tops[0]
    if robot.base == "fixed":  # Pinocchio puts a fixed top body at the world's origin
        _set_pose(mujoco, root, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))
    else:
        free = [j for j in root.joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
        if robot.base == "free-flyer" and not free:
            for j in list(root.joints):
                spec.delete(j)  # type: ignore[attr-defined]
            root.add_freejoint(name=_unused(spec, "root_joint"))
        elif robot.base == "planar":
            for j in list(root.joints):
                spec.delete(j)  # type: ignore[attr-defined]
            for axis, kind, suffix in (((1, 0, 0), mujoco.mjtJoint.mjJNT_SLIDE, "x"),
                                       ((0, 1, 0), mujoco.mjtJoint.mjJNT_SLIDE, "y"),
                                       ((0, 0, 1), mujoco.mjtJoint.mjJNT_HINGE, "theta")):
                root.add_joint(name=_unused(spec, f"root_{suffix}"), type=kind, axis=axis)
    if from_file:
        for name, value in robot.locked.items():
            _lock(mujoco, spec, robot, name, value)
    spec.compiler.fusestatic = True  # type: ignore[attr-defined]
    for joint in spec.joints:  # type: ignore[attr-defined]
        for name in ("damping", "stiffness"):  # a number, or MuJoCo 4's polynomial
            value = getattr(joint, name)
            setattr(joint, name, 0.0 if np.ndim(value) == 0 else np.zeros(np.shape(value)))
        joint.frictionloss = joint.armature = 0.0
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
    opt = spec.option  # type: ignore[attr-defined]
    opt.gravity = robot.model.gravity.linear
    opt.timestep = timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return root.name if robot.base != "fixed" else None


def _children(body: object) -> list[object]:
    out, child = [], body.first_body()  # type: ignore[attr-defined]
    while child is not None:
        out.append(child)
        child = body.next_body(child)  # type: ignore[attr-defined]
    return out


def _unused(spec: object, name: str) -> str:
    taken = {j.name for j in spec.joints}  # type: ignore[attr-defined]
    out, k = name, 1
    while out in taken:
        out, k = f"{name}_{k}", k + 1
    return out


def _lock(mujoco: ModuleType, spec: object, robot: Robot, name: str, value: float) -> None:
    """Remove joint ``name``, its body turned (or slid) to ``value`` about the joint."""
    joint = spec.joint(name)  # type: ignore[attr-defined]
    if joint is None:
        raise MujocoModelError(robot.name, f"locked joint '{name}' is not in the MuJoCo model")
    body = joint.parent
    axis = np.asarray(joint.axis, dtype=float)
    axis /= np.linalg.norm(axis)
    ref = float(joint.ref)
    if joint.type == mujoco.mjtJoint.mjJNT_HINGE and spec.compiler.degree:  # type: ignore[attr-defined]
        ref = np.deg2rad(ref)  # the spec keeps the file's units
    offset = value - ref
    pos, quat = np.asarray(body.pos, dtype=float), _body_quat(mujoco, spec, body)
    placement = pin.SE3(pin.Quaternion(*quat).normalized().toRotationMatrix(), pos)
    anchor = np.asarray(joint.pos, dtype=float)
    if joint.type == mujoco.mjtJoint.mjJNT_HINGE:
        move = (pin.SE3(np.eye(3), anchor) * pin.SE3(pin.AngleAxis(offset, axis).matrix(),
                                                     np.zeros(3)) * pin.SE3(np.eye(3), -anchor))
    elif joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
        move = pin.SE3(np.eye(3), offset * axis)
    else:
        raise MujocoModelError(robot.name, f"locked joint '{name}' is neither a hinge nor a "
                               "slide in MuJoCo")
    placement = placement * move
    q = pin.Quaternion(placement.rotation)
    _set_pose(mujoco, body, placement.translation, np.array([q.w, q.x, q.y, q.z]))
    spec.delete(joint)  # type: ignore[attr-defined]


def _body_quat(mujoco: ModuleType, spec: object, body: object) -> np.ndarray:
    """A spec body's orientation (w, x, y, z), also when the MJCF gives it as Euler angles."""
    alt = body.alt  # type: ignore[attr-defined]
    if alt.type == mujoco.mjtOrientation.mjORIENTATION_QUAT:
        return np.asarray(body.quat, dtype=float)  # type: ignore[attr-defined]
    compiler = spec.compiler  # type: ignore[attr-defined]
    return np.asarray(mujoco.MjSpec.resolve_orientation(compiler.degree, compiler.eulerseq,
                                                        alt), dtype=float)


def _set_pose(mujoco: ModuleType, body: object, pos: np.ndarray, quat: np.ndarray) -> None:
    """Place a spec body (its orientation as a quaternion from now on)."""
    body.pos = pos  # type: ignore[attr-defined]
    body.quat = quat  # type: ignore[attr-defined]
    body.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT  # type: ignore[attr-defined]


def _add_sites(spec: object, robot: Robot, sites: Sequence[str]) -> None:
    """A MuJoCo site per frame name, on the body of the frame's joint."""
    model = robot.model
    existing = {site.name for site in spec.sites}  # type: ignore[attr-defined]
    for name in sites:
        frame = model.frames[robot.frame_id(name)]
        if name in existing:  # robot_mjcf writes the robot's frames as sites
            continue
        body = _joint_body(spec, robot, frame.parentJoint)
        quat = pin.Quaternion(frame.placement.rotation)
        body.add_site(name=name, pos=frame.placement.translation,  # type: ignore[attr-defined]
                      quat=[quat.w, quat.x, quat.y, quat.z])


def _joint_body(spec: object, robot: Robot, j: int) -> object:
    """The MuJoCo body (spec) moved by Pinocchio joint ``j`` (the root body for the root)."""
    if j == 0:
        return spec.worldbody  # type: ignore[attr-defined]
    if j == robot.body_joint_id and robot.base != "fixed":
        return _children(spec.worldbody)[0]  # type: ignore[attr-defined]
    return spec.joint(robot.model.names[j]).parent  # type: ignore[attr-defined]


_INERTIA_REFUSALS = ("mjMINVAL", "A + B >= C", "positive eigenvalues")


def _compile(mujoco: ModuleType, spec: object, robot: Robot, notes: list[str]
             ) -> tuple[object, bool]:
    """The compiled model, and whether MuJoCo refused inertias (then written exactly later)."""
    try:
        return spec.compile(), False  # type: ignore[attr-defined]
    except ValueError as exc:
        message = str(exc).splitlines()[0]
        if not any(r in str(exc) for r in _INERTIA_REFUSALS):
            raise MujocoModelError(robot.name, f"MuJoCo cannot compile it: {message}") from None
    # MuJoCo refuses a massless moving link, a zero principal moment or moments that
    # break A + B >= C by round-off, which Pinocchio takes: compile past its checks,
    # then write Pinocchio's exact values into the compiled model (_write_inertias)
    spec.compiler.balanceinertia = True  # type: ignore[attr-defined]
    spec.compiler.boundmass = MIN_INERTIAL  # type: ignore[attr-defined]
    spec.compiler.boundinertia = MIN_INERTIAL  # type: ignore[attr-defined]
    refusal = message.removeprefix("Error: ")
    notes.append(f"MuJoCo's compiler refuses inertias Pinocchio takes ({refusal}"
                 "): compiled with balanceinertia, then the robot's exact masses and inertias "
                 "written into the compiled model")
    try:
        return spec.compile(), True  # type: ignore[attr-defined]
    except ValueError as exc:
        raise MujocoModelError(robot.name, f"MuJoCo cannot compile it: "
                               f"{str(exc).splitlines()[0]}") from None


def _write_inertias(mujoco: ModuleType, model: object, robot: Robot, state: StateMap) -> None:
    """Pinocchio's mass, centre of mass and principal inertia of each joint's body."""
    pm = robot.model
    bodies = joint_bodies(model, robot, state)
    for j, b in zip(range(max(1, robot.body_joint_id), pm.njoints), bodies, strict=True):
        inertia = pm.inertias[j]
        lever = np.array(inertia.lever, dtype=float)
        if j != robot.body_joint_id:  # a joint off its body's origin (MJCF joint pos)
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, pm.names[j])
            lever = lever + model.jnt_pos[jid]  # type: ignore[attr-defined]
        moments, axes = np.linalg.eigh(np.asarray(inertia.inertia, dtype=float))
        if np.linalg.det(axes) < 0:
            axes[:, 2] *= -1.0
        quat = pin.Quaternion(axes)
        model.body_mass[b] = inertia.mass  # type: ignore[attr-defined]
        model.body_ipos[b] = lever  # type: ignore[attr-defined]
        model.body_inertia[b] = np.clip(moments, 0.0, None)  # type: ignore[attr-defined]
        model.body_iquat[b] = quat.w, quat.x, quat.y, quat.z  # type: ignore[attr-defined]
    mujoco.mj_setConst(model, mujoco.MjData(model))


def _set_armature(model: object, robot: Robot, state: StateMap) -> None:
    """Pinocchio's armature (a rotor inertia on the joint's diagonal) in MuJoCo's dofs."""
    armature = np.asarray(robot.model.armature, dtype=float)
    model.dof_armature[:] = 0.0  # type: ignore[attr-defined]
    model.dof_armature[state.mj_dof] = armature[state.pin_v]  # type: ignore[attr-defined]
    if robot.base == "free-flyer" and np.any(armature[:6]):
        raise MujocoModelError(robot.name, "armature on the free-flyer's coordinates has no "
                               "MuJoCo counterpart")


# ---------------------------------------------------------------------- from Pinocchio
def _xyz(x: np.ndarray) -> str:
    return " ".join(f"{float(c):.17g}" for c in x)


def _quat(rot: np.ndarray) -> str:
    q = pin.Quaternion(rot)
    return _xyz(np.array([q.w, q.x, q.y, q.z]))


def _joint_xml(robot: Robot, j: int) -> str:
    joint = robot.model.joints[j]
    kind = joint.shortname()
    name = robot.model.names[j]
    armature = float(robot.model.armature[robot.model.idx_vs[j]])
    extra = f' armature="{armature:.17g}"' if armature else ""
    for prefix, mj in (("JointModelR", "hinge"), ("JointModelP", "slide")):
        if kind.startswith(prefix):
            if kind.endswith(("Unaligned",)):
                axis = np.asarray(joint.axis, dtype=float)
            else:
                letter = kind[-1]
                if letter not in "XYZ":
                    break
                axis = np.eye(3)["XYZ".index(letter)]
            return f'<joint name="{name}" type="{mj}" axis="{_xyz(axis)}"{extra}/>'
    raise MujocoModelError(robot.name, f"joint '{name}' is a {kind}: only revolute, continuous "
                           "and prismatic arm joints map to MuJoCo")


def _body_names(robot: Robot) -> dict[int, str]:
    """A body name per joint: the link its joint moves (the joint's name if none)."""
    model = robot.model
    names: dict[int, str] = {}
    for f in model.frames:
        j = f.parentJoint
        if f.type == pin.FrameType.BODY and j not in names and f.placement.isIdentity(1e-12) \
                and f.name != "world":  # MuJoCo's world body
            names[j] = f.name
    taken = set(names.values())
    for j in range(1, model.njoints):
        if j not in names:
            name = model.names[j] if model.names[j] not in taken else f"{model.names[j]}_body"
            names[j] = name
            taken.add(name)
    return names


#: Colours of :func:`robot_mjcf`'s stick figure (ffct's pictures: body red, arms blue).
_BODY_RGBA, _ARM_RGBA = "0.62 0.16 0.12 1", "0.16 0.36 0.78 1"


def _stick(robot: Robot, j: int, children: list[int], sites: list[np.ndarray],
           radius: float) -> list[str]:
    """Visual geoms of joint ``j``'s body: its equivalent box (the robot's body), links."""
    model = robot.model
    out = []
    if j == robot.body_joint_id:
        inertia = model.inertias[j]
        moments, axes = np.linalg.eigh(np.asarray(inertia.inertia, dtype=float))
        if np.linalg.det(axes) < 0:
            axes[:, 2] *= -1.0
        edges = np.sqrt(np.clip(6.0 * (moments.sum() - 2.0 * moments)
                                / max(inertia.mass, 1e-12), 0.0, None))
        half = np.maximum(edges / 2, 2 * radius)
        out.append(f'<geom type="box" size="{_xyz(half)}" pos="{_xyz(inertia.lever)}" '
                   f'quat="{_quat(axes)}" rgba="{_BODY_RGBA}" contype="0" conaffinity="0"/>')
        if robot.base != "free-flyer":
            return out
    ends = [model.jointPlacements[c].translation for c in children] + list(sites)
    if j != robot.body_joint_id:
        out.append(f'<geom type="sphere" size="{1.5 * radius:.6g}" rgba="{_ARM_RGBA}" '
                   'contype="0" conaffinity="0"/>')
        for end in ends:
            if np.linalg.norm(end) > 1e-6:
                out.append(f'<geom type="capsule" fromto="0 0 0 {_xyz(end)}" '
                           f'size="{radius:.6g}" rgba="{_ARM_RGBA}" contype="0" '
                           'conaffinity="0"/>')
    return out


def robot_mjcf(robot: Robot, timestep: float = 1e-3, geoms: bool = True) -> str:
    """The robot's Pinocchio model as an MJCF (17 significant digits), ready for MuJoCo.

    One body per Pinocchio joint, named after the link it moves, with the joint's
    inertial (links merged into it included) and armature; the root a free joint
    named after Pinocchio's root joint (a planar root: slide x, slide y, hinge z named
    ``root_x``, ``root_y``, ``root_theta``); every other link and operational frame a
    site (Pinocchio reads sites back as frames); zero gravity unless the robot has
    it, contacts disabled, MuJoCo's RK4 at ``timestep`` [s]. No actuators: apply
    torques through ``data.qfrc_applied`` (or add motors).

    Args:
        robot: The robot.
        timestep: MuJoCo's physics step [s].
        geoms: Draw a stick figure for MuJoCo's viewer and renderer: the body's
            equivalent box (the uniform box of its mass and inertia), capsules along
            the links, spheres at the joints; without contacts and, with
            ``inertiafromgeom="false"``, without mass.

    Raises:
        MujocoModelError: A joint other than revolute, continuous or prismatic.
    """
    model = robot.model
    bodies = _body_names(robot)
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(model.parents[j], []).append(j)
    sites: dict[int, list[str]] = {}
    tips: dict[int, list[np.ndarray]] = {}
    skip = set(bodies.values()) | {"universe", "world"}
    for f in model.frames:
        if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME) and f.name not in skip \
                and f.parentJoint > 0:
            sites.setdefault(f.parentJoint, []).append(
                f'<site name="{f.name}" pos="{_xyz(f.placement.translation)}" '
                f'quat="{_quat(f.placement.rotation)}"/>')
            skip.add(f.name)
    for arm in robot.arms:  # the endpoints end the arms' last links
        f = model.frames[arm.endpoint_id]
        tips.setdefault(f.parentJoint, []).append(f.placement.translation)
    radius = 0.02 * max([float(np.linalg.norm(model.jointPlacements[j].translation))
                         for j in range(2, model.njoints)] or [0.5])

    def body(j: int, indent: str) -> str:
        placement = model.jointPlacements[j]
        inertia = model.inertias[j]
        i3 = inertia.inertia
        lines = [f'{indent}<body name="{bodies[j]}" pos="{_xyz(placement.translation)}" '
                 f'quat="{_quat(placement.rotation)}">']
        if j != robot.body_joint_id:
            lines.append(f"{indent}  {_joint_xml(robot, j)}")
        elif robot.base == "free-flyer":
            lines.append(f'{indent}  <freejoint name="{model.names[j]}"/>')
        else:
            lines += [f'{indent}  <joint name="root_x" type="slide" axis="1 0 0"/>',
                      f'{indent}  <joint name="root_y" type="slide" axis="0 1 0"/>',
                      f'{indent}  <joint name="root_theta" type="hinge" axis="0 0 1"/>']
        full = np.array([i3[0, 0], i3[1, 1], i3[2, 2], i3[0, 1], i3[0, 2], i3[1, 2]])
        if inertia.mass > 0:
            lines.append(f'{indent}  <inertial pos="{_xyz(inertia.lever)}" '
                         f'mass="{inertia.mass:.17g}" fullinertia="{_xyz(full)}"/>')
        lines += [indent + "  " + site for site in sites.get(j, [])]
        if geoms:
            lines += [indent + "  " + g for g in _stick(robot, j, children.get(j, []),
                                                        tips.get(j, []), radius)]
        lines += [body(c, indent + "  ") for c in children.get(j, [])]
        lines.append(f"{indent}</body>")
        return "\n".join(lines)

    if robot.base == "fixed":
        inner = "\n".join(body(c, "      ") for c in children.get(0, []))
        inner = f'    <body name="{robot.name}_base">\n{inner}\n    </body>'
    else:
        inner = body(robot.body_joint_id, "    ")
    gravity = _xyz(model.gravity.linear)
    return (f'<mujoco model="{robot.name}">\n'
            '  <compiler angle="radian" inertiafromgeom="false" balanceinertia="false"/>\n'
            f'  <option timestep="{timestep:.17g}" gravity="{gravity}" integrator="RK4">\n'
            '    <flag contact="disable"/>\n  </option>\n'
            f"  <worldbody>\n{inner}\n  </worldbody>\n</mujoco>\n")
