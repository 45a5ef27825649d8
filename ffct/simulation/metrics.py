"""Summary statistics of a closed-loop run: :class:`Metrics` from a :class:`SimulationLog`.

Tracking errors are evaluated after the transient (``t >= settle``); momentum drift,
energy, work and actuator saturation over the whole run. Definitions, per axis of
each monitored frame's position error ``e = p - p_ref`` [m] over the window:

- ``rms = sqrt(mean(e^2))``, ``max = max |e|``, ``peak_to_peak = max e - min e``;

and the same for the orientation error angle ``|log3(R R_ref^T)|`` [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ffct.errors import ConfigurationError
from ffct.simulation.checks import saturation_fractions
from ffct.simulation.log import SimulationLog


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
        max_kinetic_energy: Largest energy of the plant over the run [J] (kinetic;
            plus potential with gravity).
        work: Total actuator work [J]: the sum over control periods of the held
            torque times the joint travel.
        wall_time: Wall-clock seconds of the run.
        real_time_factor: Simulated seconds per wall-clock second.
        saturation: Fraction of the control samples in which each actuator (a
            column of ``SimulationLog.tau``) saturated, over the whole run; empty
            for logs without commanded torques.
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
    saturation: tuple[float, ...] = ()

    def worst(self, label: str | None = None) -> float:
        """The largest maximum position error over axes (and monitors) [m]."""
        items = [self.position[label]] if label else list(self.position.values())
        return max((m.max for axes in items for m in axes.values()), default=0.0)


def compute_metrics(log: SimulationLog, settle: float, wall_time: float) -> Metrics:
    """Tracking statistics after ``settle`` seconds; momentum drift, energy, saturation.

    Args:
        log: The run.
        settle: Start of the evaluation window of the tracking errors [s].
        wall_time: Wall-clock seconds the run took.

    Raises:
        ConfigurationError: No sample at or after ``settle``.
    """
    window = log.t >= settle - 1e-12
    if not window.any():
        raise ConfigurationError("settle", f"no samples after {settle} s (run ends at "
                                 f"{log.t[-1]:.3g} s)")
    err = log.position_error
    position: dict[str, dict[str, AxisMetrics]] = {}
    for j, label in enumerate(log.labels):
        tracked = np.all(np.isfinite(log.reference_position[:, j]), axis=0)
        if not tracked.any():
            continue
        axes = {}
        for a, axis in enumerate("xyz"):
            if not tracked[a]:
                continue  # an axis the task leaves free (a two-row task)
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
    saturation = () if log.tau_commanded is None else tuple(
        float(f) for f in saturation_fractions(log.tau, log.tau_commanded))
    log.release()  # a spooled log: its pages back to disk
    return Metrics(position, orientation, settle, drift, scale, float(log.energy.max()),
                   float(log.work[-1]), wall_time,
                   duration / wall_time if wall_time > 0 else math.inf, saturation)


