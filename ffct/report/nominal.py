"""The nominal open-loop T of the Table 1 robot beside the paper's Eq. (16)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffct.analysis.paper import OTHER_ARM, PAPER_COOPERATIVE_PAYLOAD, PAPER_T_ENDPOINT, Convention
from ffct.report import shared
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import fmt, matrix, pct, table
from ffct.robot import Robot

__all__ = ["build"]


def _shift_body_com(robot: Robot, dx: float, dy: float) -> Robot:
    model = robot.model.copy()
    body = model.inertias[1]
    model.inertias[1] = pin.Inertia(body.mass, body.lever + np.array([dx, dy, 0.0]),
                                    body.inertia)
    return Robot(model, robot.base, name=robot.name, endpoints=robot.endpoints,
                 source=robot.source)


def _entries(t: np.ndarray) -> list[str]:
    return [fmt(x) for x in np.asarray(t).ravel()]


def build(ctx: ReportContext) -> SectionOutput:
    """Our nominal T beside Eq. (16), the full T and the conventions' sensitivity."""
    robot = shared.planar_robot(ctx)
    case, err = shared.nominal(ctx)
    t = err.T
    diff = t - PAPER_T_ENDPOINT
    rows = [(name, fmt(p, 3), fmt(o), f"{d:+.4f}") for name, p, o, d in
            zip(shared.ENTRY, PAPER_T_ENDPOINT.ravel(), t.ravel(), diff.ravel(), strict=True)]
    off = max(abs(t[0, 1]), abs(t[1, 0]))
    variants: list[tuple[str, Convention, Robot | None]] = [
        ("ours (nominal)", case.convention, None),
        ("left arm", case.convention.with_(arm="left"), None),
        ("elbow -90 deg (tips beside the shoulders)", case.convention.with_(elbow_deg=-90.0),
         None),
        ("shoulder -45 deg (upper arms cross the midline)",
         case.convention.with_(shoulder_deg=-45.0), None),
        ("shoulder -45 deg, elbow -90 deg",
         case.convention.with_(shoulder_deg=-45.0, elbow_deg=-90.0), None),
    ]
    variants += [(f"other arm: {k}", case.convention.with_(other_arm=k), None)
                 for k in OTHER_ARM if k != case.convention.other_arm]
    variants += [(f"payload {PAPER_COOPERATIVE_PAYLOAD:g} kg: {k}",
                  case.convention.with_(payload=k), None)
                 for k in ("tip", "split", "other", "disc")]
    variants += [(f"body COM {d * 100:+.0f} cm along x", case.convention,
                  _shift_body_com(robot, d, 0.0)) for d in (0.05, -0.05)]
    sens = []
    best = None
    for label, conv, rob in variants:
        e = shared.case(ctx, conv, rob).error()
        dist = float(np.abs(e.T - PAPER_T_ENDPOINT).max())
        sens.append((label, *_entries(e.T), pct(e.max_deviation), fmt(dist)))
        if best is None or dist < best[1]:
            best = (label, dist)
    ctx.results["sensitivity"] = sens
    whole = case.setup.error()
    full_rows = [(lbl, *[fmt(x) for x in row]) for lbl, row in zip(whole.labels, whole.T,
                                                                    strict=True)]
    worst_entry = shared.ENTRY[int(np.argmax(np.abs(diff).ravel()))]
    text = [
        f"Convention: {case.convention.describe()}.",
        "",
        table(["entry", "paper, Eq. (16)", "ours", "ours - paper"], rows),
        "",
        f"Ours: max |T - I| = {pct(err.max_deviation)}, largest off-diagonal "
        f"{pct(off)}: within a percent of the identity with off-diagonals below a percent, "
        f"as the paper's. The paper's own Eq. (16) has max |T - I| = "
        f"{pct(np.abs(PAPER_T_ENDPOINT - np.eye(2)).max())}.",
        "",
        f"**Where they differ.** The largest difference is {worst_entry} "
        f"({fmt(abs(diff).max())}): the paper's cross-coupling is "
        f"{PAPER_T_ENDPOINT[0, 1] / max(abs(t[0, 1]), 1e-12):.1f} times ours and its "
        "T_yy is 1.000 where ours is "
        f"{fmt(t[1, 1])}. No reading of the paper's ambiguities closes the gap (table "
        f"below; the closest is \"{best[0]}\", {fmt(best[1])} from Eq. (16) in its worst "
        "entry), and the configuration grid further down finds no arm pose that matches "
        "all four entries either. Table 1 is all the paper gives of its robot; the "
        "laboratory robot's remaining mass properties (body centre of mass, cabling, air "
        "bearings) and the paper's three-decimal rounding are the likely sources. Both "
        "matrices say the same thing: the error is a few tenths of a percent.",
        "",
        "The full T of the two endpoint tasks (rows: actual, columns: desired); the paper's "
        "T is its right-right block, the off-diagonal blocks say how much one endpoint "
        "moves when the other is commanded:",
        "",
        table(["", *whole.labels], full_rows),
        "",
        "**Sensitivity to the conventions** (the moved arm's 2 x 2 block; at rest, the "
        "controller commands no torque to an arm whose task or posture asks for no "
        "acceleration, so \"task\", \"posture\" and \"passive\" coincide exactly):",
        "",
        table(["reading", *shared.ENTRY, "max abs(T-I)", "max abs(T - Eq. 16)"], sens),
    ]
    ctx.claim("nominal T (Eq. 16)", matrix(PAPER_T_ENDPOINT, 3), matrix(t),
              f"differs by up to {fmt(abs(diff).max(), 3)}")
    ctx.claim("T within 1% of identity, little cross coupling (Eq. 16)",
              f"max abs(T-I) = {pct(np.abs(PAPER_T_ENDPOINT - np.eye(2)).max(), 1)}",
              f"{pct(err.max_deviation)}", "holds" if err.max_deviation < 0.01 else
              "does not hold")
    return SectionOutput("\n".join(text))
