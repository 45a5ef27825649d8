"""What the suite times besides the whole step: the solve stage and the library floor.

- The *stage* of a controller: the solve of its Equation on rows Pinocchio computed
  beforehand (from the library's rows to accelerations).
- The *floor* of a controller step: the summed time of exactly the Pinocchio calls
  the step makes (:func:`pinocchio_floor`), what a compiled implementation would
  still pay, against which the Python overhead of ffct is measured.

These functions use the controllers' ``equation`` and ``solve`` steps, so they change
with them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ffct.controllers import Controller, FullOrderController, SimplifiedController
from ffct.tasks import LWA

__all__ = ["full_stage", "pinocchio_floor", "simplified_stage"]


def pinocchio_floor(controller: Controller, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """A callable making exactly the Pinocchio calls of ``controller.compute`` (no QP).

    The controller's kinematics pass (forward kinematics at zero acceleration, then
    the centroidal map and momentum rate with momentum rows, else the joint
    Jacobians), each endpoint task's Jacobian and classical acceleration, and RNEA.

    Raises:
        TypeError: Not a controller, or a task that is not a frame task.
    """
    if not isinstance(controller, Controller):
        raise TypeError(f"no floor for {type(controller).__name__}")
    model, data = controller.model, controller.model.createData()
    frames = []
    for t in controller.tasks:
        if not hasattr(t, "frame_id"):
            raise TypeError(f"no floor for task {t.label}")
        frames.append(t.frame_id)
    qdd, zero = np.zeros(controller.nv), np.zeros(controller.nv)
    momentum = bool(controller.momentum_rows)
    jac, acc = pin.getFrameJacobian, pin.getFrameClassicalAcceleration

    def floor() -> None:
        pin.forwardKinematics(model, data, q, v, zero)
        if momentum:
            pin.computeCentroidalMap(model, data, q)
            pin.computeCentroidalMomentumTimeVariation(model, data)
        else:
            pin.computeJointJacobians(model, data)
        for f in frames:
            jac(model, data, f, LWA)
            acc(model, data, f, LWA)
        pin.rnea(model, data, q, v, qdd)

    return floor


def simplified_stage(c: SimplifiedController, q: np.ndarray, v: np.ndarray,
                     a: np.ndarray) -> Callable[[], np.ndarray]:
    """The simplified step's solve of its Equation, built beforehand (rows from Pinocchio)."""
    eq = c.equation(q, v, a)
    return lambda: c.solve(eq).qdd


def full_stage(c: FullOrderController, q: np.ndarray, v: np.ndarray,
               a: np.ndarray) -> Callable[[], np.ndarray]:
    """The full-order step's solve of its Equation, built beforehand (rows from Pinocchio)."""
    eq = c.equation(q, v, a)
    return lambda: c.solve(eq).qdd
