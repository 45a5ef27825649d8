"""Benchmark timings: the last ``ffct bench`` run, and the paper's savings claim.

Timing is not repeated here (a report must be quick and a timing is a property of
the machine): the section renders ``bench.json`` and its plot from the folder
``ffct reproduce --bench-results DIR`` names, and checks the paper's savings claim
against the operation counts and the times.
"""

from __future__ import annotations

import json
import shutil

from ffct.analysis import opcount
from ffct.analysis.paper import PAPER_OPS_FULL_TWO_ARMS, PAPER_OPS_SIMPLIFIED_TWO_ARMS
from ffct.bench import VARIANTS, results_dir
from ffct.report import verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import fmt, table

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """The step times of every variant, and the n = 20 solve and step ratios."""
    folder = results_dir(ctx)
    path = folder / "bench.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        rows = data["rows"]
    except (OSError, ValueError, KeyError):
        return SectionOutput(f"No benchmark results at `{path}`: run `ffct bench --out "
                             f"{folder}` (add `--quick` for a run of seconds), then "
                             f"`ffct reproduce --bench-results {folder}`.")
    machine = data.get("machine", {})
    versions = ", ".join(f"{k} {v}" for k, v in machine.get("versions", {}).items())
    variants = [v.name for v in VARIANTS]
    body = []
    for r in rows:
        cells = [r["robot"], str(r["nv"]), f"{r['kind']} x{r['arms']}"]
        for v in variants:
            t = r["timings"].get(f"step:{v}")
            cells.append("-" if t is None else
                         f"{fmt(t['median'], 3)} ({fmt(r['ratios'][f'step:{v}'], 2)}x)")
        cells.append(fmt(r["floor_ratios"]["simplified"], 2))
        body.append(cells)
    files = []
    plot = folder / "bench_scaling.png"
    if plot.is_file():
        target = ctx.path("bench_scaling.png")
        shutil.copyfile(plot, target)
        files.append(target)
    dual = next((r for r in rows if r["nv"] == 20 and r["kind"] == "pose"), None)
    counts = {row.case: row.paper_convention for row in opcount.paper_comparison()}
    full20 = counts["3D, two 7-DoF arms, full order"]
    simp20 = counts["3D, two 7-DoF arms, simplified, decoupled"]
    text = [f"From `{path}` (`{data.get('mode', 'full')}` run of `ffct "
            f"bench` on {machine.get('date', '?')}, {machine.get('cpu', '?')}, "
            f"{machine.get('cores', '?')} cores, {versions}): median microseconds per control "
            "step and, in parentheses, the ratio to the simplified step measured in the same "
            "run; the last column is the simplified step over the summed time of the "
            "Pinocchio calls it makes.", "",
            table(["robot", "n", "tasks", *(v.label for v in VARIANTS), "simplified / floor"],
                  body)]
    if dual is not None:
        stage = {v: dual["timings"][f"stage:{v}"]["median"] for v in variants
                 if f"stage:{v}" in dual["timings"]}
        op_ratio = full20 / simp20
        time_ratio = stage["full-augmented"] / stage["simplified"]
        text += ["", f"The paper's savings at n = 20: {full20} against {simp20} operations for "
                 f"the Jacobian solve ({fmt(op_ratio, 2)}x, our count). Measured, the solve "
                 f"stage takes {fmt(stage['full-augmented'], 3)} us (augmented, a KKT system "
                 f"since 12 pose rows leave 14 joint columns redundant) against "
                 f"{fmt(stage['simplified'], 3)} us ({fmt(time_ratio, 2)}x), and the whole "
                 f"step {fmt(dual['ratios']['step:full-augmented'], 2)}x: Pinocchio's "
                 "kinematics and inverse dynamics, common to both, dilute the saving."]
        paper_ratio = PAPER_OPS_FULL_TWO_ARMS / PAPER_OPS_SIMPLIFIED_TWO_ARMS
        ctx.claim("order-of-magnitude-saving",
                  verdicts.combine(
                      operations=verdicts.order_of_magnitude(op_ratio, "operation ratio",
                                                             paper=paper_ratio),
                      solve=verdicts.order_of_magnitude(time_ratio, "solve-time ratio"),
                      step=verdicts.order_of_magnitude(dual["ratios"]["step:full-augmented"],
                                                       "step-time ratio")),
                  paper=f"{PAPER_OPS_FULL_TWO_ARMS} vs {PAPER_OPS_SIMPLIFIED_TWO_ARMS} "
                        "operations (n = 20)",
                  ours=f"{full20} vs {simp20} operations; solve {fmt(time_ratio, 2)}x, step "
                       f"{fmt(dual['ratios']['step:full-augmented'], 2)}x in time")
    if files:
        text += ["", "Step time against n for the scaling family (log-log): "
                 "`bench_scaling.png`."]
    return SectionOutput("\n".join(text), tuple(files))
