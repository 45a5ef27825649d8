"""The paper's closed-loop experiments, as numbers: gains, rates, circles, object, sensor.

The one place the simulation layer names the paper's set-up (Figs. 5-10):

- Endpoint experiment (Figs. 5-7): the Table 1 robot; one endpoint holds, the other
  follows a circle of radius 0.10 m and period 5 s in inertial space.
- Cooperative experiment (Figs. 8-10): both endpoints hold a 6.9 kg object (the
  paper's payload, Eq. 17) whose centre follows a circle of radius 0.05 m and
  period 5 s, its orientation held.
- Both: PD gains Kp = 100 1/s^2 and Kv = 22 1/s, control at 60 Hz (zero-order
  hold); the body position from a vision sensor with a 4 mm x 10 mm resolution.

The simulator, the feedback law and the plants below this layer keep their own
defaults; the scenarios pass these values explicitly (:func:`paper_pd`,
:func:`paper_settings`). The analysis layer's ``paper`` module re-exports everything
here beside the open-loop numbers (Eqs. 16-17, operation counts); code above this
layer takes the paper from there.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ffct import catalog
from ffct.feedback import TaskSpacePD
from ffct.objects import CooperativeSystem, RigidObject
from ffct.simulation.imperfections import Imperfections, combine
from ffct.simulation.simulator import SimulationSettings

__all__ = [
    "CIRCLE_RAMP",
    "ENDPOINT_CIRCLE_PERIOD",
    "ENDPOINT_CIRCLE_RADIUS",
    "OBJECT_CIRCLE_PERIOD",
    "OBJECT_CIRCLE_RADIUS",
    "PAPER_CONTROL_RATE",
    "PAPER_KP",
    "PAPER_KV",
    "PAPER_OBJECT_MASS",
    "PAPER_PHYSICS_RATE",
    "PAPER_ROBOT",
    "PAPER_VISION_RESOLUTION",
    "paper_cooperative_system",
    "paper_imperfections",
    "paper_pd",
    "paper_settings",
]

#: The paper's laboratory robot (Table 1), by its catalog name.
PAPER_ROBOT = "planar-two-arm"
#: PD position gain [1/s^2] and velocity gain [1/s] of the experiments.
PAPER_KP = 100.0
PAPER_KV = 22.0
#: Control rate of the experiments [Hz] (torques held between samples).
PAPER_CONTROL_RATE = 60.0
#: ffct's physics rate for the experiments [Hz] (the paper's plant is the real robot).
PAPER_PHYSICS_RATE = 1000.0
#: Fig. 5: radius [m] and period [s] of the moving endpoint's circle.
ENDPOINT_CIRCLE_RADIUS = 0.10
ENDPOINT_CIRCLE_PERIOD = 5.0
#: Fig. 8: radius [m] and period [s] of the object centre's circle.
OBJECT_CIRCLE_RADIUS = 0.05
OBJECT_CIRCLE_PERIOD = 5.0
#: ffct's spin-up of both circles from rest [s] (the paper does not say).
CIRCLE_RAMP = 1.0
#: The cooperatively manipulated object [kg] (Eq. 17, Fig. 8).
PAPER_OBJECT_MASS = 6.9
#: Resolution of the vision sensor that measures the body position, x and y [m].
PAPER_VISION_RESOLUTION = (0.004, 0.010)

#: ffct's choice for the object's depth (x) and height (z) [m]; its length spans the grasps.
_OBJECT_DEPTH, _OBJECT_HEIGHT = 0.10, 0.05


def paper_pd() -> TaskSpacePD:
    """The experiments' task-space PD law (Kp, Kv)."""
    return TaskSpacePD(PAPER_KP, PAPER_KV)


def paper_settings(duration: float = 10.0) -> SimulationSettings:
    """The experiments' timing: 60 Hz control, 1 kHz physics, RK4, ``duration`` [s]."""
    return SimulationSettings(duration, PAPER_PHYSICS_RATE, PAPER_CONTROL_RATE)


def paper_imperfections() -> Imperfections:
    """The lab's imperfections: the vision grid and the joint springs and friction."""
    return replace(combine("springs"), quantization=PAPER_VISION_RESOLUTION)


def paper_object(span: float) -> RigidObject:
    """The 6.9 kg object as a uniform box whose length ``span`` [m] joins the grasps."""
    return RigidObject.box(PAPER_OBJECT_MASS, (_OBJECT_DEPTH, span, _OBJECT_HEIGHT))


def paper_cooperative_system(body_factor: float = 1.0,
                             object_factor: float = 1.0) -> CooperativeSystem:
    """The paper's cooperative set-up (Eq. 17), with the conventions ffct chose.

    The Table 1 robot (``planar-two-arm``) at its ready configuration (shoulders
    45 deg, elbows 90 deg) holds a 6.9 kg object with both endpoints, each a point
    grasp (the object may turn about each endpoint; the paper gives no wrists). The
    object is a uniform box spanning the grasp points: 0.10 m deep (x), as long as
    the hands are apart (y, 0.310 m), 0.05 m high; its frame sits at the midpoint of
    the endpoints with the body's axes. The paper does not give the object's
    geometry; these choices are ffct's.

    Args:
        body_factor: Factor on the body mass and inertia (the paper's Fig. 1 sweep).
        object_factor: Factor on the object mass and inertia (Fig. 2).
    """
    robot = catalog.load(PAPER_ROBOT)
    q = catalog.ready_configuration(robot)
    hands = robot.endpoint_positions(q)
    system = CooperativeSystem.grasping(
        robot, paper_object(float(np.linalg.norm(hands["left"] - hands["right"]))), q)
    if body_factor != 1.0 or object_factor != 1.0:
        system = system.with_scaled_masses(body=body_factor, obj=object_factor)
    return system
