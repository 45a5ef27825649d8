"""Fig. 2: T against the payload mass factor, for four payload models."""

from __future__ import annotations

import math

import numpy as np

from ffct.analysis.plots import plot_curves, plot_sweep
from ffct.report import shared, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import figure, fmt, matrix, pct, sci, table

__all__ = ["build"]


def _err(t: np.ndarray) -> np.ndarray:
    """``|T - I|`` entry by entry for a stack of 2 x 2 matrices, (n, 4)."""
    t = np.asarray(t)
    return np.abs(t - np.eye(t.shape[-1])).reshape(len(t), -1)


def _trend(factors: np.ndarray, err: np.ndarray) -> tuple[str, bool, float, float]:
    """Trend of ``err`` from the smallest to the largest factor.

    Returns the direction, whether it is monotone, and the factors between which 10%
    and 90% of the change happens (NaN when flat).
    """
    total = float(err[-1] - err[0])
    scale = max(float(np.max(np.abs(err))), 1e-300)
    if abs(total) < 1e-3 * scale:
        return "is flat", True, math.nan, math.nan
    sign = math.copysign(1.0, total)
    monotone = bool(np.all(sign * np.diff(err) >= -1e-12 * scale))
    frac = (err - err[0]) / total
    lo = float(factors[int(np.argmax(frac >= 0.1))])
    hi = float(factors[int(np.argmax(frac >= 0.9))])
    return ("decreases" if total < 0 else "increases"), monotone, lo, hi


