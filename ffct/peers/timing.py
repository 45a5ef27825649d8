"""One control step of each peer, ready to be timed beside ffct's controllers.

:func:`peer_step_callables` builds the peers on the robot, tasks and random state
that the benchmark suite uses for a case (``ready_configuration``, ``v = 0.3 N(0,
1)``, ``a = N(0, 1)`` from ``default_rng(seed)``), checks their torques against
:class:`~ffct.controllers.FullOrderController` on that state, and returns zero-argument
callables for one step each, from ffct's state to torques (the state conversion is
inside the step, as for the MuJoCo baseline).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ffct import catalog
from ffct.controllers import FullOrderController
from ffct.peers.base import PeerModelError, PeerUnavailableError
from ffct.peers.drake import DrakeFullOrderController
from ffct.peers.spart import SpartFullOrderController
from ffct.robot import Robot
from ffct.tasks import EndpointTask, endpoint_tasks

__all__ = ["PEERS", "SPART_EXAMPLE_DEG", "PeerSteps", "peer_controller", "peer_step_callables",
           "peer_steps", "suite_state"]

#: The peers, in the order the benchmark shows them.
PEERS: tuple[str, ...] = ("spartpy", "drake")

#: Joint angles of SPART's example (SPARTpy_example.py) [deg], repeated along each
#: arm: the configuration of robots without a catalog ready configuration.
SPART_EXAMPLE_DEG = (30.0, 20.0)


def peer_controller(peer: str, robot: Robot, tasks: Sequence[EndpointTask]) -> object:
    """The full-order controller of ``peer`` ("spartpy" or "drake") on ``robot``.

    Raises:
        PeerModelError: An unknown peer name (the message lists them), or a robot the
            peer cannot model.
        PeerUnavailableError: The peer's package is not installed.
    """
    if peer == "spartpy":
        return SpartFullOrderController(robot, tasks)
    if peer == "drake":
        return DrakeFullOrderController(robot, tasks)
    raise PeerModelError(f"unknown peer {peer!r}; peers are: {', '.join(PEERS)}")


@dataclass(frozen=True)
class PeerSteps:
    """The peers' step callables for one case.

    Attributes:
        steps: Peer name to a zero-argument callable making one control step.
        tau_error: Peer name to ``max |tau_peer - tau_ffct|`` [N m] against
            :class:`~ffct.controllers.FullOrderController` on the same state.
        missing: Peer name to the one-line reason it is absent (not installed, or a
            robot it cannot model).
        ffct: ffct's full-order step on the same state, to time beside the peers.
    """

    steps: dict[str, Callable[[], object]]
    tau_error: dict[str, float]
    missing: dict[str, str] = field(default_factory=dict)
    ffct: Callable[[], object] | None = None


def peer_steps(robot: Robot, tasks: Sequence[EndpointTask], q: np.ndarray, v: np.ndarray,
               desired_accel: np.ndarray, peers: Sequence[str] = PEERS) -> PeerSteps:
    """The peers' steps on a given robot, task set and state (see :class:`PeerSteps`)."""
    full = FullOrderController(robot, tasks)
    tau = full.compute(q, v, desired_accel).tau
    steps: dict[str, Callable[[], object]] = {}
    errors: dict[str, float] = {}
    missing: dict[str, str] = {}
    for name in peers:
        try:
            ctrl = peer_controller(name, robot, tasks)
        except (PeerUnavailableError, PeerModelError) as exc:
            missing[name] = str(exc)
            continue
        errors[name] = float(np.abs(ctrl.compute(q, v, desired_accel).tau - tau).max())
        steps[name] = _bind(ctrl, q, v, desired_accel)
    return PeerSteps(steps, errors, missing, _bind(full, q, v, desired_accel))


def _bind(ctrl: object, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> Callable[[], object]:
    return lambda: ctrl.compute(q, v, a)  # type: ignore[attr-defined]


def suite_state(robot_name: str, kind: str = "position", seed: int = 0
                ) -> tuple[Robot, list[EndpointTask], np.ndarray, np.ndarray, np.ndarray]:
    """The benchmark suite's robot, tasks and state (q, v, desired accel) of one case.

    ``q`` is the catalog's ready configuration (robots without one get SPART's
    example joint angles, :data:`SPART_EXAMPLE_DEG`), ``v = 0.3 N(0, 1)`` and
    ``a = N(0, 1)`` drawn in that order from ``default_rng(seed)``.
    """
    robot = catalog.load(robot_name)
    rng = np.random.default_rng(seed)
    q = catalog.ready_configuration(robot)
    if robot.name not in catalog.names():
        angles = {name: SPART_EXAMPLE_DEG[i % 2]
                  for arm in robot.arms for i, name in enumerate(arm.joint_names)}
        q = robot.q_from_angles(angles, degrees=True)
    v = 0.3 * rng.standard_normal(robot.nv)
    tasks = endpoint_tasks(robot, kind)
    a = rng.standard_normal(sum(t.bind(robot).dim for t in tasks))
    return robot, tasks, q, v, a


def peer_step_callables(robot_name: str, kind: str = "position", seed: int = 0,
                        peers: Sequence[str] = PEERS) -> PeerSteps:
    """The peers' steps on the benchmark suite's state of one case (:func:`suite_state`).

    Args:
        robot_name: A catalog robot or a URDF path (e.g. :func:`~ffct.peers.spart_urdf`).
        kind: Task kind of every arm endpoint.
        seed: Seed of the random velocity and desired accelerations.
        peers: Which peers to build.
    """
    return peer_steps(*suite_state(robot_name, kind, seed), peers)
