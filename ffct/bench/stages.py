"""What the suite times besides the whole step: the solve stage and the library floor.

- The *stage* of a controller: its Jacobian-solve kernels on rows Pinocchio computed
  beforehand (from the library's rows to accelerations).
- The *floor* of a controller step: the summed time of exactly the Pinocchio calls
  the step makes (:func:`pinocchio_floor`), what a compiled implementation would
  still pay, against which the Python overhead of ffct is measured.
- The *C++ floor*: the same library calls timed inside compiled code, when ffct's
  compiled backend provides it (:func:`cpp_floor`); a compiled whole step may go
  below the Python-call floor, so it is measured against this one as well.

These functions reach into the controllers' compiled-path internals, so they change
with them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ffct.bench.timing import SelfTimed
from ffct.controllers import (
    Controller,
    FixedBaseController,
    FullOrderController,
    SimplifiedController,
)
from ffct.tasks import LWA

__all__ = ["CPP_FLOOR_HOOK", "cpp_floor", "full_stage", "pinocchio_floor", "simplified_stage"]

#: Where the compiled backend provides its C++ floor: module and function name. The
#: function is ``floor_timer(controller, q, v) -> run``, where ``run(n)`` makes the
#: library calls of ``n`` steps of ``controller`` inside C++ and returns the time per
#: step [s]; it raises ``ValueError`` for a controller it has no compiled step for.
CPP_FLOOR_HOOK = ("ffct._native", "floor_timer")


def pinocchio_floor(controller: Controller, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """A callable making exactly the Pinocchio calls of ``controller.compute`` (no QP).

    Raises:
        TypeError: A controller class this function does not know.
    """
    model, data = controller.model, controller.model.createData()
    frames = [t.frame_id for t in controller.tasks]
    qdd = np.zeros(controller.nv)
    jac, jac_dot = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation
    if isinstance(controller, FullOrderController):
        first = pin.computeCentroidalMapTimeVariation
    elif isinstance(controller, SimplifiedController | FixedBaseController):
        first = pin.computeJointJacobiansTimeVariation
    else:
        raise TypeError(f"no floor for {type(controller).__name__}")

    def floor() -> None:
        first(model, data, q, v)
        for f in frames:
            jac(model, data, f, LWA)
            jac_dot(model, data, f, LWA)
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
    """The simplified step's kernel calls on rows Pinocchio computed beforehand."""
    from ffct import kernels

    model, data = c.model, c.data
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    jac, jac_dot = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation
    calls = []
    for fa, sa, fb, sb in c._pairs:
        ja, dja = jac(model, data, fa, LWA), jac_dot(model, data, fa, LWA)
        jb, djb = (ja, dja) if sb < 0 else (jac(model, data, fb, LWA),
                                            jac_dot(model, data, fb, LWA))
        calls.append((ja, dja, jb, djb, sa, sb))
    for start, block in c._stacked:
        j, dj = c._stack(block)
        calls.append((j, dj, j, dj, start, -1))
    index, state, blocks = c._index, c._state, kernels.simplified_blocks
    qdd = np.zeros(c.nv)

    def stage() -> np.ndarray:
        for ja, dja, jb, djb, sa, sb in calls:
            blocks(ja, dja, jb, djb, v, a, index, sa, sb, state, qdd)
        return qdd

    return stage


def full_stage(c: FullOrderController, q: np.ndarray, v: np.ndarray,
                a: np.ndarray) -> Callable[[], np.ndarray]:
    """The full-order step's kernel calls on rows Pinocchio computed beforehand."""
    from ffct import kernels

    model, data = c.model, c.data
    pin.computeCentroidalMapTimeVariation(model, data, q, v)
    ag, dag = data.Ag.copy(), data.dAg.copy()
    rows = [(pin.getFrameJacobian(model, data, fid, LWA),
             pin.getFrameJacobianTimeVariation(model, data, fid, LWA), index, offset)
            for fid, index, offset in c._plan]
    aug, rhs, rate, qdd = c._aug, c._rhs, c._zero_rate, np.empty(c.nv)
    solve, momentum, gather = c._solve, kernels.momentum_rows, kernels.gather_task

    def stage() -> np.ndarray:
        momentum(ag, dag, v, rate, c.momentum_rows, aug, rhs)
        for j, dj, index, offset in rows:
            gather(j, dj, v, a, index, offset, aug, rhs)
        if solve is None:
            kernels.full_augmented(aug, rhs, qdd)
        else:
            solve(aug, rhs, c.nb, v, c._params, c._xref, qdd)
        return qdd

    return stage
