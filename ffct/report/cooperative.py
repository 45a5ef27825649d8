"""The cooperative open-loop T (the object task, two arms on one object) beside Eq. (17).

For the paper's cooperative set-up (the Table 1 robot and a 6.9 kg object, with
ffct's conventions for what the paper leaves open): the simplified and full-order
controllers' T on the closed-chain plant, a rigid + point variant, and T over body
and object mass factors (the Figs. 1-2 sweeps for the cooperative task); writes
``cooperative_t.csv``.
"""

from __future__ import annotations

import numpy as np

from ffct.analysis.cooperative import object_open_loop, paper_object_t
from ffct.analysis.paper import (
    PAPER_COOPERATIVE_PAYLOAD,
    PAPER_T_COOPERATIVE,
    paper_cooperative_system,
)
from ffct.analysis.table1 import printed_precision_band
from ffct.controllers.cooperative import (
    CooperativeFullOrderController,
    CooperativeSimplifiedController,
)
from ffct.objects import CooperativeSystem
from ffct.report import verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import fmt, matrix, pct, table
from ffct.simulation.closed_chain import ClosedChainPlant

__all__ = ["build"]


def _sweep_rows(system: CooperativeSystem, which: str,
                factors: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """The simplified controller's object T at rest, over a mass factor."""
    out = []
    for f in factors:
        scaled = system.with_scaled_masses(**{which: float(f)})
        ctrl = CooperativeSimplifiedController(scaled)
        res = object_open_loop(ctrl, ClosedChainPlant(scaled), scaled.q_grasp,
                               np.zeros(scaled.nv))
        out.append((float(f), _clean(res.t)))
    return out


def _clean(t: np.ndarray) -> np.ndarray:
    """Round-off (and its sign) removed from exact zeros, for printing."""
    return np.where(np.abs(t) < 1e-10, 0.0, t)


def build(ctx: ReportContext) -> SectionOutput:
    """Our object T beside Eq. (17), a rigid + point variant, and T over mass factors."""
    system = paper_cooperative_system()
    q, v = system.q_grasp, np.zeros(system.nv)
    plant = ClosedChainPlant(system)
    simple = object_open_loop(CooperativeSimplifiedController(system), plant, q, v)
    full = object_open_loop(CooperativeFullOrderController(system), plant, q, v)
    heavy_system = system.with_scaled_masses(body=1e6)
    heavy = object_open_loop(CooperativeSimplifiedController(heavy_system),
                             ClosedChainPlant(heavy_system), q, v)
    q_robot = system.robot_configuration(q)
    mixed_system = CooperativeSystem.grasping(system.robot, system.object, q_robot,
                                              kinds=("rigid", "point"))
    mixed = object_open_loop(CooperativeSimplifiedController(mixed_system, "xy"),
                             ClosedChainPlant(mixed_system), mixed_system.q_grasp,
                             np.zeros(mixed_system.nv))
    t_simple, t_mixed = _clean(simple.t), _clean(mixed.t)
    xy = t_simple[:2, :2]
    xy_dev = float(np.abs(xy - np.eye(2)).max())
    paper_dev = float(np.abs(PAPER_T_COOPERATIVE - np.eye(2)).max())
    length = float(np.linalg.norm(np.diff(system.grasp_points(q), axis=0)))
    factors = np.logspace(-3, 3, 7 if ctx.fast else 13)
    sweeps = {which: _sweep_rows(system, which, factors) for which in ("body", "obj")}
    path = ctx.path("cooperative_t.csv")
    lines = ["parameter,factor,T_xx,T_xy,T_yx,T_yy,T_thth,T_thy_rad_per_m,max_xy_dev"]
    rows = []
    for which, label in (("body", "body"), ("obj", "object")):
        for f, t in sweeps[which]:
            dev = float(np.abs(t[:2, :2] - np.eye(2)).max())
            lines.append(f"{label},{f:.6g},{t[0, 0]:.8f},{t[0, 1]:.8f},{t[1, 0]:.8f},"
                         f"{t[1, 1]:.8f},{t[2, 2]:.8f},{t[2, 1]:.8f},{dev:.8f}")
            rows.append((label, f"{f:.3g}", fmt(t[0, 0]), fmt(t[1, 1]), fmt(t[0, 1]),
                         fmt(t[2, 2]), fmt(t[2, 1]), pct(dev)))
    path.write_text("\n".join(lines) + "\n")
    body_dev = [float(np.abs(t[:2, :2] - np.eye(2)).max()) for _, t in sweeps["body"]]
    within = [f for (f, _), d in zip(sweeps["body"], body_dev, strict=True) if d <= 0.03]
    band = printed_precision_band(lambda robot: paper_object_t(robot)[:2, :2])
    verdict17 = verdicts.values(xy, PAPER_T_COOPERATIVE, decimals=4, band=band,
                                names=("T_xx", "T_xy", "T_yx", "T_yy"),
                                units="T_xx, T_xy, T_yx, T_yy of the object's x, y block "
                                      "(m/s^2 per m/s^2)")
    text = [
        "The Table 1 robot at its ready configuration holds a "
        f"{system.object.mass:g} kg object with both endpoints (the paper's payload: "
        f"{PAPER_COOPERATIVE_PAYLOAD:g} kg). The paper does not give the object's "
        "geometry or its grasps; ffct's choices (`ffct.analysis.paper.paper_cooperative_system`): "
        "a uniform box 0.10 m deep, as long as "
        f"the hands are apart ({length:.3f} m), 0.05 m high, its frame at the midpoint of "
        "the endpoints with the body's axes; each endpoint a point grasp (a pin: "
        "two-link arms control positions only, and two rigid grasps would leave the "
        "object one degree of freedom). The simplified cooperative controller solves "
        "the object's x, y, theta rows and the 2 closure rows over the 4 arm columns and "
        "the pin; T is measured at rest on the closed-chain plant "
        "(`ffct.analysis.cooperative.object_open_loop`, Pinocchio constraint "
        "dynamics).",
        "",
        table(["", "T"], [
            ("paper, Eq. (17) (x, y)", matrix(PAPER_T_COOPERATIVE)),
            ("ours, x, y block", matrix(xy)),
            ("ours, x, y, theta", matrix(t_simple)),
            ("ours, rigid left + point right, x, y task", matrix(t_mixed)),
            ("ours, body mass x 1e6", f"identity to {heavy.deviation():.1e}"),
            ("ours, full-order controller", f"identity to {full.deviation():.1e}"),
        ]),
        "",
        f"The x, y block deviates from the identity by at most {pct(xy_dev)} (the paper's "
        f"Eq. 17: {pct(paper_dev)}); at the mirror-symmetric ready pose our x-y coupling "
        "is zero. The theta row is in rad/s^2 per m/s^2: a desired y acceleration also "
        f"turns the object by {fmt(t_simple[2, 1], 4)} rad/s^2 per m/s^2 "
        f"({pct(t_simple[2, 1] * length / 2)} of the y acceleration, at the grasp points), "
        "through the body's reaction, which the simplified model neglects; the paper "
        "does not report that row.",
        "",
        "**Against Eq. (17), by the verdict rule:** Table 1's printed precision moves our "
        "x, y block by up to " + ", ".join(f"{n} {fmt(b)}" for n, b in zip(
            ("T_xx", "T_xy", "T_yx", "T_yy"), band.ravel(), strict=True))
        + f" (the model band; the object's geometry and grasps, which the paper does not "
        f"give, are not in it); with Eq. (17)'s rounding (0.00005): {verdict17.word}, "
        f"{verdict17.reason}.",
        "",
        "Over mass factors (`cooperative_t.csv`; the object factor scales its mass and "
        "inertia, the body factor the body's):",
        "",
        table(["factor on", "factor", "T_xx", "T_yy", "T_xy", "T_thth", "T_thy [rad/m]",
               "max |T_xy-block - I|"], rows),
    ]
    ctx.claim("eq17", verdict17, paper=matrix(PAPER_T_COOPERATIVE),
              ours=f"{matrix(xy)} (x, y block)")
    ctx.claim("eq17-small",
              verdicts.bound(xy_dev, 0.01, "max |T - I| of the x, y block",
                             paper=float(paper_dev),
                             units="max |T - I| of the object's x, y block (dimensionless); "
                                   "limit: the 1% mass uncertainty"),
              paper=f"small; max abs(T-I) = {pct(paper_dev)}", ours=pct(xy_dev))
    ctx.claim("augmentation-momentum-cooperative",
              verdicts.is_zero(full.deviation(), 1.0, what="max |T - I|",
                               units="max |T - I| of the object task, full-order "
                                     "(dimensionless); reference: |I| = 1"),
              part="closed chains (cooperative T = I)", paper="T = I",
              ours=f"|T - I| = {full.deviation():.1e}")
    ctx.claim("cooperative-similar",
              verdicts.over_range(factors, np.array(body_dev), 0.03, (1e-3, 1e3),
                                  "body factor",
                                  units="max |T - I| of the object's x, y block "
                                        "(dimensionless); x: body mass factor"),
              paper="<= 3% over body factors 1e-3..1e3 (as Fig. 1)",
              ours=f"x, y block within 3% for factors {within[0]:.3g}..{within[-1]:.3g}"
              if within else "nowhere within 3%")
    return SectionOutput("\n".join(text), (path,))
