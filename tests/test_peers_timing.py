"""The peers' step callables for the benchmark, and what happens without the extra."""

import importlib
import sys

import numpy as np
import pytest

import ffct
from ffct.peers import (
    PEERS,
    DrakeModel,
    PeerModelError,
    PeerUnavailableError,
    SpartModel,
    peer_controller,
    peer_step_callables,
)
from ffct.tasks import endpoint_tasks


def importable(module):
    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True


HAVE_PEERS = importable("SPARTpy") and importable("pydrake.multibody.plant")
needs_peers = pytest.mark.skipif(not HAVE_PEERS, reason="spartpy or drake not installed "
                                 "(extra 'peers')")


@needs_peers
@pytest.mark.parametrize("robot,kind", [("spacecraft-7dof", "position"),
                                        ("spacecraft-dual-7dof", "pose")])
def test_peer_steps_give_ffct_torques(robot, kind):
    steps = peer_step_callables(robot, kind, seed=3)
    assert set(steps.steps) == set(PEERS) and not steps.missing
    tau = steps.ffct().tau
    for name, step in steps.steps.items():
        assert steps.tau_error[name] < 1e-9 * max(1.0, np.abs(tau).max())
        assert np.allclose(step().tau, tau, rtol=0, atol=1e-9 * max(1.0, np.abs(tau).max()))


@needs_peers
def test_peer_steps_report_a_robot_a_peer_cannot_model():
    steps = peer_step_callables("panda-spacecraft", "position", peers=("spartpy",))
    assert steps.steps == {}
    assert "the SPART peer" in steps.missing["spartpy"]


def test_unknown_peer_is_rejected():
    robot = ffct.load("spacecraft-7dof")
    with pytest.raises(PeerModelError, match="unknown peer 'spart'; peers are: spartpy, drake"):
        peer_controller("spart", robot, endpoint_tasks(robot))


def test_missing_packages_are_reported(monkeypatch):
    robot = ffct.load("spacecraft-7dof")
    monkeypatch.setitem(sys.modules, "SPARTpy", None)
    with pytest.raises(PeerUnavailableError, match="the spartpy peer needs the 'spartpy' "
                       r"package: pip install 'ffct\[peers\]'"):
        SpartModel(robot)
    monkeypatch.setitem(sys.modules, "pydrake.multibody", None)
    with pytest.raises(PeerUnavailableError, match="the drake peer needs the 'drake' "
                       r"package: pip install 'ffct\[peers\]'"):
        DrakeModel(robot)
    steps = peer_step_callables("spacecraft-7dof")
    assert steps.steps == {} and set(steps.missing) == set(PEERS)
