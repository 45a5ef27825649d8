"""The generalized-Jacobian controller (Umetani and Yoshida), for closed-loop comparisons.

The paper's introduction names the alternatives to its augmented Jacobian: the
generalized Jacobian of Umetani and Yoshida (used by Masutani et al. with Jacobian
transpose control) and generalized inverses. With the equations of motion solved for
the body, the generalized Jacobian maps joint accelerations to endpoint
accelerations of the free-floating robot; a computed-torque controller on it is::

    H = [[H_b, H_bm], [H_mb, H_m]],  c = [c_b; c_m]        (mass matrix, bias)
    J* = J_m - J_b H_b^-1 H_bm                             (generalized Jacobian)
    J* qdd_m = a_des - J-dot v + J_b H_b^-1 c_b             (joint accelerations)
    qdd_b = -H_b^-1 (H_bm qdd_m + c_b)                     (body: no external force)
    tau = H_mb qdd_b + H_m qdd_m + c_m

It computes what the full-order controller computes (zero momentum rate), by another
route: written here in numpy on Pinocchio's ``crba`` and ``nonLinearEffects``,
independently of :mod:`ffct.controllers`, so that the two cross-check; the benchmark's
generalized-Jacobian baseline is this controller, timed. Redundant tasks take the joint
acceleration closest to ``-kv v_m`` (the controllers' default posture objective).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ffct.controllers.base import ControlResult, TaskState
from ffct.errors import BaseKindError, TaskError
from ffct.robot import Robot
from ffct.tasks import LWA, EndpointTask, bind_tasks

__all__ = ["GeneralizedJacobianController"]


class GeneralizedJacobianController:
    """Computed torque on the generalized Jacobian: ``compute(q, v, a_des) -> ControlResult``.

    Args:
        robot: The controller's model of a free-floating robot.
        tasks: Endpoint tasks.
        kv: Joint velocity damping of the posture objective for redundant tasks [1/s].

    Raises:
        BaseKindError: A fixed-base robot.
        TaskError: More task rows than joint columns.
    """

    name = "generalized-Jacobian"

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask,
                 kv: float = 2.0) -> None:
        if robot.base == "fixed":
            raise BaseKindError(robot.base, ("free-flyer", "planar"),
                                "the generalized-Jacobian controller needs a free-floating base")
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.tasks = bind_tasks(robot, tasks)
        self.nb, self.nv = robot.body_nv, robot.nv
        self.task_dim = sum(t.dim for t in self.tasks)
        if self.task_dim > self.nv - self.nb:
            raise TaskError(f"generalized Jacobian: {self.task_dim} task rows for "
                            f"{self.nv - self.nb} joint columns")
        self.kv = float(kv)

    @property
    def task_labels(self) -> tuple[str, ...]:
        """Labels of the tasks, in the order of the rows of ``desired_accel``."""
        return tuple(t.label for t in self.tasks)

    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray) -> ControlResult:
        """One control step: accelerations from the generalized Jacobian, then torques."""
        h, c, jac, djac = self.rows(q, v)
        qdd = self.solve(h, c, jac, djac, v, desired_accel)
        return ControlResult(h @ qdd + c, qdd, self.nb)

    def rows(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, ...]:
        """The Pinocchio calls: mass matrix H (symmetric), bias c, stacked task J and J-dot."""
        model, data = self.model, self.data
        h = pin.crba(model, data, q)
        h = np.triu(h) + np.triu(h, 1).T
        c = pin.nonLinearEffects(model, data, q, v)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        jac = np.vstack([pin.getFrameJacobian(model, data, t.frame_id, LWA)[t.row_sel]
                         for t in self.tasks])
        djac = np.vstack([pin.getFrameJacobianTimeVariation(model, data, t.frame_id,
                                                            LWA)[t.row_sel]
                          for t in self.tasks])
        return h, c, jac, djac

    def solve(self, h: np.ndarray, c: np.ndarray, jac: np.ndarray, djac: np.ndarray,
              v: np.ndarray, desired_accel: np.ndarray) -> np.ndarray:
        """The Jacobian-solve stage: generalized Jacobian, task solve, body rows -> qdd."""
        nb = self.nb
        hb = h[:nb, :nb]
        hb_hbm = np.linalg.solve(hb, h[:nb, nb:])
        hb_cb = np.linalg.solve(hb, c[:nb])
        jb, jm = jac[:, :nb], jac[:, nb:]
        j_star = jm - jb @ hb_hbm  # the generalized Jacobian
        rhs = np.asarray(desired_accel, float) - djac @ v + jb @ hb_cb
        if j_star.shape[0] == j_star.shape[1]:
            qdd_m = np.linalg.solve(j_star, rhs)
        else:  # least norm from the posture objective's preferred acceleration
            x0 = -self.kv * v[nb:]
            qdd_m = x0 + j_star.T @ np.linalg.solve(j_star @ j_star.T, rhs - j_star @ x0)
        return np.concatenate([-hb_hbm @ qdd_m - hb_cb, qdd_m])  # body: H_b qdd + c_b = 0

    def task_state(self, q: np.ndarray, v: np.ndarray) -> list[TaskState]:
        """Pose and velocity of every task frame, LOCAL_WORLD_ALIGNED (for the PD law)."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        out = []
        for t in self.tasks:
            placement = pin.updateFramePlacement(model, data, t.frame_id)
            twist = pin.getFrameVelocity(model, data, t.frame_id, LWA)
            out.append(TaskState(placement.translation.copy(), placement.rotation.copy(),
                                 twist.linear.copy(), twist.angular.copy()))
        return out

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(robot={self.robot.name!r}, "
                f"tasks=[{', '.join(self.task_labels)}])")
