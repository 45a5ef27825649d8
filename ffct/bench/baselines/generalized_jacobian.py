"""The SpaceDyn/SPART-style full-order baseline: explicit generalized Jacobian, in numpy.

What a user of SpaceDyn or SPART would write: the full mass matrix ``H``
(``pin.crba``) and bias ``c`` (``pin.nonLinearEffects``), an explicit inverse of its
body block, the generalized Jacobian ``J* = J_m - J_b H_b^-1 H_bm`` (Umetani and
Yoshida), the task solve in the joint columns, the body accelerations from the body
rows of the equations of motion, and the torques ``tau = H_m qdd + c_m`` from the
mass matrix already at hand. It computes what
:class:`~ffct.controllers.FullOrderController` computes (zero momentum rate; the same
least-norm posture objective for redundant tasks).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from ffct.bench.baselines.base import BaselineResult, free_floating, redundant_solve
from ffct.errors import TaskError
from ffct.robot import Robot
from ffct.tasks import LWA, EndpointTask, bind_tasks

__all__ = ["GeneralizedJacobianBaseline"]


class GeneralizedJacobianBaseline:
    """SpaceDyn/SPART-style full-order controller: explicit generalized Jacobian, numpy.

    Args:
        robot: A free-floating robot.
        tasks: Endpoint tasks (as for the ffct controllers).
        kv: Joint velocity damping of the posture objective for redundant tasks
            [1/s] (ffct's default :class:`~ffct.controllers.Posture`).

    Raises:
        BaseKindError: A fixed-base robot.
        TaskError: More task rows than joint columns.
    """

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask,
                 kv: float = 2.0) -> None:
        free_floating(robot, "generalized-Jacobian")
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.tasks = bind_tasks(robot, tasks)
        self.nb = robot.body_nv
        self.task_dim = sum(t.dim for t in self.tasks)
        if self.task_dim > robot.nv - self.nb:
            raise TaskError(f"generalized Jacobian: {self.task_dim} task rows for "
                            f"{robot.nv - self.nb} joint columns")
        self.kv = float(kv)

    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray) -> BaselineResult:
        """One control step (zero momentum rate, desired task accelerations)."""
        h, c, jac, djac = self.rows(q, v)
        qdd = self.solve(h, c, jac, djac, v, desired_accel)
        nb = self.nb
        return BaselineResult(h[nb:] @ qdd + c[nb:], qdd)  # tau = H_m qdd + c_m

    def rows(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, ...]:
        """The Pinocchio calls: mass matrix H, bias c, stacked task J and J-dot."""
        model, data = self.model, self.data
        h = pin.crba(model, data, q)  # full symmetric mass matrix (pin >= 3)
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
        """The Jacobian-solve stage: generalized Jacobian, task solve, body rows."""
        nb = self.nb
        hb_inv = np.linalg.inv(h[:nb, :nb])
        h_bm = h[:nb, nb:]
        j_b, j_m = jac[:, :nb], jac[:, nb:]
        j_star = j_m - j_b @ hb_inv @ h_bm  # the generalized Jacobian
        rhs = desired_accel - djac @ v + j_b @ (hb_inv @ c[:nb])
        if j_star.shape[0] == j_star.shape[1]:
            qdd_m = np.linalg.solve(j_star, rhs)
        else:
            qdd_m = redundant_solve(j_star, rhs, -self.kv * v[nb:])
        qdd_b = -hb_inv @ (h_bm @ qdd_m + c[:nb])  # body rows: H_b qdd + c_b = 0
        return np.concatenate([qdd_b, qdd_m])

    def stage(self, q: np.ndarray, v: np.ndarray,
              desired_accel: np.ndarray) -> Callable[[], np.ndarray]:
        """The Jacobian-solve stage alone, on rows computed once for ``(q, v)``."""
        rows = self.rows(q, v)
        return lambda: self.solve(*rows, v, desired_accel)

    def floor(self, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
        """A callable making exactly the Pinocchio calls of :meth:`compute`."""
        model, data = self.model, self.model.createData()
        frames = [t.frame_id for t in self.tasks]
        jac, jac_dot = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation

        def floor() -> None:
            pin.crba(model, data, q)
            pin.nonLinearEffects(model, data, q, v)
            pin.computeJointJacobiansTimeVariation(model, data, q, v)
            for f in frames:
                jac(model, data, f, LWA)
                jac_dot(model, data, f, LWA)

        return floor
