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

Everything is logged at the control instants: time, state, applied torques,
references and actual poses of the monitored frames (measured on the *plant*, the
truth), body pose, momentum and energy, and the actuator work (exact for held
torques: torque times joint travel over each period).
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.controllers.base import ControlResult
from ffct.errors import ConfigurationError
from ffct.feedback import Reference
from ffct.simulation.imperfections import Imperfections, JointDisturbance, Sensor
from ffct.simulation.integrators import INTEGRATORS
from ffct.simulation.plant import Plant

ControlLaw = Callable[[float, np.ndarray, np.ndarray], ControlResult]


@dataclass(frozen=True)
class SimulationSettings:
    """Timing of a run.

    Attributes:
        duration: Simulated time [s].
        physics_rate: Physics steps per second, at least [Hz] (steps are shortened
            so that an integer number fits a control period).
        control_rate: Controller rate [Hz] (the paper: 60 Hz).
        integrator: "rk4" (commutator-free Lie group Runge-Kutta, order 4; the default),
            "rkmk4" (Runge-Kutta-Munthe-Kaas, order 4) or "euler" (first order).
    """

    duration: float = 10.0
    physics_rate: float = 1000.0
    control_rate: float = 60.0
    integrator: str = "rk4"

    def __post_init__(self) -> None:
        if not (self.duration > 0 and self.physics_rate > 0 and self.control_rate > 0):
            raise ConfigurationError("SimulationSettings", "duration and rates must be "
                                     f"positive, got {self}")
        if self.control_rate > self.physics_rate:
            raise ConfigurationError("SimulationSettings", "the control rate cannot exceed "
                                     "the physics rate")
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
    """

    label: str
    frame: str
    reference: Reference | None = None


@dataclass(frozen=True)
class SimulationLog:
    """Everything a run recorded, at the control instants.

    Shapes: N samples, k monitors. Rotations are rotation vectors (world axes) [rad].

    Attributes:
        t: Time [s], (N,).
        q: Configuration, (N, nq).
        v: Velocity, (N, nv).
        tau: Applied joint torques (after delay and saturation), (N, n_joints).
        position: Monitored frame positions [m], (N, k, 3).
        rotation: Monitored frame orientations, (N, k, 3).
        reference_position: Reference positions [m], (N, k, 3) (NaN: no reference).
        reference_rotation: Reference orientations, (N, k, 3) (NaN: none).
        body_position: Body origin [m], (N, 3).
        body_rotation: Body orientation, (N, 3).
        momentum: Linear and angular momentum about the centre of mass, world axes,
            (N, 6).
        energy: Kinetic energy [J], (N,).
        work: Actuator work done so far [J], (N,).
        labels: Monitor labels.
        meta: Run description (robot, scenario, controller, imperfections, timing).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    reference_position: np.ndarray
    reference_rotation: np.ndarray
    body_position: np.ndarray
    body_rotation: np.ndarray
    momentum: np.ndarray
    energy: np.ndarray
    work: np.ndarray
    labels: tuple[str, ...]
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def position_error(self) -> np.ndarray:
        """Actual minus reference position [m], (N, k, 3)."""
        return self.position - self.reference_position

    @property
    def rotation_error(self) -> np.ndarray:
        """Orientation error ``log3(R R_ref^T)`` [rad], (N, k, 3) (NaN without reference)."""
        out = np.full_like(self.rotation, np.nan)
        for i in range(self.t.size):
            for j in range(len(self.labels)):
                ref = self.reference_rotation[i, j]
                if np.all(np.isfinite(ref)):
                    out[i, j] = pin.log3(pin.exp3(self.rotation[i, j]) @ pin.exp3(ref).T)
        return out

    def save_npz(self, path: str | Path) -> Path:
        """Save every array (and the labels and metadata as strings) to ``.npz``."""
        path = Path(path)
        arrays = {k: getattr(self, k) for k in self.__dataclass_fields__
                  if isinstance(getattr(self, k), np.ndarray)}
        np.savez_compressed(path, labels=np.array(self.labels),
                            meta=np.array(repr(self.meta)), **arrays)
        return path

    def save_csv(self, path: str | Path) -> Path:
        """Save a flat CSV: one row per sample, named columns with units."""
        path = Path(path)
        cols: list[tuple[str, np.ndarray]] = [("t [s]", self.t)]
        for j, label in enumerate(self.labels):
            key = label.replace(" ", "_")
            for a, axis in enumerate("xyz"):
                cols.append((f"{key}_{axis} [m]", self.position[:, j, a]))
                cols.append((f"{key}_ref_{axis} [m]", self.reference_position[:, j, a]))
            for a, axis in enumerate("xyz"):
                cols.append((f"{key}_rot_{axis} [rad]", self.rotation[:, j, a]))
        for a, axis in enumerate("xyz"):
            cols.append((f"body_{axis} [m]", self.body_position[:, a]))
        for a, axis in enumerate("xyz"):
            cols.append((f"body_rot_{axis} [rad]", self.body_rotation[:, a]))
        for a, name in enumerate(("px", "py", "pz", "lx", "ly", "lz")):
            unit = "kg m/s" if a < 3 else "kg m^2/s"
            cols.append((f"momentum_{name} [{unit}]", self.momentum[:, a]))
        cols.append(("kinetic_energy [J]", self.energy))
        cols.append(("work [J]", self.work))
        for i in range(self.q.shape[1]):
            cols.append((f"q{i}", self.q[:, i]))
        for i in range(self.v.shape[1]):
            cols.append((f"v{i}", self.v[:, i]))
        for i in range(self.tau.shape[1]):
            cols.append((f"tau{i} [N m]", self.tau[:, i]))
        with path.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow([c[0] for c in cols])
            w.writerows(np.column_stack([c[1] for c in cols]).tolist())
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> SimulationLog:
        """Read a log written by :meth:`save_npz` (the metadata comes back as text)."""
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files if k not in ("labels", "meta")}
            return cls(labels=tuple(str(s) for s in z["labels"]),
                       meta={"text": str(z["meta"])}, **arrays)


