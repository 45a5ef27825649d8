"""The compiled closed loop: a run of :class:`~ffct.simulation.simulator.Simulator` in C++.

The extension (``ffct._native_ext``, ``src/native/loop.cpp``) runs what
:meth:`ffct.simulation.simulator.Simulator.run` does, with the same
numbers to round-off (``tests/test_compiled_loop.py``: logs equal to 1e-9): the sensor
(noise drawn by numpy up front, from the sensor's own generator, the vision grid), the
tracker's task-space PD on the references (:class:`~ffct.feedback.HoldPoint` and
:class:`~ffct.feedback.Circle` in C++, any other reference sampled at the control
instants by Python), the controller's compiled step (the same object its ``compute``
calls) at the control rate with a zero-order hold, the one-sample delay, the torque
limits, the joint springs and friction, the plant's dynamics (``pinocchio::aba``, or
Pinocchio's constraint dynamics for the closed chain of a grasp), the integrators
(CF4, RKMK4, semi-implicit Euler) and the log, into arrays preallocated here.

The Python loop stays the reference and decides how a run ends. The compiled loop
stops at the first control step where one of its checks could stop the run (the
controller's condition number over its limit or a failed step, the run watch's
condition threshold and speed limits, the divergence criterion, a state no longer
finite after the period) and hands the run over with the state at the start of that
step: :meth:`CompiledRun.handover` gives the Python loop the rows logged so far, the
divergence criterion's state and the sensor's generator rewound, and the Python loop
redoes the step and raises its error (or carries on to the end). A run whose control
law, controller, plant or references the compiled loop does not know runs on Python
(:func:`unsupported_reason` says why; ``Simulator(backend=...)``), and so does a run
whose log is too large for memory (the Python loop spools it to disk).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ffct.controllers.base import ControlResult

__all__ = ["CompiledRun", "Handover", "LOG_FIELDS", "build", "unsupported_reason"]

#: The log arrays the compiled loop fills, in the order the extension takes them.
LOG_FIELDS = ("t", "q", "v", "tau", "tau_commanded", "position", "rotation",
              "reference_position", "reference_rotation", "body_position", "body_rotation",
              "momentum", "energy", "work")


def _ext() -> Any:
    from ffct import _native

    return _native._ext  # noqa: SLF001 - the module's own extension handle


def _tracker(control: object) -> Any:
    """The :class:`~ffct.feedback.Tracker` whose unmodified ``step`` ``control`` is, or None."""
    from ffct.feedback import Tracker

    owner = getattr(control, "__self__", None)
    if type(owner) is not Tracker or getattr(control, "__func__", None) is not Tracker.step:
        return None
    return owner


def _plant_kind(plant: object) -> tuple[str, Any, tuple[int, ...]]:
    """("free-floating" | "closed-chain" | "", the innermost plant, v indices with no torque)."""
    from ffct.simulation.closed_chain import ClosedChainPlant
    from ffct.simulation.passive import PassiveJointsPlant
    from ffct.simulation.plant import FreeFloatingPlant

    if type(plant) is FreeFloatingPlant:
        return "free-floating", plant, ()
    if type(plant) is ClosedChainPlant:
        return "closed-chain", plant, tuple(int(i) for i in plant.system.passive_v)
    if type(plant) is PassiveJointsPlant and type(plant.inner) is FreeFloatingPlant:
        nb = plant.robot.body_nv
        return "free-floating", plant.inner, tuple(int(i) + nb for i in plant._passive)
    return "", plant, ()


def unsupported_reason(sim: Any) -> str:
    """Why the run of ``sim`` cannot be compiled ("" when it can).

    Args:
        sim: A :class:`~ffct.simulation.simulator.Simulator`.
    """
    from ffct import _native
    from ffct.feedback import TaskSpacePD
    from ffct.tasks.frame import BoundEndpointTask

    if not _native.available:
        return f"the compiled step is not available: {_native.reason}"
    tracker = _tracker(sim.control)
    if tracker is None:
        return "the control law is not an ffct Tracker's step (a user's control law)"
    if sim.body_wrench is not None:
        return "a body wrench (thrusters) is a Python callback"
    ctrl = tracker.controller
    if getattr(ctrl, "backend", "python") != "native" or ctrl._step is None:
        why = _native.unsupported_reason(ctrl) or "it was built with backend='python'"
        return f"the {getattr(ctrl, 'name', 'controller')} controller runs on Python ({why})"
    if type(tracker.pd) is not TaskSpacePD:
        return f"the feedback law is a {type(tracker.pd).__name__}, not a TaskSpacePD"
    for task in ctrl.tasks:
        if type(task) is not BoundEndpointTask:
            return (f"task {task.label} is a {type(task).__name__}: the compiled loop reads "
                    "frame tasks' states only")
    kind, _, _ = _plant_kind(sim.plant)
    if not kind:
        return f"the plant is a {type(sim.plant).__name__}, which the compiled loop does not know"
    if ctrl.nv != sim.robot.nv or ctrl.model.nq != sim.robot.model.nq:
        return "the controller's model and the plant's have different sizes"
    return ""


def _rotation_list(rotation: np.ndarray | None) -> list[float]:
    return [] if rotation is None else [float(x) for x in np.asarray(rotation, float).ravel()]


def _reference_spec(ref: Any, table: int, ext: Any) -> tuple[Any, bool]:
    """The extension's spec of a reference, and whether it is a table Python samples."""
    from ffct.feedback import Circle, HoldPoint

    spec = ext.ReferenceSpec()
    if type(ref) is HoldPoint:
        sample = ref(0.0)
        spec.kind = "hold"
        spec.position = [float(x) for x in sample.position]
        spec.rotation = _rotation_list(sample.rotation)
        return spec, False
    if type(ref) is Circle:
        spec.kind = "circle"
        spec.center = [float(x) for x in ref.center]
        spec.u, spec.w = [float(x) for x in ref.u], [float(x) for x in ref.w]
        spec.radius, spec.period, spec.phase, spec.ramp = ref.radius, ref.period, ref.phase, \
            ref.ramp
        spec.rotation = _rotation_list(ref.rotation)
        return spec, False
    spec.kind, spec.table = "table", table
    return spec, True


