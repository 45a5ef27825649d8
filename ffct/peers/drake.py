"""Drake (``pydrake``) as a peer: ffct's full-order controller on a MultibodyPlant.

The plant is parsed from the URDF ffct loaded, with zero gravity; its root link
becomes a free body with a quaternion floating joint. One control step sets the
plant's state from ffct's (:meth:`DrakeModel.state`, part of the step), and uses
Drake's kernels only: ``CalcMassMatrix`` and ``CalcBiasTerm`` for the body rows of
the equations of motion, ``CalcJacobianSpatialVelocity`` and
``CalcBiasSpatialAcceleration`` for the task rows, the generalized Jacobian for the
solve (:func:`~ffct.peers.base.generalized_jacobian_solve`), and
``CalcInverseDynamics`` for the torques.

Conventions (Drake's ``QuaternionFloatingJoint`` and ``SpatialVelocity``), against
Pinocchio's (ffct's):

- Positions ``[qw, qx, qy, qz, x, y, z, joints]``: the quaternion is scalar first;
  Pinocchio's is ``[x, y, z, qx, qy, qz, qw]``. Same body frame (the root link's).
- Velocities ``[w_WB; v_WBo]``: angular velocity first, *world* frame, then the body
  origin's velocity, world frame; Pinocchio's ``v[:6] = [v; omega]`` is in the
  body frame, linear first. With ``R`` world from body, ``v_drake = T v``,
  ``T = [[0, R], [R, 0]]`` on the body block, and ``vdot_drake = T qdd + [0; R
  (omega x v)]``. Spatial vectors (Jacobian rows) are ``[angular; linear]``: ffct's
  LOCAL_WORLD_ALIGNED row ``r`` is Drake's row ``(r + 3) % 6``.
- Joint coordinates are ordered by Drake's ``velocity_start``, mapped by joint name.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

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

__all__ = ["DrakeFullOrderController", "DrakeModel"]


def _import_drake():  # noqa: ANN202 - the modules, typed only when installed
    try:
        from pydrake.multibody import plant, tree
        from pydrake.multibody.parsing import Parser
    except ImportError:
        raise PeerUnavailableError("drake") from None
    return plant, tree, Parser


def _rotation_xyzw(quat: np.ndarray) -> np.ndarray:
    x, y, z, w = quat
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


class DrakeModel:
    """ffct's robot as a Drake MultibodyPlant, with the state conversion.

    Args:
        robot: A free-flyer robot loaded from a URDF file, unchanged by ffct.
        urdf: The URDF to parse; default ``robot.source``.

    Raises:
        PeerUnavailableError: ``drake`` is not installed.
        PeerModelError: Another base kind, no URDF file, a URDF Drake rejects, not
            exactly one floating body, or other joints or mass than ffct's.
    """

    def __init__(self, robot: Robot, urdf: str | os.PathLike[str] | None = None) -> None:
        plant_mod, tree, parser_cls = _import_drake()
        path = robot_urdf(robot, urdf, "Drake")
        plant = plant_mod.MultibodyPlant(0.0)
        try:
            parser_cls(plant).AddModels(str(path))
        except RuntimeError as exc:
            raise PeerModelError(f"Drake cannot read '{path}': {exc}") from None
        plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
        plant.Finalize()
        floating = sorted(plant.GetFloatingBaseBodies())
        if len(floating) != 1:
            raise PeerModelError(f"Drake found {len(floating)} floating bodies in '{path}'; "
                                 "the peer needs exactly one (the robot body)")
        self.body = plant.get_body(floating[0])
        joints = [plant.get_joint(j) for j in plant.GetJointIndices()]
        moving = {j.name(): j for j in joints
                  if j.num_velocities() > 0 and j.child_body().index() != self.body.index()}
        bodies = [plant.get_body(tree.BodyIndex(b)) for b in range(1, plant.num_bodies())]
        check_same_robot(robot, "Drake", sum(b.default_mass() for b in bodies), set(moving))
        self.robot = robot
        self.urdf = path
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        self.world = plant.world_frame()
        self.tree = tree
        self.nv = plant.num_velocities()
        model = robot.model
        floating_joint = [j for j in joints if j.child_body().index() == self.body.index()][0]
        self.body_q = floating_joint.position_start()  # qw, qx, qy, qz, x, y, z
        self.body_v = floating_joint.velocity_start()  # w_WB, v_WBo
        names = robot.joint_names
        ids = [model.getJointId(n) for n in names]
        self.q_from = np.array([model.idx_qs[j] for j in ids])
        self.q_to = np.array([moving[n].position_start() for n in names])
        self.v_from = np.array([model.idx_vs[j] for j in ids])
        self.v_to = np.array([moving[n].velocity_start() for n in names])
        self.continuous = np.array([model.nqs[j] == 2 for j in ids])
        self.body_rows = np.arange(self.body_v, self.body_v + 6)
        self.joint_cols = self.v_to  # Drake's columns of ffct's joints, in ffct's order
        self.forces = tree.MultibodyForces(plant)  # zero: no external forces
        self._q = plant.GetPositions(self.context).copy()  # welds' and defaults' template

    def frame(self, name: str) -> object:
        """Drake's frame for ffct frame ``name`` (a link, or a joint's child frame).

        Raises:
            PeerModelError: ``name`` is neither a link nor a joint of the URDF.
        """
        plant = self.plant
        if plant.HasBodyNamed(name):
            return plant.GetBodyByName(name).body_frame()
        if plant.HasJointNamed(name):
            return plant.GetJointByName(name).frame_on_child()
        bodies = sorted(plant.get_body(self.tree.BodyIndex(b)).name()
                        for b in range(1, plant.num_bodies()))
        raise PeerModelError(f"frame '{name}' is no link or joint of '{self.urdf}'; "
                             f"links are: {', '.join(bodies)}")

    def state(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state (q, v) of ffct as Drake's (positions, velocities)."""
        qd, vd = self._q.copy(), np.empty(self.nv)
        b, c = self.body_q, self.body_v
        qd[b] = q[6]
        qd[b + 1:b + 4] = q[3:6]
        qd[b + 4:b + 7] = q[:3]
        rot = _rotation_xyzw(q[3:7])
        vd[c:c + 3] = rot @ v[3:6]
        vd[c + 3:c + 6] = rot @ v[:3]
        joints = q[self.q_from]
        if self.continuous.any():
            k = self.q_from[self.continuous]
            joints[self.continuous] = np.arctan2(q[k + 1], q[k])
        qd[self.q_to] = joints
        vd[self.v_to] = v[self.v_from]
        return qd, vd

    def set_state(self, q: np.ndarray, v: np.ndarray) -> None:
        """Set the plant context to ffct's state (q, v)."""
        qd, vd = self.state(q, v)
        self.plant.SetPositions(self.context, qd)
        self.plant.SetVelocities(self.context, vd)

    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """``T`` (nv, nv) with ``v_drake = T v``."""
        rot = _rotation_xyzw(q[3:7])
        t = np.zeros((self.nv, self.nv))
        c = self.body_v
        t[c:c + 3, 3:6] = rot
        t[c + 3:c + 6, :3] = rot
        t[self.v_to, self.v_from] = 1.0
        return t

    def acceleration_offset(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``T-dot v`` (nv,): ``vdot_drake = T qdd + T-dot v``."""
        out = np.zeros(self.nv)
        c = self.body_v
        w, u = v[3:6], v[:3]
        out[c + 3:c + 6] = _rotation_xyzw(q[3:7]) @ np.array(
            [w[1] * u[2] - w[2] * u[1], w[2] * u[0] - w[0] * u[2], w[0] * u[1] - w[1] * u[0]])
        return out


class DrakeFullOrderController:
    """ffct's full-order controller on Drake's kernels (optional extra ``peers``).

    Same semantics as :class:`~ffct.controllers.FullOrderController` with the
    default posture (see :class:`~ffct.peers.spart.SpartFullOrderController`).

    Args:
        robot: A free-flyer robot loaded from a URDF (see :class:`DrakeModel`).
        tasks: Endpoint tasks; ``desired_accel`` stacks their LOCAL_WORLD_ALIGNED rows.
        urdf: The URDF to parse; default ``robot.source``.
        kv: Joint velocity damping of the redundancy resolution [1/s].

    Raises:
        PeerUnavailableError, PeerModelError: See :class:`DrakeModel`; also a task
            frame Drake has no body for, or more task rows than joints.
    """

    name = "drake"

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask, *,
                 urdf: str | os.PathLike[str] | None = None, kv: float = 2.0) -> None:
        self.model = DrakeModel(robot, urdf)
        self.robot = robot
        bound = bind_tasks(robot, tasks)
        self.task_dim = sum(t.dim for t in bound)
        if self.task_dim > robot.n_joints:
            raise PeerModelError(f"Drake full-order: {self.task_dim} task rows for "
                                 f"{robot.n_joints} joints")
        self._frames = [(self.model.frame(t.task.frame),
                         np.array([(r + 3) % 6 for r in t.rows])) for t in bound]
        self.kv = float(kv)
        self._kv_wrt = self.model.tree.JacobianWrtVariable.kV
        self._origin = np.zeros(3)

    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray) -> PeerResult:
        """One control step: ffct's (q, v) and task accelerations to joint torques."""
        m = self.model
        plant, ctx, world, wrt, origin = m.plant, m.context, m.world, self._kv_wrt, self._origin
        m.set_state(q, v)
        mass = plant.CalcMassMatrix(ctx)
        bias = plant.CalcBiasTerm(ctx)
        jac, drift = [], []
        for frame, rows in self._frames:
            jac.append(plant.CalcJacobianSpatialVelocity(ctx, wrt, frame, origin, world,
                                                         world)[rows])
            acc = plant.CalcBiasSpatialAcceleration(ctx, wrt, frame, origin, world, world)
            drift.append(np.concatenate([acc.rotational(), acc.translational()])[rows])
        jac = np.vstack(jac)
        b, cols = m.body_rows, m.joint_cols
        vdot_b, vdot_m = generalized_jacobian_solve(
            mass[np.ix_(b, b)], mass[np.ix_(b, cols)], bias[b], jac[:, b], jac[:, cols],
            desired_accel - np.concatenate(drift), -self.kv * v[m.v_from])
        vdot = np.zeros(m.nv)
        vdot[b] = vdot_b
        vdot[cols] = vdot_m
        force = plant.CalcInverseDynamics(ctx, vdot, m.forces)
        tau = np.empty(self.robot.n_joints)
        tau[m.v_from - self.robot.body_nv] = force[cols]
        return PeerResult(tau, vdot, force[b])
