"""Peer toolkits: ffct's full-order controller written on SPART's and Drake's kernels.

Optional extra ``peers`` (``pip install 'ffct[peers]'``): ``spartpy`` (SPART's Python
port) and ``drake``. Importing this package needs neither; building a peer controller
without its toolkit raises :class:`PeerUnavailableError`.
"""

from ffct.peers.base import (
    PeerModelError,
    PeerResult,
    PeerUnavailableError,
    generalized_jacobian_solve,
    robot_urdf,
)
from ffct.peers.drake import DrakeFullOrderController, DrakeModel
from ffct.peers.spart import SpartFullOrderController, SpartModel, SpartState, spart_urdf
from ffct.peers.timing import (
    PEERS,
    PeerSteps,
    peer_controller,
    peer_step_callables,
    peer_steps,
    suite_state,
)

__all__ = [
    "DrakeFullOrderController",
    "DrakeModel",
    "PEERS",
    "PeerModelError",
    "PeerResult",
    "PeerSteps",
    "PeerUnavailableError",
    "SpartFullOrderController",
    "SpartModel",
    "SpartState",
    "generalized_jacobian_solve",
    "peer_controller",
    "peer_step_callables",
    "peer_steps",
    "robot_urdf",
    "spart_urdf",
    "suite_state",
]
