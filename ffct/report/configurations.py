"""T over a grid of arm configurations at nominal masses."""

from __future__ import annotations

import numpy as np

from ffct.analysis.paper import PAPER_T_ENDPOINT
from ffct.analysis.plots import plot_map
from ffct.analysis.sweeps import configuration_grid, mass_sweep
from ffct.progress import counter
from ffct.report import shared
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import figure, fmt, matrix, pct

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """The largest |T - I| over a shoulder-elbow grid and the grid point nearest Eq. (16)."""
    robot = shared.planar_robot(ctx)
    case, err = shared.nominal(ctx)
    step = ctx.grid_step
    shoulders = np.arange(-180.0, 180.0 + 1e-9, step)
    elbows = np.arange(-180.0 + step, 180.0 - step + 1e-9, step)
    # the paper's angles (outward shoulder, inward elbow) in Pinocchio's signs
    qs, labels = configuration_grid(
        robot, {"right_shoulder": -shoulders, "right_elbow": elbows},
        mirror={"left_shoulder": "right_shoulder", "left_elbow": "right_elbow"})
    with ctx.bar(len(qs), "configuration grid", "point") as b:
        res = mass_sweep(case.setup, "configuration", configurations=qs, config_labels=labels,
                         executor=ctx.executor, progress=counter(b)).select(case.frame)
    dev = res.max_deviation.reshape(len(shoulders), len(elbows))
    dist = np.abs(res.T - PAPER_T_ENDPOINT[None]).reshape(len(res), -1).max(axis=1)
    k = int(np.nanargmin(dist))
    sh_best, el_best = shoulders[k // len(elbows)], elbows[k % len(elbows)]
    files = [res.to_csv(ctx.path("data/configuration_grid.csv"))]
    fig = plot_map(ctx.path("fig_configurations.png"), np.log10(dev.T), shoulders, elbows,
                   xlabel="shoulder angle [deg] (outward +)",
                   ylabel="elbow angle [deg] (toward the midline +)",
                   title="log10 max |T - I| at nominal masses, both arms mirrored",
                   colorbar="log10 max |T - I|",
                   marker=(case.convention.shoulder_deg, case.convention.elbow_deg))
    files.append(fig)
    finite = dev[np.isfinite(dev)]
    singular = int(np.sum(~np.isfinite(dev)))
    text = [
        figure(ctx, fig, f"max |T - I| over a {step:g} deg grid of the moved arm's angles "
               "(other arm mirrored, nominal masses); star: the paper's configuration"),
        "",
        f"Over {finite.size} non-singular grid points ({singular} singular: straight or "
        f"folded elbow), max |T - I| ranges from {pct(finite.min())} to {pct(finite.max())} "
        f"(median {pct(np.median(finite))}); the paper's 45/90 deg configuration gives "
        f"{pct(err.max_deviation)}. The grid point closest to Eq. (16) is shoulder "
        f"{sh_best:+g} deg, elbow {el_best:+g} deg, with T = {matrix(res.T[k])}, "
        f"{fmt(dist[k])} from Eq. (16) in its worst entry: no configuration reproduces all "
        "four entries, so the arm pose does not explain the difference from the paper.",
    ]
    return SectionOutput("\n".join(text), tuple(files))
