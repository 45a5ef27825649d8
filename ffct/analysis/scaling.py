"""Robots scaled in arm mass and reach, for the "when is the simplification safe" chart.

:func:`scale_arms` changes two things of a free-floating robot and nothing else:

- the **arm-to-body mass ratio** ``m_arms / m_body`` (every arm link's mass and
  rotational inertia multiplied by one factor, centres of mass kept);
- the **reach**: every length inside the arms multiplied by ``s`` (joint placements
  after each arm's first joint, link centres of mass, frames on arm links such as
  the endpoints), each link's rotational inertia about its centre of mass by ``s^2``
  (a geometrically similar link of the same mass), the mounts on the body kept.

So an arm of ``reach=s`` is the same arm drawn ``s`` times larger; at the same joint
angles its endpoint is ``s`` times further from the shoulder, and its inertia about
any joint axis is ``k s^2`` times the original for a mass factor ``k``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ffct.errors import AnalysisError, InvalidMassError
from ffct.robot import Robot

__all__ = ["arm_mass", "arm_to_body_ratio", "scale_arms"]


def _arm_joints(robot: Robot) -> list[int]:
    return [j for arm in robot.arms for j in arm.joint_ids]


def arm_mass(robot: Robot) -> float:
    """Total mass of the arm links [kg]."""
    return float(sum(robot.model.inertias[j].mass for j in _arm_joints(robot)))


def arm_to_body_ratio(robot: Robot) -> float:
    """``m_arms / m_body``: total arm mass over the body's mass."""
    return arm_mass(robot) / robot.body_mass


def scale_arms(robot: Robot, mass_ratio: float | None = None, reach: float = 1.0) -> Robot:
    """The robot with its arms at a given mass ratio and reach (see the module docstring).

    Args:
        robot: A free-floating robot without payloads.
        mass_ratio: Target ``m_arms / m_body``; ``None`` keeps the masses.
        reach: Length factor of the arms.

    Raises:
        AnalysisError: A fixed-base robot, a robot with payloads (scale the bare robot,
            then attach them), or one whose arms share joints.
        InvalidMassError: A non-positive or non-finite ratio or reach.
    """
    if robot.base == "fixed":
        raise AnalysisError("scale_arms needs a free-floating robot: a fixed base has no body "
                            "mass to compare the arms with")
    if robot.payloads:
        raise AnalysisError("scale_arms needs a robot without payloads (they would scale "
                            "with their links); attach payloads to the scaled robot")
    for label, x in (("mass_ratio", mass_ratio), ("reach", reach)):
        if x is not None and not (math.isfinite(x) and x > 0):
            raise InvalidMassError(f"{label} must be positive and finite, got {x!r}")
    joints = _arm_joints(robot)
    if len(set(joints)) != len(joints):
        raise AnalysisError(f"robot '{robot.name}': arms share joints; scale_arms needs "
                            "separate arms")
    k = 1.0 if mass_ratio is None else mass_ratio / arm_to_body_ratio(robot)
    s = float(reach)
    model = robot.model.copy()
    first = {arm.joint_ids[0] for arm in robot.arms}
    for j in joints:
        link = model.inertias[j]
        model.inertias[j] = pin.Inertia(link.mass * k, link.lever * s, link.inertia * k * s * s)
        if j not in first:
            placement = model.jointPlacements[j]
            model.jointPlacements[j] = pin.SE3(placement.rotation, placement.translation * s)
    arm_set = set(joints)
    for fid, frame in enumerate(model.frames):
        if frame.parentJoint in arm_set and np.any(frame.placement.translation):
            frame.placement = pin.SE3(frame.placement.rotation, frame.placement.translation * s)
            model.frames[fid] = frame
    return Robot(model, robot.base, name=robot.name,
                 endpoints={a.name: a.endpoint for a in robot.arms},
                 source=f"{robot.source}, arms x{k:.4g} mass, x{s:g} reach",
                 gravity=robot.gravity)
