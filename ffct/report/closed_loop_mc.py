"""Closed loop with a per-link random 1% model error: the Monte Carlo of the paper's claim."""

from __future__ import annotations

import numpy as np

from ffct.analysis.charts import plot_monte_carlo_distributions
from ffct.analysis.closed_loop_mc import NOISE, closed_loop_monte_carlo
from ffct.analysis.paper import PAPER_ROBOT
from ffct.progress import counter
from ffct.report import verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import figure, fmt, pct, table

__all__ = ["SAMPLES", "build"]

#: Samples per mode: fast (tests), default (``make run``), full (``--full``).
SAMPLES = {"fast": 4, "default": 64, "full": 1000}
#: Simulated seconds per run, per mode (errors count after 2 s).
DURATION = {"fast": 3.0, "default": 5.0, "full": 5.0}


def build(ctx: ReportContext) -> SectionOutput:
    """Three closed-loop runs per sample; distributions, shares and the claim."""
    mode = "fast" if ctx.fast else "full" if ctx.full else "default"
    # one sample (three runs) a work item on one process, so that the bar moves by samples
    n, duration = SAMPLES[mode], DURATION[mode]
    chunk = 4 if ctx.executor.workers > 1 else 1
    ctx.log(f"  closed-loop Monte Carlo: {n} samples x 3 runs of {duration:g} s on "
            f"{ctx.executor!r}")
    with ctx.bar(n, "closed-loop Monte Carlo", "sample") as bar:
        mc = closed_loop_monte_carlo(PAPER_ROBOT, n, sigma=0.01, seed=ctx.seed,
                                     duration=duration, executor=ctx.executor,
                                     progress=counter(bar), chunk_size=chunk)
    files = [mc.to_csv(ctx.path("data/closed_loop_monte_carlo.csv"))]
    fig = plot_monte_carlo_distributions(ctx.path("fig_closed_loop_monte_carlo.png"), mc)
    files.append(fig)

    def q(x: np.ndarray, p: float) -> str:
        return fmt(1e3 * float(np.quantile(x, p)), 4)

    rows = []
    for col, label in (("error_full", "A: full order, exact model"),
                       ("error_simplified", "B: simplified, exact model"),
                       ("error_mass_error", "C: full order, per-link 1% model error"),
                       ("d_simplification", "B vs A: the simplification's effect"),
                       ("d_mass_error", "C vs A: the model error's effect")):
        x = mc.column(col)
        rows.append((label, q(x, 0.05), q(x, 0.5), q(x, 0.95), fmt(1e3 * float(x.max()), 4)))
    simp, mass = mc.column("d_simplification"), mc.column("d_mass_error")
    smaller = mc.simplification_smaller
    verdict = verdicts.fraction(smaller, len(mc), "closed-loop samples",
                                units="share of samples where the simplification moves the "
                                      "error less than the per-link 1% model error")
    ratio = mass / simp
    text = [
        "The simulation section's \"1% mass error\" scales every mass by +1% alike, a pure "
        "gain change (T = 1.01 I). Real uncertainty differs link by link. Here each "
        f"sample draws, for each of the robot's {mc.mass_factors.shape[1]} links (body and "
        "arm links), a mass factor and an independent inertia factor 1 + N(0, 1%) "
        "(normal, 1 sigma; centres of mass kept), and a sensing-noise seed (the `noise` "
        f"preset: body position noise {1e3 * NOISE.position_noise:g} mm and velocity noise "
        f"{NOISE.rate_noise:g} per control sample, the same sequence for the sample's "
        f"runs). Three runs of the endpoint experiment per sample ({duration:g} s each, "
        "errors after 2 s): A the full-order controller on the exact model, B the "
        "simplified one on the exact model, C the full-order one on the perturbed model "
        f"(`ffct.analysis.closed_loop_mc`). {len(mc)} samples ({3 * len(mc)} closed-loop "
        f"runs), seed {mc.seed}, run on {ctx.executor!r}; per-sample data in "
        "`data/closed_loop_monte_carlo.csv`. Largest error of the circling endpoint, and "
        "the largest change of its error trajectory, on any axis [mm]:",
        "",
        table(["quantity", "5th percentile", "median", "95th percentile", "max"], rows),
        "",
        f"The simplification moves the error less than the per-link 1% model error in "
        f"{smaller} of {len(mc)} samples ({pct(smaller / len(mc), 0)}, Wilson 95% interval "
        f"{pct(verdict.ci95[0], 0)}-{pct(verdict.ci95[1], 0)}); the model error's "  # type: ignore[index]
        f"effect is a median {fmt(float(np.median(ratio)), 2)} times the simplification's "
        f"(5th-95th percentile {fmt(float(np.quantile(ratio, 0.05)), 2)}-"
        f"{fmt(float(np.quantile(ratio, 0.95)), 2)}). The simplification's effect barely "
        "varies between samples (the same controller on the same robot, only the noise "
        "differs); the model error's spreads with the draw.",
        "",
        figure(ctx, fig, "Closed-loop Monte Carlo: each controller's largest error (left) and "
               "the two effects (right)"),
    ]
    lo, hi = verdict.ci95  # type: ignore[misc]
    ctx.claim("less-than-mass-uncertainty", verdict,
              part="closed loop, per-link random model error",
              paper="less than 1% mass uncertainty",
              ours=f"smaller in {smaller} of {len(mc)} samples (95% interval {pct(lo, 0)}-"
                   f"{pct(hi, 0)}; medians {fmt(1e3 * float(np.median(simp)), 4)} vs "
                   f"{fmt(1e3 * float(np.median(mass)), 4)} mm)")
    return SectionOutput("\n".join(text), tuple(files))
