"""Thrusters: a wrench on the body, as the controllers and the plant see it (Eqs. 7-8, 13).

The paper's two ways to live with thrusters:

- Eqs. (7)-(8): the full-order controller's momentum rows ask for the momentum rate
  the thrusters produce, ``h-dot_des = external wrench about the centre of mass``;
  its RNEA body residual is then the wrench the thrusters must apply.
- Eq. (13): the simplified controller takes the body acceleration the thrusters
  cause as a known constant, "invariant to manipulator activity".

This module converts between the two descriptions of one thrust and gives the plant
a thrust for open-loop analysis:

- :func:`momentum_rate_of_body_wrench`: body wrench -> momentum rate (Eqs. 7-8 input);
- :func:`locked_body_acceleration`: body wrench -> the body acceleration it gives the
  robot with its joints locked (Eq. 13 input: the acceleration "invariant to
  manipulator activity");
- :class:`ThrustPlant`: a plant with a constant body wrench added.

Conventions: a body wrench is in the body frame at the body-frame origin, linear then
angular, (6,) for a free-flyer and (fx, fy, mz) for a planar body (the plants'
convention, :class:`~ffct.simulation.plant.FreeFloatingPlant`); a momentum rate is
linear then angular about the centre of mass, world axes, (6,) or (x, y, rz) planar
(:class:`~ffct.controllers.FullOrderController`'s ``momentum_rate``); body
accelerations are Pinocchio's body block of ``qdd``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from ffct.analysis.experiments import EndpointRun, named_controller, run_endpoint
from ffct.catalog import load
from ffct.errors import ConfigurationError
from ffct.robot import Robot
from ffct.simulation.plant import FreeFloatingPlant, Plant

__all__ = ["THRUST", "THRUST_RUNS", "OscillatingThrust", "ThrustPlant", "body_wrench_6d",
           "locked_body_acceleration", "momentum_rate_of_body_wrench", "thrust_experiment"]

#: Rows of a 6D wrench or motion that a planar body has (x, y, rz).
PLANAR_ROWS = (0, 1, 5)


def body_wrench_6d(robot: Robot, wrench: np.ndarray) -> np.ndarray:
    """A body wrench as a 6D vector (planar (fx, fy, mz) padded with zeros).

    Raises:
        ConfigurationError: A fixed-base robot, or a wrench of the wrong size.
    """
    w = np.asarray(wrench, dtype=float)
    if robot.base == "fixed" or w.shape != (robot.body_nv,):
        raise ConfigurationError("wrench", f"expected a body wrench of shape "
                                 f"({robot.body_nv},) for base '{robot.base}', got {w.shape}")
    if robot.base == "free-flyer":
        return w.copy()
    out = np.zeros(6)
    out[list(PLANAR_ROWS)] = w
    return out


def momentum_rate_of_body_wrench(robot: Robot, q: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """The system's momentum rate under a body wrench (the full-order ``momentum_rate``).

    The rate of the momentum about the centre of mass is the external wrench there:
    the body wrench expressed in world axes (``oMb.act``) and moved from the world
    origin to the centre of mass ``c`` (``n_c = n_0 - c x f``).

    Args:
        robot: The robot.
        q: Configuration (nq,).
        wrench: Body wrench (body frame, at the body origin).

    Returns:
        (body_nv,): linear, then angular about the centre of mass, world axes.
    """
    q = robot.check_q(q)
    force = pin.Force(body_wrench_6d(robot, wrench))
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    world = data.oMi[robot.body_joint_id].act(force)
    com = pin.centerOfMass(robot.model, data, q)
    rate = np.concatenate([world.linear, world.angular - np.cross(com, world.linear)])
    return rate if robot.base == "free-flyer" else rate[list(PLANAR_ROWS)]


def locked_body_acceleration(robot: Robot, q: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """The body acceleration a wrench gives the robot with its joints locked (Eq. 13).

    ``M_bb qdd_b = wrench``, with ``M_bb`` the body block of the mass matrix (the
    composite inertia of the whole robot at the body): the thrust's acceleration,
    "invariant to manipulator activity", at rest.

    Returns:
        (body_nv,): Pinocchio's body block of ``qdd``.
    """
    q = robot.check_q(q)
    nb = robot.body_nv
    w = body_wrench_6d(robot, wrench)
    w = w if robot.base == "free-flyer" else w[list(PLANAR_ROWS)]
    mass = pin.crba(robot.model, robot.model.createData(), q)
    mbb = np.triu(mass[:nb, :nb]) + np.triu(mass[:nb, :nb], 1).T
    return np.linalg.solve(mbb, w)


class ThrustPlant:
    """A plant with a constant body wrench (thrust) added to every step.

    Args:
        plant: The truth model, or a :class:`Robot` (its free-floating plant).
        wrench: Body wrench (body frame, at the body origin).
    """

    def __init__(self, plant: Plant | Robot, wrench: np.ndarray) -> None:
        self.plant = FreeFloatingPlant(plant) if isinstance(plant, Robot) else plant
        self.robot = self.plant.robot
        body_wrench_6d(self.robot, wrench)  # validate
        self.wrench = np.asarray(wrench, dtype=float).copy()

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                         body_wrench: np.ndarray | None = None) -> np.ndarray:
        """Accelerations under the torques and the thrust (plus ``body_wrench``, if any)."""
        w = self.wrench if body_wrench is None else self.wrench + body_wrench
        return self.plant.forward_dynamics(q, v, tau, w)

    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """System momentum (the plant's)."""
        return self.plant.momentum(q, v)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Energy (the plant's)."""
        return self.plant.energy(q, v)


@dataclass(frozen=True)
class OscillatingThrust:
    """A thrust along one body axis, ``amplitude cos(2 pi t / period)`` (body frame).

    Starting at full thrust from rest, the body oscillates about a point displaced
    along the axis by ``amplitude / (M w^2)`` and returns to rest every period: a
    station-keeping manoeuvre that keeps the arms' targets in reach.

    Attributes:
        amplitude: Peak force [N] (or torque [N m] for an angular axis).
        period: [s].
        axis: Row of the body wrench (0: x, 1: y; planar 2: mz).
        size: Size of the body wrench (3 planar, 6 free-flyer).
    """

    amplitude: float
    period: float
    axis: int = 0
    size: int = 3

    def __call__(self, t: float) -> np.ndarray:
        """The body wrench at time ``t`` [s]."""
        w = np.zeros(self.size)
        w[self.axis] = self.amplitude * math.cos(2.0 * math.pi * t / self.period)
        return w


#: The report's thrust on the Table 1 robot: 10 N along body x, period 2 s (peak body
#: acceleration 0.18 m/s^2, like the circle's centripetal 0.16 m/s^2; the body moves
#: up to 5 cm).
THRUST = OscillatingThrust(10.0, 2.0, 0, 3)

#: The runs of :func:`thrust_experiment`, by key, with what each does.
THRUST_RUNS: Mapping[str, str] = MappingProxyType({
    "full, no thrust": "full-order controller, no thrust (the reference)",
    "simplified, no thrust": "simplified controller (Eq. 12), no thrust",
    "full, Eqs. 7-8": "full-order controller told the thrust's momentum rate (Eqs. 7-8)",
    "full, thrust not modelled": "full-order controller assuming momentum is conserved",
    "simplified, Eq. 12": "simplified controller, body acceleration taken as zero",
    "simplified, Eq. 13": "simplified controller told the thrust's locked-robot body "
                          "acceleration (Eq. 13)",
})


def thrust_experiment(robot: str = "planar-two-arm", thrust: OscillatingThrust | None = None,
                      duration: float = 10.0,
                      progress: Callable[[float], None] | None = None,
                      ) -> dict[str, EndpointRun]:
    """The endpoint experiment under a body thrust, with each way of handling it.

    Each controller gets its input from the measured state at every control step:
    Eqs. (7)-(8) the momentum rate of the commanded thrust
    (:func:`momentum_rate_of_body_wrench`), Eq. (13) its locked-robot body
    acceleration (:func:`locked_body_acceleration`).

    Args:
        robot: A catalog robot name.
        thrust: The thrust (default 10 N along body x, period 2 s).
        duration: Simulated time per run [s].
        progress: A callback of each run's simulated time reached [s].

    Returns:
        One run per key of :data:`THRUST_RUNS`.
    """
    truth = load(robot)
    w = thrust or OscillatingThrust(THRUST.amplitude, THRUST.period, 0, truth.body_nv)

    def rate(t: float, q: np.ndarray, _v: np.ndarray) -> dict[str, np.ndarray]:
        return {"momentum_rate": momentum_rate_of_body_wrench(truth, q, w(t))}

    def accel(t: float, q: np.ndarray, _v: np.ndarray) -> dict[str, np.ndarray]:
        return {"body_accel": locked_body_acceleration(truth, q, w(t))}

    full, simple = named_controller("full"), named_controller("simplified")
    known = named_controller("known-body-accel")
    p = progress
    return {
        "full, no thrust": run_endpoint(truth, full, duration=duration, progress=p),
        "simplified, no thrust": run_endpoint(truth, simple, duration=duration, progress=p),
        "full, Eqs. 7-8": run_endpoint(truth, full, duration=duration, body_wrench=w,
                                       inputs=rate, progress=p),
        "full, thrust not modelled": run_endpoint(truth, full, duration=duration,
                                                  body_wrench=w, progress=p),
        "simplified, Eq. 12": run_endpoint(truth, simple, duration=duration, body_wrench=w,
                                           progress=p),
        "simplified, Eq. 13": run_endpoint(truth, known, duration=duration, body_wrench=w,
                                           inputs=accel, progress=p),
    }
