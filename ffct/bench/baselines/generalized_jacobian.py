"""The SpaceDyn/SPART-style full-order baseline: explicit generalized Jacobian, in numpy.

What a user of SpaceDyn or SPART would write: the full mass matrix ``H``
(``pin.crba``) and bias ``c`` (``pin.nonLinearEffects``), solves with its body
block, the generalized Jacobian ``J* = J_m - J_b H_b^-1 H_bm`` (Umetani and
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

from ffct.analysis.generalized_jacobian import GeneralizedJacobianController
from ffct.bench.baselines.base import BaselineResult, free_floating
from ffct.robot import Robot
from ffct.tasks import LWA, EndpointTask

__all__ = ["GeneralizedJacobianBaseline"]


class GeneralizedJacobianBaseline(GeneralizedJacobianController):
    """SpaceDyn/SPART-style full-order controller: explicit generalized Jacobian, numpy.

    The closed-loop comparison's
    :class:`~ffct.analysis.generalized_jacobian.GeneralizedJacobianController`, timed:
    its Pinocchio calls (:meth:`rows`), its Jacobian-solve stage (:meth:`solve`), and
    the torques ``tau = H_m qdd + c_m`` from the mass matrix at hand.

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
        super().__init__(robot, tasks, kv)

    def compute(self, q: np.ndarray, v: np.ndarray,  # type: ignore[override]
                desired_accel: np.ndarray) -> BaselineResult:
        """One control step (zero momentum rate, desired task accelerations)."""
        h, c, jac, djac = self.rows(q, v)
        qdd = self.solve(h, c, jac, djac, v, desired_accel)
        nb = self.nb
        return BaselineResult(h[nb:] @ qdd + c[nb:], qdd)  # tau = H_m qdd + c_m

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
