"""What several open-loop sections share: the Table 1 robot, the nominal case, sweeps.

Each is computed once per report and kept in :attr:`ReportContext.results`, so a
section built alone (``ffct reproduce --section KEY``) computes what it needs.
"""

from __future__ import annotations

import numpy as np

from ffct.analysis.open_loop import OpenLoopError
from ffct.analysis.paper import PAPER_ROBOT, Convention, PaperCase, paper_case
from ffct.analysis.sweeps import OpenLoopSetup, SweepResult, default_factors, mass_sweep
from ffct.analysis.table1 import printed_precision_band
from ffct.analysis.thrusters import THRUST, thrust_experiment
from ffct.catalog import load
from ffct.progress import counter, time_progress
from ffct.report.context import ReportContext
from ffct.robot import Robot

__all__ = ["ENTRY", "case", "cross_response", "endpoint_band", "nominal", "planar_robot", "sweep",
           "sweep_full", "thrust_runs"]

#: Names of the 2 x 2 T's entries, row by row.
ENTRY = ("T_xx", "T_xy", "T_yx", "T_yy")


def planar_robot(ctx: ReportContext) -> Robot:
    """The Table 1 robot (``planar-two-arm``), loaded once per report."""
    if "robot" not in ctx.results:
        ctx.results["robot"] = load(PAPER_ROBOT)
    return ctx.results["robot"]  # type: ignore[return-value]


def case(ctx: ReportContext, convention: Convention | None = None,
         robot: Robot | None = None, **kwargs: object) -> PaperCase:
    """:func:`ffct.analysis.paper.paper_case` on the report's robot (or ``robot``)."""
    return paper_case(convention, robot if robot is not None else planar_robot(ctx), **kwargs)


def nominal(ctx: ReportContext) -> tuple[PaperCase, OpenLoopError]:
    """The paper's nominal case (Eq. 16) and its moved endpoint's T and f_NL."""
    if "nominal" not in ctx.results:
        c = case(ctx)
        ctx.results["nominal"] = (c, c.error())
    return ctx.results["nominal"]  # type: ignore[return-value]


def endpoint_band(ctx: ReportContext) -> np.ndarray:
    """The nominal T's model band (2 x 2): what Table 1's printed precision can move.

    :func:`ffct.analysis.table1.printed_precision_band` of the moved endpoint's T
    under the report's convention; the tolerance of the ``values`` verdict rule for
    Eq. (16) and the numbers taken from it.
    """
    if "band_endpoint" not in ctx.results:
        conv = nominal(ctx)[0].convention
        ctx.results["band_endpoint"] = printed_precision_band(
            lambda robot: paper_case(conv, robot).error().T)
    return ctx.results["band_endpoint"]  # type: ignore[return-value]


def thrust_runs(ctx: ReportContext) -> dict[str, object]:
    """The endpoint experiment under the report's thrust, each way of handling it, once."""
    if "thrust_runs" not in ctx.results:
        duration = 4.0 if ctx.fast else 10.0
        ctx.log(f"  simulating the thrust experiment ({duration:g} s runs)")
        with ctx.bar(6 * duration, "thrust runs", "s") as b:  # the six runs of THRUST_RUNS
            ctx.results["thrust_runs"] = thrust_experiment(PAPER_ROBOT, THRUST, duration,
                                                           progress=time_progress(b))
    return ctx.results["thrust_runs"]  # type: ignore[return-value]


def sweep_full(ctx: ReportContext, setup: OpenLoopSetup, parameter: str,
               description: str = "") -> SweepResult:
    """A mass sweep of ``ctx.points`` factors on the report's executor (every endpoint)."""
    ctx.log(f"    {parameter} sweep, {ctx.points} points ({description or setup.controller})")
    with ctx.bar(ctx.points, f"{parameter} sweep", "point") as b:
        return mass_sweep(setup, parameter, default_factors(ctx.points), executor=ctx.executor,
                          description=description, progress=counter(b))


def sweep(ctx: ReportContext, setup: OpenLoopSetup, parameter: str, frame: str,
          description: str = "") -> SweepResult:
    """:func:`sweep_full`, the 2 x 2 block of ``frame`` only."""
    return sweep_full(ctx, setup, parameter, description).select(frame)


def cross_response(res: SweepResult, moved: str) -> np.ndarray:
    """Largest response of the other endpoints' rows to the moved endpoint's columns, (n,)."""
    rows = [i for i, s in enumerate(res.labels) if s.split(".")[0] != moved]
    cols = [j for j, s in enumerate(res.labels) if s.split(".")[0] == moved]
    if not rows:
        return np.zeros(len(res))
    return np.abs(res.T[:, rows][:, :, cols]).reshape(len(res), -1).max(axis=1)
