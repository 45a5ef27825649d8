"""The fixed-base controller, Eqs. (1)-(5): one solve of all task rows, then RNEA.

Written independently of the simplified controller (one stacked solve, no body
handling), so that the two cross-check each other on a fixed-base robot.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ffct import kernels
from ffct.controllers.base import Controller, DenseRows, Limits, Posture
from ffct.errors import BaseKindError, TaskError
from ffct.robot import Robot
from ffct.solve import COND_LIMIT
from ffct.tasks import LWA, EndpointTask


class FixedBaseController(Controller):
    """CT endpoint controller for a fixed-base robot: ``qdd = J^-1 (a_des - J-dot v)``.

    Raises:
        BaseKindError: The robot is not fixed-base.
        TaskError: More task rows than joints.
    """

    name = "fixed-base"

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask, *,
                 damping: float = 0.0, posture: Posture | None = None,
                 cond_limit: float = COND_LIMIT, limits: Limits | None = None) -> None:
        if robot.base != "fixed":
            raise BaseKindError(robot.base, ("fixed",),
                                f"the fixed-base controller needs base='fixed', got "
                                f"{robot.base!r}; use FullOrderController or "
                                "SimplifiedController")
        super().__init__(robot, tasks, damping=damping, posture=posture, cond_limit=cond_limit,
                         limits=limits)
        if self.task_dim > self.nv:
            raise TaskError(f"fixed-base Jacobian: over-determined, {self.task_dim} task rows "
                            f"for {self.nv} joints")
        self._plan = [(t.frame_id, kernels.block_index(t.rows, range(sl.start, sl.stop), []),
                       sl.start) for t, sl in zip(self.tasks, self.task_slices, strict=True)]
        self._jac = np.zeros((self.task_dim, self.nv))
        self._rhs = np.zeros(self.task_dim)

    def _accelerations(self, q: np.ndarray, v: np.ndarray,
                       desired: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        model, data, jac, rhs = self.model, self.data, self._jac, self._rhs
        pin.computeJointJacobiansTimeVariation(model, data, q, v)  # Eqs. (1) and (3)
        for fid, index, offset in self._plan:
            kernels.gather_task(pin.getFrameJacobian(model, data, fid, LWA),
                                pin.getFrameJacobianTimeVariation(model, data, fid, LWA),
                                v, desired, index, offset, jac, rhs)
        qdd = np.empty(self.nv)
        cond = kernels.dense_solve(jac, rhs, v, self._params, self._xref, qdd)  # Eq. (5)
        return qdd, v, cond

    def _dense_rows(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray) -> DenseRows:
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, v)
        empty = (np.zeros((0, self.nv)), np.zeros(0))
        return DenseRows(empty, self._task_rows_dense(v, desired), np.arange(self.nv),
                         np.zeros(self.nv), v)
