"""What the report computes, how, and the conventions chosen where the paper is silent."""

from __future__ import annotations

import numpy as np

from ffct.analysis.open_loop import closed_form_error, open_loop_error
from ffct.analysis.paper import OTHER_ARM, PAPER_COOPERATIVE_PAYLOAD
from ffct.analysis.sweeps import OpenLoopSetup
from ffct.controllers import Controller, FullOrderController, make_controller
from ffct.report import shared, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import fmt, sci, table

__all__ = ["build"]


def _controller(setup: OpenLoopSetup) -> Controller:
    return make_controller(setup.controller, setup.robot, list(setup.tasks), **setup.options)


def build(ctx: ReportContext) -> SectionOutput:
    """The robot, the two ways T is computed, and the conventions table."""
    robot = shared.planar_robot(ctx)
    case, err = shared.nominal(ctx)
    setup = case.setup
    tips = robot.endpoint_positions(setup.q)
    cf = closed_form_error(_controller(setup), robot, setup.q, setup.v).block(case.frame)
    full = open_loop_error(FullOrderController(robot, list(setup.tasks)), None, setup.q,
                           setup.v).block(case.frame)
    ctx.results["crosscheck_nominal"] = float(np.abs(cf.T - err.T).max())
    conv = case.convention
    rows = [
        ("which arm's T", f"the {conv.arm} arm (the paper's Fig. 7 reports right-endpoint "
         "errors; its Eq. (16) off-diagonal signs are the right arm's)", "left arm"),
        ("sign of the angles", f"shoulder {conv.shoulder_deg:+g} deg outward from the "
         f"body's forward axis, elbow {conv.elbow_deg:+g} deg folding toward the midline: "
         f"tips in front of the body, right at ({fmt(tips['right'][0], 3)}, "
         f"{fmt(tips['right'][1], 3)}) m, left at ({fmt(tips['left'][0], 3)}, "
         f"{fmt(tips['left'][1], 3)}) m", "elbow -90 deg, shoulder -45 deg, a grid"),
        ("how the other arm is held", OTHER_ARM[conv.other_arm] + " (the paper's "
         "experiment: \"the other is held stationary\", Fig. 5)",
         "; ".join(f"{k}: {v}" for k, v in OTHER_ARM.items() if k != conv.other_arm)),
        ("link inertias of Table 1", "about each link's centre of mass", "about the joint "
         "for the upper arms (impossible for the lower arms, whose mass alone has more "
         "inertia about the joint than Table 1 gives; see the nominal T)"),
        ("body centre of mass", "at the body-frame origin, from which Table 1 measures "
         "the arm mounts (Table 1 gives no offset)", "moved 5 cm along x"),
        ("nominal payload (Fig. 2)", f"a {PAPER_COOPERATIVE_PAYLOAD:g} kg point mass at the "
         "moved endpoint (the paper's only payload mass is its 6.9 kg cooperative object)",
         "split over both endpoints, at the other endpoint, a 15 cm disc"),
        ("body mass vs inertia (Fig. 1)", "scaled together, the paper's \"base mass (and "
         "inertia)\"", "mass only, inertia only"),
        ("direction of the factor", "the factor multiplies the body (payload) mass: "
         "1e3 is the heavy end", "the paper's text calls 1e-3 the massive end (see Fig. 1)"),
        ("state", "at rest: T depends on the configuration and masses only, and f_NL = 0 at "
         "rest without gravity", "body rotating (velocity ablation)"),
    ]
    text = [
        "The robot is Table 1's (`urdf/planar_two_arm.urdf`, catalog name `planar-two-arm`): "
        f"total mass {robot.total_mass:.2f} kg, body {robot.body_mass:.1f} kg and "
        f"{robot.body_inertia[2, 2]:.1f} kg m^2. The controller is ffct's "
        "`SimplifiedController` (Eqs. 9-12: body acceleration zero, body velocity kept), "
        "with an exact model of the plant unless a section says otherwise; the plant is "
        "Pinocchio's articulated-body algorithm with no force on the body.",
        "",
        "T and f_NL (Eq. 14) are computed exactly, column by column from the plant's forward "
        "dynamics (`ffct.analysis.open_loop.open_loop_error`), and independently in closed "
        "form from the mass-matrix blocks, `T = J* S^-1 M_mm J_m^-1` with `S` the "
        "joint-space Schur complement and `J*` the generalized Jacobian "
        "(`closed_form_error`). At the nominal point the two agree to "
        f"{sci(ctx.results['crosscheck_nominal'])}; the full-order controller (Eqs. 6-8) "
        f"on the same plant gives max |T - I| = {sci(full.max_deviation)} (exact).",
        "",
        "Where the paper is ambiguous we chose as follows; the next sections show how "
        "much each choice matters.",
        "",
        table(["question", "our choice", "alternatives shown"], rows),
    ]
    ctx.claim("full-order-exact",
              verdicts.is_zero(full.max_deviation, 1.0, what="max |T - I|",
                               units="max |T - I| (dimensionless); reference: |I| = 1"),
              paper="T = I (accelerations solved exactly)",
              ours=f"max abs(T - I) = {sci(full.max_deviation)}")
    return SectionOutput("\n".join(text))