def _table(ref: Callable[[float], Any], times: np.ndarray) -> np.ndarray:
    """A reference sampled at the control instants: (N, 24) (see loop.hpp's ReferenceSpec)."""
    out = np.empty((len(times), 24))
    for i, t in enumerate(times):
        s = ref(float(t))
        out[i, 0:3], out[i, 3:6], out[i, 6:9] = s.position, s.velocity, s.acceleration
        out[i, 9:18] = np.nan if s.rotation is None else np.asarray(s.rotation).ravel()
        out[i, 18:21], out[i, 21:24] = s.angular_velocity, s.angular_acceleration
    return out


@dataclass
class Handover:
    """A run handed to the Python loop at the start of control step ``k``.

    Attributes:
        k: The control step the Python loop redoes.
        q: Configuration at its start.
        v: Velocity at its start.
        work: Actuator work so far [J].
        pending: The delayed control output waiting (with a one-sample delay), or None.
        rows: The log so far (a :class:`~ffct.simulation.log.LogRecorder`).
        watch: The divergence criterion having seen steps 0..k-1 (None: none).
        event: Why the compiled loop stopped (the extension's event code).
    """

    k: int
    q: np.ndarray
    v: np.ndarray
    work: float
    pending: ControlResult | None
    rows: Any
    watch: Any
    event: int


#: Why the compiled loop stopped, by event code.
EVENTS = {1: "the control step failed or its condition number exceeds the controller's limit",
          2: "the controller's condition number rose past the run watch's threshold",
          3: "a joint or the body moved faster than its limit",
          4: "the divergence criterion", 5: "the state was no longer finite",
          6: "the log's arrays were full"}


