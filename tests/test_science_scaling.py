"""Robots scaled in arm mass and reach: the helper behind the safety chart."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ffct.analysis.scaling import arm_mass, arm_to_body_ratio, scale_arms
from ffct.catalog import load, ready_configuration
from ffct.errors import AnalysisError, InvalidMassError


def _joint_inertia(robot, joint):
    """The arm's inertia about one joint axis, distal joints locked (a mass-matrix entry)."""
    q = ready_configuration(robot)
    m = pin.crba(robot.model, robot.model.createData(), q)
    i = robot.model.joints[robot.joint_id(joint)].idx_v
    return float(m[i, i])


@pytest.mark.parametrize(("name", "shoulder", "tip"), [
    ("planar-two-arm", "right_shoulder", "right"),
    ("spacecraft-7dof", "arm_joint1", "arm"),
])
def test_mass_ratio_and_reach(name, shoulder, tip):
    robot = load(name)
    k_ratio, s = 0.3, 1.7
    scaled = scale_arms(robot, k_ratio, s)
    assert arm_to_body_ratio(scaled) == pytest.approx(k_ratio, rel=1e-12)
    assert scaled.body_mass == robot.body_mass
    np.testing.assert_allclose(scaled.body_inertia, robot.body_inertia)
    k = k_ratio / arm_to_body_ratio(robot)
    assert arm_mass(scaled) == pytest.approx(k * arm_mass(robot))
    # at the same joint angles, the endpoint is s times further from the shoulder
    q = ready_configuration(robot)
    sh = robot.model.jointPlacements[robot.joint_id(shoulder)].translation
    body = robot.body_pose(q)
    mount = body.act(sh)
    far = np.linalg.norm(robot.endpoint_positions(q)[tip] - mount)
    far_s = np.linalg.norm(scaled.endpoint_positions(q)[tip] - mount)
    assert far_s == pytest.approx(s * far, rel=1e-12)
    # the arm's inertia about its shoulder axis: k s^2 times
    assert _joint_inertia(scaled, shoulder) == pytest.approx(
        k * s * s * _joint_inertia(robot, shoulder), rel=1e-12)


def test_reach_only_and_errors():
    robot = load("planar-two-arm")
    longer = scale_arms(robot, reach=2.0)
    assert arm_mass(longer) == pytest.approx(arm_mass(robot))
    with pytest.raises(InvalidMassError, match="reach must be positive and finite, got 0.0"):
        scale_arms(robot, reach=0.0)
    with pytest.raises(InvalidMassError, match="mass_ratio must be positive"):
        scale_arms(robot, -1.0)
    with pytest.raises(AnalysisError, match="scale_arms needs a robot without payloads"):
        scale_arms(robot.with_payload("right_tip", 1.0), 0.1)
    from ffct.analysis.fixed_base_limit import fixed_base_twin

    with pytest.raises(AnalysisError, match="scale_arms needs a free-floating robot"):
        scale_arms(fixed_base_twin(robot, ready_configuration(robot)), 0.1)
