"""The sections of the reproduction report that ffct ships (see :mod:`ffct.report`).

Each function builds one section from the library at run time; the paper's
numbers are the only constants. Slots for results of other components (the
cooperative ``T``, the closed-loop simulation, the benchmark suite) are registered
at the end with :func:`ffct.report.delegated_section`.
"""

from __future__ import annotations

import math
import platform
import time

import numpy as np
import pinocchio as pin

from ffct.analysis import opcount
from ffct.analysis.monte_carlo import monte_carlo
from ffct.analysis.open_loop import (
    OpenLoopError,
    closed_form_error,
    closed_loop_prediction,
    open_loop_error,
)
from ffct.analysis.paper import (
    OTHER_ARM,
    PAPER_COOPERATIVE_PAYLOAD,
    PAPER_T_COOPERATIVE,
    PAPER_T_ENDPOINT,
    Convention,
    PaperCase,
    paper_case,
)
from ffct.analysis.plots import plot_curves, plot_histogram, plot_map, plot_sweep
from ffct.analysis.sweeps import (
    OpenLoopSetup,
    SweepResult,
    configuration_grid,
    default_factors,
    mass_sweep,
)
from ffct.catalog import load
from ffct.controllers import Controller, FullOrderController, make_controller
from ffct.feedback import PAPER_KP, PAPER_KV
from ffct.report import (
    ReportContext,
    SectionOutput,
    delegated_section,
    figure,
    fmt,
    matrix,
    pct,
    sci,
    section,
    table,
)
from ffct.robot import Robot
from ffct.simulation.plant import FreeFloatingPlant

_ENTRY = ("T_xx", "T_xy", "T_yx", "T_yy")


# ------------------------------------------------------------------------ shared
def _robot(ctx: ReportContext) -> Robot:
    if "robot" not in ctx.results:
        ctx.results["robot"] = load("planar-two-arm")
    return ctx.results["robot"]  # type: ignore[return-value]


def _case(ctx: ReportContext, convention: Convention | None = None,
          robot: Robot | None = None, **kwargs: object) -> PaperCase:
    return paper_case(convention, robot if robot is not None else _robot(ctx), **kwargs)


def _nominal(ctx: ReportContext) -> tuple[PaperCase, OpenLoopError]:
    if "nominal" not in ctx.results:
        case = _case(ctx)
        ctx.results["nominal"] = (case, case.error())
    return ctx.results["nominal"]  # type: ignore[return-value]


def _sweep_full(ctx: ReportContext, setup: OpenLoopSetup, parameter: str,
                description: str = "") -> SweepResult:
    ctx.log(f"    {parameter} sweep, {ctx.points} points ({description or setup.controller})")
    return mass_sweep(setup, parameter, default_factors(ctx.points), executor=ctx.executor,
                      description=description)


def _sweep(ctx: ReportContext, setup: OpenLoopSetup, parameter: str, frame: str,
           description: str = "") -> SweepResult:
    return _sweep_full(ctx, setup, parameter, description).select(frame)


def _cross(res: SweepResult, moved: str) -> np.ndarray:
    """Largest response of the other endpoints' rows to the moved endpoint's columns, (n,)."""
    rows = [i for i, s in enumerate(res.labels) if s.split(".")[0] != moved]
    cols = [j for j, s in enumerate(res.labels) if s.split(".")[0] == moved]
    if not rows:
        return np.zeros(len(res))
    return np.abs(res.T[:, rows][:, :, cols]).reshape(len(res), -1).max(axis=1)


def _shift_body_com(robot: Robot, dx: float, dy: float) -> Robot:
    model = robot.model.copy()
    body = model.inertias[1]
    model.inertias[1] = pin.Inertia(body.mass, body.lever + np.array([dx, dy, 0.0]),
                                    body.inertia)
    return Robot(model, robot.base, name=robot.name, endpoints=robot.endpoints,
                 source=robot.source)


def _entries(t: np.ndarray) -> list[str]:
    return [fmt(x) for x in np.asarray(t).ravel()]


def _err(t: np.ndarray) -> np.ndarray:
    """``|T - I|`` entry by entry for a stack of 2 x 2 matrices, (n, 4)."""
    t = np.asarray(t)
    return np.abs(t - np.eye(t.shape[-1])).reshape(len(t), -1)


def _trend(factors: np.ndarray, err: np.ndarray) -> tuple[str, bool, float, float]:
    """Trend of ``err`` from the smallest to the largest factor.

    Returns the direction, whether it is monotone, and the factors between which 10%
    and 90% of the change happens (NaN when flat).
    """
    total = float(err[-1] - err[0])
    scale = max(float(np.max(np.abs(err))), 1e-300)
    if abs(total) < 1e-3 * scale:
        return "is flat", True, math.nan, math.nan
    sign = math.copysign(1.0, total)
    monotone = bool(np.all(sign * np.diff(err) >= -1e-12 * scale))
    frac = (err - err[0]) / total
    lo = float(factors[int(np.argmax(frac >= 0.1))])
    hi = float(factors[int(np.argmax(frac >= 0.9))])
    return ("decreases" if total < 0 else "increases"), monotone, lo, hi


