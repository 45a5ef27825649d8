"""What the suite times besides the whole step: the solve stage and the library floor.

- The *stage* of a controller: the solve of its Equation on rows Pinocchio computed
  beforehand (from the library's rows to accelerations).
- The *floor* of a controller step: the summed time of exactly the Pinocchio calls
  the step makes (:func:`pinocchio_floor`), what a compiled implementation would
  still pay, against which the Python overhead of ffct is measured.
- The *C++ floor*: the same library calls timed inside compiled code, when ffct's
  compiled backend provides it (:func:`cpp_floor`); a compiled whole step may go
  below the Python-call floor, so it is measured against this one as well.

These functions use the controllers' ``equation`` and ``solve`` steps, so they change
with them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ffct.bench.timing import SelfTimed
from ffct.controllers import Controller, FullOrderController, SimplifiedController
from ffct.tasks import LWA

__all__ = ["CPP_FLOOR_HOOK", "cpp_floor", "full_stage", "pinocchio_floor", "simplified_stage"]

#: Where the compiled backend provides its C++ floor: module and function name. The
#: function is ``floor_timer(controller, q, v) -> run``, where ``run(n)`` makes the
#: library calls of ``n`` steps of ``controller`` inside C++ and returns the time per
#: step [s]; it raises ``ValueError`` for a controller it has no compiled step for.
CPP_FLOOR_HOOK = ("ffct._native", "floor_timer")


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


def cpp_floor(controller: Controller, q: np.ndarray, v: np.ndarray) -> SelfTimed | None:
    """The C++ floor of ``controller``'s step (:data:`CPP_FLOOR_HOOK`), or None.

    None when ffct has no compiled backend, the backend is not available here (its
    module's ``available`` is False) or it has no compiled step for this controller.
    """
    module, name = CPP_FLOOR_HOOK
    try:
        native = importlib.import_module(module)
    except ImportError:
        return None
    timer = getattr(native, name, None)
    if timer is None or not getattr(native, "available", True):
        return None
    try:
        return SelfTimed(timer(controller, q, v))
    except ValueError:
        return None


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