class CompiledRun:
    """The compiled loop of one simulator at one timing (:func:`build` makes it).

    Args:
        sim: The simulator (its plant, tracker, monitors, imperfections, checks).
        settings: The run's timing.
        step: The compiled step the loop calls (default the controller's own; a copy
            for a run on another thread, :func:`ffct.simulation.batch.simulate_many`).
    """

    def __init__(self, sim: Any, settings: Any, step: Any = None) -> None:
        from ffct.simulation.watch import BODY_RATE_LIMIT

        ext = _ext()
        self.sim, self.settings = sim, settings
        tracker = _tracker(sim.control)
        ctrl = tracker.controller
        self.controller = ctrl
        robot, imp = sim.robot, sim.imperfections
        kind, plant, zero = _plant_kind(sim.plant)
        spec = ext.LoopSpec()
        self.n_ctrl = int(round(settings.duration * settings.control_rate))
        spec.steps, spec.substeps = self.n_ctrl, settings.substeps
        spec.dt, spec.control_rate = settings.physics_dt, float(settings.control_rate)
        spec.integrator = settings.integrator
        spec.log_every = int(settings.log_every)
        # the log's rows: every log_every-th sample and the last (Simulator._begin's)
        self.capacity = self.n_ctrl // settings.log_every + 2
        spec.plant, spec.body_nv, spec.body_joint = kind, robot.body_nv, robot.body_joint_id
        spec.zero_torque = list(zero)
        # the sensor
        sensor = sim.sensor
        self.draws = sensor.draws if not sensor._exact else 0
        spec.draws = self.draws
        spec.position_index = list(sensor._pos)
        spec.position_noise, spec.angle_noise, spec.rate_noise = imp.position_noise, \
            imp.angle_noise, imp.rate_noise
        if sensor.grid_steps is not None:
            spec.grid_steps = [float(x) for x in sensor.grid_steps]
            spec.grid_offset = [float(x) for x in sensor.grid_offset]
        spec.angle_body = {"planar": 1, "free-flyer": 3}.get(robot.base, 0)
        spec.angle_body_start = 2 if robot.base == "planar" else 3
        # springs, friction, actuators
        spec.spring, spec.viscous, spec.coulomb = imp.spring, imp.viscous, imp.coulomb
        mask = np.ones(robot.n_joints)
        if len(sim.passive):
            mask[np.asarray(sim.passive) - robot.body_nv] = 0.0
        spec.disturbance_mask = [float(x) for x in mask]
        spec.torque_limit = -1.0 if imp.torque_limit is None else float(imp.torque_limit)
        spec.delay = bool(imp.delay)
        # the tracker and the monitors: each distinct reference once
        refs: list[Any] = []
        specs, self._tables = [], []

        def index(ref: Any) -> int:
            for i, r in enumerate(refs):
                if r is ref:
                    return i
            rs, table = _reference_spec(ref, len(self._tables), ext)
            if table:
                self._tables.append(ref)
            refs.append(ref)
            specs.append(rs)
            return len(refs) - 1

        spec.kp, spec.kv = float(tracker.pd.kp), float(tracker.pd.kv)
        extra = ctrl._native_extra({})  # the known body acceleration (Eq. 13), or none
        spec.extra = [] if extra is None else [float(x) for x in np.ravel(extra)]
        tasks = []
        for task, ref in zip(ctrl.tasks, tracker.references, strict=True):
            ts = ext.TrackSpec()
            ts.frame, ts.rows, ts.reference = int(task.frame_id), [int(r) for r in task.rows], \
                index(ref)
            tasks.append(ts)
        monitors = []
        for mon, fid, rotation in zip(sim.monitors, sim._monitor_ids, sim._with_rotation,
                                      strict=True):
            ms = ext.MonitorSpec()
            ms.frame, ms.axes = int(fid), [int(a) for a in mon.axes]
            ms.reference = -1 if mon.reference is None else index(mon.reference)
            ms.watch_rotation = bool(rotation)
            monitors.append(ms)
        spec.references, spec.tasks, spec.monitors = specs, tasks, monitors
        # what stops the compiled loop
        spec.cond_limit, spec.damping = float(ctrl.cond_limit), float(ctrl.damping)
        wrenches = getattr(ctrl, "wrenches", None)
        spec.wrench_cond_limit = -1.0 if wrenches is None else float(wrenches.cond_limit)
        spec.body_rate_limit = float(BODY_RATE_LIMIT)
        crit = sim.divergence
        if crit is not None:
            spec.divergence = True
            spec.samples = max(3, round(crit.window * settings.control_rate))
            spec.growth, spec.windows, spec.start = crit.growth, crit.windows, crit.start
            spec.energy_tolerance, spec.energy_floor = crit.energy_tolerance, crit.energy_floor
            floors = []
            for mon, rotation in zip(sim.monitors, sim._with_rotation, strict=True):
                if mon.reference is not None:
                    floors.append(crit.position_floor)
                    if rotation:
                        floors.append(crit.orientation_floor)
            spec.floors = [float(f) for f in floors]
            spec.energy = True
        self.spec = spec
        self._kind, self._plant = kind, plant
        self._step_object = ctrl._step.__self__ if step is None else step
        self._own_step = step is None  # a thread's copy gets its own watch step too
        self._loop: Any = None
        self._watch_step: Any = None

    def _new_loop(self, speed_limits: np.ndarray) -> Any:
        ext, spec = _ext(), self.spec
        spec.speed_limits = [float(x) for x in speed_limits]
        closed = self._kind == "closed-chain"
        return ext.Loop(self.sim.robot.model, self.controller.model, self._step_object, spec,
                        self._plant._models[0] if closed else None,
                        self._plant._prox if closed else None, self._watch())

    def _watch(self) -> Any:
        """The controller's step built to always form its condition estimate (the watch's).

        A step returns a certified bound when it proves the estimate below its limit;
        with a limit below 1 nothing is proved, so this one returns the estimate that
        the run watch compares with its threshold (as the reference does).
        """
        from ffct import _native

        if self._watch_step is None:  # kept with the controller for its next runs
            ctrl = self.controller
            cached = getattr(ctrl, "_watch_step", None) if self._own_step else None
            if cached is None:
                spec = _native.spec_for(ctrl)
                spec.cond_limit = 0.5
                cached = _native.NativeStep(ctrl.model, spec).model_check
                if self._own_step:
                    ctrl._watch_step = cached
            self._watch_step = cached
        return self._watch_step

    def arrays(self) -> dict[str, np.ndarray]:
        """Fresh log arrays of one run (``np.empty``: the rows not written stay undefined)."""
        shapes = self.sim._sample_shapes()
        return {f: np.empty((self.capacity, *shapes[f])) for f in LOG_FIELDS}

    def start(self, q: np.ndarray, v: np.ndarray, guard: Any) -> tuple[Any, dict, Any]:
        """A started run: the extension's loop, its arrays, the generator state it drew from.

        Computes the run watch's reference condition at the first measured state (its
        ``start``), as the Python loop does at its first control step.
        """
        from ffct.simulation.watch import RISE, SINGULAR_CONDITION

        sensor = self.sim.sensor
        n = self.n_ctrl + 1
        rng_state = sensor.rng.bit_generator.state
        draws = sensor.rng.standard_normal((n, self.draws)) if self.draws else None
        q_m, v_m = (sensor.apply(q, v, draws[0]) if draws is not None else (q, v))
        start = guard.reference_condition(q_m, v_m)
        limit = min(SINGULAR_CONDITION, RISE * start) if start else SINGULAR_CONDITION
        if self._loop is None:
            self._loop = self._new_loop(guard.limits)
        logs = self.arrays()
        times = np.arange(n) / self.settings.control_rate
        tables = [np.ascontiguousarray(_table(r, times)) for r in self._tables]
        self._loop.start(np.ascontiguousarray(q, float), np.ascontiguousarray(v, float),
                         [logs[f].reshape(-1) for f in LOG_FIELDS], draws, tables, float(limit),
                         self.capacity)
        return self._loop, logs, (rng_state, start)

    def handover(self, loop: Any, logs: dict[str, np.ndarray], drawn: Any, event: int,
                 guard: Any, watch: Any, rows: Any) -> Handover:
        """The Python loop's state at the step the compiled loop stopped at (module docstring).

        Args:
            loop: The extension's loop, stopped.
            logs: Its arrays.
            drawn: The sensor's generator state before the run's draws, and the run
                watch's start condition (:meth:`start`).
            event: Why it stopped.
            guard: The run's :class:`~ffct.simulation.watch.RunWatch`.
            watch: A fresh :class:`~ffct.simulation.checks.DivergenceWatch` of the run
                (None: none), given the compiled criterion's state.
            rows: An empty :class:`~ffct.simulation.log.LogRecorder`, given the rows
                logged so far.
        """
        k = int(loop.next)
        q_k, v_k, work_k, pending_k, q_prev, v_prev, logged, state = loop.state()
        if watch is not None:  # DivergenceWatch's fields (loop.cpp's Divergence::state)
            n = len(watch.quantities)
            watch._current = [float(x) for x in state[:n]]
            watch._envelope = [float(x) for x in state[n:2 * n]]
            watch._from = [float(x) for x in state[2 * n:3 * n]]
            watch._streak = [int(x) for x in state[3 * n:4 * n]]
            count, e0, peak, spread, gross, work = state[4 * n:]
            watch._count = int(count)
            watch._e0 = None if math.isnan(e0) else float(e0)
            watch._peak, watch._spread, watch._gross, watch._work = peak, spread, gross, work
        for j in range(int(logged)):
            rows.append(**{f: logs[f][j] for f in LOG_FIELDS})
        nb = self.sim.robot.body_nv
        pending = None
        if pending_k is not None:
            force = np.zeros(self.sim.robot.nv)
            force[nb:] = pending_k
            pending = ControlResult(force, np.full(self.sim.robot.nv, np.nan), nb)
        rng_state, start = drawn
        sensor = self.sim.sensor
        sensor.rng.bit_generator.state = rng_state
        if k:  # the sensor's generator as the Python loop leaves it after step k - 1
            if self.draws:
                sensor.rng.standard_normal((k - 1, self.draws))
            guard.start = start
            guard.last = sensor.measure(np.array(q_prev), np.array(v_prev))
        return Handover(k, np.array(q_k, dtype=float), np.array(v_k, dtype=float),
                        float(work_k), pending, rows, watch, event)


def build(sim: Any, settings: Any) -> CompiledRun:
    """The compiled loop of ``sim`` at ``settings`` (cached on the simulator)."""
    cached = getattr(sim, "_compiled", None)
    key = (settings, id(_tracker(sim.control).controller))
    if cached is not None and cached[0] == key:
        return cached[1]
    run = CompiledRun(sim, settings)
    sim._compiled = (key, run)
    return run


def chunks(n_ctrl: int, progress: object) -> int:
    """Control steps per call of the extension: all at once without progress."""
    if progress is True or callable(progress):
        return max(1, math.ceil((n_ctrl + 1) / 50))
    return n_ctrl + 1
