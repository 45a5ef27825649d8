"""The peer toolkits (SPART, Drake) in the benchmark suite: equal torques, notes when absent."""

from __future__ import annotations

import importlib.util
import sys
from importlib import metadata

import numpy as np
import pytest

from ffct import UrdfRepairWarning, bench
from ffct.bench import SPART_ROBOT, case_callables
from ffct.bench.variants import BASELINES

HAVE_PEERS = all(importlib.util.find_spec(m) is not None for m in ("SPARTpy", "pydrake"))
needs_peers = pytest.mark.skipif(not HAVE_PEERS, reason="spartpy or drake not installed "
                                 "(extra 'peers')")
PEERS = ("spartpy", "drake")


def _assert_peers_give_ffct_torques(c: bench.CaseCallables) -> None:
    tau = c.fns["step:full-augmented"]().tau
    tol = 1e-9 * max(1.0, float(np.abs(tau).max()))
    for peer in PEERS:
        assert c.torque_error[peer] <= tol, peer
        assert np.allclose(c.fns[f"step:{peer}"]().tau, tau, rtol=0, atol=tol), peer
        # a peer is another library's kernels: the suite times its whole step only
        assert f"stage:{peer}" not in c.fns and f"floor:{peer}" not in c.fns


@needs_peers
@pytest.mark.parametrize(("robot", "kind"), [("spacecraft-7dof", "pose"),
                                             ("spacecraft-dual-7dof", "position"),
                                             ("spacecraft-2x7dof", "pose")])
def test_peer_rows_have_ffct_torques(robot, kind):
    c = case_callables(robot, kind, seed=4, mujoco=False)
    _assert_peers_give_ffct_torques(c)
    assert not set(PEERS) & set(c.notes)


@needs_peers
def test_spart_robot_case_is_the_peers_suite_state():
    from ffct.peers import peer_step_callables, spart_urdf

    c = case_callables(SPART_ROBOT, "position", seed=1, mujoco=False)
    _assert_peers_give_ffct_torques(c)
    assert (c.nv, c.arms, c.task_rows) == (13, 1, 3)
    assert "7 URDF repairs at load" in c.notes["robot"] and "Link_EE" in c.notes["robot"]
    # the suite's state of SPART's robot is the one the peers' own timing uses
    with pytest.warns(UrdfRepairWarning):
        theirs = peer_step_callables(str(spart_urdf()), "position", seed=1)
    assert np.allclose(theirs.ffct().tau, c.fns["step:full-augmented"]().tau, rtol=0,
                       atol=1e-12)


@needs_peers
def test_suite_row_times_the_peers_beside_ffct():
    row = bench.suite_row(bench.SuiteCase(SPART_ROBOT, "position"), repeats=2, target_s=1e-4,
                          mujoco=False)
    for peer in PEERS:
        assert row.timings[f"step:{peer}"].median > 0
        assert row.ratios[f"step:{peer}"] > 0
        assert peer not in row.floor_ratios
    assert row.ratios["step:simplified"] == 1.0
    table = bench.format_suite_table([row])
    assert "spartpy" in table.splitlines()[0] and "drake" in table.splitlines()[0]


@needs_peers
def test_peers_note_a_robot_they_cannot_model():
    c = case_callables("planar-two-arm", "xy", mujoco=False)
    for peer in PEERS:
        assert f"step:{peer}" not in c.fns
        assert c.notes[peer] == (f"the {'SPART' if peer == 'spartpy' else 'Drake'} peer models "
                                 "free-flyers only; robot 'planar-two-arm' has base 'planar'")


def test_absent_peers_are_notes_and_spart_robot_is_skipped(monkeypatch):
    monkeypatch.setitem(sys.modules, "SPARTpy", None)
    monkeypatch.setitem(sys.modules, "pydrake", None)
    c = case_callables("spacecraft-7dof", "position", mujoco=False)
    assert c.notes == {"spartpy": "spartpy is not installed (pip install 'ffct[peers]')",
                       "drake": "drake is not installed (pip install 'ffct[peers]')"}
    assert not any(k.endswith(("spartpy", "drake")) for k in c.fns)
    cases, skipped = bench.available_cases(bench.QUICK_CASES)
    assert SPART_ROBOT not in [x.robot for x in cases] and len(cases) == 2
    assert skipped == {SPART_ROBOT: "spartpy is not installed (pip install 'ffct[peers]'): "
                       "SPART's bundled robot ships with it"}


def test_peers_are_step_only_baselines_between_numpy_and_mujoco():
    names = [b.name for b in BASELINES]
    assert names == ["generalized-jacobian", "spartpy", "drake", "mujoco"]
    assert [b.stages for b in BASELINES if b.name in PEERS] == [("step",), ("step",)]


def test_machine_info_records_the_peer_versions():
    versions = bench.machine_info()["versions"]
    for dist in ("spartpy", "drake"):
        try:
            assert versions[dist] == metadata.version(dist)
        except metadata.PackageNotFoundError:
            assert dist not in versions
