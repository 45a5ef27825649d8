"""Fig. 1: T against the body mass (and inertia) factor."""

from __future__ import annotations

import math

import numpy as np

from ffct.analysis.paper import PAPER_T_ENDPOINT
from ffct.analysis.plots import plot_curves, plot_sweep
from ffct.analysis.sweeps import OpenLoopSetup
from ffct.report import shared, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import figure, matrix, pct, sci

__all__ = ["build"]


def _range(r: tuple[float, float] | None) -> str:
    return "nowhere" if r is None else f"{r[0]:.3g} to {r[1]:.3g}"


def build(ctx: ReportContext) -> SectionOutput:
    """Fig. 1 and its claims (within 3% over a wide range; T -> I when heavy)."""
    robot = shared.planar_robot(ctx)
    case, err = shared.nominal(ctx)
    frame = case.frame
    full_res = shared.sweep_full(ctx, case.setup, "body", "body mass and inertia scaled together")
    res = full_res.select(frame)
    cross = shared.cross_response(full_res, frame)
    mass_only = shared.sweep(ctx, case.setup, "body-mass", frame, "body mass only")
    inertia_only = shared.sweep(ctx, case.setup, "body-inertia", frame, "body inertia only")
    cf_setup = OpenLoopSetup(case.setup.robot, case.setup.tasks, case.setup.q, case.setup.v,
                             method="closed-form")
    cf = shared.sweep(ctx, cf_setup, "body", frame)
    crosscheck = float(np.nanmax(np.abs(cf.T - res.T)))
    ctx.results["crosscheck_body_sweep"] = crosscheck
    ctx.results["body_sweep"] = res
    files = [full_res.to_csv(ctx.path("data/fig1_body_mass.csv")),
             mass_only.to_csv(ctx.path("data/fig1_body_mass_only.csv")),
             inertia_only.to_csv(ctx.path("data/fig1_body_inertia_only.csv"))]
    fig1 = plot_sweep(res, ctx.path("fig1_body_mass.png"),
                      title=f"Fig. 1: T of the {case.convention.arm} endpoint vs body mass "
                            "factor (ffct)",
                      xlabel="body mass (and inertia) factor", paper=PAPER_T_ENDPOINT,
                      paper_label="paper Eq. (16)",
                      compare=[("mass only", mass_only), ("inertia only", inertia_only)])
    dev = res.max_deviation
    fig1b = plot_curves(ctx.path("fig1_deviation.png"), res.factors,
                        {"mass and inertia": dev, "mass only": mass_only.max_deviation,
                         "inertia only": inertia_only.max_deviation},
                        xlabel="body factor", ylabel="max |T - I|", logy=True,
                        title="Largest deviation of T from the identity",
                        hlines={"3%": 0.03, "1%": 0.01})
    files += [fig1, fig1b]
    within3, within1 = res.within(0.03), res.within(0.01)
    lo, hi = res.factors[0], res.factors[-1]
    off = np.maximum(np.abs(res.T[:, 0, 1]), np.abs(res.T[:, 1, 0]))
    if within3 is not None:
        mask = (res.factors >= within3[0]) & (res.factors <= within3[1])
        off3 = float(off[mask].max())
    else:
        off3 = math.nan
    # T depends on mass ratios only: body factor k equals arm factor 1/k
    ks = (1e-2, 1e2)
    inv = max(float(np.abs(case.setup.error(robot.with_scaled_masses(body=k)).block(frame).T
                           - case.setup.error(robot.with_scaled_masses(arms=1.0 / k))
                           .block(frame).T).max()) for k in ks)
    body_kg = robot.body_mass
    text = [
        figure(ctx, fig1, "Fig. 1 (ours): each entry of the moved arm's T against the body "
               "mass and inertia factor; every panel has the same scale around the "
               "identity (1 on the diagonal, 0 off it), grey: within 1%; dashed: mass only "
               "and inertia only; circle: nominal; star: the paper's Eq. (16)"),
        "",
        f"{len(res)} log-spaced factors from {lo:g} to {hi:g} (body {body_kg * lo:.3g} kg to "
        f"{body_kg * hi:.3g} kg). At {lo:g}: T = {matrix(res.T[0])}, max |T - I| = "
        f"{pct(dev[0])}; at the nominal point {matrix(res.T[res.nominal_point()])}; at "
        f"{hi:g}: T = {matrix(res.T[-1], 6)}, max |T - I| = {sci(dev[-1])}: T tends to the "
        "identity as the body mass grows. The closed form and the forward-dynamics "
        f"computation agree to {sci(crosscheck)} over the sweep. The held endpoint's "
        "acceleration per unit commanded acceleration of the moved one (the cross-arm "
        f"block of the full T) goes from {pct(cross[0])} at {lo:g} through "
        f"{pct(cross[res.nominal_point()])} at the nominal point to {sci(cross[-1])}.",
        "",
        figure(ctx, fig1b, "max |T - I| against the body factor, for the three ways of "
               "scaling the body"),
        "",
        "**\"The matrix T deviates from unity by no more than 3% with very little cross "
        "coupling for a very wide range of base masses.\"** "
        + (f"Holds for body factors from {_range(within3)} (body mass from "
           f"{body_kg * within3[0]:.3g} kg up), {math.log10(within3[1] / within3[0]):.1f} of "
           f"the {math.log10(hi / lo):.0f} decades swept, with off-diagonals at most "
           f"{pct(off3)} there; it fails for lighter bodies, up to {pct(dev.max())} at "
           f"factor {res.factors[int(np.nanargmax(dev))]:.3g}."
           if within3 is not None else "Does not hold at the nominal point.")
        + f" Within 1%: factors {_range(within1)}.",
        "",
        f"Scaling only the mass or only the inertia: max |T - I| at factor {lo:g} is "
        f"{pct(mass_only.max_deviation[0])} (mass only) and "
        f"{pct(inertia_only.max_deviation[0])} (inertia only), against {pct(dev[0])} for "
        "both; the 3% range is "
        f"{_range(mass_only.within(0.03))} and {_range(inertia_only.within(0.03))}.",
        "",
        "**Direction of the axis.** The paper describes its factor 1e-3 as \"an extremely "
        "massive\" body and 1e3 as one with \"practically no mass\", the reverse of a factor "
        "on the body mass. T depends only on mass ratios (scaling every mass leaves it "
        "unchanged), so a body factor k is an arm factor 1/k (checked: "
        f"{sci(inv)} apart at k = 0.01 and 100); if the paper's factor multiplies the arms, "
        "its Fig. 1 is ours mirrored about the nominal line. The CSV tables are in "
        "`data/`.",
    ]
    ctx.claim("fig1-within-3-percent",
              verdicts.over_range(res.factors, dev, 0.03, (lo, hi), "body factor",
                                  units="max |T - I| of the moved arm (dimensionless); x: "
                                        "body mass and inertia factor"),
              paper=f"<= 3% for factors {lo:g}..{hi:g}",
              ours=f"<= 3% for body factors {_range(within3)}; {pct(dev.max())} at the "
                   "lightest")
    ctx.claim("heavy-body",
              verdicts.tends_to_zero(res.factors, dev, "max |T - I|",
                                     units="max |T - I| of the moved arm (dimensionless); "
                                           "x: body mass and inertia factor"),
              part="Fig. 1: T -> I", paper="T -> I",
              ours=f"max abs(T-I) = {sci(dev[-1])} at factor {hi:g}")
    return SectionOutput("\n".join(text), tuple(files))
