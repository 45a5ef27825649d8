"""The closed-loop simulator: a plant integrated at the physics rate, a controller at its own.

The loop, per control period ``T_c = 1 / control_rate``:

1. the sensor turns the true state into the measured one;
2. the closed loop (PD + CT controller, a :class:`~ffct.feedback.Tracker`) computes
   torques from the measurement; with a one-sample delay the previous output is
   applied instead; actuators saturate;
3. the plant is integrated over ``T_c`` in equal steps no longer than
   ``1 / physics_rate`` (so control instants fall exactly on physics steps), the
   torques held (zero-order hold) and joint springs and friction acting at every
   integrator stage.

Everything is logged at the control instants: time, state, applied and commanded
torques, references and actual poses of the monitored frames (measured on the
*plant*, the truth), body pose, momentum and energy, and the actuator work (exact
for held torques: torque times joint travel over each period).

The run is checked as it goes (:mod:`ffct.simulation.checks`): gains are validated
when the simulator is built, a sampled loop that the control rate makes unstable is
warned about, a diverging run stops with :class:`~ffct.errors.SimulationDivergedError`,
and actuators saturated in many samples are warned about at the end.

:class:`SimulationLog` (:mod:`ffct.simulation.log`) and :class:`Metrics`,
:func:`compute_metrics` (:mod:`ffct.simulation.metrics`) are re-exported here.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ffct.controllers.base import ControlResult
from ffct.errors import (
    ConfigurationError,
    SampledLoopWarning,
    SaturationWarning,
    SimulationDivergedError,
    SingularConfigurationError,
)
from ffct.feedback import Reference, TaskSpacePD
from ffct.simulation.checks import (
    DEFAULT_DIVERGENCE,
    SATURATION_WARNING_FRACTION,
    DivergenceCriterion,
    DivergenceWatch,
    Watched,
    actuated_names,
    check_gains,
    sampled_pd_spectral_radius,
    saturation_fractions,
)
from ffct.simulation.imperfections import Imperfections, JointDisturbance, Sensor
from ffct.simulation.integrators import INTEGRATORS
from ffct.simulation.log import LogRecorder, SimulationLog
from ffct.simulation.metrics import AxisMetrics, Metrics, compute_metrics
from ffct.simulation.plant import Plant
from ffct.simulation.watch import RunWatch

__all__ = ["AxisMetrics", "ControlLaw", "Metrics", "Monitor", "SimulationLog",
           "SimulationSettings", "Simulator", "compute_metrics"]

ControlLaw = Callable[[float, np.ndarray, np.ndarray], ControlResult]
#: Most physics steps per control period (a physics rate beyond is a unit slip).
MAX_SUBSTEPS = 1e6
#: The loops a simulator runs on (``Simulator(backend=...)``).
LOOP_BACKENDS = ("auto", "native", "python")

_LOG_FIELDS = ("t", "q", "v", "tau", "tau_commanded", "position", "rotation",
               "reference_position", "reference_rotation", "body_position", "body_rotation",
               "momentum", "energy", "work")


@dataclass(frozen=True)
class SimulationSettings:
    """Timing of a run.

    Attributes:
        duration: Simulated time [s], at least one control period.
        physics_rate: Physics steps per second, at least [Hz] (steps are shortened
            so that an integer number fits a control period).
        control_rate: Controller rate [Hz] (the paper: 60 Hz), at most the physics
            rate.
        integrator: "rk4" (commutator-free Lie group Runge-Kutta, order 4; the default),
            "rkmk4" (Runge-Kutta-Munthe-Kaas, order 4) or "euler" (first order).
        log_every: Log every this many control samples (and always the last one):
            1 logs them all; a larger value bounds the memory of long runs (the
            metrics are computed over the logged samples).
    """

    duration: float = 10.0
    physics_rate: float = 1000.0
    control_rate: float = 60.0
    integrator: str = "rk4"
    log_every: int = 1

    def __post_init__(self) -> None:
        for name, unit in (("duration", "s"), ("physics_rate", "Hz"), ("control_rate", "Hz")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigurationError(f"SimulationSettings.{name}", f"must be finite and "
                                         f"positive [{unit}], got {value!r}")
        if self.control_rate > self.physics_rate:
            raise ConfigurationError("SimulationSettings", "the control rate cannot exceed "
                                     f"the physics rate ({self.control_rate:g} Hz > "
                                     f"{self.physics_rate:g} Hz)")
        if self.duration * self.control_rate < 1.0 - 1e-9:
            raise ConfigurationError("SimulationSettings.duration", f"{self.duration:g} s is "
                                     f"shorter than one control period "
                                     f"({1.0 / self.control_rate:.4g} s at "
                                     f"{self.control_rate:g} Hz)")
        if self.physics_rate / self.control_rate > MAX_SUBSTEPS:
            raise ConfigurationError("SimulationSettings.physics_rate", f"{self.physics_rate:g} "
                                     f"Hz is {self.physics_rate / self.control_rate:.3g} physics "
                                     f"steps per control period at {self.control_rate:g} Hz; "
                                     f"at most {MAX_SUBSTEPS:g}")
        if not (isinstance(self.log_every, (int, np.integer)) and not isinstance(
                self.log_every, bool) and self.log_every >= 1):
            raise ConfigurationError("SimulationSettings.log_every", "must be an integer >= 1, "
                                     f"got {self.log_every!r}")
        if self.integrator not in INTEGRATORS:
            raise ConfigurationError("SimulationSettings.integrator",
                                     f"unknown '{self.integrator}'; integrators are: "
                                     f"{', '.join(INTEGRATORS)}")

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return max(1, math.ceil(self.physics_rate / self.control_rate - 1e-9))

    @property
    def physics_dt(self) -> float:
        """Actual physics step [s]."""
        return 1.0 / self.control_rate / self.substeps


@dataclass(frozen=True)
class Monitor:
    """A frame whose pose is logged and compared with its reference.

    Attributes:
        label: Name in logs and plots ("right endpoint", "object").
        frame: Frame of the plant's robot.
        reference: The reference it tracks, or ``None`` (logged only).
        axes: The position axes its task controls (0, 1, 2 for x, y, z); the others
            are logged with a NaN reference and count in no error (a task of two
            rows leaves the third axis free).
    """

    label: str
    frame: str
    reference: Reference | None = None
    axes: tuple[int, ...] = (0, 1, 2)


@dataclass
class _Run:
    """One run's state: at its start, or where the compiled loop handed it over."""

    settings: SimulationSettings
    q: np.ndarray
    v: np.ndarray
    guard: RunWatch
    watch: DivergenceWatch | None
    disturbance: JointDisturbance
    info: dict[str, object]
    rows: LogRecorder
    wall0: float
    n_ctrl: int
    k: int = 0
    work: float = 0.0
    pending: ControlResult | None = None


