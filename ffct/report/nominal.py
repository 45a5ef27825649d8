"""The nominal open-loop T of the Table 1 robot beside the paper's Eq. (16)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffct.analysis.paper import OTHER_ARM, PAPER_COOPERATIVE_PAYLOAD, PAPER_T_ENDPOINT, Convention
from ffct.analysis.table1 import TABLE1, com_inertia_from_joint, inertia_about_joint
from ffct.errors import InvalidMassError
from ffct.report import shared, verdicts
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
    joint_reading = inertia_about_joint(("upper",))
    variants.append(("upper-arm inertias about the joint (Table 1 read so)", case.convention,
                     joint_reading))
    sens = []
    best = None
    readings: dict[str, np.ndarray] = {}
    for label, conv, rob in variants:
        e = shared.case(ctx, conv, rob).error()
        readings[label] = e.T
        dist = float(np.abs(e.T - PAPER_T_ENDPOINT).max())
        sens.append((label, *_entries(e.T), pct(e.max_deviation), fmt(dist)))
        if best is None or dist < best[1]:
            best = (label, dist)
    ctx.results["sensitivity"] = sens
    joint_label = variants[-1][0]
    t_joint = readings[joint_label]
    # which entries the joint reading brings closest to Eq. (16), of every reading tried
    closest = [name for k, name in enumerate(shared.ENTRY)
               if all(abs(t_joint.ravel()[k] - PAPER_T_ENDPOINT.ravel()[k])
                      <= abs(other.ravel()[k] - PAPER_T_ENDPOINT.ravel()[k])
                      for lbl, other in readings.items() if lbl != joint_label)]
    values = {e.name: e.value for e in TABLE1}
    upper_com = com_inertia_from_joint(values["right upper inertia"], values["right upper mass"],
                                       (values["right upper com x"], values["right upper com y"]))
    try:
        com_inertia_from_joint(values["right lower inertia"], values["right lower mass"],
                               (values["right lower com x"], values["right lower com y"]),
                               "the lower arm")
        lower_note = "possible for the lower arm too"
    except InvalidMassError as exc:
        lower_note = str(exc)
    band = shared.endpoint_band(ctx)
    verdict16 = verdicts.values(t, PAPER_T_ENDPOINT, decimals=3, band=band, names=shared.ENTRY,
                                units="T_xx, T_xy, T_yx, T_yy of the moved arm (m/s^2 per "
                                      "m/s^2)")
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
        "",
        "**About which point are Table 1's link inertias?** We read them about each link's "
        "centre of mass. About the joint is the other common convention, and it is "
        f"impossible for the lower arm ({lower_note}); for the upper arm it means "
        f"{upper_com:.4f} kg m^2 about the centre of mass (0.02 - 1.92 x (0.059^2 + "
        f"0.002^2)) and gives T = {matrix(t_joint)}: "
        + (f"{' and '.join(closest)} closer to Eq. (16) than any other reading tried"
           if closest else "no entry closer to Eq. (16) than every other reading")
        + f", T_yy further ({fmt(abs(t_joint[1, 1] - PAPER_T_ENDPOINT[1, 1]))} from 1.000 "
        f"against {fmt(abs(diff[1, 1]))} for ours); in its worst entry it is "
        f"{fmt(float(np.abs(t_joint - PAPER_T_ENDPOINT).max()))} from Eq. (16), against "
        f"{fmt(abs(diff).max())} for ours.",
        "",
        "**How close can a reproduction from Table 1 be?** Table 1 prints its numbers to a "
        "few digits (the upper arm's inertia 0.02 kg m^2 to one significant digit). "
        "Moving each of its 30 numbers by half a unit of its last digit, one at a time, "
        "moves our T by up to " + ", ".join(f"{n} {fmt(b)}" for n, b in zip(
            shared.ENTRY, band.ravel(), strict=True))
        + " (changes added): the model band of the verdict rule. With Eq. (16)'s own "
        f"rounding (0.0005) that is the tolerance: {verdict16.reason}.",
    ]
    ctx.claim("eq16", verdict16, paper=matrix(PAPER_T_ENDPOINT, 3), ours=matrix(t))
    paper_dev = float(np.abs(PAPER_T_ENDPOINT - np.eye(2)).max())
    ctx.claim("eq16-small",
              verdicts.bound(err.max_deviation, 0.01, "max |T - I|", paper=paper_dev,
                             units="max |T - I| of the moved arm's 2 x 2 T (dimensionless); "
                                   "limit: the 1% mass uncertainty"),
              paper=f"small; max abs(T-I) = {pct(paper_dev, 1)}",
              ours=f"{pct(err.max_deviation)}")
    return SectionOutput("\n".join(text))