@dataclass(frozen=True)
class AxisMetrics:
    """Tracking error statistics of one axis after the transient [m or rad]."""

    rms: float
    max: float
    peak_to_peak: float


@dataclass(frozen=True)
class Metrics:
    """Summary of a run.

    Attributes:
        position: ``{label: {"x": AxisMetrics, "y": ..., "z": ...}}`` for monitors
            with a reference.
        orientation: ``{label: AxisMetrics}`` of the orientation error angle [rad]
            (the norm of ``log3(R R_ref^T)``) for monitors with a reference rotation.
        settle: Start of the evaluation window [s].
        momentum_drift: Largest change of linear [kg m/s] and angular [kg m^2/s]
            momentum over the run.
        momentum_scale: Largest magnitude of linear and angular momentum (for relative
            drift).
        max_kinetic_energy: [J].
        work: Total actuator work [J].
        wall_time: Wall-clock seconds of the run.
        real_time_factor: Simulated seconds per wall-clock second.
    """

    position: dict[str, dict[str, AxisMetrics]]
    orientation: dict[str, AxisMetrics]
    settle: float
    momentum_drift: tuple[float, float]
    momentum_scale: tuple[float, float]
    max_kinetic_energy: float
    work: float
    wall_time: float
    real_time_factor: float

    def worst(self, label: str | None = None) -> float:
        """The largest maximum position error over axes (and monitors) [m]."""
        items = [self.position[label]] if label else list(self.position.values())
        return max((m.max for axes in items for m in axes.values()), default=0.0)