def _range(r: tuple[float, float] | None) -> str:
    return "nowhere" if r is None else f"{r[0]:.3g} to {r[1]:.3g}"


# ------------------------------------------------------------------------ sections
@section("summary", "Claims checked", 5, deferred=True)
def _summary(ctx: ReportContext) -> SectionOutput:
    rows = [(i, c.claim, c.paper, c.ours, f"**{c.verdict}**")
            for i, c in enumerate(ctx.claims, 1)]
    text = ("Every claim of the paper that this report checks, with the paper's number "
            "and ours; the sections below give the details and the reasons for each "
            "difference.\n\n")
    return SectionOutput(text + table(["#", "claim", "paper", "ours", "verdict"], rows))


@section("setup", "What is computed, and the conventions chosen", 10)
def _setup(ctx: ReportContext) -> SectionOutput:
    robot = _robot(ctx)
    case, err = _nominal(ctx)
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
    ctx.claim("the full-order controller linearizes and decouples (T = I)", "T = I",
              f"max abs(T - I) = {sci(full.max_deviation)}", "holds")
    return SectionOutput("\n".join(text))


def _controller(setup: OpenLoopSetup) -> Controller:
    return make_controller(setup.controller, setup.robot, list(setup.tasks), **setup.options)


@section("nominal", "Nominal T beside Eq. (16)", 20)
def _nominal_section(ctx: ReportContext) -> SectionOutput:
    robot = _robot(ctx)
    case, err = _nominal(ctx)
    t = err.T
    diff = t - PAPER_T_ENDPOINT
    rows = [(name, fmt(p, 3), fmt(o), f"{d:+.4f}") for name, p, o, d in
            zip(_ENTRY, PAPER_T_ENDPOINT.ravel(), t.ravel(), diff.ravel(), strict=True)]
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
        e = _case(ctx, conv, rob).error()
        dist = float(np.abs(e.T - PAPER_T_ENDPOINT).max())
        sens.append((label, *_entries(e.T), pct(e.max_deviation), fmt(dist)))
        if best is None or dist < best[1]:
            best = (label, dist)
    ctx.results["sensitivity"] = sens
    whole = case.setup.error()
    full_rows = [(lbl, *[fmt(x) for x in row]) for lbl, row in zip(whole.labels, whole.T,
                                                                    strict=True)]
    worst_entry = _ENTRY[int(np.argmax(np.abs(diff).ravel()))]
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
        table(["reading", *_ENTRY, "max abs(T-I)", "max abs(T - Eq. 16)"], sens),
    ]
    ctx.claim("nominal T (Eq. 16)", matrix(PAPER_T_ENDPOINT, 3), matrix(t),
              f"differs by up to {fmt(abs(diff).max(), 3)}")
    ctx.claim("T within 1% of identity, little cross coupling (Eq. 16)",
              f"max abs(T-I) = {pct(np.abs(PAPER_T_ENDPOINT - np.eye(2)).max(), 1)}",
              f"{pct(err.max_deviation)}", "holds" if err.max_deviation < 0.01 else
              "does not hold")
    return SectionOutput("\n".join(text))


