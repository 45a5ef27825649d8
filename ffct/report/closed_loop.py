"""The closed-loop predictions of Eqs. (18)-(20) from the nominal T."""

from __future__ import annotations

import math

import numpy as np

from ffct.analysis.closed_loop import closed_loop_prediction
from ffct.analysis.open_loop import open_loop_error
from ffct.analysis.paper import PAPER_KP, PAPER_KV, PAPER_T_COOPERATIVE, PAPER_T_ENDPOINT
from ffct.controllers import FullOrderController
from ffct.report import shared, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import figure, fmt, matrix, pct, sci, table
from ffct.simulation.plant import FreeFloatingPlant
from ffct.viz.diagram import plot_block_diagram

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """Loop gain, bandwidth, damping and cross coupling, ours and the paper's."""
    robot = shared.planar_robot(ctx)
    case, err = shared.nominal(ctx)
    ours = closed_loop_prediction(err, PAPER_KP, PAPER_KV)
    paper = closed_loop_prediction(PAPER_T_ENDPOINT, PAPER_KP, PAPER_KV)
    rows = []
    for i, axis in enumerate(("x", "y")):
        rows.append((f"loop gain K_g ({axis})", fmt(paper.loop_gain[i], 3),
                     fmt(ours.loop_gain[i])))
        rows.append((f"bandwidth omega ({axis}), Eq. (18) [rad/s]",
                     fmt(paper.omega_new[i]), fmt(ours.omega_new[i])))
        rows.append((f"damping ratio zeta ({axis}), Eq. (19)", fmt(paper.zeta_new[i]),
                     fmt(ours.zeta_new[i])))
        rows.append((f"equivalent mass error ({axis})", pct(paper.equivalent_mass_error[i]),
                     pct(ours.equivalent_mass_error[i])))
    kx_paper = float(np.abs(paper.cross_coupling).max())
    kx_ours = float(np.abs(ours.cross_coupling).max())
    rows.append(("cross coupling K_x: error e [m/s^2] per 1 m/s^2 on the other axis, "
                 "Eq. (20)", fmt(kx_paper, 3), fmt(kx_ours)))
    rows.append(("modes of the coupled loop: omega [rad/s]",
                 ", ".join(fmt(w) for w in np.sort(np.real(paper.mode_omega))),
                 ", ".join(fmt(w) for w in np.sort(np.real(ours.mode_omega)))))
    # the paper's equivalence: loop gain 1 + eps <=> every model mass scaled by 1 + eps
    eps = float(paper.equivalent_mass_error[0])
    model = robot.with_scaled_masses(body=1 + eps, arms=1 + eps)
    full = open_loop_error(FullOrderController(model, list(case.setup.tasks)),
                           FreeFloatingPlant(robot), case.setup.q, case.setup.v).block(case.frame)
    circle_w = 2 * math.pi / 4.0
    resp = np.abs(ours.error_response(circle_w)).max()
    fig3 = plot_block_diagram(ctx.path("fig3_closed_loop.png"), PAPER_KP, PAPER_KV)
    text = [
        figure(ctx, fig3, "Fig. 3 (ours): the closed loop of the model-simplified CT "
               "controller: reference -> PD feedback -> CT law with the simplification "
               "inside (body acceleration assumed, body velocity kept) -> free-flying "
               "robot, sensed state fed back. CT law and robot act as a = T a_des + f_NL: "
               "T's diagonal changes the loop gain (Eqs. 18-19), its off-diagonal couples "
               "the axes (Eq. 20)"),
        "",
        f"The paper's PD gains, Kp = {PAPER_KP:g} 1/s^2 and Kv = {PAPER_KV:g} 1/s: nominal "
        f"bandwidth {fmt(ours.omega, 1)} rad/s and damping ratio {fmt(ours.zeta, 2)}. With "
        "`a = T a_des` the error obeys `e'' + T Kv e' + T Kp e = (I - T) a_ref`; Eqs. "
        "(18)-(19) read each diagonal entry as a loop gain, Eq. (20) each off-diagonal as "
        "a leak of the other axis' acceleration. The last row is exact for the coupled "
        "loop (one mode per eigenvalue of T).",
        "",
        table(["quantity", "paper (from Eq. 16)", "ours"], rows),
        "",
        "**\"The loop gain is expected to change by 1.004, an amount equivalent to an error "
        "in the mass and inertia estimates of the robot of roughly the same magnitude: "
        "0.4%.\"** Checked: a full-order controller whose model has every mass and inertia "
        f"{pct(eps, 1)} too large gives T = {matrix(full.T)} on the true robot, a loop "
        "gain of exactly 1 + eps with no cross coupling. Our simplified controller's "
        f"largest loop-gain change, {pct(np.abs(ours.equivalent_mass_error).max())}, is "
        f"worth a {pct(np.abs(ours.equivalent_mass_error).max())} mass error, and its cross "
        f"coupling is {fmt(kx_ours)} against the paper's {fmt(kx_paper, 3)}.",
        "",
        "For a reference circle of period 4 s (0.25 Hz), the steady tracking error per "
        "unit reference acceleration is at most "
        f"{sci(resp)} m per m/s^2 (`ClosedLoopPrediction.error_response`).",
        "",
        "The paper's cooperative-task statement (\"cross coupling ... approximately 0.5%, "
        "whereas the loop gain is expected to change by 0.7%\") does not match its own "
        f"Eq. (17), whose diagonal {matrix(np.diag(PAPER_T_COOPERATIVE)[None])} is a "
        f"{pct(np.abs(np.diag(PAPER_T_COOPERATIVE) - 1).max())} change; the cooperative T "
        "itself is the next component's (see the cooperative section).",
    ]
    band = shared.endpoint_band(ctx)
    off_band = float(max(band[0, 1], band[1, 0]))
    claim = "eq16-loop-gain"
    ctx.claim(claim, verdicts.values(kx_ours, kx_paper, decimals=3, band=off_band,
                                     names=["K_x"],
                                     units="largest |K_x| (Eq. 20): error per unit "
                                           "acceleration of the other axis"),
              part="cross coupling about 0.008", paper=fmt(kx_paper, 3), ours=fmt(kx_ours))
    ctx.claim(claim, verdicts.values(full.T, (1 + eps) * np.eye(2), decimals=3,
                                     names=shared.ENTRY,
                                     units="T of the full-order controller with every model "
                                           "mass and inertia scaled by 1 + eps"),
              part="loop gain 1.004 is a 0.4% mass error", paper=f"T = {fmt(1 + eps, 3)} I",
              ours=f"T = {matrix(full.T)} for a {pct(eps, 1)} model mass error")
    claim = "small-bandwidth-change"
    ctx.claim(claim, verdicts.bound(float(np.abs(ours.loop_gain - 1).max()), 0.01,
                                    "largest loop-gain change |K_g - 1|",
                                    paper=float(np.abs(paper.loop_gain - 1).max()),
                                    units="largest |K_g - 1| (Eqs. 18-19: bandwidth and "
                                          "damping scale by sqrt(K_g)); limit: 1%"),
              part="bandwidth and damping",
              paper=f"omega {fmt(paper.omega_new.max(), 2)} rad/s, zeta "
                    f"{fmt(paper.zeta_new.max(), 3)}",
              ours=f"omega {fmt(ours.omega_new.min(), 3)}-{fmt(ours.omega_new.max(), 3)} "
                   f"rad/s, zeta {fmt(ours.zeta_new.min(), 4)}-{fmt(ours.zeta_new.max(), 4)}")
    ctx.claim(claim, verdicts.bound(kx_ours, 0.01, "largest cross coupling |K_x|",
                                    paper=kx_paper,
                                    units="largest |K_x| (Eq. 20); limit: 1%"),
              part="cross coupling", paper=fmt(kx_paper, 3), ours=fmt(kx_ours))
    return SectionOutput("\n".join(text), (fig3,))
