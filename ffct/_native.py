"""The compiled control step (``ffct._native_ext``): the default backend of the controllers.

Every controller runs its step on one of two backends with the same numbers (to
round-off times conditioning, tested on random states: at most ``100 eps kappa`` of the
inertia forces, ``kappa`` the solve's condition estimate, squared for a least-norm
solve): ``"python"``, the readable reference (:mod:`ffct.tasks`,
:mod:`ffct.solve`, Pinocchio's Python bindings), and ``"native"``, one C++ call per
step that does all of it: the kinematics pass, the rows of every task and the hard
rows (momentum, closure), the assumed body acceleration, the posture objective, the
solve by the same rule and the same blocks (CORE_SPEC.md), RNEA, and for a closed
chain the grasp-wrench distribution. ``Controller(..., backend="auto")`` (the
default) takes the native step when this extension is available and the controller
is made only of what it knows (:func:`step_for`); otherwise, silently, the Python one:
a user-defined task or controller hook, or limits (the QP path), stay on Python.
``controller.backend`` says which ran; ``controller.equation(q, v, a)`` is always the
Python Equation (for analysis and the QP path).

The extension is compiled with the package (``CMakeLists.txt``, ``src/native/``)
against the Pinocchio C++ library that the ``libpinocchio`` wheel ships, and copies the
very ``pin.Model`` the Python side holds (payloads, locked joints and scaled masses
included). When it is missing (no C++ compiler at install, Pinocchio's CMake package
not found, a pin whose minor version differs from the one it was built against, or
``FFCT_NATIVE=0`` in the environment), importing this module, which the first
controller does, warns one line (:class:`NativeUnavailableWarning`), ``available`` is
False and every controller runs on Python; ``reason`` says why.

The compiled step mirrors the reference's physics: the simplified controllers'
``body_motion`` (:data:`BODY_MOTIONS`), the nondimensional scalings of every factored
matrix (the condition numbers judged are the reference's, scale-free; the solve by
arms, ``method="hub"``, certifies bounds of unscaled matrices and is therefore only
chosen automatically where no scaling is needed), the unit-norm check of q's
quaternions and (cos, sin) pairs, and the arm-inertia ratio of the simplified
controllers (``ControlResult.arm_inertia_ratio``).

Bindings: nanobind for the module and classes (a method call costs ~20 ns, pybind11
~30 ns); the hot path reads and allocates its numpy arrays through numpy's C API,
because both libraries' ndarray casters cost 100-150 ns per array on this machine.
The benchmark hooks: :func:`floor_timer` (the step's library calls timed in C++) and
``NativeStep.time_compute``.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any

import numpy as np

from ffct.errors import NativeUnavailableWarning
from ffct.robot.state import UNIT_NORM_TOL

#: Environment variable that disables the extension when set to "0".
ENV_VARIABLE = "FFCT_NATIVE"
#: The backends a controller accepts: "auto" (native when possible), "native", "python".
BACKENDS = ("auto", "native", "python")
#: Assumed accelerations of a simplified controller's body columns: "constant-twist"
#: (``qdd_b = 0``, the body's body-frame twist constant), "zero" (the body frame does
#: not accelerate: ``qdd_b = [-w x v, 0]``, planar ``[w vy, -w vx, 0]``) and
#: "free-drift" (the body's torque-free motion, ``(S^T I S) qdd_b = -S^T (v x* I v)``
#: with ``I`` its spatial inertia about the body frame origin).
BODY_MOTIONS = ("constant-twist", "zero", "free-drift")
#: Methods of structured blocks: "auto" (by arms when they split into independent arms
#: and have more than 18 task rows, else dense), or either one forced.
METHODS = ("auto", "eliminate", "hub")
#: The stages of a compiled step (NativeStep.time_stages).
STAGES = ("kinematics", "rows", "solve", "rnea", "wrenches")
#: Methods whose override (in a class outside ffct) keeps a controller on Python.
_HOOKS = ("compute", "equation", "solve", "solver", "_kinematics", "_momentum", "_fixed",
          "_model_velocity", "_body_acceleration", "_constraint_rows", "_constraint_count",
          "_finish", "_finish_native", "_native_extra", "_momentum_rate",
          "_checked_body_accel", "_attach_backend", "_compute_native", "_indicator",
          "_native_ratio", "_judged")


class Unsupported(ValueError):
    """A controller the compiled step does not implement (the message says why)."""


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


class NativeStep:
    """One control step of a controller in C++ (:func:`step_for` builds it).

    Attributes:
        compute: ``compute(q, v, desired, extra=None)`` -> ``(force, qdd, cond)``; for
            a closed chain ``(force, qdd, cond, grasp_wrenches, squeeze, wrench_cond)``.
            ``extra`` is the momentum rate (full order) or the body acceleration
            (simplified). ``ValueError``/``TypeError`` for inputs of the wrong size or type.
    """

    def __init__(self, model: object, spec: object) -> None:
        self._step = _ext.Step(model, spec)  # type: ignore[union-attr]
        self.compute: Callable[..., tuple] = self._step.compute

    @property
    def solver(self) -> str:
        """The algorithm of each block ("lu", "least-norm", "kkt", "eliminate/lu", "hub/...")."""
        return self._step.solver

    @property
    def fallbacks(self) -> int:
        """Steps a hub block handed to the dense elimination to decide a doubtful verdict."""
        return self._step.fallbacks

    @property
    def cooperative(self) -> bool:
        """Whether the step distributes grasp wrenches (a closed chain)."""
        return self._step.cooperative

    def time_compute(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                     extra: np.ndarray | None, n: int) -> float:
        """Mean seconds per step over ``n`` steps timed inside C++."""
        return self._step.time_compute(q, v, desired, extra, n)

    def time_stages(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                    extra: np.ndarray | None, n: int) -> dict[str, float]:
        """Mean seconds per step of each stage (kinematics, rows, solve, rnea, wrenches)."""
        return dict(zip(STAGES, self._step.time_stages(q, v, desired, extra, n), strict=True))

    def time_floor(self, q: np.ndarray, v: np.ndarray, n: int) -> float:
        """Mean seconds per step of the reference step's Pinocchio calls, timed in C++."""
        return self._step.time_floor(q, v, n)

    @property
    def model_check(self) -> Any:
        """The C++ copy of the model: ``rnea``, ``crba``, ``inertias_and_placements``."""
        return self._step


