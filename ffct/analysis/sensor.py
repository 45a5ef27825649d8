"""Errors as the paper's vision sensor would have measured them.

The laboratory's errors (Figs. 7 and 10) come from an overhead CCD camera that "has
the ability to resolve to 4 mm in one axis and 10 mm in the other"; the object's
position is "inferred from the grasp points". A simulation logs the true positions.
To compare like with like, this module measures a run as that camera would:

- each sensed point (an endpoint; for the object, both grasp points) is quantized
  to the camera's grid, ``round((p - o) / s) * s + o`` per axis, with a grid origin
  ``o`` that a camera not aligned with the robot puts anywhere in one cell;
- the object's centre is the mean of its quantized grasp points (the object frame
  sits at their midpoint);
- the measured error is that minus the reference.

The peak-to-peak of a quantized error depends on where the grid falls;
:func:`peak_to_peak_over_origins` gives its distribution over random origins.

Frames and units: world x, y [m] (z is not sensed: the table plane).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError
from ffct.robot import Robot
from ffct.simulation.simulator import SimulationLog

__all__ = ["grid_origins", "measured_error", "peak_to_peak_over_origins", "quantize",
           "sensed_points"]


def quantize(points: np.ndarray, resolution: Sequence[float],
             origin: Sequence[float] = (0.0, 0.0)) -> np.ndarray:
    """Points (..., 3) with x and y on the camera grid (z unchanged) [m].

    Raises:
        ConfigurationError: Non-positive resolution.
    """
    res = np.asarray(resolution, dtype=float)
    if res.shape != (2,) or not np.all(res > 0):
        raise ConfigurationError("resolution", f"expected two positive grid steps (x, y) "
                                 f"[m], got {resolution!r}")
    o = np.asarray(origin, dtype=float)
    out = np.array(points, dtype=float, copy=True)
    out[..., :2] = np.round((out[..., :2] - o) / res) * res + o
    return out


def sensed_points(log: SimulationLog, robot: Robot, frames: Sequence[str]) -> np.ndarray:
    """World positions (N, k, 3) of ``frames`` of ``robot`` along a run (from ``log.q``)."""
    model, data = robot.model, robot.model.createData()
    ids = [robot.frame_id(f) for f in frames]
    out = np.empty((len(log.t), len(ids), 3))
    for i, q in enumerate(log.q):
        pin.framesForwardKinematics(model, data, q)
        for j, f in enumerate(ids):
            out[i, j] = data.oMf[f].translation
    return out


def measured_error(points: np.ndarray, reference: np.ndarray, resolution: Sequence[float],
                   origin: Sequence[float] = (0.0, 0.0)) -> np.ndarray:
    """The error the camera reports: mean of the quantized points minus the reference.

    Args:
        points: Sensed points (N, k, 3), e.g. one endpoint (k = 1) or two grasp points.
        reference: Reference positions (N, 3).
        resolution: Grid steps (x, y) [m].
        origin: Grid origin (x, y) [m].

    Returns:
        (N, 3) [m]; z is the true error's.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 3 or pts.shape[0] != len(reference):
        raise ConfigurationError("points", f"expected (N, k, 3) with N = {len(reference)}, "
                                 f"got {pts.shape}")
    return quantize(pts, resolution, origin).mean(axis=1) - np.asarray(reference, float)


def grid_origins(resolution: Sequence[float], count: int, seed: int) -> np.ndarray:
    """``count`` grid origins (count, 2), uniform over one cell, from ``seed``."""
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 1.0, (count, 2)) * np.asarray(resolution, dtype=float)


def peak_to_peak_over_origins(points: np.ndarray, reference: np.ndarray,
                              resolution: Sequence[float], origins: np.ndarray,
                              window: np.ndarray | None = None) -> np.ndarray:
    """Peak-to-peak of the measured x and y error for each grid origin, (count, 2) [m].

    Args:
        points: Sensed points (N, k, 3), as for :func:`measured_error`.
        reference: Reference positions (N, 3).
        resolution: Grid steps (x, y) [m].
        origins: Grid origins (count, 2).
        window: Samples to evaluate (bool, (N,)); default all.
    """
    out = np.empty((len(origins), 2))
    for i, o in enumerate(origins):
        e = measured_error(points, reference, resolution, o)
        if window is not None:
            e = e[window]
        out[i] = e[:, :2].max(axis=0) - e[:, :2].min(axis=0)
    return out
