"""``ffct.mujoco.Controller``: ffct's control in a user's own MuJoCo loop."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.errors import ConfigurationError, MujocoModelError

mujoco = pytest.importorskip("mujoco", reason="the 'mujoco' extra is not installed "
                             "(pip install 'ffct[mujoco]')")

import ffct.mujoco  # noqa: E402 - after the skip

BOX = ('<body name="box" pos="2 0 0"><freejoint name="box_free"/>'
       '<inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/></body>')
MOTORS = "".join(f'<motor joint="{side}_joint{k}" gear="{20 + k}"/>'
                 for side in ("left", "right") for k in range(1, 8))
TASKS = [ffct.EndpointTask("left_tool", "pose"), ffct.EndpointTask("right_tool", "position")]


def scene(robot: ffct.Robot, motors: bool = False, gravity: bool = False):
    """A user's scene: the robot, a free box beside it, maybe motors and gravity."""
    xml = ffct.mujoco.robot_mjcf(robot).replace("</worldbody>", BOX + "</worldbody>")
    if motors:
        xml = xml.replace("</mujoco>", f"<actuator>{MOTORS}</actuator></mujoco>")
    if gravity:
        xml = xml.replace('gravity="0 0 0"', 'gravity="0 0 -9.81"')
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(5)
    q = ffct.ready_configuration(robot)
    data.qpos[:3] = [0.1, -0.2, 0.3]
    quat = rng.normal(size=4)
    data.qpos[3:7] = quat / np.linalg.norm(quat)
    data.qpos[7:21] = q[7:] + 0.05 * rng.normal(size=14)
    data.qvel[:20] = 0.1 * rng.normal(size=20)
    mujoco.mj_forward(model, data)
    return model, data


def test_lazy_module_alias():
    assert ffct.mujoco.Controller is __import__("ffct.integrations.mujoco",
                                                fromlist=["Controller"]).Controller


def test_torques_are_ffcts_and_only_the_robots_forces_are_written(dual):
    model, data = scene(dual)
    data.qfrc_applied[20:] = 7.0  # the box's: the user's business
    control = ffct.mujoco.Controller(model, data, TASKS, robot=dual, controller="simplified")
    result = control.step()
    q, v = control.read()
    expected = control.tracker.step(float(data.time), q, v).tau
    np.testing.assert_array_equal(result.tau, expected)
    np.testing.assert_array_equal(data.qfrc_applied[20:], 7.0)
    np.testing.assert_array_equal(data.qfrc_applied[:6], 0.0)  # no force on the body
    np.testing.assert_array_equal(data.qfrc_applied[6:20], result.tau)  # same joint order
    assert control.comparison is not None and control.comparison.mass_matrix_error < 1e-12


def test_full_order_torques_give_the_desired_accelerations_in_mujoco(dual):
    """MuJoCo's own dynamics under ffct's torques: the tasks accelerate as commanded."""
    model, data = scene(dual)
    control = ffct.mujoco.Controller(model, data, TASKS, robot=dual)
    control.step()
    q, v = control.read()
    a_des, _ = control.tracker.desired(float(data.time), q, v)
    mujoco.mj_forward(model, data)
    qdd = control.state.acceleration_to_pinocchio(q, v, data.qacc)
    from ffct.simulation.plant import task_accelerations

    frames = [dual.frame_id(t.frame) for t in TASKS]
    got = task_accelerations(dual, frames, [list(t.rows) for t in control.controller.tasks],
                             q, v, qdd)
    np.testing.assert_allclose(got, a_des, atol=1e-8 * max(1.0, np.abs(a_des).max()))
    # and the momentum rate is zero: the box untouched, the robot's momentum constant
    pin.computeCentroidalMomentumTimeVariation(dual.model, dual.model.createData(), q, v, qdd)
    data2 = dual.model.createData()
    pin.computeCentroidalMomentumTimeVariation(dual.model, data2, q, v, qdd)
    np.testing.assert_allclose(data2.dhg.vector, 0.0, atol=1e-8)


