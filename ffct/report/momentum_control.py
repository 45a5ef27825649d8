"""Eqs. (7)-(8): momentum control, the full-order controller with thrusters."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffct.analysis.open_loop import open_loop_error
from ffct.analysis.thrusters import (
    THRUST,
    THRUST_RUNS,
    ThrustPlant,
    momentum_rate_of_body_wrench,
)
from ffct.controllers import FullOrderController
from ffct.report import shared, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import fmt, sci, table
from ffct.report.known_body_accel import OPEN_LOOP_THRUSTS

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """Momentum-rate objectives from a commanded wrench: residual, T, closed loop."""
    case, _ = shared.nominal(ctx)
    robot, q, v = case.setup.robot, case.setup.q, case.setup.v
    tasks = list(case.setup.tasks)
    full = FullOrderController(robot, tasks)
    a_des = np.zeros(full.task_dim)
    data = robot.model.createData()
    centroidal = pin.computeCentroidalMap(robot.model, data, q)[[0, 1, 5]]
    rows, residual_err, rate_err, t_err, f_err = [], 0.0, 0.0, 0.0, 0.0
    for label, w in OPEN_LOOP_THRUSTS.items():
        w = np.array(w)
        rate = momentum_rate_of_body_wrench(robot, q, w)
        res = full.compute(q, v, a_des, momentum_rate=rate)
        plant = ThrustPlant(robot, res.body_wrench_residual)  # the thrusters apply it
        qdd = plant.forward_dynamics(q, v, res.tau)
        err = open_loop_error(full, plant, q, v, compute_kwargs={"momentum_rate": rate})
        residual_err = max(residual_err, float(np.abs(res.body_wrench_residual - w).max()))
        rate_err = max(rate_err, float(np.abs(centroidal @ qdd - rate).max()))
        t_err = max(t_err, float(np.abs(err.T - np.eye(full.task_dim)).max()))
        f_err = max(f_err, float(np.abs(err.f_nl).max()))
        rows.append((label, ", ".join(fmt(x, 4) for x in rate),
                     ", ".join(fmt(x, 4) for x in res.body_wrench_residual)))
    runs = shared.thrust_runs(ctx)
    err = {k: r.max_error() for k, r in runs.items()}  # type: ignore[attr-defined]
    closed = [(THRUST_RUNS[k], fmt(1e3 * e, 4)) for k, e in err.items()]
    text = [
        "\"If no external forces or torques are to be applied to the robot via thrusters, "
        "etc., then the momentum change objectives must be zero\": with thrusters, the "
        "full-order controller's momentum rows (Eq. 7) ask for the momentum rate the "
        "thrust produces, and its RNEA body rows are then the wrench the thrusters must "
        "apply (`FullOrderController.compute(..., momentum_rate=...)`). For a commanded "
        "body wrench w (body frame, at the body origin) the momentum rate is w in world "
        "axes about the system's centre of mass "
        "(`ffct.analysis.thrusters.momentum_rate_of_body_wrench`):",
        "",
        table(["commanded body wrench w", "momentum rate asked (x, y [N], rz [N m])",
               "body residual of the full-order controller (fx, fy [N], mz [N m])"], rows),
        "",
        f"- The residual equals w to {sci(residual_err)}; applied by the thrusters to the "
        f"plant, the momentum rate it produces (`A_g qdd`) equals the one asked to "
        f"{sci(rate_err)}; T = I to {sci(t_err)} and f_NL = 0 to {sci(f_err)} under the "
        "thrust: momentum control and endpoint control at once, exactly.",
        f"- Closed loop, the endpoint experiment under the oscillating {THRUST.amplitude:g} N "
        "thrust of the previous section; largest error of the circling endpoint [mm]:",
        "",
        table(["run", "max error [mm]"], closed),
        "",
        "Told the thrust, the full-order controller keeps its error near the no-thrust "
        f"one ({fmt(1e3 * err['full, Eqs. 7-8'], 4)} against "
        f"{fmt(1e3 * err['full, no thrust'], 4)} mm; the thrust varies within each control "
        "period); assuming momentum conserved while the thrusters fire costs as much as "
        "the simplified controller without Eq. (13) "
        f"({fmt(1e3 * err['full, thrust not modelled'], 4)} and "
        f"{fmt(1e3 * err['simplified, Eq. 12'], 4)} mm). The simplification's "
        "price, as the paper says: \"the Jacobian augmentation terms that could implement "
        "integrated momentum control ... are lost\"; Eq. (13) buys most of it back "
        f"({fmt(1e3 * err['simplified, Eq. 13'], 4)} mm).",
    ]
    ctx.claim("augmentation-momentum-cooperative",
              verdicts.combine(
                  residual=verdicts.is_zero(residual_err, float(np.abs(
                      list(OPEN_LOOP_THRUSTS.values())).max()), what="|residual - w| [N]",
                      units="N or N m: largest |body residual - commanded wrench|; "
                            "reference: the largest wrench entry"),
                  t=verdicts.is_zero(t_err, 1.0, what="max |T - I| under thrust",
                                     units="max |T - I| under thrust (dimensionless); "
                                           "reference: |I| = 1")),
              part="momentum objectives (thrusters, Eqs. 7-8)",
              paper="momentum objectives = thrust",
              ours=f"residual - w = {sci(residual_err)}, T - I = {sci(t_err)}")
    ctx.claim("momentum-objectives-zero",
              verdicts.less(err["full, Eqs. 7-8"], err["full, thrust not modelled"],
                            "error with the thrust's momentum rate [m]", "with zero",
                            units="m: largest error of the circling endpoint under thrust, "
                                  "full order told the thrust's momentum rate; tolerance: "
                                  "with zero momentum objectives"),
              paper="must be zero only without thrusters",
              ours=f"{fmt(1e3 * err['full, Eqs. 7-8'], 4)} mm told the thrust vs "
                   f"{fmt(1e3 * err['full, thrust not modelled'], 4)} mm assuming zero")
    return SectionOutput("\n".join(text))
