"""The peers' convention mapping on a URDF that uses every part of it.

A base whose centre of mass is off its link frame and whose inertial frame is turned
(SPART's base frame then differs from Pinocchio's body frame), a continuous joint
(Pinocchio's q = (cos, sin), the peers' one angle), a prismatic joint, a turned link
inertial and a massless tool link without ``<inertial>`` (which SPART's parser needs).
"""

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.controllers import FullOrderController
from ffct.tasks import EndpointTask

URDF = """<robot name="conventions">
  <link name="body"><inertial>
    <origin xyz="0.1 -0.05 0.02" rpy="0.3 -0.2 0.5"/><mass value="50"/>
    <inertia ixx="4" ixy="0.3" ixz="-0.2" iyy="5" iyz="0.1" izz="6"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="body"/><child link="l1"/>
    <origin xyz="0.4 0 0.1" rpy="0 0.4 0"/><axis xyz="0 0 1"/></joint>
  <link name="l1"><inertial><origin xyz="0 0 0.15"/><mass value="3"/>
    <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="1"/></joint>
  <link name="l2"><inertial><origin xyz="0.2 0 0" rpy="0.1 0.2 -0.3"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial></link>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.4 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.2" effort="50" velocity="1"/></joint>
  <link name="l3"><inertial><origin xyz="0.05 0 0"/><mass value="1"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial></link>
  <joint name="tool_joint" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0.1 0.02 0"/></joint>
  <link name="tool"/>
</robot>
"""


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    path = tmp_path_factory.mktemp("urdf") / "conventions.urdf"
    path.write_text(URDF)
    return ffct.load_robot(path)


def states(robot, seed=21, count=6):
    rng = np.random.default_rng(seed)
    j1 = robot.model.idx_qs[robot.joint_id("j1")]
    for _ in range(count):
        q = pin.neutral(robot.model)
        q[:3] = rng.standard_normal(3)
        quat = rng.standard_normal(4)
        q[3:7] = quat / np.linalg.norm(quat)
        theta = rng.uniform(-np.pi, np.pi)
        q[j1:j1 + 2] = np.cos(theta), np.sin(theta)
        q[robot.model.idx_qs[robot.joint_id("j2")]] = rng.uniform(-1.5, 1.5)
        q[robot.model.idx_qs[robot.joint_id("j3")]] = rng.uniform(-0.2, 0.2)
        yield q, 0.5 * rng.standard_normal(robot.nv), rng.standard_normal(3)


@pytest.mark.parametrize("peer", ["spartpy", "drake"])
def test_peer_torques_equal_full_order_on_every_convention(robot, peer):
    pytest.importorskip({"spartpy": "SPARTpy", "drake": "pydrake"}[peer],
                        reason=f"{peer} not installed (extra 'peers')")
    from ffct.peers import peer_controller
    assert robot.model.nqs[robot.joint_id("j1")] == 2  # Pinocchio's continuous joint
    tasks = [EndpointTask("tool", "position")]
    full = FullOrderController(robot, tasks)
    ctrl = peer_controller(peer, robot, tasks)
    for q, v, a in states(robot):
        tau = full.compute(q, v, a).tau
        assert np.abs(ctrl.compute(q, v, a).tau - tau).max() <= 1e-9 * max(1, np.abs(tau).max())


def test_spart_base_frame_is_the_turned_inertial_frame(robot):
    pytest.importorskip("SPARTpy", reason="spartpy not installed (extra 'peers')")
    from ffct.peers import SpartModel
    sp = SpartModel(robot)
    model, data = robot.model, robot.model.createData()
    rot_c = pin.rpy.rpyToMatrix(0.3, -0.2, 0.5)
    for q, v, _ in states(robot, count=2):
        s = sp.state(q, v)
        body = pin.XYZQUATToSE3(q[:7])
        assert np.allclose(s.R0, body.rotation @ rot_c, atol=1e-12)
        assert np.allclose(s.r0, body.act(np.array([0.1, -0.05, 0.02])), atol=1e-12)
        k = sp.kinematics(s)
        t = sp.velocity_map(q)
        h = sp.mass_matrix(k)
        assert np.allclose(t.T @ h @ t, pin.crba(model, data, q), rtol=0, atol=1e-11)
        c0, cm = sp.inverse_dynamics(k, *sp.accelerations(k, np.zeros(6), np.zeros(3)))
        bias = t.T @ (np.concatenate([c0, cm]) + h @ sp.acceleration_offset(q, v))
        assert np.allclose(bias, pin.nonLinearEffects(model, data, q, v), rtol=0, atol=1e-11)
