"""Grasped objects: a rigid object held by two hands, and the closed chain they form.

The paper's second task (cooperative-arm object manipulation): both arm endpoints
grasp one object and the controller moves the object, "expressing closed kinematic
chains as velocity constraints" (Koningstein et al., the paper's Ref. 5).

Three pieces:

- :class:`RigidObject`: mass, centre of mass and rotational inertia, in the object
  frame (the frame whose motion the cooperative controllers control).
- :class:`Grasp`: which two frames hold the object, where each sits in the object
  frame, and how: ``"rigid"`` (the hand and the object cannot move relative to each
  other) or ``"point"`` (the hand holds one point of the object, which may turn
  about it: a pin for a planar robot, whose two-link arms control positions only).
- :class:`CooperativeSystem`: robot + object + grasp as one Pinocchio model. The
  object rides on one hand, the *carrier* (a rigid grasp is preferred; it is welded
  to that hand's link, or pinned to it by a passive revolute joint when both grasps
  are points), and the loop is closed at the other hand, the *closing* hand, by the
  closure: the closing hand's frame and the object's *grasp site* (where the grasp
  puts that hand) coincide.

Conventions. Inertial quantities are Pinocchio LOCAL_WORLD_ALIGNED: world axes at
the frame origin, linear rows before angular rows. A wrench is (force [N], moment
[N m]) in world axes about a stated point. Planar robots use the rows x, y and
theta (0, 1, 5) of every 6D quantity.

State. The system's configuration is the robot's, plus the passive joint's angle
for two point grasps on a planar robot (:attr:`CooperativeSystem.nq` and
:meth:`CooperativeSystem.configuration` convert); integrate it with
``pin.integrate(system.model, q, v * dt)``.
"""

from ffct.objects.grasp import GRASP_KINDS, Grasp
from ffct.objects.rigid_object import RigidObject
from ffct.objects.system import MIN_GRASP_SEPARATION, CooperativeSystem

__all__ = [
    "GRASP_KINDS",
    "MIN_GRASP_SEPARATION",
    "CooperativeSystem",
    "Grasp",
    "RigidObject",
]
