"""Eqs. (1)-(5): the fixed-base arm, and the free-floating controllers' heavy-body limit."""

from __future__ import annotations

import numpy as np

from ffct.analysis.fixed_base_limit import fixed_base_limit
from ffct.catalog import load, ready_configuration
from ffct.report import shared, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import sci, table
from ffct.tasks import EndpointTask

__all__ = ["build"]

#: Desired task accelerations of the comparison [m/s^2]: both planar endpoints.
_A_PLANAR = np.array([0.1, -0.05, 0.2, 0.1])
#: Arm joint rates of the "arms moving" state [rad/s] (body at rest).
_ARM_RATES = np.array([0.3, -0.2, 0.4, 0.1])
#: Body turning rate of the "body turning" state [rad/s].
_BODY_RATE = 0.3


def build(ctx: ReportContext) -> SectionOutput:
    """Torques and T of the three controllers over body factors 1 .. 1e6."""
    case, _ = shared.nominal(ctx)
    robot, q = case.setup.robot, case.setup.q
    tasks = list(case.setup.tasks)
    states = {"at rest": np.zeros(robot.nv)}
    moving = np.zeros(robot.nv)
    moving[robot.body_nv:] = _ARM_RATES
    states["arms moving, body at rest"] = moving
    turning = np.zeros(robot.nv)
    turning[2] = _BODY_RATE
    states[f"body turning at {_BODY_RATE:g} rad/s"] = turning
    limits = {k: fixed_base_limit(robot, tasks, q, v, _A_PLANAR) for k, v in states.items()}
    rest = limits["at rest"]
    arm3 = load("spacecraft-7dof")
    q3 = ready_configuration(arm3)
    space = fixed_base_limit(arm3, [EndpointTask("arm_tool", "position")], q3,
                             np.zeros(arm3.nv), np.array([0.1, -0.2, 0.15]))
    rows = []
    for i, k in enumerate(rest.factors):
        rows.append((f"{k:g}", *(sci(limits[s].simplified_torque[i]) for s in states),
                     sci(rest.full_torque[i]), sci(rest.simplified_t[i]), sci(rest.full_t[i]),
                     sci(space.full_torque[i]), sci(space.simplified_t[i])))
    exact = max(float(limits[s].simplified_torque.max()) for s in list(states)[:2])
    turning_diff = float(limits[list(states)[2]].simplified_torque[-1])
    slope_tau, slope_t = rest.slope("full_torque"), rest.slope("simplified_t")
    text = [
        "The paper builds its controllers from the fixed-base arm (Eqs. 1-5, "
        "`FixedBaseController`): the simplified controller's reduced Jacobian \"is the "
        "(original) fixed-base manipulator Jacobian, however, the nonlinear terms ... are "
        "not the same\". Here the fixed-base arm is the Table 1 robot with its body bolted "
        "to the world where it stands (`ffct.analysis.fixed_base_limit.fixed_base_twin`), "
        "and the free-floating controllers run on the robot with its body mass and "
        "inertia scaled by k, at the paper's configuration with "
        f"a_des = {_A_PLANAR.tolist()} m/s^2. Torque differences are the largest joint "
        "torque difference over the largest fixed-base torque "
        f"({np.abs(rest.tau_fixed).max():.4f} N m); T is measured on the robot's own "
        "plant (for the fixed-base controller on the bolted arm: max |T - I| = "
        f"{sci(rest.fixed_t)}). Last two columns: `spacecraft-7dof`, one position task.",
        "",
        table(["k", *(f"simplified vs fixed, {s}" for s in states), "full vs fixed, at rest",
               "simplified max abs(T - I)", "full max abs(T - I)",
               "3D: full vs fixed", "3D: simplified max abs(T - I)"], rows),
        "",
        f"- With the body at rest the simplified controller *is* the fixed-base controller: "
        f"its torques agree to {sci(exact)} at every body mass, the arms moving or not. With "
        f"the body turning they differ by {turning_diff:.1%} of the torque whatever k: the "
        "body-velocity terms of Eq. (11), which the fixed-base arm does not have.",
        f"- The full-order controller's torques tend to the fixed-base ones as k^"
        f"{slope_tau:.2f} (log-log slope over the last two decades), while its T stays the "
        f"identity; the simplified controller's T tends to the identity as k^{slope_t:.2f}. "
        "Both free-floating controllers have the fixed-base arm as their limit, one by "
        "construction, the other in its torques.",
    ]
    claim = "fixed-base-jacobian"
    ctx.claim(claim, verdicts.is_zero(exact, 1.0, what="relative torque difference, body at "
                                                        "rest",
                                      units="largest joint-torque difference over the "
                                            "largest fixed-base torque; reference: 1"),
              part="the Jacobian: body at rest, same torques", paper="same Jacobian",
              ours=f"torques equal to {sci(exact)}")
    ctx.claim(claim, verdicts.above(turning_diff, verdicts.ROUNDOFF,
                                    "relative torque difference, body turning", "round-off",
                                    units="largest joint-torque difference over the largest "
                                          f"fixed-base torque, body turning at "
                                          f"{_BODY_RATE:g} rad/s; tolerance: round-off"),
              part="the nonlinear terms: body turning, torques differ",
              paper="nonlinear terms differ",
              ours=f"{turning_diff:.1%} apart with the body turning at {_BODY_RATE:g} rad/s")
    ctx.claim("heavy-body",
              verdicts.combine(torques=verdicts.tends_to_zero(
                  rest.factors, rest.full_torque, "full-order torque difference",
                  units="full-order vs fixed-base torque difference (relative); x: body "
                        "mass and inertia factor"),
                  t=verdicts.tends_to_zero(
                      rest.factors, rest.simplified_t, "simplified max |T - I|",
                      units="simplified controller's max |T - I| (dimensionless); x: body "
                            "mass and inertia factor")),
              part="the controllers tend to the fixed-base arm", paper="(implied)",
              ours=f"full-order torques -> fixed-base as k^{slope_tau:.2f}, simplified T -> I "
                   f"as k^{slope_t:.2f}")
    return SectionOutput("\n".join(text))
