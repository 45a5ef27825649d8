"""The compiled control step (``ffct._native_ext``), or why it is not available.

The package build (``CMakeLists.txt``) compiles, when it can, one C++ extension that
runs a whole control step in one call: the kinematics pass, the rows of every task
(Jacobian and drift, CORE_SPEC.md), the solve and RNEA, on Pinocchio's C++ library as
the ``libpinocchio`` wheel ships it. The step copies the very ``pin.Model`` the Python
side holds (payloads, locked joints and scaled masses included).

When the extension is missing (no C++ compiler at install, Pinocchio's CMake package
not found, a pin whose minor version differs from the one it was built against, or
``FFCT_NATIVE=0`` in the environment), importing this module warns one line
(:class:`NativeUnavailableWarning`) and ``available`` is False: ffct then runs its
numpy/scipy path. ``reason`` says why.

Bindings: nanobind for the module and classes (a method call costs ~20 ns, pybind11
~30 ns); the hot path reads and allocates its numpy arrays through numpy's C API,
because both libraries' ndarray casters cost 100-150 ns per array on this machine,
about a tenth of a whole simplified step in C++ (``benchmarks/bench_native.py``).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import Protocol

import numpy as np

#: Environment variable that disables the extension when set to "0".
ENV_VARIABLE = "FFCT_NATIVE"

#: Controllers the step implements and the methods of each.
METHODS = {"simplified": ("blocks",), "full-order": ("augmented", "structured", "eliminate")}


class NativeUnavailableWarning(RuntimeWarning):
    """The compiled step is not available; ffct uses its numpy/scipy path."""


def _minor(version: str) -> tuple[str, ...]:
    return tuple(version.split(".")[:2])


def _load() -> tuple[ModuleType | None, str]:
    """The extension module and "", or None and the reason it cannot be used."""
    if os.environ.get(ENV_VARIABLE, "") == "0":
        return None, f"disabled by {ENV_VARIABLE}=0"
    try:
        from ffct import _native_build as build
    except ImportError:
        return None, "this installation has no build record (ffct/_native_build.py)"
    if not build.BUILT:
        return None, build.REASON
    import pinocchio  # registers pin.Model with Boost.Python before the extension reads one

    if _minor(pinocchio.__version__) != _minor(build.PINOCCHIO_VERSION):
        return None, (f"it was built against pin {build.PINOCCHIO_VERSION} but pin "
                      f"{pinocchio.__version__} is installed; reinstall ffct")
    try:
        from ffct import _native_ext as ext
    except ImportError as exc:
        return None, f"ffct._native_ext does not load ({exc})"
    return ext, ""


_ext, reason = _load()
#: True when the compiled step can be used.
available: bool = _ext is not None
if not available:
    # one line: no source line follows a warning whose "file" does not exist
    warnings.warn_explicit(f"compiled step unavailable ({reason}); using the "
                           "numpy/scipy path", NativeUnavailableWarning, "ffct", 0)


class TaskLike(Protocol):
    """What the step needs from a bound task: its frame and its 6D rows."""

    frame_id: int
    rows: Sequence[int]


class NativeStep:
    """One control step in C++: rows, solve and RNEA on the robot's own model.

    Args:
        robot: The controller's :class:`ffct.Robot` (its ``model`` is copied).
        tasks: Bound tasks (``frame_id``, ``rows`` of the LOCAL_WORLD_ALIGNED 6D motion),
            in the order of the desired-acceleration rows.
        controller: "simplified" (Eqs. 9-13) or "full-order" (Eqs. 6-8).
        method: "blocks" (simplified); "augmented", "structured" or "eliminate"
            (full-order; "structured" eliminates the body by arm blocks when the arms
            are independent, "eliminate" always densely).
        damping: Damped-least-squares factor of the task rows (0: exact).
        q_ref: Posture reference (nq,) or None.
        kp: Posture stiffness [1/s^2] (with ``q_ref``).
        kv: Posture velocity damping [1/s].
        split_arms: Simplified: solve independent arms apart.
        neglect_body_velocity: The ablation that takes the body at rest.

    Raises:
        RuntimeError: The extension is not available (see ``reason``).
        ValueError: An unknown controller or method, or tasks the step cannot solve.
    """

    def __init__(self, robot: object, tasks: Sequence[TaskLike], *,
                 controller: str = "simplified", method: str | None = None,
                 damping: float = 0.0, q_ref: np.ndarray | None = None, kp: float = 0.0,
                 kv: float = 2.0, split_arms: bool = True,
                 neglect_body_velocity: bool = False) -> None:
        if _ext is None:
            raise RuntimeError(f"the compiled step is not available: {reason}")
        if controller not in METHODS:
            raise ValueError(f"unknown controller {controller!r}; controllers are: "
                             f"{', '.join(METHODS)}")
        method = method or METHODS[controller][0]
        if method not in METHODS[controller]:
            raise ValueError(f"unknown {controller} method {method!r}; methods are: "
                             f"{', '.join(METHODS[controller])}")
        spec = _ext.StepSpec()
        spec.controller, spec.method = controller, method
        spec.body_nv = int(robot.body_nv)  # type: ignore[attr-defined]
        specs = []
        for t in tasks:
            s = _ext.TaskSpec()
            s.frame_id, s.rows = int(t.frame_id), [int(r) for r in t.rows]
            specs.append(s)
        spec.tasks = specs
        planar = robot.base == "planar"  # type: ignore[attr-defined]
        spec.momentum_rows = [0, 1, 5] if planar else list(range(6))
        spec.damping = float(damping)
        spec.kp = float(kp) if q_ref is not None else 0.0
        spec.kv = float(kv)
        spec.q_ref = [] if q_ref is None else [float(x) for x in np.asarray(q_ref, float)]
        spec.split_arms = bool(split_arms)
        spec.neglect_body_velocity = bool(neglect_body_velocity)
        self.controller, self.method = controller, method
        self._step = _ext.Step(robot.model, spec)  # type: ignore[attr-defined]
        #: The one-call step: ``compute(q, v, desired, extra=None) -> (force, qdd, cond)``.
        self.compute = self._step.compute

    @property
    def solver(self) -> str:
        """The algorithm solving the Equation ("blocks", "dense-lu", "hub", ...)."""
        return self._step.solver

    @property
    def model_check(self) -> object:
        """The C++ copy of the model: ``rnea``, ``crba``, ``inertias_and_placements``."""
        return self._step


def step_for(controller: object, method: str | None = None) -> NativeStep:
    """The compiled step of an ffct controller (same robot, tasks and options).

    Reads the controller's public description (robot, bound tasks, damping, posture,
    method); ``method`` overrides the full-order method.

    Raises:
        ValueError: A controller this prototype does not implement (limits, fixed base).
    """
    name = getattr(controller, "name", "")
    if getattr(controller, "limits", None) is not None:
        raise ValueError("the compiled step does not solve limits (QP) yet")
    kinds = {"simplified": "simplified", "known-body-accel": "simplified",
             "no-body-velocity": "simplified", "full-order": "full-order"}
    if name not in kinds:
        raise ValueError(f"no compiled step for controller {name!r}; controllers are: "
                         f"{', '.join(kinds)}")
    kind = kinds[name]
    posture = controller.posture  # type: ignore[attr-defined]
    if kind == "full-order":
        method = method or controller.method  # type: ignore[attr-defined]
    return NativeStep(controller.robot, controller.tasks,  # type: ignore[attr-defined]
                      controller=kind, method=method,
                      damping=controller.damping,  # type: ignore[attr-defined]
                      q_ref=posture.q_ref, kp=posture.kp, kv=posture.kv,
                      split_arms=getattr(controller, "split_arms", True),
                      neglect_body_velocity=name == "no-body-velocity")