def unsupported_reason(controller: Any) -> str:
    """Why ``controller`` has no compiled step ("" when it has one)."""
    from ffct.tasks.com import BoundCenterOfMassTask
    from ffct.tasks.frame import BoundEndpointTask
    from ffct.tasks.relative import BoundRelativePoseTask

    if _ext is None:
        return f"the compiled step is not available: {reason}"
    if getattr(controller, "limits", None) is not None:
        return "limits are solved as a QP on the Python path"
    for cls in type(controller).__mro__:
        if cls.__module__.startswith("ffct.") or cls is object:
            continue
        hooks = sorted(h for h in _HOOKS if h in vars(cls))
        if hooks:
            return f"{cls.__name__} overrides {', '.join(hooks)}"
    known = (BoundEndpointTask, BoundCenterOfMassTask, BoundRelativePoseTask)
    for t in controller.tasks:
        if type(t) not in known:
            return f"task {t.label} is a {type(t).__name__}, which the compiled step does not know"
    motion = getattr(controller, "body_motion", BODY_MOTIONS[0])
    if motion not in BODY_MOTIONS:
        return f"body motion {motion!r} is not one of {', '.join(BODY_MOTIONS)}"
    return ""


def _floats(values: Any) -> list[float]:
    return [float(x) for x in np.asarray(values, dtype=float).ravel()]


def _indices(index: slice | np.ndarray | None, n: int) -> list[int]:
    if index is None:
        return []
    return [int(i) for i in range(n)[index]] if isinstance(index, slice) else \
        [int(i) for i in index]


