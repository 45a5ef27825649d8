"""Figs. 7 and 10 as the paper's camera would have measured them (for the simulation section)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffct.analysis.charts import plot_measured_errors
from ffct.analysis.paper import PAPER_VISION_RESOLUTION
from ffct.analysis.sensor import (
    grid_origins,
    measured_error,
    peak_to_peak_over_origins,
    sensed_points,
)
from ffct.report.context import ReportContext
from ffct.report.formatting import fmt, table
from ffct.simulation.scenarios import RunResult

__all__ = ["GRID_ORIGINS", "Measured", "measure_runs"]

#: Random grid origins over which the measured peak-to-peak is summarized.
GRID_ORIGINS = 100


@dataclass(frozen=True)
class Measured:
    """The camera's view of some runs.

    Attributes:
        peak_to_peak: Median over grid origins of the measured x, y peak-to-peak [m],
            by run name.
        spread: (min, max) over grid origins of the same, by run name, (2, 2) [m].
        text: Markdown (a table and the figure reference).
        figure: The PNG written.
    """

    peak_to_peak: Mapping[str, np.ndarray]
    spread: Mapping[str, np.ndarray]
    text: str
    figure: Path


def measure_runs(ctx: ReportContext, runs: Mapping[str, RunResult], frames: Sequence[str],
                 monitor: str, figure: str, what: str) -> Measured:
    """Quantize the sensed points of each run, as the camera of Figs. 7 and 10.

    Args:
        ctx: The report context (its seed draws the grid origins).
        runs: Runs by name (same scenario).
        frames: The sensed frames (one endpoint; both grasp points for the object).
        monitor: The monitored label whose reference the error is taken against.
        figure: File name of the figure.
        what: What is measured, for the text.
    """
    res = PAPER_VISION_RESOLUTION
    origins = grid_origins(res, GRID_ORIGINS, ctx.seed)
    p2p, spread, curves, rows = {}, {}, {}, []
    for name, run in runs.items():
        log = run.log
        j = log.labels.index(monitor)
        window = log.t >= run.metrics.settle - 1e-12
        points = sensed_points(log, run.setup.plant.robot, frames)
        reference = log.reference_position[:, j]
        pp = peak_to_peak_over_origins(points, reference, res, origins, window)
        p2p[name], spread[name] = np.median(pp, axis=0), np.array([pp.min(0), pp.max(0)])
        true = log.position_error[window, j]
        true_pp = true[:, :2].max(axis=0) - true[:, :2].min(axis=0)
        curves[name] = (log.t, log.position_error[:, j],
                        measured_error(points, reference, res, origins[0]))
        rows.append((name, *(fmt(1e3 * x, 3) for x in true_pp),
                     *(f"{fmt(1e3 * m, 2)} ({fmt(1e3 * lo, 2)}-{fmt(1e3 * hi, 2)})"
                       for m, lo, hi in zip(p2p[name], *spread[name], strict=True))))
    fig = plot_measured_errors(ctx.path(figure), curves, res,
                               title=f"{what}: true error and as the camera measures it")
    grid = f"{1e3 * res[0]:g} mm x {1e3 * res[1]:g} mm"
    text = "\n".join([
        f"**As the camera would measure it** ({what}): the paper's errors come from its "
        f"vision sensor ({grid} resolution), ours from the plant's truth. Quantizing the "
        "sensed points on that grid (`ffct.analysis.sensor`; "
        + ("the object's centre is the mean of its quantized grasp points, as the paper "
           "infers it" if len(frames) > 1 else "the endpoint's position")
        + f") and taking the reference off gives the measured error; its peak-to-peak "
        f"depends on where the grid falls, so it is given as the median (and range) over "
        f"{GRID_ORIGINS} random grid origins (seed {ctx.seed}) [mm]:",
        "",
        table(["run", "true p-p x", "true p-p y", "measured p-p x", "measured p-p y"], rows),
        "",
        f"Figure: `{figure}` (true error solid, measured stepped, the first grid origin).",
    ])
    return Measured(p2p, spread, text, fig)
