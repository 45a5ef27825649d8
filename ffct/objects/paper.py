"""The paper's cooperative set-up: the Table 1 robot holding a 6.9 kg object (Eq. 17)."""

from __future__ import annotations

import numpy as np

from ffct.objects.rigid_object import RigidObject
from ffct.objects.system import CooperativeSystem

#: Mass of the object the paper's robot manipulates cooperatively (Eq. 17) [kg].
PAPER_OBJECT_MASS = 6.9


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
    from ffct.catalog import load, ready_configuration

    robot = load("planar-two-arm")
    q = ready_configuration(robot)
    hands = robot.endpoint_positions(q)
    length = float(np.linalg.norm(hands["left"] - hands["right"]))
    obj = RigidObject.box(PAPER_OBJECT_MASS, (0.10, length, 0.05))
    system = CooperativeSystem.grasping(robot, obj, q)
    if body_factor != 1.0 or object_factor != 1.0:
        system = system.with_scaled_masses(body=body_factor, obj=object_factor)
    return system

