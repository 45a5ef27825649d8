"""The full-order controller: momentum-rate rows plus endpoint rows over all of v.

The paper's Eqs. (6)-(8), on Pinocchio's centroidal momentum map: the system
momentum about the centre of mass, world axes, is ``h = A_g v`` and its rate
``h-dot = A_g qdd + A_g-dot v``. Stacked on the endpoint rows ``a = J qdd + J-dot v``
this is the augmented Jacobian equation (Eq. 7), square for the paper's robots:

    [ A_g ] qdd = [ h-dot_des - A_g-dot v ]
    [ J   ]       [ a_des     - J-dot v   ]

``h-dot_des`` is zero without thrusters (momentum is conserved), or the external
wrench's momentum rate. A planar robot keeps the rows linear x, y and angular z.

Two solves that give the same answer:

- ``method="augmented"``: the paper's single solve of the whole system (Eq. 8);
  redundant task sets solve the equivalent KKT system;
- ``method="structured"``: eliminate the body columns through the body block
  ``H_b`` of the momentum rows (invertible: the system's composite inertia), then
  solve the reduced system in the joint columns, whose matrix is the generalized
  Jacobian of Umetani and Yoshida, ``J* = J_m - J_b H_b^-1 H_m``:

      qdd_b = H_b^-1 (h-dot_des - A_g-dot v - H_m qdd_m)
      J* qdd_m = a_des - J-dot v - J_b H_b^-1 (h-dot_des - A_g-dot v)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ffct import kernels
from ffct.controllers.base import Controller, DenseRows, Limits, Posture
from ffct.errors import BaseKindError, ConfigurationError, TaskError
from ffct.robot import Robot
from ffct.solve import COND_LIMIT
from ffct.tasks import LWA, PLANAR_ROWS, EndpointTask

_frame_jacobian = pin.getFrameJacobian
_frame_jacobian_dot = pin.getFrameJacobianTimeVariation
_gather_task = kernels.gather_task

METHODS = ("augmented", "structured")


class FullOrderController(Controller):
    """Full-order CT controller for a free-floating robot, Eqs. (6)-(8).

    Args:
        robot: The controller's robot model (base "free-flyer" or "planar").
        tasks: Endpoint tasks.
        method: "augmented" (the paper's single solve) or "structured" (body
            columns eliminated through the momentum rows' body block).
        damping, posture, cond_limit, limits: See
            :class:`~ffct.controllers.base.Controller`.

    Raises:
        BaseKindError: A fixed-base robot (use the fixed-base controller).
        TaskError: More task rows than joint columns, or an unknown method.
    """

    name = "full-order"

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask, *,
                 method: str = "augmented", damping: float = 0.0,
                 posture: Posture | None = None, cond_limit: float = COND_LIMIT,
                 limits: Limits | None = None) -> None:
        if robot.base == "fixed":
            raise BaseKindError(robot.base, ("free-flyer", "planar"),
                                "the full-order controller needs a free-floating base; "
                                "for base='fixed' use FixedBaseController")
        if method not in METHODS:
            raise TaskError(f"unknown full-order method {method!r}; methods are: "
                            f"{', '.join(METHODS)}")
        super().__init__(robot, tasks, damping=damping, posture=posture, cond_limit=cond_limit,
                         limits=limits)
        self.method = method
        self.matrix_name = ("augmented Jacobian" if method == "augmented"
                            else "generalized Jacobian J*")
        nb, nv, m = self.nb, self.nv, self.task_dim
        if m > nv - nb:
            raise TaskError(f"full-order Jacobian: over-determined, {nb} momentum + {m} task "
                            f"rows for {nv} columns; remove task rows")
        self.momentum_rows = np.asarray(PLANAR_ROWS if robot.base == "planar" else range(6),
                                        np.int64)
        self.redundant = m < nv - nb
        self._plan = [(t.frame_id, kernels.block_index(t.rows, range(sl.start, sl.stop), []),
                       nb + sl.start) for t, sl in zip(self.tasks, self.task_slices, strict=True)]
        self._aug = np.zeros((nb + m, nv))
        self._rhs = np.zeros(nb + m)
        self._zero_rate = np.zeros(nb)
        if method == "structured":
            self._solve = kernels.full_structured
        elif self.redundant or self.damping2:
            self._solve = kernels.full_kkt
        else:
            self._solve = None

    def _rate(self, momentum_rate: np.ndarray | None) -> np.ndarray:
        if momentum_rate is None:
            return self._zero_rate
        rate = np.asarray(momentum_rate, dtype=float)
        if rate.shape != (self.nb,):
            raise ConfigurationError("momentum_rate", f"expected shape ({self.nb},) (linear, "
                                     "then angular, about the centre of mass, world axes), "
                                     f"got {rate.shape}")
        return rate

    def _accelerations(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                       momentum_rate: np.ndarray | None = None) -> tuple[np.ndarray,
                                                                         np.ndarray, float]:
        model, data, aug, rhs = self.model, self.data, self._aug, self._rhs
        rate = self._rate(momentum_rate)
        # A_g and A_g-dot; this also computes data.J and data.dJ for the frame rows
        pin.computeCentroidalMapTimeVariation(model, data, q, v)
        kernels.momentum_rows(data.Ag, data.dAg, v, rate, self.momentum_rows, aug, rhs)
        for fid, index, offset in self._plan:
            _gather_task(_frame_jacobian(model, data, fid, LWA),
                         _frame_jacobian_dot(model, data, fid, LWA), v, desired, index, offset,
                         aug, rhs)
        qdd = np.empty(self.nv)
        if self._solve is None:  # Eq. (8): one LU of the square augmented Jacobian
            cond = kernels.full_augmented(aug, rhs, qdd)
        else:
            cond = self._solve(aug, rhs, self.nb, v, self._params, self._xref, qdd)
        return qdd, v, cond

    def _dense_rows(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                    momentum_rate: np.ndarray | None = None) -> DenseRows:
        rate = self._rate(momentum_rate)
        pin.computeCentroidalMapTimeVariation(self.model, self.data, q, v)
        rows = self.momentum_rows
        hard = (self.data.Ag[rows].copy(), rate - (self.data.dAg @ v)[rows])
        task = self._task_rows_dense(v, desired)
        return DenseRows(hard, task, np.arange(self.nv), np.zeros(self.nv), v)
