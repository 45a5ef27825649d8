"""Many control steps in one call: ``controller.compute_many(q, v, desired)``.

A trajectory, a batch of Monte-Carlo samples or a learning data set asks a controller
for its step at many states. :func:`compute_many` takes them stacked, ``q`` (N, nq),
``v`` (N, nv), ``desired`` (N, task_dim) and each extra input (N, its size), and
returns a :class:`ControlBatch`: the rows of N :meth:`~ffct.controllers.base.Controller.compute`
calls. On the compiled step the loop over the states runs in C++ with the GIL released,
optionally split over ``threads`` threads (each on its own copy of the step: a step
keeps buffers), and gives the one-by-one calls' numbers bit for bit; on the Python
path it calls ``compute`` per state. A state that ``compute`` refuses (a singular
equation, a non-unit quaternion, non-finite input) raises that call's error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ffct.errors import ConfigurationError

__all__ = ["ControlBatch", "compute_many"]


@dataclass(frozen=True, eq=False)
class ControlBatch:
    """N control steps, stacked (the fields of N :class:`~ffct.controllers.ControlResult`).

    Attributes:
        generalized_force: RNEA's output at each state's planned accelerations, (N, nv).
        qdd: Planned accelerations, (N, nv).
        condition: Condition number of each solved equation (the compiled step's
            bound or estimate, as ``controller.last_condition``), (N,).
        body_nv: Number of body rows.
        arm_inertia_ratio: The simplified controllers' indicator per state, (N,), or None.
        grasp_wrenches: A closed chain's grasp wrenches, (N, 2, 6), or None.
        squeeze: A closed chain's squeeze force [N], (N,), or None.
    """

    generalized_force: np.ndarray
    qdd: np.ndarray
    condition: np.ndarray
    body_nv: int
    arm_inertia_ratio: np.ndarray | None = None
    grasp_wrenches: np.ndarray | None = None
    squeeze: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.qdd)

    @property
    def tau(self) -> np.ndarray:
        """Joint torques [N m or N], (N, n_joints), in v order."""
        return self.generalized_force[:, self.body_nv:]


def _stacked(x: object, n: int | None, width: int, what: str) -> np.ndarray:
    arr = np.ascontiguousarray(x, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != width or (n is not None and arr.shape[0] != n):
        rows = "N" if n is None else str(n)
        raise ConfigurationError(what, f"expected shape ({rows}, {width}), got {arr.shape}")
    return arr


def _steps(controller: Any, threads: int) -> list[Any]:
    """The controller's compiled step and copies of it, one per thread (kept with it)."""
    from ffct import _native

    steps = [controller._step.__self__]
    extra = getattr(controller, "_thread_steps", None) or []
    while len(extra) < threads - 1:
        extra.append(_native.step_for(controller).model_check)
    controller._thread_steps = extra
    return steps + extra[: threads - 1]


def compute_many(controller: Any, q: object, v: object, desired: object, *, threads: int = 1,
                 **inputs: object) -> ControlBatch:
    """``controller.compute`` at N states (module docstring).

    Args:
        controller: A :class:`~ffct.controllers.base.Controller`.
        q: Configurations, (N, nq).
        v: Velocities, (N, nv).
        desired: Desired task accelerations, (N, task_dim).
        threads: Threads of the compiled loop over the states (>= 1).
        **inputs: The controller's extra inputs, each (N, its size) (``momentum_rate``,
            ``body_accel``).

    Raises:
        ConfigurationError: Arrays of the wrong shapes, an unknown input, ``threads`` < 1.
        FfctError: What ``compute`` raises at the first state it refuses.
    """
    c = controller
    if not (isinstance(threads, int) and threads >= 1):
        raise ConfigurationError("threads", f"must be an integer >= 1, got {threads!r}")
    qs = _stacked(q, None, c.model.nq, "q")
    n = qs.shape[0]
    vs = _stacked(v, n, c.nv, "v")
    a = _stacked(desired, n, c.task_dim, "desired_accel")
    if inputs:
        c._check_inputs(inputs)
    given = {k: np.asarray(x, dtype=float) for k, x in inputs.items() if x is not None}
    for k, x in given.items():
        if x.ndim != 2 or x.shape[0] != n:
            raise ConfigurationError(k, f"expected one row per state, ({n}, size), got {x.shape}")

    def row(i: int) -> dict[str, np.ndarray]:
        return {k: x[i] for k, x in given.items()}

    if c._step is None:  # the Python reference, one state at a time
        results, conds = [], []
        for i in range(n):
            results.append(c.compute(qs[i], vs[i], a[i], **row(i)))
            conds.append(c.last_condition)
        return _from_results(c, results, np.array(conds, dtype=float))
    from ffct import _native

    extra = None
    if given or c._native_extra({}) is not None:
        rows = [c._native_extra(row(i)) for i in range(n)]
        extra = None if rows[0] is None else np.ascontiguousarray(np.stack(rows), dtype=float)
    nv = c.nv
    force, qdd = np.empty((n, nv)), np.empty((n, nv))
    cond, ratio, ok = np.empty(n), np.empty(n), np.empty(n, dtype=np.int8)
    coop = bool(c._step.__self__.cooperative)
    wrenches = np.empty((n, 2, 6)) if coop else None
    squeeze = np.empty(n) if coop else None
    wcond = np.empty(n) if coop else None
    _native._ext.compute_many(_steps(c, threads), qs, vs, a, extra, force, qdd, cond, ratio,
                              wrenches, squeeze, wcond, ok)
    # what compute() judges after the step (Controller._compute_native, _finish_native)
    bad = (ok == 0) | ~(cond <= c.cond_limit)
    if c.damping:
        bad &= ~((ok == 1) & np.isfinite(cond))
    if coop:
        bad |= ~(wcond <= c.wrenches.cond_limit)
    for i in np.flatnonzero(bad):
        c.compute(qs[i], vs[i], a[i], **row(int(i)))  # raises the one-by-one call's error
    if n:
        c.last_condition = float(cond[-1])
    if c._native_ratio(math.nan) is None:  # not a simplified controller: no indicator
        ratio = None
    elif np.any(np.isfinite(ratio)):
        c._native_ratio(float(np.nanmax(ratio)))  # the warning of a large indicator, once
    return ControlBatch(force, qdd, cond, c.nb, ratio, wrenches, squeeze)


def _from_results(c: Any, results: list[Any], cond: np.ndarray) -> ControlBatch:
    nv, n = c.nv, len(results)
    if not n:
        return ControlBatch(np.empty((0, nv)), np.empty((0, nv)), cond, c.nb)
    ratio = [r.arm_inertia_ratio for r in results]
    coop = hasattr(results[0], "grasp_wrenches")
    return ControlBatch(
        np.stack([r.generalized_force for r in results]), np.stack([r.qdd for r in results]),
        cond, c.nb, None if ratio[0] is None else np.array(ratio, dtype=float),
        np.stack([r.grasp_wrenches for r in results]) if coop else None,
        np.array([r.squeeze for r in results]) if coop else None)
