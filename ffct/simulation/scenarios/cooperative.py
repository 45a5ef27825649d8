"""The ``cooperative`` scenario (Figs. 8-10): both hands move one object around a circle.

The grasped object's centre follows a circle in inertial space while its orientation
is held constant, with the cooperative controllers of
:mod:`ffct.controllers.cooperative` on the closed-chain plant of
:mod:`ffct.simulation.closed_chain` (the object rides on one hand, the loop is
closed at the other by Pinocchio's constraint dynamics with Baumgarte
stabilisation).

- ``planar-two-arm``: the paper's set-up
  (:func:`~ffct.simulation.scenarios.paper.paper_cooperative_system`: 6.9 kg box
  between the endpoints, point grasps); task ``xytheta``; the object's centre
  circles counter-clockwise, radius 0.05 m, period 5 s, centre 0.05 m towards the
  body from its start.
- ``spacecraft-dual-7dof``: a 6.9 kg box (0.10 x 0.80 x 0.05 m) held rigidly by both
  tools at the ready pose; task ``pose``; circle of radius 0.05 m, period 5 s, in the
  vertical y-z plane in front of the bus.

Both start at rest at the grasp configuration (the scenario takes no ``q0``) and
spin up over 1 s; PD Kp = 100, Kv = 22 at 60 Hz; 1 kHz physics.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from functools import partial
from types import MappingProxyType

import numpy as np

from ffct import catalog
from ffct.controllers import Controller, takes_body_motion
from ffct.controllers.cooperative import (
    CooperativeFullOrderController,
    CooperativeSimplifiedController,
)
from ffct.errors import ConfigurationError
from ffct.feedback import Circle, TaskSpacePD, Tracker
from ffct.objects import CooperativeSystem
from ffct.simulation.closed_chain import ClosedChainPlant
from ffct.simulation.imperfections import Imperfections
from ffct.simulation.scenarios.base import RobotSpec, Scenario, Setup, robot_label
from ffct.simulation.scenarios.paper import (
    CIRCLE_RAMP,
    OBJECT_CIRCLE_PERIOD,
    OBJECT_CIRCLE_RADIUS,
    PAPER_ROBOT,
    paper_cooperative_system,
    paper_object,
)
from ffct.simulation.simulator import Monitor

__all__ = ["CONTROLLERS", "COOPERATIVE", "ROBOTS", "cooperative_system"]

#: The robots the scenario is defined for.
ROBOTS = (PAPER_ROBOT, "spacecraft-dual-7dof")

#: The controllers it runs, by name: ``factory(system) -> Controller``.
CONTROLLERS: Mapping[str, Callable[[CooperativeSystem], Controller]] = MappingProxyType({
    "full": CooperativeFullOrderController,
    "full-structured": partial(CooperativeFullOrderController, method="structured"),
    "simplified": CooperativeSimplifiedController,
})


def cooperative_system(robot: RobotSpec) -> CooperativeSystem:
    """The grasp of the cooperative scenario for a catalog robot.

    Raises:
        ConfigurationError: A robot the scenario is not defined for.
    """
    if robot == PAPER_ROBOT:
        return paper_cooperative_system()
    if robot == "spacecraft-dual-7dof":
        arms = catalog.load(robot)
        q = catalog.ready_configuration(arms)
        tips = arms.endpoint_positions(q)
        span = float(np.linalg.norm(tips["left"] - tips["right"]))
        return CooperativeSystem.grasping(arms, paper_object(span), q)
    raise ConfigurationError("robot", f"the cooperative scenario is defined for "
                             f"{' and '.join(ROBOTS)}, not '{robot_label(robot)}'")


def _build(robot: RobotSpec, controller_name: str, imp: Imperfections,
           pd: TaskSpacePD, options: Mapping[str, object] | None = None,
           q0: np.ndarray | None = None) -> Setup:
    COOPERATIVE.check_start(q0)  # it starts at its grasp
    truth = cooperative_system(robot)
    model = truth
    if imp.mass_error:
        k = 1.0 + imp.mass_error
        model = truth.with_scaled_masses(body=k, arms=k, obj=k)
    controller = CONTROLLERS[controller_name](model, **(options or {}))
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
                    OBJECT_CIRCLE_PERIOD, normal=normal, phase=phase, ramp=CIRCLE_RAMP,
                    rotation=start.rotation)
    monitors = (Monitor("object (circle)", truth.object_frame, circle),)
    return Setup(ClosedChainPlant(truth), controller, Tracker(controller, [circle], pd),
                 monitors, q0, v0, settle=CIRCLE_RAMP + 1.0,
                 passive=tuple(int(i) for i in truth.passive_v))


#: The cooperative scenario.
COOPERATIVE = Scenario(
    "cooperative", "both hands move one grasped object around a circle, its orientation "
    "held (Figs. 8-10)", ROBOTS, tuple(CONTROLLERS), _build,
    tuple(n for n, f in CONTROLLERS.items() if takes_body_motion(f)),
    fixed_start="grasp configuration")
