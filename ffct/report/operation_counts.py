"""Operation counts of the Jacobian solves and of the body-velocity terms."""

from __future__ import annotations

from ffct.analysis import opcount
from ffct.analysis.paper import (
    PAPER_DYNAMICS_OPS,
    PAPER_OPS_FULL_ONE_ARM,
    PAPER_OPS_FULL_TWO_ARMS,
    PAPER_OPS_SIMPLIFIED_ONE_ARM,
    PAPER_OPS_SIMPLIFIED_TWO_ARMS,
    PAPER_VELOCITY_TERM_OPS,
)
from ffct.report import verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import pct, table

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """Counted operations beside the paper's 1794, 6132, 322, 644 and 47 of 265."""
    rows = opcount.paper_comparison()
    tab = [(r.case, r.n, r.paper_convention, "-" if r.paper is None else r.paper,
            "-" if r.matches is None else ("yes" if r.matches else "**no**"),
            f"{r.ops.mul}/{r.ops.div}/{r.ops.add}/{r.ops.sub}") for r in rows]
    n20 = opcount.paper_solve_count(20)
    matching = opcount.conventions_matching(PAPER_OPS_FULL_TWO_ARMS)
    costs = {f: opcount.velocity_term_cost(formulation=f) for f in ("inertial", "body")}
    vrows = [(f, c.with_velocity.ops.total, c.without_velocity.ops.total, c.delta.total,
              opcount.paper_convention(c.delta), pct(c.delta.total / c.with_velocity.ops.total, 0))
             for f, c in costs.items()]
    extra, total = PAPER_VELOCITY_TERM_OPS, PAPER_DYNAMICS_OPS
    vrows.append(("paper (its own algorithm)", total, "-", extra, "-", pct(extra / total, 0)))
    full1, full2 = PAPER_OPS_FULL_ONE_ARM, PAPER_OPS_FULL_TWO_ARMS
    simp1, simp2 = PAPER_OPS_SIMPLIFIED_ONE_ARM, PAPER_OPS_SIMPLIFIED_TWO_ARMS
    text = [
        "Counted, not quoted: instrumented solvers count every multiply, divide, add and "
        "subtract while they solve (`ffct.analysis.opcount`). The paper's counts are twice "
        "the multiplications and divisions of Gaussian elimination with back substitution, "
        "`2 (n^3/3 + n^2 - n/3)`.",
        "",
        table(["case", "n", "ours (paper's convention)", "paper", "match",
               "exact mul/div/add/sub"], tab),
        "",
        f"**{full2} is not reproducible.** The convention that gives {simp1}, {full1} and "
        f"{simp2} exactly "
        f"gives {n20} at n = 20; "
        + ("no" if not matching else "only " + ", ".join(r.convention for r in matching))
        + f" counting convention of the {len(opcount.convention_table((20,)))} tabulated "
        "(elimination, LU, Gauss-Jordan, inverse-multiply, Cholesky, with and without "
        f"reciprocal pivots) gives {full2} at any n from 1 to 60, so it is most likely an "
        "arithmetic slip in the paper (a convention outside those 20 may exist). The "
        f"simplified solve is {simp2} either way: a "
        f"{n20 / simp2:.1f}x (paper: {full2 / simp2:.1f}x) saving.",
        "",
        f"**Body angular velocity terms ({extra} of {total}).** Our planar recursive forward "
        "kinematics "
        "and Newton-Euler inverse dynamics of the Table 1 robot, counted with the body "
        "angular velocity a variable and then a structural zero:",
        "",
        table(["formulation", "total ops", "without body rate", "extra ops",
               "extra, paper's convention", "share"], vrows),
        "",
        "The paper's algorithm is unpublished, so the totals differ; the claim's substance "
        "holds: the body-velocity terms are a small share of an already cheap computation.",
    ]
    for r in rows:
        if r.paper is not None and "Schur" not in r.case:
            claim = "operations-one-arm" if "one 7-DoF arm" in r.case else "operations-two-arms"
            ctx.claim(claim, verdicts.count(r.paper_convention, r.paper, "operations"),
                      part=r.case, paper=str(r.paper), ours=str(r.paper_convention))
    inertial = costs["inertial"]
    ours_share = inertial.delta.total / inertial.with_velocity.ops.total
    ctx.claim("velocity-terms-cheap",
              verdicts.bound(ours_share, extra / total, "our share (at most the paper's)",
                             paper=extra / total,
                             units="share of the kinematics and inverse dynamics operations "
                                   "due to the body-velocity terms; limit: the paper's share"),
              paper=f"{extra} / {total} = {pct(extra / total, 0)}",
              ours=f"{inertial.delta.total} / {inertial.with_velocity.ops.total} = "
                   f"{pct(ours_share, 0)} (our algorithm)")
    return SectionOutput("\n".join(text))