def test_ctrl_through_motors_divides_by_the_gear(dual):
    model, data = scene(dual, motors=True)
    control = ffct.mujoco.Controller(model, data, TASKS, robot=dual, actuation="ctrl")
    result = control.step()
    gears = np.array([20 + k for _ in range(2) for k in range(1, 8)], dtype=float)
    np.testing.assert_allclose(data.ctrl * gears, result.tau, rtol=1e-14)
    np.testing.assert_array_equal(data.qfrc_applied, 0.0)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.qfrc_actuator[6:20], result.tau, rtol=1e-12)


def test_a_closed_loop_in_the_users_mujoco_tracks_a_circle(dual):
    model, data = scene(dual)
    data.qpos[:7] = [0, 0, 0, 1, 0, 0, 0]
    data.qpos[7:21] = ffct.ready_configuration(dual)[7:]
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    q = ffct.ready_configuration(dual)
    right = dual.frame_placement(q, "right_tool")
    left = dual.frame_placement(q, "left_tool")
    circle = ffct.Circle(right.translation - [0, 0, 0.05], 0.05, 4.0, normal=(1, 0, 0),
                         phase=math.pi / 2, ramp=1.0)
    control = ffct.mujoco.Controller(
        model, data, TASKS, [ffct.HoldPoint(left.translation, rotation=left.rotation), circle],
        robot=dual)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "right_tool")
    worst = 0.0
    for k in range(2000):
        if k % 16 == 0:
            control.step()
        mujoco.mj_step(model, data)
        if data.time > 1.0:
            worst = max(worst, float(np.linalg.norm(data.site_xpos[site]
                                                    - circle(data.time).position)))
    assert worst < 1e-3, worst
    moved = float(np.linalg.norm(data.site_xpos[site] - right.translation))
    assert moved > 0.02  # it went round


def test_the_controller_checks_the_users_model(dual, ur5_robot):
    model, data = scene(dual)
    with pytest.raises(MujocoModelError, match=r"MuJoCo model of 'ur5': 2 bodies have a free "
                       r"joint; the robot's body must be named like its root link \(base, "
                       r"base_link, world\)"):
        ffct.mujoco.Controller(model, data, TASKS, robot=ur5_robot)
    # the dual-arm robot's body named like the UR5's root link: the joints do not match
    renamed = mujoco.MjModel.from_xml_string(
        ffct.mujoco.robot_mjcf(dual).replace('<body name="body"', '<body name="base_link"'))
    with pytest.raises(MujocoModelError, match="joint 'shoulder_pan_joint' of the Pinocchio "
                       "model has no MuJoCo joint of that name"):
        ffct.mujoco.Controller(renamed, mujoco.MjData(renamed), TASKS, robot=ur5_robot)
    with pytest.raises(MujocoModelError, match="the MuJoCo model is not this robot"):
        ffct.mujoco.Controller(model, data, TASKS, robot=dual.with_scaled_masses(arms=1.01))
    with pytest.raises(ConfigurationError, match=r"the MuJoCo model's gravity \[0.0, 0.0, "
                       r"-9.81\] m/s\^2 is not the robot's"):
        ffct.mujoco.Controller(*scene(dual, gravity=True), TASKS, robot=dual)
    with pytest.raises(ConfigurationError, match="'ctrl' needs a motor .* none on: "
                       "left_joint1, left_joint2"):
        ffct.mujoco.Controller(model, data, TASKS, robot=dual, actuation="ctrl")
    with pytest.raises(ConfigurationError, match="unknown 'torque'; choose one of: "
                       "qfrc_applied, ctrl"):
        ffct.mujoco.Controller(model, data, TASKS, robot=dual, actuation="torque")


@pytest.fixture(scope="module")
def ur5_robot() -> ffct.Robot:
    return ffct.load("ur5")