def _row(kind: str, rows: Sequence[int], frame: int = -1, reference: int = -1) -> Any:
    spec = _ext.RowSpec()  # type: ignore[union-attr]
    spec.kind, spec.rows, spec.frame, spec.reference = kind, [int(r) for r in rows], \
        int(frame), int(reference)
    return spec


def _task_row(task: Any) -> Any:
    if hasattr(task, "reference_id"):
        return _row("relative", task.rows, task.frame_id, task.reference_id)
    if hasattr(task, "frame_id"):
        return _row("frame", task.rows, task.frame_id)
    return _row("com", task.rows)


def _wrench_spec(w: Any) -> Any:
    """The grasp-wrench distribution's constants (a WrenchDistribution's attributes)."""
    spec = _ext.WrenchSpec()  # type: ignore[union-attr]
    spec.enabled = True
    spec.rows = [int(r) for r in w._rows]
    spec.actuated = [int(c) for c in w._act]
    spec.passive = [int(c) for c in w._pas]
    spec.carrier, spec.planar = int(w._carrier), bool(w._planar)
    spec.object_joint = int(w._object_joint)
    spec.inertia = [float(x) for x in np.asarray(w._inertia, float).ravel()]
    spec.origin = [float(x) for x in w._origin]
    spec.hand_joints = [int(j) for j, _ in w._hands]
    spec.hand_points = [float(x) for _, p in w._hands for x in p]
    spec.equal_sharing = w.load_sharing == "equal"
    spec.squeeze = float(w.squeeze)
    if w._scaling is not None:  # the KKT matrix made nondimensional
        spec.scale = _floats(w._scaling.row)
    return spec


def step_for(controller: Any, *, method: str = "auto",
             body_motion: str | None = None) -> NativeStep:
    """The compiled step of an ffct controller: its robot, rows, columns, blocks and options.

    Args:
        controller: A controller (:class:`ffct.controllers.Controller`).
        method: How structured blocks are solved (:data:`METHODS`).
        body_motion: Override of the assumed body motion (:data:`BODY_MOTIONS`).

    Raises:
        Unsupported: See :func:`spec_for`.
        ValueError: See :func:`spec_for`.
    """
    return NativeStep(controller.model, spec_for(controller, method=method,
                                                 body_motion=body_motion))


