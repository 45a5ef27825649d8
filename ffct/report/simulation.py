"""The closed-loop simulations of the paper's two experiments (Figs. 5-10).

The endpoint experiment (Figs. 5-7) on the Table 1 robot with exact models, with a
1% mass error and with the paper's imperfections (sensing and springs), and in full
mode the control-rate study and the 3D analogue; then the cooperative experiment
(Figs. 8-10) likewise. Writes the figures and records the closed-loop claims.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ffct.analysis.paper import (
    CIRCLE_RAMP,
    ENDPOINT_CIRCLE_PERIOD,
    ENDPOINT_CIRCLE_RADIUS,
    OBJECT_CIRCLE_PERIOD,
    OBJECT_CIRCLE_RADIUS,
    PAPER_CONTROL_RATE,
    PAPER_FIG7_PEAK_TO_PEAK,
    PAPER_FIG10_PEAK_TO_PEAK,
    PAPER_KP,
    PAPER_KV,
    PAPER_OBJECT_MASS,
    PAPER_PHYSICS_RATE,
    PAPER_ROBOT,
    PAPER_VISION_RESOLUTION,
    paper_imperfections,
)
from ffct.progress import time_progress
from ffct.report import verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import fmt, table
from ffct.report.measured import measure_runs
from ffct.simulation import plots
from ffct.simulation.scenarios import (
    ModelErrorComparison,
    RunResult,
    compare_model_errors,
    run_scenario,
)
from ffct.simulation.simulator import SimulationSettings

__all__ = ["build"]


@dataclass(frozen=True)
class PaperExperiment:
    """The runs behind one of the paper's closed-loop experiments in the report.

    Attributes:
        comparison: Exact full-order, exact simplified and +1% mass full-order runs.
        noisy: Full-order and simplified runs with the paper's imperfections.
    """

    comparison: ModelErrorComparison
    noisy: dict[str, RunResult]

    @property
    def named(self) -> dict[str, RunResult]:
        """The five runs under the names the report's tables use."""
        runs = self.comparison.runs
        return {"full-order, exact model": runs["full"],
                "simplified, exact model": runs["simplified"],
                "full-order, +1% masses": runs["full-mass-error"],
                "full-order, sensing + springs": self.noisy["full"],
                "simplified, sensing + springs": self.noisy["simplified"]}

    def figures(self, ctx: ReportContext, snapshots: str, tracking: str,
                errors: str) -> list[Path]:
        """Figs. 5/8 (snapshots), 6/9 (tracking) and 7/10 (errors) into the report."""
        exact = self.comparison.runs["simplified"]
        return [plots.plot_snapshots(exact.log, exact.setup.plant.robot, ctx.path(snapshots)),
                plots.plot_tracking(self.noisy["simplified"].log, ctx.path(tracking)),
                plots.plot_error_comparison({"full-order": self.noisy["full"].log,
                                             "simplified": self.noisy["simplified"].log},
                                            ctx.path(errors))]


def paper_experiment(name: str, robot: str, duration: float,
                     progress: Callable[[float], None] | None = None) -> PaperExperiment:
    """Run a scenario exactly, with a 1% mass error, and with the paper's imperfections.

    Five runs; ``progress`` is a callback of each run's simulated time reached [s].
    """
    p = progress or False
    noisy = {c: run_scenario(name, robot, c, duration, paper_imperfections(), progress=p)
             for c in ("full", "simplified")}
    return PaperExperiment(compare_model_errors(name, robot, duration, progress=p), noisy)


def _less_than_mass_error(cmp: ModelErrorComparison) -> verdicts.Verdict:
    """The paper's closed-loop claim on one comparison, by the ``less`` rule."""
    return verdicts.less(cmp.simplification_effect, cmp.mass_error_effect,
                         "simplification effect [m]", "the 1% mass error's",
                         units="m: largest change of the tracking error by the "
                               "simplification; tolerance: by a +1% mass error")


def _effects(cmp: ModelErrorComparison) -> str:
    """The two effects of a comparison, for the summary [mm]."""
    return (f"{fmt(1e3 * cmp.simplification_effect, 4)} mm vs "
            f"{fmt(1e3 * cmp.mass_error_effect, 4)} mm")


def build(ctx: ReportContext) -> SectionOutput:
    """Both experiments: tables of errors, the figures and the closed-loop claims."""
    duration = 4.0 if ctx.fast else 10.0
    # five runs per experiment; in full mode also the endpoint's six control-rate runs
    # and a 3D comparison (three runs) per experiment
    runs = 10 if ctx.fast else 22
    with ctx.bar(runs * duration, "closed-loop runs", "s") as bar:
        progress = time_progress(bar)
        text, files = _endpoint(ctx, duration, progress)
        more, more_files = _cooperative(ctx, duration, progress)
    return SectionOutput("\n".join([*text, "", *more]), tuple(files + more_files))


