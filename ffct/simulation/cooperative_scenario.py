"""The ``cooperative`` scenario (Figs. 8-10): both hands move one object around a circle.

The grasped object's centre follows a circle in inertial space while its orientation
is held constant, with the cooperative controllers of
:mod:`ffct.controllers.cooperative` on the closed-chain plant of
:mod:`ffct.simulation.closed_chain` (the object rides on one hand, the loop is
closed at the other by Pinocchio's constraint dynamics with Baumgarte
stabilisation).

- ``planar-two-arm``: the paper's set-up (:func:`ffct.objects.paper_cooperative_system`:
  6.9 kg box between the endpoints, point grasps); task ``xytheta``; the object's
  centre circles counter-clockwise, radius 0.05 m, period 5 s, centre 0.05 m towards
  the body from its start.
- ``spacecraft-dual-7dof``: a 6.9 kg box (0.10 x 0.80 x 0.05 m) held rigidly by both
  tools at the ready pose; task ``pose``; circle of radius 0.05 m, period 5 s, in the
  vertical y-z plane in front of the bus.

Both spin up over 1 s from rest; PD Kp = 100, Kv = 22 at 60 Hz; 1 kHz physics.
"""

from __future__ import annotations

import math

import numpy as np

from ffct import catalog
from ffct.controllers.cooperative import (
    CooperativeFullOrderController,
    CooperativeSimplifiedController,
)
from ffct.errors import ConfigurationError
from ffct.feedback import Circle, TaskSpacePD, Tracker
from ffct.objects import CooperativeSystem, RigidObject, paper_cooperative_system
from ffct.simulation.closed_chain import ClosedChainPlant
from ffct.simulation.imperfections import Imperfections
from ffct.simulation.scenarios import (
    CIRCLE_PERIOD,
    CIRCLE_RAMP,
    Scenario,
    Setup,
    compare_model_errors,
    paper_experiment,
    register,
)
from ffct.simulation.simulator import Monitor

#: Radius of the object's circle [m].
OBJECT_CIRCLE_RADIUS = 0.05
#: Mass of the grasped object [kg] (the paper's cooperative payload).
OBJECT_MASS = 6.9

_CONTROLLERS = {"full": (CooperativeFullOrderController, {}),
                "full-structured": (CooperativeFullOrderController, {"method": "structured"}),
                "simplified": (CooperativeSimplifiedController, {})}


def cooperative_system(robot_name: str) -> CooperativeSystem:
    """The grasp of the cooperative scenario for a catalog robot.

    Raises:
        ConfigurationError: A robot the scenario is not defined for.
    """
    if robot_name == "planar-two-arm":
        return paper_cooperative_system()
    if robot_name == "spacecraft-dual-7dof":
        robot = catalog.load(robot_name)
        q = catalog.ready_configuration(robot)
        tips = robot.endpoint_positions(q)
        span = float(np.linalg.norm(tips["left"] - tips["right"]))
        return CooperativeSystem.grasping(robot, RigidObject.box(OBJECT_MASS, (0.10, span, 0.05)),
                                          q)
    raise ConfigurationError("robot", f"the cooperative scenario is defined for planar-two-arm "
                             f"and spacecraft-dual-7dof, not '{robot_name}'")


def _build(robot_name: str, controller_name: str, imp: Imperfections,
           pd: TaskSpacePD) -> Setup:
    if controller_name not in _CONTROLLERS:
        raise ConfigurationError("controller", f"the cooperative scenario runs "
                                 f"{', '.join(_CONTROLLERS)}, not '{controller_name}'")
    truth = cooperative_system(robot_name)
    model = truth
    if imp.mass_error:
        k = 1.0 + imp.mass_error
        model = truth.with_scaled_masses(body=k, arms=k, obj=k)
    cls, options = _CONTROLLERS[controller_name]
    controller = cls(model, **options)
    q0 = truth.q_grasp.copy()
    v0 = np.zeros(truth.nv)
    start = controller.task_state(q0, v0)[0]
    planar = truth.planar
    normal = (0.0, 0.0, 1.0) if planar else (1.0, 0.0, 0.0)
    probe = Circle(np.zeros(3), 1.0, 1.0, normal=normal)
    # planar: centre towards the body (-x), start at phase 0 (the circle's +u = +x side);
    # 3D: centre below the start (-z), start at the top
    towards = np.array([-1.0, 0.0, 0.0]) if planar else np.array([0.0, 0.0, -1.0])
    phase = math.atan2(-towards @ probe.w, -towards @ probe.u)
    circle = Circle(start.position + OBJECT_CIRCLE_RADIUS * towards, OBJECT_CIRCLE_RADIUS,
                    CIRCLE_PERIOD, normal=normal, phase=phase, ramp=CIRCLE_RAMP,
                    rotation=start.rotation)
    monitors = (Monitor("object (circle)", truth.object_frame, circle),)
    return Setup(ClosedChainPlant(truth), controller, Tracker(controller, [circle], pd),
                 monitors, q0, v0, settle=CIRCLE_RAMP + 1.0,
                 passive=tuple(int(i) for i in truth.passive_v))


register(Scenario("cooperative", "both hands move one grasped object around a circle, its "
                  "orientation held (Figs. 8-10)", ("planar-two-arm", "spacecraft-dual-7dof"),
                  _build))