def compute_metrics(log: SimulationLog, settle: float, wall_time: float) -> Metrics:
    """Tracking statistics after ``settle`` seconds, momentum drift, energy."""
    window = log.t >= settle - 1e-12
    if not window.any():
        raise ConfigurationError("settle", f"no samples after {settle} s (run ends at "
                                 f"{log.t[-1]:.3g} s)")
    err = log.position_error
    position: dict[str, dict[str, AxisMetrics]] = {}
    for j, label in enumerate(log.labels):
        if not np.all(np.isfinite(log.reference_position[:, j])):
            continue
        axes = {}
        for a, axis in enumerate("xyz"):
            e = err[window, j, a]
            if not np.any(np.abs(log.position[:, j, a]) > 0) and not np.any(e):
                continue  # an axis the robot does not move in (planar z)
            axes[axis] = AxisMetrics(float(np.sqrt(np.mean(e**2))), float(np.abs(e).max()),
                                     float(e.max() - e.min()))
        position[label] = axes
    orientation: dict[str, AxisMetrics] = {}
    rot_err = log.rotation_error
    for j, label in enumerate(log.labels):
        if np.all(np.isfinite(log.reference_rotation[window, j])):
            angle = np.linalg.norm(rot_err[window, j], axis=1)
            orientation[label] = AxisMetrics(float(np.sqrt(np.mean(angle**2))),
                                             float(angle.max()),
                                             float(angle.max() - angle.min()))
    dh = log.momentum - log.momentum[0]
    drift = (float(np.abs(dh[:, :3]).max()), float(np.abs(dh[:, 3:]).max()))
    scale = (float(np.abs(log.momentum[:, :3]).max()), float(np.abs(log.momentum[:, 3:]).max()))
    duration = float(log.t[-1] - log.t[0])
    return Metrics(position, orientation, settle, drift, scale, float(log.energy.max()),
                   float(log.work[-1]), wall_time,
                   duration / wall_time if wall_time > 0 else math.inf)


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
    """

    def __init__(self, plant: Plant, control: ControlLaw, monitors: Sequence[Monitor] = (),
                 imperfections: Imperfections | None = None,
                 body_wrench: Callable[[float, ControlResult], np.ndarray] | None = None,
                 passive: Sequence[int] = ()) -> None:
        self.plant = plant
        self.control = control
        self.imperfections = imperfections or Imperfections()
        robot = plant.robot
        self.robot = robot
        self.monitors = tuple(monitors)
        self._monitor_ids = [robot.frame_id(m.frame) for m in self.monitors]
        self.sensor = Sensor(robot, self.imperfections)
        self.body_wrench = body_wrench
        self.passive = np.asarray(passive, dtype=int)

    def run(self, q0: np.ndarray, v0: np.ndarray, settings: SimulationSettings | None = None,
            progress: bool | Callable[[float], None] = False,
            meta: dict[str, object] | None = None) -> SimulationLog:
        """Simulate from ``(q0, v0)``.

        Args:
            q0: Initial configuration.
            v0: Initial velocity.
            settings: Timing (default 10 s, 1 kHz physics, 60 Hz control, RK4).
            progress: Show a progress bar (True), or a callback of the simulated time.
            meta: Extra metadata stored in the log.
        """
        settings = settings or SimulationSettings()
        robot, plant, imp = self.robot, self.plant, self.imperfections
        q = robot.check_q(q0, "q0").copy()
        v = robot.check_v(v0, "v0").copy()
        integrator = INTEGRATORS[settings.integrator](robot.model, robot.body_nv)
        disturbance = JointDisturbance(robot, imp, q, self.passive)
        n_ctrl = int(round(settings.duration * settings.control_rate))
        dt, sub = settings.physics_dt, settings.substeps
        nb = robot.body_nv
        limit = imp.torque_limit
        data = robot.model.createData()
        rows: dict[str, list[np.ndarray]] = {k: [] for k in (
            "t", "q", "v", "tau", "position", "rotation", "reference_position",
            "reference_rotation", "body_position", "body_rotation", "momentum", "energy",
            "work")}
        bar = None
        if progress is True:
            from tqdm import tqdm

            bar = tqdm(total=n_ctrl, unit="ctrl", desc=str((meta or {}).get("label", "simulate")),
                       leave=False, mininterval=0.5, disable=None)  # None: only on a tty
        pending: ControlResult | None = None
        work = 0.0
        wall0 = time.perf_counter()
        for k in range(n_ctrl + 1):
            t = k / settings.control_rate
            q_m, v_m = self.sensor.measure(q, v)
            result = self.control(t, q_m, v_m)
            applied = result
            if imp.delay:
                applied, pending = (pending if pending is not None else result), result
            tau = applied.tau.copy()
            if limit is not None:
                np.clip(tau, -limit, limit, out=tau)
            wrench = self.body_wrench(t, applied) if self.body_wrench else None
            self._log(rows, t, q, v, tau, work, data)
            if k == n_ctrl:
                break

            def dynamics(qs: np.ndarray, vs: np.ndarray, tau: np.ndarray = tau,
                         wrench: np.ndarray | None = wrench) -> np.ndarray:
                if disturbance.active:
                    return plant.forward_dynamics(qs, vs, tau + disturbance.torque(qs, vs),
                                                  wrench)
                return plant.forward_dynamics(qs, vs, tau, wrench)

            q_start = q
            for _ in range(sub):
                q, v = integrator.step(dynamics, q, v, dt)
            # the torque is held over the period: its work is exactly tau . (joint travel)
            work += float(tau @ pin.difference(robot.model, q_start, q)[nb:])
            if not np.all(np.isfinite(v)):
                raise ConfigurationError("simulation", f"the state diverged at t = {t:.3f} s "
                                         "(non-finite velocity); the loop is unstable")
            if bar is not None:
                bar.update(1)
            elif callable(progress):
                progress(t)
        if bar is not None:
            bar.close()
        wall = time.perf_counter() - wall0
        arrays = {k: np.array(vals) for k, vals in rows.items()}
        info = {"settings": settings, "imperfections": imp.describe(), "wall_time": wall,
                **(meta or {})}
        return SimulationLog(labels=tuple(m.label for m in self.monitors), meta=info,
                             **arrays)

    def _log(self, rows: dict[str, list[np.ndarray]], t: float, q: np.ndarray, v: np.ndarray,
             tau: np.ndarray, work: float, data: pin.Data) -> None:
        model = self.robot.model
        pin.framesForwardKinematics(model, data, q)
        pos, rot, ref_pos, ref_rot = [], [], [], []
        for mon, fid in zip(self.monitors, self._monitor_ids, strict=True):
            placement = data.oMf[fid]
            pos.append(placement.translation.copy())
            rot.append(pin.log3(placement.rotation))
            if mon.reference is None:
                ref_pos.append(np.full(3, np.nan))
                ref_rot.append(np.full(3, np.nan))
            else:
                sample = mon.reference(t)
                ref_pos.append(sample.position)
                ref_rot.append(pin.log3(sample.rotation) if sample.rotation is not None
                               else np.full(3, np.nan))
        body = data.oMi[self.robot.body_joint_id]
        rows["t"].append(t)
        rows["q"].append(q.copy())
        rows["v"].append(v.copy())
        rows["tau"].append(tau.copy())
        rows["position"].append(np.array(pos).reshape(-1, 3))
        rows["rotation"].append(np.array(rot).reshape(-1, 3))
        rows["reference_position"].append(np.array(ref_pos).reshape(-1, 3))
        rows["reference_rotation"].append(np.array(ref_rot).reshape(-1, 3))
        rows["body_position"].append(body.translation.copy())
        rows["body_rotation"].append(pin.log3(body.rotation))
        rows["momentum"].append(self.plant.momentum(q, v))
        rows["energy"].append(self.plant.energy(q, v))
        rows["work"].append(work)