@section("body-sweep", "Fig. 1: T against body mass", 40)
def _body_sweep(ctx: ReportContext) -> SectionOutput:
    robot = _robot(ctx)
    case, err = _nominal(ctx)
    frame = case.frame
    full_res = _sweep_full(ctx, case.setup, "body", "body mass and inertia scaled together")
    res = full_res.select(frame)
    cross = _cross(full_res, frame)
    mass_only = _sweep(ctx, case.setup, "body-mass", frame, "body mass only")
    inertia_only = _sweep(ctx, case.setup, "body-inertia", frame, "body inertia only")
    cf_setup = OpenLoopSetup(case.setup.robot, case.setup.tasks, case.setup.q, case.setup.v,
                             method="closed-form")
    cf = _sweep(ctx, cf_setup, "body", frame)
    crosscheck = float(np.nanmax(np.abs(cf.T - res.T)))
    ctx.results["crosscheck_body_sweep"] = crosscheck
    ctx.results["body_sweep"] = res
    files = [full_res.to_csv(ctx.path("data/fig1_body_mass.csv")),
             mass_only.to_csv(ctx.path("data/fig1_body_mass_only.csv")),
             inertia_only.to_csv(ctx.path("data/fig1_body_inertia_only.csv"))]
    fig1 = plot_sweep(res, ctx.path("fig1_body_mass.png"),
                      title=f"Fig. 1: T of the {case.convention.arm} endpoint vs body mass "
                            "factor (ffct)",
                      xlabel="body mass (and inertia) factor", paper=PAPER_T_ENDPOINT,
                      paper_label="paper Eq. (16)",
                      compare=[("mass only", mass_only), ("inertia only", inertia_only)])
    dev = res.max_deviation
    fig1b = plot_curves(ctx.path("fig1_deviation.png"), res.factors,
                        {"mass and inertia": dev, "mass only": mass_only.max_deviation,
                         "inertia only": inertia_only.max_deviation},
                        xlabel="body factor", ylabel="max |T - I|", logy=True,
                        title="Largest deviation of T from the identity",
                        hlines={"3%": 0.03, "1%": 0.01})
    files += [fig1, fig1b]
    within3, within1 = res.within(0.03), res.within(0.01)
    lo, hi = res.factors[0], res.factors[-1]
    off = np.maximum(np.abs(res.T[:, 0, 1]), np.abs(res.T[:, 1, 0]))
    if within3 is not None:
        mask = (res.factors >= within3[0]) & (res.factors <= within3[1])
        off3 = float(off[mask].max())
    else:
        off3 = math.nan
    # T depends on mass ratios only: body factor k equals arm factor 1/k
    ks = (1e-2, 1e2)
    inv = max(float(np.abs(case.setup.error(robot.with_scaled_masses(body=k)).block(frame).T
                           - case.setup.error(robot.with_scaled_masses(arms=1.0 / k))
                           .block(frame).T).max()) for k in ks)
    body_kg = robot.body_mass
    text = [
        figure(ctx, fig1, "Fig. 1 (ours): each entry of the moved arm's T against the body "
               "mass and inertia factor; dashed: mass only and inertia only; circle: "
               "nominal; star: the paper's Eq. (16)"),
        "",
        f"{len(res)} log-spaced factors from {lo:g} to {hi:g} (body {body_kg * lo:.3g} kg to "
        f"{body_kg * hi:.3g} kg). At {lo:g}: T = {matrix(res.T[0])}, max |T - I| = "
        f"{pct(dev[0])}; at the nominal point {matrix(res.T[res.nominal_point()])}; at "
        f"{hi:g}: T = {matrix(res.T[-1], 6)}, max |T - I| = {sci(dev[-1])}: T tends to the "
        "identity as the body mass grows. The closed form and the forward-dynamics "
        f"computation agree to {sci(crosscheck)} over the sweep. The held endpoint's "
        "acceleration per unit commanded acceleration of the moved one (the cross-arm "
        f"block of the full T) goes from {pct(cross[0])} at {lo:g} through "
        f"{pct(cross[res.nominal_point()])} at the nominal point to {sci(cross[-1])}.",
        "",
        figure(ctx, fig1b, "max |T - I| against the body factor, for the three ways of "
               "scaling the body"),
        "",
        "**\"The matrix T deviates from unity by no more than 3% with very little cross "
        "coupling for a very wide range of base masses.\"** "
        + (f"Holds for body factors from {_range(within3)} (body mass from "
           f"{body_kg * within3[0]:.3g} kg up), {math.log10(within3[1] / within3[0]):.1f} of "
           f"the {math.log10(hi / lo):.0f} decades swept, with off-diagonals at most "
           f"{pct(off3)} there; it fails for lighter bodies, up to {pct(dev.max())} at "
           f"factor {res.factors[int(np.nanargmax(dev))]:.3g}."
           if within3 is not None else "Does not hold at the nominal point.")
        + f" Within 1%: factors {_range(within1)}.",
        "",
        f"Scaling only the mass or only the inertia: max |T - I| at factor {lo:g} is "
        f"{pct(mass_only.max_deviation[0])} (mass only) and "
        f"{pct(inertia_only.max_deviation[0])} (inertia only), against {pct(dev[0])} for "
        "both; the 3% range is "
        f"{_range(mass_only.within(0.03))} and {_range(inertia_only.within(0.03))}.",
        "",
        "**Direction of the axis.** The paper describes its factor 1e-3 as \"an extremely "
        "massive\" body and 1e3 as one with \"practically no mass\", the reverse of a factor "
        "on the body mass. T depends only on mass ratios (scaling every mass leaves it "
        "unchanged), so a body factor k is an arm factor 1/k (checked: "
        f"{sci(inv)} apart at k = 0.01 and 100); if the paper's factor multiplies the arms, "
        "its Fig. 1 is ours mirrored about the nominal line. The CSV tables are in "
        "`data/`.",
    ]
    ok = within3 is not None
    ctx.claim("T within 3% over a very wide range of body masses (Fig. 1)", "<= 3%",
              f"<= 3% for body factors {_range(within3)}; {pct(dev.max())} at the lightest",
              "holds in part" if ok and (within3[0] > lo or within3[1] < hi) else
              "holds" if ok else "does not hold")
    ctx.claim("T tends to the identity as the body grows heavy", "T -> I",
              f"max abs(T-I) = {sci(dev[-1])} at factor {hi:g}",
              "holds" if dev[-1] < 1e-4 else "does not hold")
    return SectionOutput("\n".join(text), tuple(files))


