"""Velocity ablation: f_NL with and without the body velocity terms."""

from __future__ import annotations

import numpy as np

from ffct.analysis import opcount
from ffct.analysis.paper import PAPER_DYNAMICS_OPS, PAPER_VELOCITY_TERM_OPS
from ffct.analysis.plots import plot_curves
from ffct.report import shared, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import figure, sci, table

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """f_NL with the body velocity kept and neglected, and what keeping it costs."""
    robot = shared.planar_robot(ctx)
    case, err = shared.nominal(ctx)
    rates = (0.1, 0.3, 1.0)
    rows = []
    values = {}
    for w in rates:
        v = np.zeros(robot.nv)
        v[2] = w  # body angular rate [rad/s], arms at rest relative to the body
        keep = shared.case(ctx, case.convention, v=v).error()
        drop = shared.case(ctx, case.convention, v=v, controller="no-body-velocity").error()
        values[w] = (keep, drop)
        rows.append((f"{w:g}", sci(np.linalg.norm(keep.f_nl)), sci(np.linalg.norm(drop.f_nl)),
                     f"{np.linalg.norm(drop.f_nl) / max(np.linalg.norm(keep.f_nl), 1e-300):.0f}"))
    w0 = 0.3
    v = np.zeros(robot.nv)
    v[2] = w0
    keep_case = shared.case(ctx, case.convention, v=v)
    drop_case = shared.case(ctx, case.convention, v=v, controller="no-body-velocity")
    keep_sweep = shared.sweep(ctx, keep_case.setup, "body", case.frame)
    drop_sweep = shared.sweep(ctx, drop_case.setup, "body", case.frame)
    nk = np.linalg.norm(keep_sweep.f_nl, axis=1)
    nd = np.linalg.norm(drop_sweep.f_nl, axis=1)
    t_diff = float(np.abs(values[w0][0].T - values[w0][1].T).max())
    fig = plot_curves(ctx.path("fig_velocity_ablation.png"), keep_sweep.factors,
                      {"body velocity kept (simplified)": nk,
                       "body velocity neglected (ablation)": nd},
                      xlabel="body mass (and inertia) factor", ylabel="|f_NL| [m/s^2]",
                      logy=True, title=f"f_NL of the moved endpoint, body turning at {w0:g} "
                                       "rad/s")
    cost = opcount.velocity_term_cost()
    kept = float(np.linalg.norm(values[w0][0].f_nl))
    dropped = float(np.linalg.norm(values[w0][1].f_nl))
    verdict = verdicts.is_zero(kept, dropped, what="|f_NL| with body velocity kept",
                               units="m/s^2: |f_NL| of the moved endpoint, body turning at "
                                     f"{w0:g} rad/s, nominal masses; reference: with the body "
                                     "velocity neglected")
    text = [
        "The robot at the paper's configuration, its body turning at a rate w with the "
        "arms at rest relative to it; f_NL of the moved endpoint (Eq. 14) for the "
        "simplified controller (body velocity kept in the drift and RNEA, Eq. 11) and for "
        "the ablation that drops it (`VelocityNeglectingController`). T is the same for "
        f"both (it does not depend on velocity: {sci(t_diff)} apart).",
        "",
        table(["w [rad/s]", "abs(f_NL), kept [m/s^2]", "abs(f_NL), neglected [m/s^2]",
               "ratio"], rows),
        "",
        figure(ctx, fig, f"abs(f_NL) against the body factor at w = {w0:g} rad/s"),
        "",
        "**\"Components of f_NL are zero if the robot body's angular velocity is accounted "
        f"for.\"** At the nominal masses: {verdict.word} ({verdict.reason}) at w = {w0:g} "
        "rad/s, a part of the claim whose other part is the heavy-body limit (the body-motion "
        "section). It holds in the limit the paper's argument assumes: with body velocity kept, "
        f"f_NL vanishes as the body grows heavy ({sci(nk[0])} m/s^2 at factor "
        f"{keep_sweep.factors[0]:g}, {sci(nk[-1])} at {keep_sweep.factors[-1]:g}) and is "
        f"{sci(np.linalg.norm(values[w0][0].f_nl))} m/s^2 at the nominal masses (the body's "
        "reaction to the arms' centripetal forces, an acceleration the model neglects); "
        "without it, f_NL stays near "
        f"{sci(nd[-1])} m/s^2 however heavy the body (the endpoint's unmodelled centripetal "
        "acceleration). Keeping the body velocity costs "
        f"{cost.delta.total} operations out of {cost.with_velocity.ops.total} in our planar "
        f"kinematics and inverse dynamics (the paper: {PAPER_VELOCITY_TERM_OPS} of "
        f"{PAPER_DYNAMICS_OPS}; see the operation counts).",
    ]
    ctx.claim("f-nl-zero", verdict, part="nominal masses, body turning",
              paper="f_NL = 0 when kept",
              ours=f"at w = {w0:g} rad/s: {sci(kept)} kept vs {sci(dropped)} neglected "
                   f"({dropped / kept:.0f}x)")
    return SectionOutput("\n".join(text), (fig,))
