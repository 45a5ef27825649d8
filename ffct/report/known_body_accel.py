"""Eq. (13): the simplified controller with a known body acceleration, under thrust."""

from __future__ import annotations

import numpy as np

from ffct.analysis.open_loop import open_loop_error
from ffct.analysis.thrusters import THRUST, ThrustPlant, locked_body_acceleration
from ffct.controllers import KnownBodyAccelerationController, SimplifiedController
from ffct.report import shared, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import fmt, sci, table

__all__ = ["OPEN_LOOP_THRUSTS", "build"]

#: Body wrenches of the open-loop table (body frame, fx [N], fy [N], mz [N m]).
OPEN_LOOP_THRUSTS = {"10 N along body x": (10.0, 0.0, 0.0),
                     "10 N along body y": (0.0, 10.0, 0.0),
                     "2 N m about z": (0.0, 0.0, 2.0)}


def build(ctx: ReportContext) -> SectionOutput:
    """f_NL under thrust with and without Eq. (13), and the closed-loop errors."""
    case, _ = shared.nominal(ctx)
    robot, q, v = case.setup.robot, case.setup.q, case.setup.v
    tasks = list(case.setup.tasks)
    rows, reductions = [], {}
    for label, w in OPEN_LOOP_THRUSTS.items():
        plant = ThrustPlant(robot, np.array(w))
        accel = locked_body_acceleration(robot, q, np.array(w))
        eq12 = open_loop_error(SimplifiedController(robot, tasks), plant, q, v).block(case.frame)
        eq13 = open_loop_error(KnownBodyAccelerationController(robot, tasks), plant, q, v,
                               compute_kwargs={"body_accel": accel}).block(case.frame)
        n12, n13 = float(np.linalg.norm(eq12.f_nl)), float(np.linalg.norm(eq13.f_nl))
        reductions[label] = (n12, n13)
        rows.append((label, ", ".join(fmt(a, 4) for a in accel), sci(n12), sci(n13),
                     f"{n12 / n13:.0f}x", sci(float(np.abs(eq13.T - eq12.T).max()))))
    runs = shared.thrust_runs(ctx)
    err = {k: r.max_error() for k, r in runs.items()}  # type: ignore[attr-defined]
    closed = [(k, fmt(1e3 * e, 4)) for k, e in err.items()
              if k.startswith("simplified") or k == "full, no thrust"]
    worst_open = max(reductions.values(), key=lambda nm: nm[1] / nm[0])
    text = [
        "\"Constant body acceleration, such as that due to rocket (thruster) activity, can "
        "be easily included\" (Eq. 13): the simplified controller is told the body "
        "acceleration and solves `J qdd_arm = a_des - J*-dot u - J_body qdd_body` "
        "(`KnownBodyAccelerationController`). The acceleration it is told is the one the "
        "thrust gives the robot with its joints locked, `M_bb qdd_body = w` "
        "(`ffct.analysis.thrusters.locked_body_acceleration`): \"invariant to manipulator "
        "activity\", the paper's assumption.",
        "",
        "**Open loop**, the Table 1 robot at rest at the paper's configuration, a constant "
        "thrust on the plant's body: f_NL of the moved endpoint (its acceleration at "
        "a_des = 0) with Eq. (12) (body acceleration taken as zero) and with Eq. (13); T "
        "is unchanged by either (last column).",
        "",
        table(["thrust", "locked-robot body acceleration (x, y [m/s^2], rz [rad/s^2])",
               "abs(f_NL), Eq. 12 [m/s^2]", "abs(f_NL), Eq. 13 [m/s^2]", "reduction",
               "max abs(T_13 - T_12)"], rows),
        "",
        "What Eq. (13) leaves is the arms' own reaction on the body: told the body "
        "accelerates, the arms move to follow it, and their reaction changes the body's "
        "acceleration, which the \"invariant\" estimate does not include (the same effect "
        "that makes T differ from I). At worst it keeps "
        f"{worst_open[1] / worst_open[0]:.1%} of the Eq. (12) f_NL.",
        "",
        f"**Closed loop**, the endpoint experiment (Figs. 5-7) under a thrust of "
        f"{THRUST.amplitude:g} N along body x, `{THRUST.amplitude:g} cos(2 pi t / "
        f"{THRUST.period:g} s)` (the body oscillates by up to "
        f"{1e2 * _body_travel(runs['simplified, Eq. 13']):.1f} cm); largest error of the "
        "circling endpoint after the transient [mm]:",
        "",
        table(["run", "max error [mm]"], closed),
        "",
        "Without Eq. (13) the thrust costs "
        f"{err['simplified, Eq. 12'] / err['simplified, no thrust']:.0f} times the no-thrust "
        "error; with it, "
        f"{err['simplified, Eq. 13'] / err['simplified, no thrust']:.2f} times (the "
        "thrust changes within each 1/60 s control period, and the arms' reaction "
        "remains). The full-order controller with the thrust in its momentum rows is the "
        "next section's.",
    ]
    n12x, n13x = reductions["10 N along body x"]
    ctx.claim("body-acceleration-invariant",
              verdicts.is_zero(n13x, n12x, what="|f_NL| with Eq. 13",
                               units="m/s^2: open-loop |f_NL| of the moved endpoint under 10 N "
                                     "along body x, with Eq. 13; reference: with Eq. 12"),
              paper="invariant: included as constants",
              ours=f"abs(f_NL) {sci(n13x)} with Eq. 13 vs {sci(n12x)} without (10 N along x)")
    no_thrust = err["simplified, no thrust"]
    ctx.claim("constant-body-acceleration",
              verdicts.bound(err["simplified, Eq. 13"], verdicts.ABOUT_FACTOR * no_thrust,
                             "closed-loop error under thrust with Eq. 13 [m]",
                             reference=no_thrust,
                             units="m: largest error of the circling endpoint under thrust, "
                                   f"with Eq. 13; limit: {verdicts.ABOUT_FACTOR:g} x the "
                                   "error without thrust (reference)"),
              paper="included easily",
              ours=f"{fmt(1e3 * err['simplified, Eq. 13'], 4)} mm under thrust with Eq. 13 vs "
                   f"{fmt(1e3 * no_thrust, 4)} mm without thrust "
                   f"({fmt(1e3 * err['simplified, Eq. 12'], 4)} mm without Eq. 13)")
    return SectionOutput("\n".join(text))


def _body_travel(run: object) -> float:
    """Largest displacement of the body from its start [m]."""
    body = run.log.body_position  # type: ignore[attr-defined]
    return float(np.linalg.norm(body - body[0], axis=1).max())