@section("payload-sweep", "Fig. 2: T against payload mass", 50)
def _payload_sweep(ctx: ReportContext) -> SectionOutput:
    robot = _robot(ctx)
    base_case, _ = _nominal(ctx)
    conv = base_case.convention.with_(payload="tip")
    case = _case(ctx, conv)
    frame = case.frame
    full_res = _sweep_full(ctx, case.setup, "payload", conv.describe())
    res = full_res.select(frame)
    cross = _cross(full_res, frame)
    models = {"point mass at the moved tip (nominal)": res}
    for label, c, rob in (
            ("split over both tips", conv.with_(payload="split"), None),
            (f"disc, radius {conv.payload_radius * 100:g} cm", conv.with_(payload="disc"), None),
            ("point mass, arm masses x 1e-3", conv, robot.with_scaled_masses(arms=1e-3))):
        models[label] = _sweep(ctx, _case(ctx, c, rob).setup, "payload", frame, label)
    files = [full_res.to_csv(ctx.path("data/fig2_payload_0.csv"))]
    files += [m.to_csv(ctx.path(f"data/fig2_payload_{i}.csv"))
              for i, m in enumerate(models.values()) if i]
    no_payload = _nominal(ctx)[1]
    fig2 = plot_sweep(res, ctx.path("fig2_payload_mass.png"),
                      title=f"Fig. 2: T of the {conv.arm} endpoint vs payload mass factor "
                            f"(nominal {conv.payload_mass:g} kg point mass, ffct)",
                      xlabel="payload mass factor",
                      compare=[("split over both tips", models["split over both tips"])])
    fig2b = plot_curves(ctx.path("fig2_payload_models.png"), res.factors,
                        {k: v.max_deviation for k, v in models.items()},
                        xlabel="payload mass factor", ylabel="max |T - I|", logy=True,
                        title="Largest deviation of T from the identity, by payload model")
    fig2c = plot_curves(ctx.path("fig2_held_endpoint.png"), res.factors,
                        {"moved endpoint: max |T - I| (the paper's T)": res.max_deviation,
                         "held endpoint: max response to the moved one's a_des": cross},
                        xlabel="payload mass factor", ylabel="|T| entries", logy=True,
                        title="The 2 x 2 T and the cross-arm block of the full T")
    files += [fig2, fig2b, fig2c]
    dev = res.max_deviation
    err = _err(res.T)
    trends = [(name, *_trend(res.factors, err[:, i])) for i, name in enumerate(_ENTRY)]
    fro = np.sqrt((err ** 2).sum(axis=1))
    trend_max = _trend(res.factors, dev)
    trend_fro = _trend(res.factors, fro)
    rows = [(name, fmt(err[0, i]), fmt(err[-1, i]), d + ("" if mono else " (not monotone)"),
             "-" if math.isnan(a) else f"{a:.3g} to {b:.3g}")
            for i, (name, d, mono, a, b) in enumerate(trends)]
    rows.append(("max entry", fmt(dev[0]), fmt(dev[-1]), trend_max[0], "-" if math.isnan(
        trend_max[2]) else f"{trend_max[2]:.3g} to {trend_max[3]:.3g}"))
    rows.append(("norm of T - I", fmt(fro[0]), fmt(fro[-1]), trend_fro[0], "-" if math.isnan(
        trend_fro[2]) else f"{trend_fro[2]:.3g} to {trend_fro[3]:.3g}"))
    decreasing = [n for n, d, *_ in trends if d == "decreases"]
    increasing = [n for n, d, *_ in trends if d == "increases"]
    light = models["point mass, arm masses x 1e-3"].max_deviation
    disc = models[f"disc, radius {conv.payload_radius * 100:g} cm"].max_deviation
    holds_pct = bool(np.nanmax(dev) < 0.01)
    lo, hi = res.factors[0], res.factors[-1]
    verdict = ("holds" if trend_max[0] == "decreases" and trend_fro[0] == "decreases"
               else "holds in part" if decreasing else "does not hold")
    band = ("-" if math.isnan(trend_fro[2]) else
            f"between factors {trend_fro[2]:.3g} and {trend_fro[3]:.3g}")
    text = [
        figure(ctx, fig2, f"Fig. 2 (ours): each entry of T against the payload factor "
               f"(1 = {conv.payload_mass:g} kg point mass at the moved endpoint); dashed: "
               "the same mass split over both endpoints"),
        "",
        f"Payload {conv.payload_mass * lo:.3g} kg to {conv.payload_mass * hi:.3g} kg. At "
        f"{lo:g}, T = {matrix(res.T[0])} (the no-payload value is "
        f"{matrix(no_payload.T)}); nominal {matrix(res.T[res.nominal_point()])}; at {hi:g}, "
        f"T = {matrix(res.T[-1])}.",
        "",
        f"**\"The matrix T deviates from unity by less than a percent.\"** "
        f"{'Holds' if holds_pct else 'Does not hold'} over the whole range: max |T - I| "
        f"is at most {pct(np.nanmax(dev))}.",
        "",
        "**\"As the mass of the payload increases, the errors due to neglecting robot body "
        f"accelerations decrease.\"** Verdict: {verdict}. The error |T - I| of each entry "
        "at the lightest and the heaviest payload, and the factors between which 10% and "
        "90% of its change happens:",
        "",
        table(["entry", f"at {lo:g}", f"at {hi:g}", "trend", "10%-90% of the change, factors"],
              rows),
        "",
        f"The errors of {', '.join(decreasing) or 'no entry'} decrease"
        + (f" and those of {', '.join(increasing)} increase" if increasing else "")
        + f"; the largest entry {trend_max[0]} ({pct(dev[0])} to {pct(dev[-1])}) and the "
        f"norm of T - I changes by {pct(fro[-1] / fro[0] - 1, 1)}, all {band}; T is "
        "constant beyond. Why the payload barely matters: a massless arm transmits the "
        "controller's force to a point payload exactly, so T = I for any point payload, "
        "whatever the body does; the error comes from the arms' own inertia meeting the "
        "body's unmodelled acceleration, and it scales with the arm-to-body mass ratio at "
        "both ends of the range. Checked: with the arm masses scaled by 1e-3, max |T - I| "
        f"stays between {sci(np.nanmin(light))} and {sci(np.nanmax(light))} over the whole "
        f"payload range, {np.nanmax(dev) / np.nanmax(light):.0f} times smaller. The paper's "
        "explanation (\"the interaction of two effectively point masses, the base and the "
        "payload\") thus predicts T close to I, not a decrease. A payload with rotational "
        "inertia (a disc on a wristless arm, which the forearm must turn) makes the error "
        f"grow instead, to {pct(disc[-1])} at the heaviest.",
        "",
        figure(ctx, fig2b, "max |T - I| against the payload factor for four payload "
               "models"),
        "",
        "**The held endpoint.** The paper's T is the moved arm's 2 x 2 block. With both "
        "endpoints tasked (the other one held at a_des = 0), the full T also has a "
        "cross-arm block: how the held endpoint accelerates per unit acceleration "
        "commanded to the moved one. Pushing the payload shoves the body, which the "
        "controller takes as fixed, and the held endpoint goes with it: that block "
        f"grows with the payload (in proportion to it beyond the nominal mass), from "
        f"{pct(cross[0])} at {lo:g} through {pct(cross[res.nominal_point()])} at the "
        f"nominal {conv.payload_mass:g} kg to {fmt(cross[-1], 1)} m/s^2 per m/s^2 at "
        f"{hi:g}. For the held endpoint the error increases with the payload mass.",
        "",
        figure(ctx, fig2c, "The moved endpoint's T against the held endpoint's response"),
    ]
    ctx.claim("T within 1% over the payload range (Fig. 2)", "< 1%",
              f"at most {pct(np.nanmax(dev))}", "holds" if holds_pct else "does not hold")
    ctx.claim("errors decrease as payload mass increases (Fig. 2)", "decrease",
              f"{', '.join(decreasing) or 'none'} decrease; max abs(T-I) {trend_max[0]} "
              f"({pct(dev[0])} to {pct(dev[-1])}), norm {pct(fro[-1] / fro[0] - 1, 1)}",
              verdict)
    return SectionOutput("\n".join(text), tuple(files))


