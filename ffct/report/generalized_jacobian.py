"""The introduction's alternative, the generalized-Jacobian controller, in closed loop."""

from __future__ import annotations

import numpy as np

from ffct.analysis.experiments import named_controller, run_endpoint, trajectory_deviation
from ffct.analysis.generalized_jacobian import GeneralizedJacobianController
from ffct.analysis.paper import PAPER_ROBOT, paper_imperfections
from ffct.catalog import load
from ffct.progress import time_progress
from ffct.report import verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import fmt, sci, table

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """Tracking of the generalized-Jacobian controller beside the full-order one's."""
    duration = 4.0 if ctx.fast else 10.0
    robot = load(PAPER_ROBOT)
    heavy_model = robot.with_scaled_masses(body=1.01, arms=1.01)
    imp = paper_imperfections()
    cases = {"exact model": {}, "model masses +1%": {"model": heavy_model},
             "sensing + springs": {"imperfections": imp}}
    full, gj = named_controller("full"), GeneralizedJacobianController
    rows, devs, errs = [], {}, {}
    with ctx.bar(2 * len(cases) * duration, "closed-loop runs", "s") as bar:
        p = time_progress(bar)
        runs = {label: tuple(run_endpoint(robot, f, duration=duration, label=name,  # type: ignore[arg-type]
                                          progress=p, **kw)
                             for name, f in (("full", full), ("gen-jac", gj)))
                for label, kw in cases.items()}
    for label, (a, b) in runs.items():
        devs[label], errs[label] = trajectory_deviation(a, b), a.max_error()
        rows.append((label, fmt(1e3 * a.max_error(), 4), fmt(1e3 * b.max_error(), 4),
                     sci(1e3 * devs[label])))
    worst = max(devs.values())
    text = [
        "The paper's introduction weighs its augmented Jacobian against Umetani and "
        "Yoshida's generalized Jacobian (with Jacobian transpose control, Masutani et al.) "
        "and generalized inverses. A computed-torque controller on the generalized "
        "Jacobian, `J* = J_m - J_b H_b^-1 H_bm` from the mass matrix, solves for the joint "
        "accelerations, gets the body's from the body rows of the equations of motion, "
        "and the torques from the mass matrix "
        "(`ffct.analysis.generalized_jacobian.GeneralizedJacobianController`, numpy, "
        "written independently of ffct's controllers). It is the full-order controller "
        "by another route (zero momentum rate). The endpoint experiment, "
        f"{duration:g} s runs; largest error of the circling endpoint [mm], the largest "
        "difference of the two error trajectories [mm]:",
        "",
        table(["run", "full order", "generalized Jacobian", "difference"], rows),
        "",
        f"The two track identically (trajectories {sci(1e3 * worst)} mm apart at most, "
        "round-off), with an exact model, a wrong one and the lab's imperfections alike: "
        "the introduction's alternative reaches the full-order controller's precision, at "
        "the cost of the mass matrix and its body-block inverse every step (the benchmark "
        "section times both).",
    ]
    ctx.claim("generalized-jacobian-with-dynamics",
              verdicts.is_zero(worst, float(np.min(list(errs.values()))),
                               what="largest trajectory difference [m]",
                               units="m: largest difference of the two controllers' error "
                                     "trajectories; reference: the smallest full-order error"),
              paper="(alternative, not evaluated)",
              ours=f"trajectories {sci(1e3 * worst)} mm apart")
    return SectionOutput("\n".join(text))
