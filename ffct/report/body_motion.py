"""The body's motion in the simplified model: f_NL against drift speed and tumbling rate.

The simplified controller fixes the body block of ``qdd`` at an assumed body
acceleration (``body_motion=``, :mod:`ffct.controllers.body_motion`). Pinocchio's
``qdd_b`` is the derivative of the body twist in body axes, so "zero body
acceleration" has three readings, and they differ once the body drifts or tumbles:
``"zero"`` (the paper's Eq. 9, no inertial acceleration of the body frame),
``"free-drift"`` (the body's own torque-free motion) and ``"constant-twist"``
(``qdd_b = 0``). This section measures ``f_NL`` (Eq. 14, the endpoint acceleration
at ``a_des = 0`` on the plant) for each, on the paper's planar robot and on the
dual-arm bus (whose centre of mass is off its body origin), at the nominal masses
and with the body 1e6 times heavier (the limit the paper's argument assumes).

The numbers are in ``data/body_motion.csv`` (one row per robot, sweep, body factor,
abscissa and choice); :func:`study` computes them.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffct.analysis.open_loop import open_loop_error
from ffct.analysis.plots import plot_curves
from ffct.catalog import load, ready_configuration
from ffct.controllers import SimplifiedController, VelocityNeglectingController
from ffct.executor import Progress
from ffct.progress import counter
from ffct.report import verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import figure, sci, table
from ffct.robot import Robot
from ffct.simulation.plant import FreeFloatingPlant
from ffct.tasks import endpoint_tasks

__all__ = ["CHOICES", "ROBOTS", "Point", "body_twist", "build", "f_nl_norm", "study", "value",
           "write_csv"]

#: The robots: the paper's planar one and the 3D bus with two 7-DoF arms.
ROBOTS = ("planar-two-arm", "spacecraft-dual-7dof")
#: What is compared: the three body motions and, for reference, the velocity ablation.
CHOICES = ("zero", "free-drift", "constant-twist", "no-body-velocity")
#: Body spin during the drift sweep [rad/s] (about body z).
SPIN = 0.3
#: Largest drift speed of the body's centre of mass [m/s] (along body x, perpendicular
#: to the spin) and largest tumbling rate [rad/s].
MAX_DRIFT, MAX_RATE = 0.5, 1.0
#: Tumbling axis of the 3D body (body axes; not a principal axis of the bus).
TUMBLE_AXIS = np.array([0.3, 0.4, 0.8]) / math.sqrt(0.89)
#: Body mass (and inertia) factors: nominal, and the heavy-body limit.
BODY_FACTORS = (1.0, 1e6)

_LABELS = {"zero": "zero inertial acceleration (Eq. 9, default)",
           "free-drift": "free drift (torque-free body)",
           "constant-twist": "constant body twist (ablation)",
           "no-body-velocity": "body velocity neglected (ablation)"}


@dataclass(frozen=True)
class Point:
    """One measured ``|f_NL|``.

    Attributes:
        robot: Catalog name.
        sweep: ``"drift"`` (speed of the centre of mass at spin :data:`SPIN`) or
            ``"tumble"`` (rate of turning, centre of mass at rest).
        body_factor: Body mass and inertia factor.
        x: The drift speed [m/s] or tumbling rate [rad/s].
        choice: One of :data:`CHOICES`.
        f_nl: ``|f_NL|``, 2-norm over every endpoint task row [m/s^2].
    """

    robot: str
    sweep: str
    body_factor: float
    x: float
    choice: str
    f_nl: float


def body_twist(robot: Robot, sweep: str, x: float) -> np.ndarray:
    """The body twist (body frame, Pinocchio's body block of v) of a sweep point.

    ``drift``: spinning at :data:`SPIN` about body z, the centre of mass moving at
    ``x`` [m/s] along body x. ``tumble``: turning at ``x`` [rad/s] about body z
    (planar) or :data:`TUMBLE_AXIS` (3D), the centre of mass at rest. The origin's
    velocity is the centre of mass's minus ``w x c``.
    """
    com = robot.body_com
    if sweep == "drift":
        omega, v_com = np.array([0.0, 0.0, SPIN]), np.array([x, 0.0, 0.0])
    else:
        omega = x * (np.array([0.0, 0.0, 1.0]) if robot.base == "planar" else TUMBLE_AXIS)
        v_com = np.zeros(3)
    v_origin = v_com - np.cross(omega, com)
    if robot.base == "planar":
        return np.r_[v_origin[:2], omega[2]]
    return np.r_[v_origin, omega]


def _controller(robot: Robot, choice: str) -> SimplifiedController:
    tasks = endpoint_tasks(robot)
    if choice == "no-body-velocity":
        return VelocityNeglectingController(robot, tasks)
    return SimplifiedController(robot, tasks, body_motion=choice)


def f_nl_norm(robot: Robot, choice: str, sweep: str, x: float) -> float:
    """``|f_NL|`` [m/s^2] at the ready pose, arms at rest relative to the body."""
    q = ready_configuration(robot)
    v = np.zeros(robot.nv)
    v[: robot.body_nv] = body_twist(robot, sweep, x)
    err = open_loop_error(_controller(robot, choice), FreeFloatingPlant(robot), q, v,
                          check_affine=False)
    return float(np.linalg.norm(err.f_nl))


def study(points: int = 11, robots: Sequence[str] = ROBOTS,
          progress: Progress | None = None) -> list[Point]:
    """Every point: robots x sweeps x body factors x abscissae x choices.

    Drift speeds ``0 .. MAX_DRIFT`` and tumbling rates ``MAX_RATE / points .. MAX_RATE``
    (``points`` each; a rate of zero is a body at rest, where all agree);
    ``progress(done, total)`` as points are computed.
    """
    out = []
    total = len(robots) * len(BODY_FACTORS) * 2 * points * len(CHOICES)
    sweeps = {"drift": np.linspace(0.0, MAX_DRIFT, points),
              "tumble": np.linspace(MAX_RATE / points, MAX_RATE, points)}
    for name in robots:
        nominal = load(name)
        for factor in BODY_FACTORS:
            robot = nominal if factor == 1.0 else nominal.with_scaled_masses(body=factor)
            for sweep, xs in sweeps.items():
                for x in xs:
                    for choice in CHOICES:
                        out.append(Point(name, sweep, factor, float(x), choice,
                                         f_nl_norm(robot, choice, sweep, float(x))))
                        if progress is not None:
                            progress(len(out), total)
    return out


def write_csv(points: Sequence[Point], path: Path) -> Path:
    """The points as CSV (header: robot, sweep, body_factor, x, choice, f_nl)."""
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["robot", "sweep", "body_factor", "x", "choice", "f_nl"])
        for p in points:
            w.writerow([p.robot, p.sweep, f"{p.body_factor:g}", f"{p.x:.6g}", p.choice,
                        f"{p.f_nl:.6e}"])
    return path


def _curve(points: Sequence[Point], robot: str, sweep: str, factor: float,
           choice: str) -> tuple[np.ndarray, np.ndarray]:
    sel = [p for p in points if (p.robot, p.sweep, p.body_factor, p.choice)
           == (robot, sweep, factor, choice)]
    return np.array([p.x for p in sel]), np.array([p.f_nl for p in sel])


def value(points: Sequence[Point], robot: str, sweep: str, factor: float, choice: str,
          x: float) -> float:
    """The ``|f_NL|`` of one point (the abscissa nearest ``x``)."""
    xs, ys = _curve(points, robot, sweep, factor, choice)
    return float(ys[int(np.argmin(np.abs(xs - x)))])


def build(ctx: ReportContext) -> SectionOutput:
    """f_NL for the three body motions, planar and 3D, nominal and heavy."""
    n = 6 if ctx.fast else 11
    with ctx.bar(len(ROBOTS) * len(BODY_FACTORS) * 2 * n * len(CHOICES), "f_NL points",
                 "point") as b:
        points = study(n, progress=counter(b))
    files = [write_csv(points, ctx.path("data/body_motion.csv"))]
    text = [
        "**The paper's claim.** \"Components of f_NL are zero if the robot body's angular "
        "velocity is accounted for\": the simplified controller neglects the body's "
        "acceleration but keeps its velocity in the drift terms and inverse dynamics "
        "(Eqs. 9-12), and f_NL vanishes as the body grows heavy. Which acceleration is "
        "neglected matters once the body moves: Pinocchio's body block of qdd is the "
        "derivative of the body twist in body axes, and a body that spins while its centre "
        "of mass drifts has a constant twist only in inertial axes. Three choices "
        "(`SimplifiedController(..., body_motion=...)`): **zero** (default, the paper's "
        "Eq. 9: no inertial acceleration of the body frame, qdd_b = [-w x v, 0]), "
        "**free-drift** (the body's own torque-free motion, qdd_b = -I^-1 (v x* I v) with "
        "its spatial inertia I about its origin) and **constant-twist** (qdd_b = 0, the "
        "earlier behaviour). Both robots at their ready pose, arms at rest relative to the "
        "body; |f_NL| is the 2-norm over every endpoint task row (`data/body_motion.csv`).",
        "",
    ]
    figs = []
    for sweep, xlabel, what in (
            ("drift", "drift speed of the body's centre of mass [m/s]",
             f"spinning at {SPIN:g} rad/s, its centre of mass drifting"),
            ("tumble", "tumbling rate [rad/s]", "turning, its centre of mass at rest")):
        for name in ROBOTS:
            curves = {}
            for choice in CHOICES:
                xs, ys = _curve(points, name, sweep, 1.0, choice)
                curves[_LABELS[choice]] = ys
            fig = plot_curves(ctx.path(f"fig_body_motion_{sweep}_{name}.png"), xs, curves,
                              xlabel=xlabel, ylabel="|f_NL| [m/s^2]", logx=False, logy=True,
                              nominal=None, title=f"{name}: body {what}")
            figs.append(fig)
            text += [figure(ctx, fig, f"{name}, nominal masses: |f_NL| against the {xlabel}"),
                     ""]
    rows = []
    for name in ROBOTS:
        for sweep, x, unit in (("drift", MAX_DRIFT, "m/s"), ("tumble", MAX_RATE, "rad/s")):
            for factor in BODY_FACTORS:
                rows.append((name, f"{sweep} {x:g} {unit}", f"{factor:g}",
                             *(sci(value(points, name, sweep, factor, c, x)) for c in CHOICES)))
    text += [table(["robot", "body motion", "body factor", "zero (Eq. 9)", "free drift",
                    "constant twist", "velocity neglected"], rows), ""]
    planar_zero = value(points, "planar-two-arm", "drift", 1e6, "zero", MAX_DRIFT)
    planar_twist = value(points, "planar-two-arm", "drift", 1e6, "constant-twist", MAX_DRIFT)
    bus_free = value(points, "spacecraft-dual-7dof", "tumble", 1e6, "free-drift", MAX_RATE)
    bus_zero = value(points, "spacecraft-dual-7dof", "tumble", 1e6, "zero", MAX_RATE)
    bus_nom = {c: value(points, "spacecraft-dual-7dof", "tumble", 1.0, c, MAX_RATE)
               for c in ("zero", "free-drift")}
    nom_rest = value(points, "planar-two-arm", "drift", 1.0, "constant-twist", 0.0)
    nom_twist = value(points, "planar-two-arm", "drift", 1.0, "constant-twist", MAX_DRIFT)
    nom_zero = value(points, "planar-two-arm", "drift", 1.0, "zero", MAX_DRIFT)
    nom_abl = value(points, "planar-two-arm", "drift", 1.0, "no-body-velocity", MAX_DRIFT)
    text += [
        "**What holds.** With the body x1e6 the claim holds for the paper's planar robot "
        f"with Eq. (9) read as zero inertial acceleration: |f_NL| {sci(planar_zero)} m/s^2 "
        f"drifting at {MAX_DRIFT:g} m/s while spinning at {SPIN:g} rad/s, against "
        f"{sci(planar_twist)} m/s^2 with a constant body twist, which does not shrink with "
        "the body's mass (a body drifting with a constant twist would move on a circle). At "
        f"the nominal masses the constant twist takes |f_NL| from {sci(nom_rest)} (centre "
        f"of mass at rest) to {sci(nom_twist)} m/s^2 at {MAX_DRIFT:g} m/s, worse than "
        f"neglecting body velocity altogether ({sci(nom_abl)}), while Eq. (9) stays at "
        f"{sci(nom_zero)}. In 3D, a body whose centre of mass is off its origin, or that "
        "tumbles about a non-principal axis, accelerates by its own dynamics (the origin "
        "circles the centre of mass; Euler's equations), which no mass makes small: tumbling "
        f"at {MAX_RATE:g} rad/s the bus x1e6 gives {sci(bus_zero)} m/s^2 with Eq. (9) and "
        f"{sci(bus_free)} with the free drift, the one choice exact in the heavy-body limit "
        "for any spin, drift and tumbling (its cost does not grow with the arms: one "
        "spatial cross product and a 6x6 product per step). At the bus's nominal masses "
        "no choice is exact: the arms (48 of 448 kg, with much of the rotational inertia) "
        "take part in the tumble, and the free drift of the body alone does no better than "
        f"Eq. (9) there ({sci(bus_nom['free-drift'])} against {sci(bus_nom['zero'])} m/s^2 "
        f"at {MAX_RATE:g} rad/s).",
    ]
    ctx.claim("f-nl-zero",
              verdicts.combine(
                  planar=verdicts.falls_with(
                      value(points, "planar-two-arm", "drift", 1.0, "zero", MAX_DRIFT),
                      planar_zero, BODY_FACTORS[-1], "planar |f_NL| with Eq. 9, drifting",
                      units=f"m/s^2: |f_NL|, drifting at {MAX_DRIFT:g} m/s; x: body mass "
                            "factor"),
                  bus=verdicts.falls_with(bus_nom["free-drift"], bus_free, BODY_FACTORS[-1],
                                          "bus |f_NL| with the free drift, tumbling",
                                          units=f"m/s^2: |f_NL|, tumbling at {MAX_RATE:g} "
                                                "rad/s; x: body mass factor")),
              part="heavy-body limit, drifting and tumbling body",
              paper="f_NL = 0 with body velocity kept",
              ours=f"body x1e6: planar, drift {MAX_DRIFT:g} m/s: {sci(planar_zero)} (Eq. 9) vs "
                   f"{sci(planar_twist)} (constant twist); bus tumbling: {sci(bus_free)} (free "
                   f"drift) vs {sci(bus_zero)} (Eq. 9)")
    return SectionOutput("\n".join(text), (*files, *figs))