def report_text(ctx: object, duration: float) -> tuple[list[str], list[object]]:
    """The cooperative rows of the report's simulation section (Figs. 8-10)."""
    from ffct.report import fmt, table

    robot = "planar-two-arm"
    ctx.log(f"  simulating the cooperative experiment ({duration:g} s runs)")  # type: ignore
    exp = paper_experiment("cooperative", robot, duration)
    cmp, noisy = exp.comparison, exp.noisy
    label = "object (circle)"
    files = exp.figures(ctx, "fig8_cooperative_snapshots.png", "fig9_cooperative_tracking.png",
                        "fig10_cooperative_errors.png")
    rows = []
    for name, run in exp.named.items():
        axes = run.metrics.position[label]
        theta = run.metrics.orientation[label]
        rows.append([name, *(fmt(1e3 * axes[a].max, 4) for a in "xy"),
                     *(fmt(1e3 * axes[a].peak_to_peak, 4) for a in "xy"),
                     fmt(math.degrees(theta.max), 4)])
    p2p = {c: [noisy[c].metrics.position[label][a].peak_to_peak for a in "xy"] for c in noisy}
    alike = max(abs(p2p["full"][i] - p2p["simplified"][i]) / max(p2p["full"][i], 1e-12)
                for i in range(2))
    paper_p2p = (0.004, 0.010)
    same_order = all(p / 3 < ours < 3 * p for p, ours in zip(paper_p2p, p2p["full"],
                                                              strict=True))
    verdict = ("holds" if alike < 0.05 and same_order else
               "holds in part (identical, other magnitude)" if alike < 0.05 else "differs")
    ctx.claim("cooperative: simplified indistinguishable from full-order, errors ~4 mm (x) "  # type: ignore
              "and ~10 mm (y) p-p from the vision sensor (Fig. 10)",
              "about 4 / 10 mm peak to peak, identical",
              f"p-p x {fmt(1e3 * p2p['full'][0], 3)} / {fmt(1e3 * p2p['simplified'][0], 3)} mm, "
              f"y {fmt(1e3 * p2p['full'][1], 3)} / {fmt(1e3 * p2p['simplified'][1], 3)} mm",
              verdict)
    ctx.claim("cooperative: simplification below a 1% mass error (abstract)",  # type: ignore
              "less than 1% mass uncertainty",
              f"{fmt(1e3 * cmp.simplification_effect, 4)} mm vs "
              f"{fmt(1e3 * cmp.mass_error_effect, 4)} mm",
              "holds" if cmp.holds else "does not hold")
    text = [
        f"The cooperative experiment (Figs. 8-10): both endpoints hold the {OBJECT_MASS:g} kg "
        f"object (point grasps, the conventions of the cooperative section); its centre "
        f"follows a circle of radius {OBJECT_CIRCLE_RADIUS:g} m and period "
        f"{CIRCLE_PERIOD:g} s, its orientation held; the plant closes the chain with "
        "Pinocchio's constraint dynamics. Errors of the object after "
        f"{fmt(cmp.runs['full'].metrics.settle, 2)} s [mm, and deg for the orientation]:",
        "",
        table(["run", "max x", "max y", "p-p x", "p-p y", "max angle"], rows),
        "",
        f"- Neglecting body acceleration moves the object's error trajectory by at most "
        f"{fmt(1e3 * cmp.simplification_effect, 4)} mm, a 1% mass error by "
        f"{fmt(1e3 * cmp.mass_error_effect, 4)} mm "
        f"({'holds' if cmp.holds else 'does not hold'}).",
        f"- With the sensing grid and springs, the full-order and simplified controllers' "
        f"peak-to-peak errors differ by {fmt(100 * alike, 2)}% at most: x "
        f"{fmt(1e3 * p2p['full'][0], 3)} mm and y {fmt(1e3 * p2p['full'][1], 3)} mm, against the "
        "paper's about 4 mm and 10 mm, \"an artifact of the vision sensor that has "
        "different resolutions in the x and y directions\". How often the sensed body "
        "position crosses a grid line (the grid's origin is drawn at random, a camera not "
        "aligned with the start) sets the size of these jumps.",
        "- Figures: `fig8_cooperative_snapshots.png`, `fig9_cooperative_tracking.png`, "
        "`fig10_cooperative_errors.png`.",
    ]
    if not ctx.fast:  # type: ignore[attr-defined]
        dual = compare_model_errors("cooperative", "spacecraft-dual-7dof", duration)
        text.append(
            "- 3D analogue, `spacecraft-dual-7dof` holding a 6.9 kg box rigidly with both "
            f"tools (6D object task and closure): full-order {fmt(1e3 * dual.full_error, 4)} "
            f"mm, simplified {fmt(1e3 * dual.simplified_error, 4)} mm; simplification effect "
            f"{fmt(1e3 * dual.simplification_effect, 4)} mm against "
            f"{fmt(1e3 * dual.mass_error_effect, 4)} mm for a 1% mass error "
            f"({'holds' if dual.holds else 'does not hold'}).")
        ctx.claim("cooperative: simplification below a 1% mass error, 3D two-arm robot "  # type: ignore
                  "(our extension)", "(not in the paper)",
                  f"{fmt(1e3 * dual.simplification_effect, 4)} mm vs "
                  f"{fmt(1e3 * dual.mass_error_effect, 4)} mm",
                  "holds" if dual.holds else "does not hold")
    return text, files