def _gains_of(control: ControlLaw) -> TaskSpacePD | None:
    """The PD gains of a ``Tracker.step``-like bound method, if it has them."""
    pd = getattr(getattr(control, "__self__", None), "pd", None)
    return pd if isinstance(pd, TaskSpacePD) else None


class Simulator:
    """Run a closed loop on a plant.

    Args:
        plant: The truth model.
        control: ``control(t, q_measured, v_measured) -> ControlResult`` (for example
            ``Tracker.step``).
        monitors: Frames of the plant's robot to log and evaluate.
        imperfections: Sensing, springs, limits, delay (the controller-model error
            is applied where the controller is built, see
            :meth:`Imperfections.controller_robot`).
        body_wrench: Optional ``f(t, result) -> wrench`` on the body (thrusters), in
            the body frame; default none.
        passive: v indices of unactuated joints (a grasp's pin): no springs or
            friction there.
        gains: The feedback gains of ``control``, checked here and against the
            control rate in :meth:`run`; default: those of a ``Tracker.step``.
        divergence: When to stop a diverging run; ``None`` disables the growth and
            energy checks (non-finite states always stop a run).
        saturation_warning: Warn when an actuator saturates in more than this
            fraction of the control samples, in [0, 1].
        on_singular: "stop" or "damp" when the controller's equation becomes singular
            (:class:`~ffct.simulation.watch.RunWatch`).
        backend: The loop that runs: "auto" (the compiled loop when the run is made
            only of what it knows, :mod:`ffct.simulation.compiled`, else the Python
            loop), "native" (required) or "python" (the readable reference). The same
            logs either way (to round-off); ``log.meta["loop"]`` says which ran and
            ``log.meta["loop_note"]`` why not the compiled one.

    Raises:
        ConfigurationError: Gains that are not finite and positive, a saturation
            fraction outside [0, 1], an unknown monitor frame, an unknown backend, or
            ``backend="native"`` for a run the compiled loop cannot do (the message
            says why).
    """

    def __init__(self, plant: Plant, control: ControlLaw, monitors: Sequence[Monitor] = (),
                 imperfections: Imperfections | None = None,
                 body_wrench: Callable[[float, ControlResult], np.ndarray] | None = None,
                 passive: Sequence[int] = (), *, gains: TaskSpacePD | None = None,
                 divergence: DivergenceCriterion | None = DEFAULT_DIVERGENCE,
                 saturation_warning: float = SATURATION_WARNING_FRACTION,
                 on_singular: str = "stop", backend: str = "auto") -> None:
        self.plant = plant
        self.control = control
        self.imperfections = imperfections or Imperfections()
        robot = plant.robot
        self.robot = robot
        self.monitors = tuple(monitors)
        self._monitor_ids = [robot.frame_id(m.frame) for m in self.monitors]
        # which monitors have an orientation to watch (decided once: the watched
        # quantities keep their order for the whole run)
        self._with_rotation = tuple(m.reference is not None and m.reference(0.0).rotation
                                    is not None for m in self.monitors)
        self.sensor = Sensor(robot, self.imperfections)
        self.body_wrench = body_wrench
        self.passive = np.asarray(passive, dtype=int)
        self.gains = gains if gains is not None else _gains_of(control)
        if self.gains is not None:
            check_gains(self.gains.kp, self.gains.kv)
        self.divergence = divergence
        if not (isinstance(saturation_warning, (int, float))
                and 0.0 <= saturation_warning <= 1.0):
            raise ConfigurationError("saturation_warning", "must be a fraction in [0, 1], "
                                     f"got {saturation_warning!r}")
        self.saturation_warning = float(saturation_warning)
        RunWatch(robot, control, on_singular)  # checks on_singular now
        self.on_singular = on_singular
        if backend not in LOOP_BACKENDS:
            raise ConfigurationError("backend", f"unknown {backend!r}; backends are: "
                                     f"{', '.join(LOOP_BACKENDS)}")
        self.backend = backend
        if backend == "native":
            self._loop_choice()  # refuses now a run that cannot be compiled

    def _loop_choice(self, observer: object = None,
                     settings: SimulationSettings | None = None) -> tuple[str, str]:
        """The loop a run takes ("compiled" or "python") and why not the compiled one."""
        if self.backend == "python":
            return "python", "backend='python' was asked for"
        from ffct.simulation.compiled import unsupported_reason
        from ffct.simulation.log import SPOOL_BYTES

        why = ("an observer (a live viewer) is a Python callback" if observer is not None
               else unsupported_reason(self))
        if not why and settings is not None:
            rows = int(round(settings.duration * settings.control_rate)) // settings.log_every
            size = 8 * rows * sum(math.prod(s) for s in self._sample_shapes().values())
            if size > SPOOL_BYTES:
                why = (f"its log ({size / 2**20:.0f} MiB) is spooled to disk by the Python "
                       f"loop; log every N-th sample (SimulationSettings.log_every) to run it "
                       "compiled")
        if why and self.backend == "native":
            raise ConfigurationError("backend", f"the compiled loop cannot run this: {why}; "
                                     "use backend='auto' or 'python'")
        return ("python", why) if why else ("compiled", "")

    def sampled_loop_radius(self, settings: SimulationSettings) -> float | None:
        """Spectral radius of the ideal sampled PD loop at these settings (None: no gains)."""
        if self.gains is None:
            return None
        return sampled_pd_spectral_radius(self.gains.kp, self.gains.kv, settings.control_rate,
                                          self.imperfections.delay)

    def _watch(self, settings: SimulationSettings) -> DivergenceWatch | None:
        crit = self.divergence
        if crit is None:
            return None
        quantities = []
        for mon, rotation in zip(self.monitors, self._with_rotation, strict=True):
            if mon.reference is None:
                continue
            quantities.append(Watched(f"position error of '{mon.label}'", crit.position_floor,
                                      "mm", 1e3))
            if rotation:
                quantities.append(Watched(f"orientation error of '{mon.label}'",
                                          crit.orientation_floor, "mrad", 1e3))
        return DivergenceWatch(crit, settings.control_rate, quantities,
                               energy=self.body_wrench is None)

    def run(self, q0: np.ndarray, v0: np.ndarray, settings: SimulationSettings | None = None,
            progress: bool | Callable[[float], None] = False,
            meta: dict[str, object] | None = None,
            observer: Callable[[float, np.ndarray, np.ndarray], None] | None = None
            ) -> SimulationLog:
        """Simulate from ``(q0, v0)``.

        A plant with an ``advance(q, v, tau, body_wrench, dt, steps, disturbance)``
        method (:class:`~ffct.simulation.mujoco_plant.MujocoPlant`) integrates itself;
        ``settings.integrator`` applies to the others.

        Args:
            q0: Initial configuration.
            v0: Initial velocity.
            settings: Timing (default 10 s, 1 kHz physics, 60 Hz control, RK4).
            progress: Show a progress bar (True), or a callback of the simulated time
                reached [s], after each control period (the compiled loop calls it after
                every few periods).
            meta: Extra metadata stored in the log.
            observer: Called with ``(t, q, v)`` of the plant at every control instant
                (a live viewer).

        Raises:
            SimulationDivergedError: The run diverged (see
                :class:`~ffct.simulation.checks.DivergenceCriterion`); the error
                carries the log up to that time.

        Warns:
            SampledLoopWarning: The gains make the sampled loop unstable at this
                control rate even on an exact model.
            SaturationWarning: An actuator saturated in more than
                ``saturation_warning`` of the control samples.
        """
        run = self._begin(q0, v0, settings, meta, observer)
        bar = None
        if progress is True:
            from tqdm import tqdm

            bar = tqdm(total=run.n_ctrl, unit="ctrl",
                       desc=str((meta or {}).get("label", "simulate")),
                       leave=False, mininterval=0.5, disable=None)  # None: only on a tty
        try:
            if run.info["loop"] == "compiled":
                from ffct.simulation import compiled

                engine = compiled.build(self, run.settings)
                started = engine.start(run.q, run.v, run.guard)
                step = compiled.chunks(run.n_ctrl, progress)
                event, done = 0, 0
                while done <= run.n_ctrl and event == 0:
                    event = started[0].advance(done + step)
                    if started[0].next > done:  # steps completed (as the Python loop reports)
                        done = started[0].next
                        if bar is not None:
                            bar.update(min(done, run.n_ctrl) - bar.n)
                        elif callable(progress):  # the time reached
                            progress(min(done, run.n_ctrl) / run.settings.control_rate)
                log = self._compiled_end(run, engine, started, event)
                if log is not None:
                    return log
            return self._python_loop(run, progress, bar, observer)
        finally:
            if bar is not None:
                bar.close()

    def _begin(self, q0: np.ndarray, v0: np.ndarray, settings: SimulationSettings | None,
               meta: dict[str, object] | None, observer: object = None) -> _Run:
        """A run's checks, warnings and state at its start (:meth:`run`)."""
        settings = settings or SimulationSettings()
        robot, imp = self.robot, self.imperfections
        q = robot.check_q(q0, "q0").copy()
        v = robot.check_v(v0, "v0").copy()
        radius, gains = self.sampled_loop_radius(settings), self.gains
        if gains is not None and radius is not None and radius >= 1.0:
            warnings.warn(
                f"PD gains kp = {gains.kp:g}, kv = {gains.kv:g} at "
                f"{settings.control_rate:g} Hz{' with a one-sample delay' if imp.delay else ''}"
                f" make the sampled loop unstable even on an exact model (spectral radius "
                f"{radius:.3g} >= 1 per control period); raise the control rate or lower "
                "the gains", SampledLoopWarning, stacklevel=3)
        loop, note = self._loop_choice(observer, settings)
        info = {"settings": settings, "plant": getattr(self.plant, "name", "pinocchio"),
                "imperfections": imp.describe(),
                "divergence": self.divergence, "sampled_loop_radius": radius,
                "loop": loop, "loop_note": note, **(meta or {})}
        n_ctrl = int(round(settings.duration * settings.control_rate))
        # every `every`-th sample, the last, and where a run diverges: at most n // every + 2
        # (the compiled loop logs into its own arrays, given to a recorder if handed over)
        rows = None if loop == "compiled" else self._recorder(settings, n_ctrl)
        return _Run(settings, q, v, RunWatch(robot, self.control, self.on_singular, radius),
                    self._watch(settings), JointDisturbance(robot, imp, q, self.passive), info,
                    rows, time.perf_counter(), n_ctrl)

    def _compiled_end(self, run: _Run, engine: Any, started: tuple, event: int
                      ) -> SimulationLog | None:
        """The log of a compiled run, or None when it was handed over (``run`` then set)."""
        from ffct.simulation import compiled

        loop, logs, drawn = started
        if event == 0:
            n = int(loop.logged)
            log = SimulationLog(labels=tuple(m.label for m in self.monitors),
                                meta={**run.info, "wall_time": time.perf_counter() - run.wall0},
                                **{f: logs[f] if n == len(logs[f]) else logs[f][:n].copy()
                                   for f in _LOG_FIELDS})
            self._warn_saturation(log)
            return log
        handover = engine.handover(loop, logs, drawn, event, run.guard,
                                   self._watch(run.settings),
                                   self._recorder(run.settings, run.n_ctrl))
        run.k, run.q, run.v, run.work = handover.k, handover.q, handover.v, handover.work
        run.pending, run.rows, run.watch = handover.pending, handover.rows, handover.watch
        run.info["loop_note"] = (f"handed to the Python loop at t = "
                                 f"{run.k / run.settings.control_rate:.4g} s "
                                 f"({compiled.EVENTS.get(event, 'an event')})")
        return None

    def _python_loop(self, run: _Run, progress: bool | Callable[[float], None], bar: Any,
                     observer: Callable[[float, np.ndarray, np.ndarray], None] | None
                     ) -> SimulationLog:
        """The reference loop, from control step ``run.k`` on (0, or a handed-over run's)."""
        settings, robot, plant, imp = run.settings, self.robot, self.plant, self.imperfections
        integrator = INTEGRATORS[settings.integrator](robot.model, robot.body_nv)
        advance = getattr(plant, "advance", None)  # a plant that integrates itself
        disturbance, watch, guard, info = run.disturbance, run.watch, run.guard, run.info
        rows, wall0, n_ctrl = run.rows, run.wall0, run.n_ctrl
        dt, sub = settings.physics_dt, settings.substeps
        nb = robot.body_nv
        limit = imp.torque_limit
        data = robot.model.createData()
        q, v, work, pending = run.q, run.v, run.work, run.pending
        every = settings.log_every
        for k in range(run.k, n_ctrl + 1):
            t = k / settings.control_rate
            q_m, v_m = self.sensor.measure(q, v)
            try:
                result = self.control(t, q_m, v_m)
            except SingularConfigurationError as exc:
                if k == 0:
                    raise  # singular at the start: the start is to blame
                raise guard.explain(self._diverged(
                    t, "condition number", exc.condition_number, "exceeds the "
                    "controller's limit", rows, info, wall0), v) from None
            try:
                guard.check(t, q_m, v_m, v)
            except SimulationDivergedError as exc:
                exc.log = self._make_log(rows, {**info, "diverged": str(exc)}, wall0)
                raise
            applied = result
            if imp.delay:
                applied, pending = (pending if pending is not None else result), result
            commanded = applied.tau
            tau = commanded.copy()
            if limit is not None:
                np.clip(tau, -limit, limit, out=tau)
            wrench = self.body_wrench(t, applied) if self.body_wrench else None
            errors, energy = self._log(rows, k % every == 0 or k == n_ctrl, t, q, v, tau,
                                       commanded, work, data)
            if watch is not None:
                found = watch.update(t, errors, energy + disturbance.potential(q), work)
                if found is not None:
                    if not (k % every == 0 or k == n_ctrl):  # log where it diverged
                        self._log(rows, True, t, q, v, tau, commanded, work, data)
                    raise guard.explain(self._diverged(found.time, found.quantity,
                                                       found.value, found.reason, rows,
                                                       info, wall0), v)
            if observer is not None:
                observer(t, q, v)
            if k == n_ctrl:
                break

            def dynamics(qs: np.ndarray, vs: np.ndarray, tau: np.ndarray = tau,
                         wrench: np.ndarray | None = wrench) -> np.ndarray:
                if disturbance.active:
                    return plant.forward_dynamics(qs, vs, tau + disturbance.torque(qs, vs),
                                                  wrench)
                return plant.forward_dynamics(qs, vs, tau, wrench)

            q_start, v_start = q, v
            if advance is not None:
                q, v = advance(q, v, tau, wrench, dt, sub,
                               disturbance.torque if disturbance.active else None)
            else:
                for _ in range(sub):
                    q, v = integrator.step(dynamics, q, v, dt)
            if not (np.all(np.isfinite(v)) and np.all(np.isfinite(q))):
                raise guard.explain(self._diverged(
                    (k + 1) / settings.control_rate, "state", math.nan, "is not finite "
                    "(the velocity or configuration overflowed)", rows, info, wall0),
                    v_start)
            # the torque is held over the period: its work is exactly tau . (joint travel)
            work += float(tau @ pin.difference(robot.model, q_start, q)[nb:])
            if bar is not None:
                bar.update(1)
            elif callable(progress):
                progress((k + 1) / settings.control_rate)  # the time reached
        if guard.damped:
            info["damped"] = guard.damped
        log = self._make_log(rows, info, wall0)
        self._warn_saturation(log)
        return log

    def _recorder(self, settings: SimulationSettings, n_ctrl: int) -> LogRecorder:
        """The log of a run: every ``log_every``-th sample, the last, and a divergence's."""
        return LogRecorder(n_ctrl // settings.log_every + 2, self._sample_shapes(),
                           **self._log_what(settings))

    def _sample_shapes(self) -> dict[str, tuple[int, ...]]:
        """The shape of one logged sample of each :class:`SimulationLog` array."""
        k, n_tau = len(self.monitors), self.robot.nv - self.robot.body_nv
        return {"t": (), "q": (self.robot.nq,), "v": (self.robot.nv,), "tau": (n_tau,),
                "tau_commanded": (n_tau,), "position": (k, 3), "rotation": (k, 3),
                "reference_position": (k, 3), "reference_rotation": (k, 3),
                "body_position": (3,), "body_rotation": (3,), "momentum": (6,), "energy": (),
                "work": ()}

    @staticmethod
    def _log_what(settings: SimulationSettings) -> dict[str, str]:
        every = f", every {settings.log_every}th sample logged" if settings.log_every > 1 else ""
        return {"what": f"a {settings.duration:g} s run at {settings.control_rate:g} Hz{every}",
                "hint": "shorten it, or log every N-th sample (SimulationSettings.log_every, "
                        "ffct simulate --log-every N)"}

    def _make_log(self, rows: LogRecorder, info: dict[str, object],
                  wall0: float) -> SimulationLog:
        return SimulationLog(labels=tuple(m.label for m in self.monitors),
                             meta={**info, "wall_time": time.perf_counter() - wall0},
                             **rows.arrays())

    def _diverged(self, t: float, quantity: str, value: float, reason: str,
                  rows: LogRecorder, info: dict[str, object],
                  wall0: float) -> SimulationDivergedError:
        log = self._make_log(rows, {**info, "diverged": f"{quantity} at t = {t:.3f} s"}, wall0)
        return SimulationDivergedError(t, quantity, value, reason, log)

    def _warn_saturation(self, log: SimulationLog) -> None:
        if self.imperfections.torque_limit is None or log.tau_commanded is None:
            return
        fractions = saturation_fractions(log.tau, log.tau_commanded)
        names = actuated_names(self.robot)
        over = [(n, f) for n, f in zip(names, fractions, strict=True)
                if f > self.saturation_warning]
        if over:
            shown = ", ".join(f"{n} {100 * f:.0f}%" for n, f in over)
            warnings.warn(
                f"actuators saturated at the torque limit {self.imperfections.torque_limit:g} "
                f"N m in more than {100 * self.saturation_warning:g}% of the control samples: "
                f"{shown}; the computed torque does not linearize the loop there (raise the "
                "limit or slow the reference)", SaturationWarning, stacklevel=3)

    def _log(self, rows: LogRecorder, keep: bool, t: float, q: np.ndarray, v: np.ndarray,
             tau: np.ndarray, commanded: np.ndarray, work: float,
             data: pin.Data) -> tuple[list[float], float]:
        """The sample at ``t``, recorded if ``keep``; the watched tracking errors and energy.

        Returns:
            The tracking errors (SI units) and the kinetic energy [J].
        """
        model = self.robot.model
        pin.framesForwardKinematics(model, data, q)
        pos, rot, ref_pos, ref_rot, errors = [], [], [], [], []
        for mon, fid, watched in zip(self.monitors, self._monitor_ids, self._with_rotation,
                                     strict=True):
            placement = data.oMf[fid]
            pos.append(placement.translation.copy())
            rot.append(pin.log3(placement.rotation))
            if mon.reference is None:
                ref_pos.append(np.full(3, np.nan))
                ref_rot.append(np.full(3, np.nan))
                continue
            sample = mon.reference(t)
            if len(mon.axes) == 3:
                ref_pos.append(sample.position)
                errors.append(math.hypot(*(placement.translation - sample.position)))
            else:
                ref = np.full(3, np.nan)
                ref[list(mon.axes)] = sample.position[list(mon.axes)]
                ref_pos.append(ref)
                errors.append(math.hypot(*(placement.translation - sample.position)[
                    list(mon.axes)]))
            if sample.rotation is None:
                ref_rot.append(np.full(3, np.nan))
            else:
                ref_rot.append(pin.log3(sample.rotation))
            if watched:
                errors.append(0.0 if sample.rotation is None else math.hypot(
                    *pin.log3(placement.rotation @ sample.rotation.T)))
        energy = self.plant.energy(q, v)
        if not keep:
            return errors, energy
        body = data.oMi[self.robot.body_joint_id]
        rows.append(t=t, q=q, v=v, tau=tau, tau_commanded=commanded,
                    position=np.reshape(pos, (-1, 3)), rotation=np.reshape(rot, (-1, 3)),
                    reference_position=np.reshape(ref_pos, (-1, 3)),
                    reference_rotation=np.reshape(ref_rot, (-1, 3)),
                    body_position=body.translation, body_rotation=pin.log3(body.rotation),
                    momentum=self.plant.momentum(q, v), energy=energy, work=work)
        return errors, energy
