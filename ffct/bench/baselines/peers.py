"""The peer toolkits (SPART, Drake) as benchmark baselines.

The peers (:mod:`ffct.peers`, optional extra ``peers``) are ffct's full-order
controller written on another toolkit's kernels. They load the robot from its URDF
file; the scaling family's robots are built in memory
(:func:`ffct.spacecraft.multi_arm_spacecraft`), so their URDF is written to a
temporary file for the peer to parse when it is built (the peers read it only then).

The suite times a peer's whole step only: its kernels are another library's, so
there is no ffct-side stage or floor to take apart.
"""

from __future__ import annotations

import importlib.util
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from ffct import spacecraft
from ffct.robot import Robot
from ffct.tasks import EndpointTask

__all__ = ["PEER_MODULES", "peer_available", "peer_factory"]

#: Peer name to the module its toolkit installs.
PEER_MODULES = {"spartpy": "SPARTpy", "drake": "pydrake"}


def peer_available(peer: str) -> Callable[[], bool]:
    """A check that the toolkit of ``peer`` is installed (without importing it)."""
    module = PEER_MODULES[peer]
    return lambda: importlib.util.find_spec(module) is not None


def peer_factory(peer: str) -> Callable[[Robot, Sequence[EndpointTask]], object]:
    """``make(robot, tasks)``: the full-order controller of ``peer`` on ``robot``.

    The controller raises :class:`~ffct.peers.PeerUnavailableError` (toolkit not
    installed) or :class:`~ffct.peers.PeerModelError` (a robot it cannot model).
    """

    def make(robot: Robot, tasks: Sequence[EndpointTask]) -> object:
        from ffct.peers import peer_controller
        from ffct.peers.drake import DrakeFullOrderController
        from ffct.peers.spart import SpartFullOrderController

        k = spacecraft.parse_family_name(robot.name)
        if k is None or Path(robot.source).is_file():
            return peer_controller(peer, robot, tasks)
        cls = SpartFullOrderController if peer == "spartpy" else DrakeFullOrderController
        with tempfile.TemporaryDirectory() as tmp:
            urdf = Path(tmp) / f"{robot.name}.urdf"
            urdf.write_text(spacecraft.robot_xml(robot.name, spacecraft.multi_arm_mounts(k)),
                            encoding="utf-8")
            return cls(robot, tasks, urdf=urdf)

    return make
