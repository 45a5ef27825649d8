"""The ``endpoint`` scenario (Figs. 5-7): endpoints hold, the last one follows a circle.

Any robot with arms (a catalog name, a URDF path or a :class:`~ffct.robot.Robot`):
every arm but the last holds its endpoint's start point inertially fixed, the last
arm's endpoint follows a circle in inertial space. All start at rest at the
catalog's ready configuration (neutral for a robot the catalog does not know), or at
the ``q0`` given; the held points and the circle are placed from that start: the
circle passes through the start point, and its angular rate ramps up smoothly over
the first second so the robot is never asked for a velocity step. Tasks: ``xy`` on
a planar robot; in 3D ``pose`` (position and orientation held) for an arm of six or
more joints, else ``position``.

- Planar (``planar-two-arm``, the paper's): the right endpoint circles
  counter-clockwise, radius 0.10 m, period 5 s, in the table plane, centre 0.10 m
  towards the body (-x) from its start; the left endpoint holds.
- 3D: the circle lies in the vertical y-z plane, its centre one radius towards the
  first arm's endpoint along y (``spacecraft-dual-7dof``: the right tool circles, the
  left tool holds its pose), or, for a one-armed robot, towards the body.

PD gains Kp = 100 1/s^2, Kv = 22 1/s at 60 Hz control, 1 kHz physics (the paper).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ffct import catalog
from ffct.controllers import CONTROLLERS, make_controller, takes_body_motion
from ffct.errors import ConfigurationError
from ffct.feedback import Circle, HoldPoint, Reference, TaskSpacePD, Tracker
from ffct.robot import Arm, Robot
from ffct.simulation.imperfections import Imperfections
from ffct.simulation.plant import FreeFloatingPlant
from ffct.simulation.scenarios.base import RobotSpec, Scenario, Setup
from ffct.simulation.scenarios.paper import (
    CIRCLE_RAMP,
    ENDPOINT_CIRCLE_PERIOD,
    ENDPOINT_CIRCLE_RADIUS,
)
from ffct.simulation.simulator import Monitor
from ffct.tasks import EndpointTask

__all__ = ["ENDPOINT", "endpoint_tasks", "load_robot"]

#: Joints an arm needs for a 6D pose task in 3D.
POSE_DOF = 6


def load_robot(robot: RobotSpec) -> Robot:
    """A :class:`Robot` from a catalog name, a URDF path or a robot.

    Raises:
        UnknownRobotError: Neither a catalog name nor an existing file.
    """
    return robot if isinstance(robot, Robot) else catalog.load(robot)


def endpoint_tasks(robot: Robot) -> list[EndpointTask]:
    """One endpoint task per arm: ``xy`` planar, else ``pose`` (>= 6 joints) or ``position``.

    Raises:
        ConfigurationError: A robot without arms.
    """
    if not robot.arms:
        raise ConfigurationError("robot", f"the endpoint scenario needs a robot with arms; "
                                 f"'{robot.name}' has none")

    def kind(arm: Arm) -> str:
        if robot.base == "planar":
            return "xy"
        return "pose" if arm.dof >= POSE_DOF else "position"

    return [EndpointTask(a.endpoint, kind(a)) for a in robot.arms]


def _towards(planar: bool, moving: np.ndarray, held: np.ndarray | None,
             body: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Unit direction from the circle's start to its centre, in the circle's plane."""
    if planar:
        return np.array([-1.0, 0.0, 0.0])  # towards the body, whose forward axis is +x
    if held is not None:
        side = np.sign(moving[1] - held[1])
        if side != 0.0:
            return -side * np.array([0.0, 1.0, 0.0])  # towards the held endpoint
    d = body - moving
    d = d - (d @ normal) * normal
    norm = float(np.linalg.norm(d))
    return d / norm if norm > 1e-9 else np.array([0.0, 0.0, -1.0])


def _build(robot: RobotSpec, controller_name: str, imp: Imperfections,
           pd: TaskSpacePD, options: Mapping[str, object] | None = None,
           q0: np.ndarray | None = None) -> Setup:
    truth = load_robot(robot)
    tasks = endpoint_tasks(truth)
    model = imp.controller_robot(truth)
    q0 = (catalog.ready_configuration(truth) if q0 is None
          else np.array(model.check_q(q0, "q0"), dtype=float))
    controller = make_controller(controller_name, model, tasks, **(options or {}))
    planar = truth.base == "planar"
    v0 = np.zeros(truth.nv)
    states = controller.task_state(q0, v0)
    moving = states[-1]
    normal = (0.0, 0.0, 1.0) if planar else (1.0, 0.0, 0.0)
    held = states[0].position if len(states) > 1 else None
    towards = _towards(planar, moving.position, held, truth.body_pose(q0).translation,
                       np.asarray(normal))
    probe = Circle(np.zeros(3), 1.0, 1.0, normal=normal)
    phase = math.atan2(-towards @ probe.w, -towards @ probe.u)
    circle = Circle(moving.position + ENDPOINT_CIRCLE_RADIUS * towards, ENDPOINT_CIRCLE_RADIUS,
                    ENDPOINT_CIRCLE_PERIOD, normal=normal, phase=phase, ramp=CIRCLE_RAMP,
                    rotation=None if planar else moving.rotation)
    refs: list[Reference] = [HoldPoint(s.position, rotation=None if planar else s.rotation)
                             for s in states[:-1]]
    refs.append(circle)
    monitors = [Monitor(f"{a.name} endpoint (held)", t.frame, r)
                for a, t, r in zip(truth.arms[:-1], tasks, refs, strict=False)]
    monitors.append(Monitor(f"{truth.arms[-1].name} endpoint (circle)", tasks[-1].frame, circle))
    return Setup(FreeFloatingPlant(truth), controller, Tracker(controller, refs, pd),
                 tuple(monitors), q0, v0, settle=CIRCLE_RAMP + 1.0)


#: The endpoint scenario; it runs every controller of :data:`ffct.controllers.CONTROLLERS`.
ENDPOINT = Scenario(
    "endpoint", "one endpoint holds a point, the other follows a circle (Figs. 5-7)", None,
    tuple(CONTROLLERS), _build, tuple(n for n in CONTROLLERS if takes_body_motion(n)))