def _endpoint(ctx: ReportContext, duration: float, progress: Callable[[float], None],
              ) -> tuple[list[str], list[Path]]:
    """The endpoint experiment (Figs. 5-7), its control-rate study and 3D analogue."""
    robot = PAPER_ROBOT
    ctx.log(f"  simulating the endpoint experiment ({duration:g} s runs)")
    exp = paper_experiment("endpoint", robot, duration, progress)
    cmp, noisy, paper_imp = exp.comparison, exp.noisy, paper_imperfections()
    moving = "right endpoint (circle)"
    paper_p2p = 1e3 * PAPER_FIG7_PEAK_TO_PEAK  # [mm]
    grid = " x ".join(f"{1e3 * s:g} mm" for s in PAPER_VISION_RESOLUTION)
    files = exp.figures(ctx, "fig5_endpoint_snapshots.png", "fig6_endpoint_tracking.png",
                        "fig7_endpoint_errors.png")
    files.append(plots.plot_error_comparison(
        {"full-order": cmp.runs["full"].log, "simplified": cmp.runs["simplified"].log},
        ctx.path("fig7_endpoint_errors_exact.png")))
    rows = []
    for name, run in exp.named.items():
        axes = run.metrics.position[moving]
        rows.append([name, *(fmt(1e3 * axes[a].max, 4) for a in "xy"),
                     *(fmt(1e3 * axes[a].peak_to_peak, 4) for a in "xy")])
    p2p = {c: [noisy[c].metrics.position[moving][a].peak_to_peak for a in "xy"]
           for c in noisy}
    seen = measure_runs(ctx, {"full-order": noisy["full"], "simplified": noisy["simplified"]},
                        ["right_tip"], moving, "fig7_endpoint_errors_measured.png",
                        "Fig. 7, right endpoint")
    files.append(seen.figure)
    m_full, m_simp = seen.peak_to_peak["full-order"], seen.peak_to_peak["simplified"]
    ctx.claim("less-than-mass-uncertainty", _less_than_mass_error(cmp),
              part="closed loop, endpoint experiment", paper="less than 1% mass uncertainty",
              ours=_effects(cmp))
    measured = (f"measured p-p x {fmt(1e3 * m_full[0], 2)} / {fmt(1e3 * m_simp[0], 2)} mm, "
                f"y {fmt(1e3 * m_full[1], 2)} / {fmt(1e3 * m_simp[1], 2)} mm (full / "
                f"simplified; true x {fmt(1e3 * p2p['full'][0], 2)}, y "
                f"{fmt(1e3 * p2p['full'][1], 2)})")
    ctx.claim("fig7-identical",
              verdicts.alike(m_full, m_simp, PAPER_VISION_RESOLUTION, "measured p-p x, y [m]",
                             units="m: |full - simplified| of the camera-measured peak to "
                                   "peak, x and y; tolerance: the camera's resolution"),
              paper="almost identical", ours=measured)
    ctx.claim("fig7-5-mm",
              verdicts.about(1e3 * m_full, [paper_p2p, paper_p2p],
                             ["measured p-p x [mm]", "measured p-p y [mm]"],
                             units="mm: camera-measured peak to peak of the full-order "
                                   "run's error, x and y (sensing + springs)"),
              paper=f"about {paper_p2p:g} mm peak to peak", ours=measured)
    text = [
        "The endpoint experiment (Figs. 5-7) on the Table 1 robot: the left endpoint holds "
        f"its start point, the right one follows a circle of radius "
        f"{ENDPOINT_CIRCLE_RADIUS:g} m and period {ENDPOINT_CIRCLE_PERIOD:g} s in inertial "
        f"space (spun up over {CIRCLE_RAMP:g} s); PD Kp = {PAPER_KP:g}, Kv = {PAPER_KV:g} at "
        f"{PAPER_CONTROL_RATE:g} Hz with a zero-order hold; the plant is Pinocchio's forward "
        "dynamics integrated by a 4th-order Lie-group Runge-Kutta method at "
        f"{PAPER_PHYSICS_RATE / 1e3:g} kHz. "
        f"Runs of {duration:g} s; errors after {fmt(cmp.runs['full'].metrics.settle, 2)} s, "
        "of the circling endpoint [mm]:",
        "",
        table(["run", "max x", "max y", "p-p x", "p-p y"], rows),
        "",
        f"- **The paper's claim, quantified.** Neglecting body acceleration moves the error "
        f"trajectory by at most {fmt(1e3 * cmp.simplification_effect, 4)} mm; a model whose "
        f"masses are all 1% too large moves it by {fmt(1e3 * cmp.mass_error_effect, 4)} mm. "
        "The simplification is "
        + ("smaller, as the paper says." if cmp.holds else "NOT smaller, unlike the paper's "
           "claim."),
        f"- **With the paper's imperfections** (body position sensed on a {grid} grid, "
        f"joint springs {paper_imp.spring:g} N m/rad and friction), both controllers show "
        f"millimetre errors, peak to peak {fmt(1e3 * p2p['full'][0], 3)} mm (x) and "
        f"{fmt(1e3 * p2p['full'][1], 3)} mm (y) for the full-order controller and "
        f"{fmt(1e3 * p2p['simplified'][0], 3)} / {fmt(1e3 * p2p['simplified'][1], 3)} mm for "
        f"the simplified one (the paper: about {paper_p2p:g} mm, indistinguishable). Our "
        "spring and "
        "sensing magnitudes are plausible guesses, not the lab's, so only the order of "
        "magnitude and the sameness compare.",
        "- Figures: `fig5_endpoint_snapshots.png` (the robot from above at six instants, "
        "coloured by time and numbered 1-6; thick outline: the body through its arm "
        "mounts; solid: actual paths; black dots: commanded; star: the held endpoint), "
        "`fig6_endpoint_tracking.png` (commanded dotted, actual solid, body path), "
        "`fig7_endpoint_errors.png` (errors side by side, with imperfections) and "
        "`fig7_endpoint_errors_exact.png` (exact models).",
        "",
        seen.text,
    ]
    if not ctx.fast:
        ctx.log("  control-rate study and the 3D analogue")
        rates = []
        for rate in (PAPER_CONTROL_RATE, 240.0, PAPER_PHYSICS_RATE):
            s = SimulationSettings(duration, PAPER_PHYSICS_RATE, rate)
            rates.append([f"{rate:g} Hz", *(fmt(1e3 * run_scenario(
                "endpoint", robot, c, duration, settings=s, progress=progress).metrics.worst(),
                4) for c in ("full", "simplified"))])
        dual = compare_model_errors("endpoint", "spacecraft-dual-7dof", duration,
                                    progress=progress)
        text += [
            "",
            "The exact full-order error is the zero-order hold's: it falls in proportion to "
            "the hold period, while the simplified controller keeps a floor, the cost of "
            "neglecting body acceleration (largest error of any monitored frame [mm]):",
            "",
            table(["control rate", "full-order", "simplified"], rates),
            "",
            "3D analogue, `spacecraft-dual-7dof` (6D pose tasks, circle in a vertical "
            f"plane): full-order {fmt(1e3 * dual.full_error, 4)} mm, simplified "
            f"{fmt(1e3 * dual.simplified_error, 4)} mm; simplification effect "
            f"{fmt(1e3 * dual.simplification_effect, 4)} mm against "
            f"{fmt(1e3 * dual.mass_error_effect, 4)} mm for a 1% mass error "
            f"({_less_than_mass_error(dual).word}).",
        ]
        ctx.claim("three-dimensional-robots", _less_than_mass_error(dual),
                  part="endpoint experiment, spacecraft-dual-7dof",
                  paper="(not in the paper)", ours=_effects(dual))
    return text, files


