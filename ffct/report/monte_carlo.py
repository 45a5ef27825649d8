"""The simplification's open-loop error against a random 1% mass uncertainty."""

from __future__ import annotations

import math

import numpy as np

from ffct.analysis.monte_carlo import monte_carlo
from ffct.analysis.plots import plot_histogram
from ffct.progress import counter
from ffct.report import shared, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import figure, pct, table

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """Random configurations and model mass errors: which error is the larger."""
    case, _ = shared.nominal(ctx)
    spread_deg, sigma = 20.0, 0.01
    with ctx.bar(ctx.samples, "Monte Carlo", "sample") as b:
        mc = monte_carlo(case.setup, ctx.samples, spread=math.radians(spread_deg),
                         mass_sigma=sigma, seed=ctx.seed, executor=ctx.executor,
                         progress=counter(b)).select(case.frame)
    ok = mc.valid
    simp, mass, both = (mc.simplification_error[ok], mc.mass_error_error[ok],
                        mc.both_error[ok])
    frac = mc.fraction_simplification_smaller
    fig = plot_histogram(ctx.path("fig_monte_carlo.png"),
                         {"simplified, exact masses": simp,
                          f"full order, {pct(sigma, 0)} mass errors": mass,
                          "simplified with the mass errors": both},
                         xlabel="max |T - I|",
                         title=f"{int(ok.sum())} random configurations and model mass errors")

    def q(x: np.ndarray, p: float) -> str:
        return pct(float(np.quantile(x, p)), 3)

    smaller = int(np.sum(simp < mass))
    verdict = verdicts.fraction(smaller, int(ok.sum()), "random samples",
                                units="share of random states where the simplification's "
                                      "open-loop max |T - I| is below the 1% mass error's")
    lo, hi = verdict.ci95  # type: ignore[misc]
    rows = [(label, q(x, 0.5), q(x, 0.95), pct(float(x.max()), 3))
            for label, x in (("simplified controller, exact masses", simp),
                             (f"full-order controller, masses off by {pct(sigma, 0)} "
                              "(1 sigma, per link)", mass),
                             ("simplified controller with those mass errors", both))]
    text = [
        "The abstract: \"The error introduced is less than that typically due to "
        "uncertainties in mass distribution (1%).\" We draw "
        f"{len(mc)} states: the paper's configuration plus {spread_deg:g} deg (1 sigma) on "
        f"every joint, and a controller model whose every link mass and inertia is off by "
        f"a normal {pct(sigma, 0)} (1 sigma); the plant is the nominal robot "
        "(`ffct.analysis.monte_carlo`).",
        "",
        table(["open-loop error of the moved arm", "median", "95th percentile", "max"], rows),
        "",
        f"The simplification's error is the smaller one in {pct(frac, 0)} of the samples "
        f"(Wilson 95% interval {pct(lo, 0)}-{pct(hi, 0)}).",
        "",
        figure(ctx, fig, "Distribution of max |T - I| over the samples"),
    ]
    ctx.claim("less-than-mass-uncertainty", verdict, part="open loop, random states",
              paper="smaller",
              ours=f"smaller in {smaller} of {int(ok.sum())} random samples ("
                   f"{pct(smaller / int(ok.sum()), 0)}, 95% interval {pct(lo, 0)}-"
                   f"{pct(hi, 0)}; medians {q(simp, 0.5)} vs {q(mass, 0.5)})")
    return SectionOutput("\n".join(text), (fig,))