def spec_for(controller: Any, *, method: str = "auto", body_motion: str | None = None) -> Any:
    """The extension's ``StepSpec`` of a controller (what :func:`step_for` compiles).

    Args:
        controller: A controller (:class:`ffct.controllers.Controller`).
        method: How structured blocks are solved (:data:`METHODS`).
        body_motion: Override of the assumed body motion (:data:`BODY_MOTIONS`; default
            the controller's ``body_motion``, else "constant-twist").

    Raises:
        Unsupported: The extension is not available, or the controller has parts the
            compiled step does not implement (:func:`unsupported_reason`).
        ValueError: An unknown method or body motion.
    """
    why = unsupported_reason(controller)
    if why:
        raise Unsupported(why)
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; methods are: {', '.join(METHODS)}")
    motion = body_motion or getattr(controller, "body_motion", BODY_MOTIONS[0])
    if motion not in BODY_MOTIONS:
        raise ValueError(f"unknown body motion {motion!r}; motions are: "
                         f"{', '.join(BODY_MOTIONS)}")
    c, nv = controller, controller.nv
    s = c.structure
    spec = _ext.StepSpec()  # type: ignore[union-attr]
    spec.body_nv, spec.body_joint = int(c.nb), int(c.robot.body_joint_id)
    hard = [_row("momentum", c.momentum_rows)] if c.momentum_rows else []
    if c._constraint_count():  # a closed chain (ffct.controllers.cooperative.ClosedChain)
        hard.append(_row("closure", c.system.closure_rows, c._hand, c._site))
        spec.wrench = _wrench_spec(c.wrenches)
    spec.hard = hard
    spec.tasks = [_task_row(t) for t in c.tasks]
    spec.fixed, spec.unused = _indices(s.fixed, nv), _indices(s.unused, nv)
    spec.weights = [float(w) for w in s.weights]
    blocks = []
    for b in s.blocks:
        bs = _ext.BlockSpec()  # type: ignore[union-attr]
        bs.hard = _indices(b.hard, c.n_hard)
        bs.task = _indices(b.task, c.task_dim)
        bs.columns = _indices(b.columns, nv)
        bs.eliminate = int(b.eliminate)
        bs.unit_weights, bs.reduced_unit_weights = bool(b.unit_weights), \
            bool(b.reduced_unit_weights)
        # the Python Block's nondimensional scalings (ffct.solve.dense.Scaling)
        if b.scaling is not None:
            bs.row_scale, bs.column_scale = _floats(b.scaling.row), _floats(b.scaling.column)
        if b.kkt_scaling is not None:
            bs.kkt_scale = _floats(b.kkt_scaling.row)
        if b.body_scaling is not None:
            bs.body_row_scale = _floats(b.body_scaling.row)
            bs.body_column_scale = _floats(b.body_scaling.column)
        if b.reduced_scaling is not None:
            bs.reduced_row_scale = _floats(b.reduced_scaling.row)
            bs.reduced_column_scale = _floats(b.reduced_scaling.column)
        if b.reduced_kkt_scaling is not None:
            bs.reduced_kkt_scale = _floats(b.reduced_kkt_scaling.row)
        blocks.append(bs)
    spec.blocks = blocks
    spec.structured, spec.method = bool(c.structured), method
    spec.damping, spec.kp, spec.kv = float(c.damping), float(c._kp), float(c._kv)
    q_ref = c.posture.q_ref
    spec.q_ref = [] if q_ref is None else [float(x) for x in np.asarray(q_ref, float)]
    spec.neglect_body_velocity = bool(c.neglects_body_velocity)
    spec.body_motion = motion
    spec.extra = ("momentum_rate" if c.momentum_rows else
                  "body_accel" if not c.solves_body else "none")
    spec.cond_limit = float(c.cond_limit)
    spec.unit_blocks = [int(i) for block in c._unit_blocks for i in block]
    spec.unit_tol = float(UNIT_NORM_TOL)
    ratio = getattr(c, "_ratio", None)  # the simplified controllers' indicator
    if ratio is not None:
        spec.ratio_weights = _floats(ratio.weights)
    return spec


def attach(controller: Any, backend: str) -> tuple[str, Callable[..., tuple] | None]:
    """The backend a controller runs on and its compiled ``compute`` (None: Python).

    Raises:
        TaskError: An unknown backend, or ``backend="native"`` for a controller that
            cannot have it (the message says why).
    """
    from ffct.errors import TaskError

    if backend not in BACKENDS:
        raise TaskError(f"unknown backend {backend!r}; backends are: {', '.join(BACKENDS)}")
    if backend == "python":
        return "python", None
    try:
        return "native", step_for(controller).compute
    except Unsupported as exc:
        if backend == "native":
            raise TaskError(f"{controller.name} controller: backend='native' is not possible: "
                            f"{exc}; use backend='auto' or 'python'") from None
    return "python", None


def floor_timer(controller: Any, q: np.ndarray, v: np.ndarray) -> Callable[[int], float]:
    """The C++ floor of a controller's step, for the benchmark suite.

    Returns ``run(n)``, which makes the Pinocchio calls of ``n`` steps of the Python
    reference (its kinematics pass, each task's calls, the posture difference, RNEA at
    ``(q, v)``) inside C++ and returns the time per step [s].

    Raises:
        ValueError: A controller with no compiled step (:class:`Unsupported`).
    """
    step = step_for(controller)
    q = np.ascontiguousarray(q, dtype=float)
    v = np.ascontiguousarray(v, dtype=float)
    return lambda n: step.time_floor(q, v, int(n))