def _cooperative(ctx: ReportContext, duration: float, progress: Callable[[float], None],
                 ) -> tuple[list[str], list[Path]]:
    """The cooperative experiment (Figs. 8-10) and, in full mode, its 3D analogue."""
    robot = PAPER_ROBOT
    ctx.log(f"  simulating the cooperative experiment ({duration:g} s runs)")
    exp = paper_experiment("cooperative", robot, duration, progress)
    cmp, noisy = exp.comparison, exp.noisy
    label = "object (circle)"
    files = exp.figures(ctx, "fig8_cooperative_snapshots.png", "fig9_cooperative_tracking.png",
                        "fig10_cooperative_errors.png")
    rows = []
    for name, run in exp.named.items():
        axes = run.metrics.position[label]
        theta = run.metrics.orientation[label]
        rows.append([name, *(fmt(1e3 * axes[a].max, 4) for a in "xy"),
                     *(fmt(1e3 * axes[a].peak_to_peak, 4) for a in "xy"),
                     fmt(math.degrees(theta.max), 4)])
    p2p = {c: [noisy[c].metrics.position[label][a].peak_to_peak for a in "xy"] for c in noisy}
    alike = max(abs(p2p["full"][i] - p2p["simplified"][i]) / max(p2p["full"][i], 1e-12)
                for i in range(2))
    seen = measure_runs(ctx, {"full-order": noisy["full"], "simplified": noisy["simplified"]},
                        ["left_tip", "right_tip"], label, "fig10_cooperative_errors_measured.png",
                        "Fig. 10, object centre")
    files.append(seen.figure)
    m_full, m_simp = seen.peak_to_peak["full-order"], seen.peak_to_peak["simplified"]
    paper_p2p = PAPER_FIG10_PEAK_TO_PEAK
    magnitude = verdicts.about(m_full, paper_p2p, ["measured p-p x [m]", "measured p-p y [m]"],
                               units="m: camera-measured peak to peak of the full-order "
                                     "run's object error, x and y (sensing + springs)")
    alike_v = verdicts.alike(m_full, m_simp, PAPER_VISION_RESOLUTION, "measured p-p x, y [m]",
                             units="m: |full - simplified| of the camera-measured peak to "
                                   "peak, x and y; tolerance: the camera's resolution")
    px, py = (f"{1e3 * p:g}" for p in paper_p2p)
    measured = (f"measured p-p x {fmt(1e3 * m_full[0], 2)} / {fmt(1e3 * m_simp[0], 2)} mm, "
                f"y {fmt(1e3 * m_full[1], 2)} / {fmt(1e3 * m_simp[1], 2)} mm (full / "
                f"simplified; true x {fmt(1e3 * p2p['full'][0], 2)}, y "
                f"{fmt(1e3 * p2p['full'][1], 2)})")
    ctx.claim("fig10-identical", alike_v, paper="almost identical", ours=measured)
    ctx.claim("fig10-4-10-mm", magnitude, paper=f"about {px} / {py} mm peak to peak",
              ours=measured)
    ctx.claim("less-than-mass-uncertainty", _less_than_mass_error(cmp),
              part="closed loop, cooperative experiment", paper="less than 1% mass uncertainty",
              ours=_effects(cmp))
    text = [
        "The cooperative experiment (Figs. 8-10): both endpoints hold the "
        f"{PAPER_OBJECT_MASS:g} kg object (point grasps, the conventions of the cooperative "
        "section); its centre "
        f"follows a circle of radius {OBJECT_CIRCLE_RADIUS:g} m and period "
        f"{OBJECT_CIRCLE_PERIOD:g} s, its orientation held; the plant closes the chain with "
        "Pinocchio's constraint dynamics. Errors of the object after "
        f"{fmt(cmp.runs['full'].metrics.settle, 2)} s [mm, and deg for the orientation]:",
        "",
        table(["run", "max x", "max y", "p-p x", "p-p y", "max angle"], rows),
        "",
        f"- Neglecting body acceleration moves the object's error trajectory by at most "
        f"{fmt(1e3 * cmp.simplification_effect, 4)} mm, a 1% mass error by "
        f"{fmt(1e3 * cmp.mass_error_effect, 4)} mm "
        f"({_less_than_mass_error(cmp).word}).",
        f"- With the sensing grid and springs, the full-order and simplified controllers' "
        f"peak-to-peak errors differ by {fmt(100 * alike, 2)}% at most: x "
        f"{fmt(1e3 * p2p['full'][0], 3)} mm and y {fmt(1e3 * p2p['full'][1], 3)} mm, against the "
        f"paper's about {px} mm and {py} mm, \"an artifact of the vision sensor that has "
        "different resolutions in the x and y directions\". How often the sensed body "
        "position crosses a grid line (the grid's origin is drawn at random, a camera not "
        "aligned with the start) sets the size of these jumps.",
        "- Figures: `fig8_cooperative_snapshots.png` (as Fig. 5; green bar: the object), "
        "`fig9_cooperative_tracking.png`, "
        "`fig10_cooperative_errors.png`.",
        "",
        seen.text,
    ]
    if not ctx.fast:
        dual = compare_model_errors("cooperative", "spacecraft-dual-7dof", duration,
                                    progress=progress)
        text.append(
            f"- 3D analogue, `spacecraft-dual-7dof` holding a {PAPER_OBJECT_MASS:g} kg box "
            "rigidly with both "
            f"tools (6D object task and closure): full-order {fmt(1e3 * dual.full_error, 4)} "
            f"mm, simplified {fmt(1e3 * dual.simplified_error, 4)} mm; simplification effect "
            f"{fmt(1e3 * dual.simplification_effect, 4)} mm against "
            f"{fmt(1e3 * dual.mass_error_effect, 4)} mm for a 1% mass error "
            f"({_less_than_mass_error(dual).word}).")
        ctx.claim("three-dimensional-robots", _less_than_mass_error(dual),
                  part="cooperative experiment, spacecraft-dual-7dof",
                  paper="(not in the paper)", ours=_effects(dual))
    return text, files
