"""A plant whose named joints are passive: their motors apply no torque.

Wraps any :class:`~ffct.simulation.plant.Plant`. Used to model an arm that is left
free (limp) while a controller drives the other one, one of the ways to read the
paper's "the other [endpoint] is held stationary" when only one arm has a task.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ffct.robot import Robot
from ffct.simulation.plant import FreeFloatingPlant, Plant

__all__ = ["PassiveJointsPlant"]


class PassiveJointsPlant:
    """Zero torque on the named joints, whatever the controller asks; otherwise ``inner``.

    Args:
        robot: The true robot.
        joints: Names of the passive joints.
        inner: Builds the wrapped plant from the robot (default
            :class:`~ffct.simulation.plant.FreeFloatingPlant`).

    Raises:
        JointNotFoundError: An unknown joint name.
    """

    def __init__(self, robot: Robot, joints: Sequence[str],
                 inner: Callable[[Robot], Plant] = FreeFloatingPlant) -> None:
        self.robot = robot
        self.joints = tuple(joints)
        self.inner = inner(robot)
        model = robot.model
        self._passive = np.array([model.idx_vs[robot.joint_id(j)] - robot.body_nv
                                  for j in self.joints], dtype=np.intp)

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                         body_wrench: np.ndarray | None = None) -> np.ndarray:
        """Accelerations (nv,) with the passive joints' torques set to zero."""
        tau = np.array(tau, dtype=float)
        tau[self._passive] = 0.0
        return self.inner.forward_dynamics(q, v, tau, body_wrench)

    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """System momentum (linear, angular) about the centre of mass, world axes (6,)."""
        return self.inner.momentum(q, v)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Energy of the wrapped plant [J]."""
        return self.inner.energy(q, v)