@section("configurations", "T over arm configurations", 55)
def _configurations(ctx: ReportContext) -> SectionOutput:
    robot = _robot(ctx)
    case, err = _nominal(ctx)
    step = ctx.grid_step
    shoulders = np.arange(-180.0, 180.0 + 1e-9, step)
    elbows = np.arange(-180.0 + step, 180.0 - step + 1e-9, step)
    # the paper's angles (outward shoulder, inward elbow) in Pinocchio's signs
    qs, labels = configuration_grid(
        robot, {"right_shoulder": -shoulders, "right_elbow": elbows},
        mirror={"left_shoulder": "right_shoulder", "left_elbow": "right_elbow"})
    res = mass_sweep(case.setup, "configuration", configurations=qs, config_labels=labels,
                     executor=ctx.executor).select(case.frame)
    dev = res.max_deviation.reshape(len(shoulders), len(elbows))
    dist = np.abs(res.T - PAPER_T_ENDPOINT[None]).reshape(len(res), -1).max(axis=1)
    k = int(np.nanargmin(dist))
    sh_best, el_best = shoulders[k // len(elbows)], elbows[k % len(elbows)]
    files = [res.to_csv(ctx.path("data/configuration_grid.csv"))]
    fig = plot_map(ctx.path("fig_configurations.png"), np.log10(dev.T), shoulders, elbows,
                   xlabel="shoulder angle [deg] (outward +)",
                   ylabel="elbow angle [deg] (toward the midline +)",
                   title="log10 max |T - I| at nominal masses, both arms mirrored",
                   colorbar="log10 max |T - I|",
                   marker=(case.convention.shoulder_deg, case.convention.elbow_deg))
    files.append(fig)
    finite = dev[np.isfinite(dev)]
    singular = int(np.sum(~np.isfinite(dev)))
    text = [
        figure(ctx, fig, f"max |T - I| over a {step:g} deg grid of the moved arm's angles "
               "(other arm mirrored, nominal masses); star: the paper's configuration"),
        "",
        f"Over {finite.size} non-singular grid points ({singular} singular: straight or "
        f"folded elbow), max |T - I| ranges from {pct(finite.min())} to {pct(finite.max())} "
        f"(median {pct(np.median(finite))}); the paper's 45/90 deg configuration gives "
        f"{pct(err.max_deviation)}. The grid point closest to Eq. (16) is shoulder "
        f"{sh_best:+g} deg, elbow {el_best:+g} deg, with T = {matrix(res.T[k])}, "
        f"{fmt(dist[k])} from Eq. (16) in its worst entry: no configuration reproduces all "
        "four entries, so the arm pose does not explain the difference from the paper.",
    ]
    return SectionOutput("\n".join(text), tuple(files))


@section("closed-loop", "Closed-loop predictions, Eqs. (18)-(20)", 60)
def _closed_loop(ctx: ReportContext) -> SectionOutput:
    robot = _robot(ctx)
    case, err = _nominal(ctx)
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
    text = [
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
    ctx.claim("loop gain 1.004 equals a 0.4% mass error (Eqs. 18-19)", "0.4%",
              f"T = {matrix(full.T)} for a {pct(eps, 1)} model mass error",
              "holds" if abs(full.T[0, 0] - (1 + eps)) < 1e-9 else "does not hold")
    ctx.claim("cross coupling approximately 0.008 (Eq. 20)", fmt(kx_paper, 3), fmt(kx_ours),
              "differs (same order)" if kx_ours < 0.01 else "differs")
    ctx.claim("only small changes to bandwidth and damping (Eqs. 18-19)",
              f"omega {fmt(paper.omega_new.max(), 2)} rad/s, zeta {fmt(paper.zeta_new.max(), 3)}",
              f"omega {fmt(ours.omega_new.min(), 3)}-{fmt(ours.omega_new.max(), 3)} rad/s, "
              f"zeta {fmt(ours.zeta_new.min(), 4)}-{fmt(ours.zeta_new.max(), 4)}",
              "holds" if np.abs(ours.loop_gain - 1).max() < 0.01 else "does not hold")
    return SectionOutput("\n".join(text))


@section("monte-carlo", "Simplification error against a 1% mass uncertainty", 65)
def _monte_carlo(ctx: ReportContext) -> SectionOutput:
    case, _ = _nominal(ctx)
    spread_deg, sigma = 20.0, 0.01
    mc = monte_carlo(case.setup, ctx.samples, spread=math.radians(spread_deg),
                     mass_sigma=sigma, seed=0, executor=ctx.executor).select(case.frame)
    ok = mc.valid
    simp, mass, both = (mc.simplification_error[ok], mc.mass_error_error[ok],
                        mc.both_error[ok])
    frac = mc.fraction_simplification_smaller
    fig = plot_histogram(ctx.path("fig_monte_carlo.png"),
                         {"simplified, exact masses": simp,
                          f"full order, {pct(sigma, 0)} mass errors": mass,
                          "simplified with the mass errors": both},
                         xlabel="max |T - I|",
                         title=f"{int(ok.sum())} random configurations and model mass errors")

    def q(x: np.ndarray, p: float) -> str:
        return pct(float(np.quantile(x, p)), 3)

    rows = [(label, q(x, 0.5), q(x, 0.95), pct(float(x.max()), 3))
            for label, x in (("simplified controller, exact masses", simp),
                             (f"full-order controller, masses off by {pct(sigma, 0)} "
                              "(1 sigma, per link)", mass),
                             ("simplified controller with those mass errors", both))]
    text = [
        "The abstract: \"The error introduced is less than that typically due to "
        "uncertainties in mass distribution (1%).\" We draw "
        f"{len(mc)} states: the paper's configuration plus {spread_deg:g} deg (1 sigma) on "
        f"every joint, and a controller model whose every link mass and inertia is off by "
        f"a normal {pct(sigma, 0)} (1 sigma); the plant is the nominal robot "
        "(`ffct.analysis.monte_carlo`).",
        "",
        table(["open-loop error of the moved arm", "median", "95th percentile", "max"], rows),
        "",
        f"The simplification's error is the smaller one in {pct(frac, 0)} of the samples.",
        "",
        figure(ctx, fig, "Distribution of max |T - I| over the samples"),
    ]
    verdict = ("holds" if frac >= 0.9 else f"holds in {pct(frac, 0)} of samples" if frac >= 0.5
               else "does not hold")
    ctx.claim("simplification error smaller than a 1% mass uncertainty's (abstract)",
              "smaller", f"smaller in {pct(frac, 0)} of {int(ok.sum())} random samples "
              f"(medians {q(simp, 0.5)} vs {q(mass, 0.5)})", verdict)
    return SectionOutput("\n".join(text), (fig,))


@section("velocity-ablation", "Velocity ablation: f_NL with and without body velocity", 70)
def _velocity(ctx: ReportContext) -> SectionOutput:
    robot = _robot(ctx)
    case, err = _nominal(ctx)
    rates = (0.1, 0.3, 1.0)
    rows = []
    values = {}
    for w in rates:
        v = np.zeros(robot.nv)
        v[2] = w  # body angular rate [rad/s], arms at rest relative to the body
        keep = _case(ctx, case.convention, v=v).error()
        drop = _case(ctx, case.convention, v=v, controller="no-body-velocity").error()
        values[w] = (keep, drop)
        rows.append((f"{w:g}", sci(np.linalg.norm(keep.f_nl)), sci(np.linalg.norm(drop.f_nl)),
                     f"{np.linalg.norm(drop.f_nl) / max(np.linalg.norm(keep.f_nl), 1e-300):.0f}"))
    w0 = 0.3
    v = np.zeros(robot.nv)
    v[2] = w0
    keep_case = _case(ctx, case.convention, v=v)
    drop_case = _case(ctx, case.convention, v=v, controller="no-body-velocity")
    keep_sweep = _sweep(ctx, keep_case.setup, "body", case.frame)
    drop_sweep = _sweep(ctx, drop_case.setup, "body", case.frame)
    nk = np.linalg.norm(keep_sweep.f_nl, axis=1)
    nd = np.linalg.norm(drop_sweep.f_nl, axis=1)
    t_diff = float(np.abs(values[w0][0].T - values[w0][1].T).max())
    fig = plot_curves(ctx.path("fig_velocity_ablation.png"), keep_sweep.factors,
                      {"body velocity kept (simplified)": nk,
                       "body velocity neglected (ablation)": nd},
                      xlabel="body mass (and inertia) factor", ylabel="|f_NL| [m/s^2]",
                      logy=True, title=f"f_NL of the moved endpoint, body turning at {w0:g} "
                                       "rad/s")
    cost = opcount.velocity_term_cost()
    text = [
        "The robot at the paper's configuration, its body turning at a rate w with the "
        "arms at rest relative to it; f_NL of the moved endpoint (Eq. 14) for the "
        "simplified controller (body velocity kept in the drift and RNEA, Eq. 11) and for "
        "the ablation that drops it (`VelocityNeglectingController`). T is the same for "
        f"both (it does not depend on velocity: {sci(t_diff)} apart).",
        "",
        table(["w [rad/s]", "abs(f_NL), kept [m/s^2]", "abs(f_NL), neglected [m/s^2]",
               "ratio"], rows),
        "",
        figure(ctx, fig, f"abs(f_NL) against the body factor at w = {w0:g} rad/s"),
        "",
        "**\"Components of f_NL are zero if the robot body's angular velocity is accounted "
        "for.\"** Holds in the limit the paper's argument assumes: with body velocity kept, "
        f"f_NL vanishes as the body grows heavy ({sci(nk[0])} m/s^2 at factor "
        f"{keep_sweep.factors[0]:g}, {sci(nk[-1])} at {keep_sweep.factors[-1]:g}) and is "
        f"{sci(np.linalg.norm(values[w0][0].f_nl))} m/s^2 at the nominal masses (the body's "
        "reaction to the arms' centripetal forces, an acceleration the model neglects); "
        "without it, f_NL stays near "
        f"{sci(nd[-1])} m/s^2 however heavy the body (the endpoint's unmodelled centripetal "
        "acceleration). Keeping the body velocity costs "
        f"{cost.delta.total} operations out of {cost.with_velocity.ops.total} in our planar "
        "kinematics and inverse dynamics (the paper: 47 of 265; see the operation counts).",
    ]
    ratio = float(np.linalg.norm(values[w0][1].f_nl) / np.linalg.norm(values[w0][0].f_nl))
    ctx.claim("body velocity terms vital: f_NL ~ 0 only if kept", "f_NL = 0 when kept",
              f"at w = {w0:g} rad/s: {sci(np.linalg.norm(values[w0][0].f_nl))} kept vs "
              f"{sci(np.linalg.norm(values[w0][1].f_nl))} neglected ({ratio:.0f}x)",
              "holds" if ratio > 10 else "holds in part")
    return SectionOutput("\n".join(text), (fig,))


@section("operation-counts", "Operation counts", 90)
def _opcounts(ctx: ReportContext) -> SectionOutput:
    rows = opcount.paper_comparison()
    tab = [(r.case, r.n, r.paper_convention, "-" if r.paper is None else r.paper,
            "-" if r.matches is None else ("yes" if r.matches else "**no**"),
            f"{r.ops.mul}/{r.ops.div}/{r.ops.add}/{r.ops.sub}") for r in rows]
    n20 = opcount.paper_solve_count(20)
    matching = opcount.conventions_matching(6132)
    costs = {f: opcount.velocity_term_cost(formulation=f) for f in ("inertial", "body")}
    vrows = [(f, c.with_velocity.ops.total, c.without_velocity.ops.total, c.delta.total,
              opcount.paper_convention(c.delta), pct(c.delta.total / c.with_velocity.ops.total, 0))
             for f, c in costs.items()]
    vrows.append(("paper (its own algorithm)", 265, "-", 47, "-", pct(47 / 265, 0)))
    text = [
        "Counted, not quoted: instrumented solvers count every multiply, divide, add and "
        "subtract while they solve (`ffct.analysis.opcount`). The paper's counts are twice "
        "the multiplications and divisions of Gaussian elimination with back substitution, "
        "`2 (n^3/3 + n^2 - n/3)`.",
        "",
        table(["case", "n", "ours (paper's convention)", "paper", "match",
               "exact mul/div/add/sub"], tab),
        "",
        f"**6132 is not reproducible.** The convention that gives 322, 1794 and 644 exactly "
        f"gives {n20} at n = 20; "
        + ("no" if not matching else "only " + ", ".join(r.convention for r in matching))
        + f" counting convention of the {len(opcount.convention_table((20,)))} tabulated "
        "(elimination, LU, Gauss-Jordan, inverse-multiply, Cholesky, with and without "
        "reciprocal pivots) gives 6132 at any n from 1 to 60, so it is most likely an "
        "arithmetic slip in the paper. The simplified solve is 644 either way: a "
        f"{n20 / 644:.1f}x (paper: {6132 / 644:.1f}x) saving.",
        "",
        "**Body angular velocity terms (47 of 265).** Our planar recursive forward kinematics "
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
            ctx.claim(f"operations: {r.case}", str(r.paper), str(r.paper_convention),
                      "matches" if r.matches else "differs (most likely a slip in the paper)")
    inertial = costs["inertial"]
    ctx.claim("body velocity terms: 47 extra of 265 operations", "47 / 265",
              f"{inertial.delta.total} / {inertial.with_velocity.ops.total} (our algorithm)",
              "holds in substance (small share)")
    return SectionOutput("\n".join(text))


@section("reproducibility", "How this report was made", 99)
def _reproducibility(ctx: ReportContext) -> SectionOutput:
    from ffct import __version__
    from ffct.bench import machine_info

    info = machine_info()
    seconds = dict(ctx.results.get("seconds", {}))  # type: ignore[arg-type]
    elapsed = time.perf_counter() - float(ctx.results.get("started", time.perf_counter()))
    rows = [(k, f"{v:.2f}") for k, v in seconds.items()]
    versions = ", ".join(f"{k} {v}" for k, v in info["versions"].items())  # type: ignore[union-attr]
    command = ctx.command or f"ffct reproduce --out {ctx.out}" + (" --fast" if ctx.fast else "")
    text = [
        f"`{command}` (ffct {__version__}), executor: {ctx.executor!r}; {ctx.points} points "
        "per sweep, "
        f"{ctx.grid_step:g} deg configuration grid, {ctx.samples} Monte-Carlo samples. "
        f"Machine: {info['cpu']}, {info['cores']} cores, {platform.system()}; {versions}.",
        "",
        f"Built in {elapsed:.1f} s (before this section). Seconds per section:",
        "",
        table(["section", "s"], rows),
    ]
    return SectionOutput("\n".join(text))


# ------------------------------------------------------------------------ slots
delegated_section(
    "cooperative", "Cooperative T beside Eq. (17)", 30, ("ffct.controllers.cooperative",),
    "The paper's Eq. (17) gives T = "
    f"{matrix(PAPER_T_COOPERATIVE)} for a {PAPER_COOPERATIVE_PAYLOAD:g} kg object held by "
    "both arms; ours will come from `ffct.controllers.cooperative` (the closed-chain "
    "controllers and plant), which is not part of this installation yet.")

delegated_section(
    "simulation", "Closed-loop simulation (Figs. 5-10)", 80, ("ffct.simulation.scenarios",),
    "The closed-loop simulations of the paper's two experiments (Figs. 5-10: tracking "
    "errors of the full-order and simplified controllers side by side, with metrics) will "
    "come from `ffct.simulation.scenarios`, which is not part of this installation yet.")

delegated_section(
    "benchmarks", "Benchmark timings", 95, ("ffct.bench",),
    "Benchmark timings will come from `ffct bench --out DIR`, read back with `ffct reproduce "
    "--bench-results DIR`.")
