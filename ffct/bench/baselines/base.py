"""What every benchmark baseline shares: its result, and two helpers.

A baseline is a controller a user might write instead of ffct's, computing what
:class:`~ffct.controllers.FullOrderController` computes (zero momentum rate, i.e. no
external wrench on the body; the same least-norm posture objective for redundant
tasks), so that its torques can be checked against ffct's and its time compared on
the same robot and state. The suite times three callables of each
(:class:`Baseline`): ``compute(q, v, a)``, ``stage(q, v, a)()`` (the Jacobian-solve
stage alone) and ``floor(q, v)()`` (the library calls of a step).

The body rows of the equations of motion, ``H_b qdd + c_b = 0``, are the system's
momentum rate expressed in body coordinates, so "zero body force" is the
full-order controller's "zero momentum rate" (Eqs. 6-8).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ffct.errors import BaseKindError
from ffct.robot import Robot

__all__ = ["Baseline", "BaselineResult", "free_floating"]


@dataclass(frozen=True)
class BaselineResult:
    """What one step of a baseline controller produced.

    Attributes:
        tau: Joint torques [N m], (n_joints,), in Pinocchio's v order.
        qdd: Planned accelerations (nv,), in the baseline's own coordinates
            (Pinocchio's for :class:`GeneralizedJacobianBaseline`, MuJoCo's qacc for
            :class:`MujocoFullOrderBaseline`).
    """

    tau: np.ndarray
    qdd: np.ndarray


def free_floating(robot: Robot, what: str) -> None:
    """Refuse a fixed-base robot (the baselines control free-floating ones).

    Raises:
        BaseKindError: A fixed-base robot.
    """
    if robot.base == "fixed":
        raise BaseKindError(robot.base, ("free-flyer", "planar"),
                            f"the {what} baseline needs a free-floating base")


class Baseline(Protocol):
    """What the suite needs of a baseline controller."""

    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray
                ) -> BaselineResult:
        """One control step: the torques for desired task accelerations."""

    def stage(self, q: np.ndarray, v: np.ndarray,
              desired_accel: np.ndarray) -> Callable[[], np.ndarray]:
        """The Jacobian-solve stage alone, on rows computed once for ``(q, v)``."""

    def floor(self, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
        """The library calls of one step, without ffct's or the baseline's own code."""