def build(ctx: ReportContext) -> SectionOutput:
    """Fig. 2 and its claims (within 1%; errors decrease with the payload)."""
    robot = shared.planar_robot(ctx)
    base_case, _ = shared.nominal(ctx)
    conv = base_case.convention.with_(payload="tip")
    case = shared.case(ctx, conv)
    frame = case.frame
    full_res = shared.sweep_full(ctx, case.setup, "payload", conv.describe())
    res = full_res.select(frame)
    cross = shared.cross_response(full_res, frame)
    models = {"point mass at the moved tip (nominal)": res}
    for label, c, rob in (
            ("split over both tips", conv.with_(payload="split"), None),
            (f"disc, radius {conv.payload_radius * 100:g} cm", conv.with_(payload="disc"), None),
            ("point mass, arm masses x 1e-3", conv, robot.with_scaled_masses(arms=1e-3))):
        models[label] = shared.sweep(ctx, shared.case(ctx, c, rob).setup, "payload", frame, label)
    files = [full_res.to_csv(ctx.path("data/fig2_payload_0.csv"))]
    files += [m.to_csv(ctx.path(f"data/fig2_payload_{i}.csv"))
              for i, m in enumerate(models.values()) if i]
    no_payload = shared.nominal(ctx)[1]
    fig2 = plot_sweep(res, ctx.path("fig2_payload_mass.png"),
                      title=f"Fig. 2: T of the {conv.arm} endpoint vs payload mass factor "
                            f"(nominal {conv.payload_mass:g} kg point mass, ffct)",
                      xlabel="payload mass factor",
                      compare=[("split over both tips", models["split over both tips"])])
    fig2b = plot_curves(ctx.path("fig2_payload_models.png"), res.factors,
                        {k: v.max_deviation for k, v in models.items()},
                        xlabel="payload mass factor", ylabel="max |T - I|", logy=True,
                        title="Largest deviation of T from the identity, by payload model")
    fig2c = plot_curves(ctx.path("fig2_held_endpoint.png"), res.factors,
                        {"moved endpoint: max |T - I| (the paper's T)": res.max_deviation,
                         "held endpoint: max response to the moved one's a_des": cross},
                        xlabel="payload mass factor", ylabel="|T| entries", logy=True,
                        title="The 2 x 2 T and the cross-arm block of the full T")
    files += [fig2, fig2b, fig2c]
    dev = res.max_deviation
    err = _err(res.T)
    trends = [(name, *_trend(res.factors, err[:, i])) for i, name in enumerate(shared.ENTRY)]
    fro = np.sqrt((err ** 2).sum(axis=1))
    trend_max = _trend(res.factors, dev)
    trend_fro = _trend(res.factors, fro)
    rows = [(name, fmt(err[0, i]), fmt(err[-1, i]), d + ("" if mono else " (not monotone)"),
             "-" if math.isnan(a) else f"{a:.3g} to {b:.3g}")
            for i, (name, d, mono, a, b) in enumerate(trends)]
    rows.append(("max entry", fmt(dev[0]), fmt(dev[-1]), trend_max[0], "-" if math.isnan(
        trend_max[2]) else f"{trend_max[2]:.3g} to {trend_max[3]:.3g}"))
    rows.append(("norm of T - I", fmt(fro[0]), fmt(fro[-1]), trend_fro[0], "-" if math.isnan(
        trend_fro[2]) else f"{trend_fro[2]:.3g} to {trend_fro[3]:.3g}"))
    decreasing = [n for n, d, *_ in trends if d == "decreases"]
    increasing = [n for n, d, *_ in trends if d == "increases"]
    light = models["point mass, arm masses x 1e-3"].max_deviation
    disc = models[f"disc, radius {conv.payload_radius * 100:g} cm"].max_deviation
    lo, hi = res.factors[0], res.factors[-1]
    within1 = verdicts.over_range(res.factors, dev, 0.01, (lo, hi), "payload factor",
                                  units="max |T - I| of the moved arm (dimensionless); x: "
                                        "payload mass factor")
    moved = verdicts.combine({n: verdicts.decrease(
        res.factors, err[:, i], f"|T - I| {n}",
        units=f"|T - I| entry {n} (dimensionless); x: payload mass factor")
        for i, n in enumerate(shared.ENTRY)})
    held = verdicts.decrease(res.factors, cross, "held endpoint's cross-arm block",
                             units="largest |entry| of the held endpoint's cross-arm block of "
                                   "T (m/s^2 per m/s^2; ideal 0); x: payload mass factor")
    verdict = verdicts.combine({"moved endpoint": moved, "held endpoint": held})
    band = ("-" if math.isnan(trend_fro[2]) else
            f"between factors {trend_fro[2]:.3g} and {trend_fro[3]:.3g}")
    text = [
        figure(ctx, fig2, f"Fig. 2 (ours): each entry of T against the payload factor "
               f"(1 = {conv.payload_mass:g} kg point mass at the moved endpoint); dashed: "
               "the same mass split over both endpoints. Every panel spans the same range "
               "around the identity (1 on the diagonal, 0 off it), grey: within 1%, so the "
               "flat trends look flat"),
        "",
        f"Payload {conv.payload_mass * lo:.3g} kg to {conv.payload_mass * hi:.3g} kg. At "
        f"{lo:g}, T = {matrix(res.T[0])} (the no-payload value is "
        f"{matrix(no_payload.T)}); nominal {matrix(res.T[res.nominal_point()])}; at {hi:g}, "
        f"T = {matrix(res.T[-1])}.",
        "",
        f"**\"The matrix T deviates from unity by less than a percent.\"** "
        f"Verdict: {within1.word} ({within1.reason}): max |T - I| "
        f"is at most {pct(np.nanmax(dev))}.",
        "",
        "**\"As the mass of the payload increases, the errors due to neglecting robot body "
        f"accelerations decrease.\"** Verdict: {verdict.word} (the moved endpoint: "
        f"{moved.word}; the held endpoint, below: {held.word}). The error |T - I| of each entry "
        "at the lightest and the heaviest payload, and the factors between which 10% and "
        "90% of its change happens:",
        "",
        table(["entry", f"at {lo:g}", f"at {hi:g}", "trend", "10%-90% of the change, factors"],
              rows),
        "",
        f"The errors of {', '.join(decreasing) or 'no entry'} decrease"
        + (f" and those of {', '.join(increasing)} increase" if increasing else "")
        + f"; the largest entry {trend_max[0]} ({pct(dev[0])} to {pct(dev[-1])}) and the "
        f"norm of T - I changes by {pct(fro[-1] / fro[0] - 1, 1)}, all {band}; T is "
        "constant beyond. Why the payload barely matters: a massless arm transmits the "
        "controller's force to a point payload exactly, so T = I for any point payload, "
        "whatever the body does; the error comes from the arms' own inertia meeting the "
        "body's unmodelled acceleration, and it scales with the arm-to-body mass ratio at "
        "both ends of the range. Checked: with the arm masses scaled by 1e-3, max |T - I| "
        f"stays between {sci(np.nanmin(light))} and {sci(np.nanmax(light))} over the whole "
        f"payload range, {np.nanmax(dev) / np.nanmax(light):.0f} times smaller. The paper's "
        "explanation (\"the interaction of two effectively point masses, the base and the "
        "payload\") thus predicts T close to I, not a decrease. A payload with rotational "
        "inertia (a disc on a wristless arm, which the forearm must turn) makes the error "
        f"grow instead, to {pct(disc[-1])} at the heaviest.",
        "",
        figure(ctx, fig2b, "max |T - I| against the payload factor for four payload "
               "models (line styles and markers differ; a curve that lies on another says so "
               "in the legend)"),
        "",
        "**The held endpoint.** The paper's T is the moved arm's 2 x 2 block. With both "
        "endpoints tasked (the other one held at a_des = 0), the full T also has a "
        "cross-arm block: how the held endpoint accelerates per unit acceleration "
        "commanded to the moved one. Pushing the payload shoves the body, which the "
        "controller takes as fixed, and the held endpoint goes with it: that block "
        f"grows with the payload (in proportion to it beyond the nominal mass), from "
        f"{pct(cross[0])} at {lo:g} through {pct(cross[res.nominal_point()])} at the "
        f"nominal {conv.payload_mass:g} kg to {fmt(cross[-1], 1)} m/s^2 per m/s^2 at "
        f"{hi:g}. For the held endpoint the error increases with the payload mass: a part "
        "of the claim's verdict, which is about the errors due to neglecting the body's "
        "accelerations, wherever they show.",
        "",
        figure(ctx, fig2c, "The moved endpoint's T against the held endpoint's response"),
    ]
    ctx.claim("fig2-within-1-percent", within1, paper=f"< 1% for factors {lo:g}..{hi:g}",
              ours=f"at most {pct(np.nanmax(dev))}")
    ctx.claim("payload-errors-decrease", moved, part="moved endpoint (the paper's T)",
              paper="every |T - I| entry decreases",
              ours=f"{', '.join(decreasing) or 'none'} decrease; max abs(T-I) {trend_max[0]} "
                   f"({pct(dev[0])} to {pct(dev[-1])}), norm {pct(fro[-1] / fro[0] - 1, 1)}")
    ctx.claim("payload-errors-decrease", held, part="held endpoint (cross-arm block)",
              paper="(the held endpoint's error is not shown)",
              ours=f"grows: {pct(cross[0])} at {lo:g}, {pct(cross[res.nominal_point()])} at "
                   f"the nominal {conv.payload_mass:g} kg, {fmt(cross[-1], 1)} m/s^2 per "
                   f"m/s^2 at {hi:g}")
    return SectionOutput("\n".join(text), tuple(files))
