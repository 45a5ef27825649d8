"""PD law, references, and the closed loop they make with an exact CT controller."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.controllers import FullOrderController, SimplifiedController, TaskState
from ffct.feedback import Circle, HoldPoint, ReferenceSample, TaskSpacePD, Tracker, Trajectory
from ffct.tasks import EndpointTask, endpoint_tasks


@pytest.mark.parametrize("ramp", [0.0, 0.8])
def test_circle_reference_is_consistent(ramp):
    c = Circle(center=(0.5, 0.1, 0.2), radius=0.05, period=2.0, normal=(0, 1, 1), ramp=ramp,
               phase=0.3)
    h = 1e-5
    for t in (0.0, 0.1, 0.5, 0.79, 0.81, 1.7, 3.0):
        s = c(t)
        assert np.linalg.norm(s.position - c.center) == pytest.approx(0.05)
        assert abs((s.position - c.center) @ np.array([0, 1, 1])) < 1e-12  # in its plane
        ds = (c(t + h).position - c(t - h).position) / (2 * h)
        np.testing.assert_allclose(s.velocity, ds, atol=1e-8)
        dv = (c(t + h).velocity - c(t - h).velocity) / (2 * h)
        np.testing.assert_allclose(s.acceleration, dv, atol=1e-5)
    if ramp:
        np.testing.assert_allclose(c(0.0).velocity, 0.0, atol=1e-15)  # starts at rest
    full_speed = 2 * math.pi * 0.05 / 2.0
    assert np.linalg.norm(c(2.0).velocity) == pytest.approx(full_speed)


def test_references_validate_their_input():
    with pytest.raises(ffct.ConfigurationError, match="radius and period must be positive"):
        Circle((0, 0), radius=-1.0, period=1.0)
    with pytest.raises(ffct.ConfigurationError, match="finite 2- or 3-vector"):
        HoldPoint((0.0, np.nan))
    with pytest.raises(ffct.ConfigurationError, match="must return a ReferenceSample"):
        Trajectory(lambda t: 3.0)(0.0)
    traj = Trajectory(lambda t: ((t, 0), (1, 0), (0, 0)))
    np.testing.assert_allclose(traj(2.0).position, [2.0, 0.0, 0.0])


def test_pd_law_matches_the_paper_formula():
    pd = TaskSpacePD()
    assert (pd.kp, pd.kv) == (100.0, 22.0)
    rot = pin.utils.rpyToMatrix(0.1, -0.2, 0.3)
    state = TaskState(np.array([0.1, 0.2, 0.3]), rot, np.array([1.0, 0.0, -1.0]),
                      np.array([0.0, 0.5, 0.0]))
    ref = ReferenceSample(np.array([0.2, 0.2, 0.2]), np.array([0.5, 0.5, 0.5]),
                          np.array([1.0, 2.0, 3.0]), np.eye(3), np.zeros(3), np.zeros(3))
    a = pd.full(state, ref)
    np.testing.assert_allclose(a[:3], ref.acceleration + 22 * (ref.velocity
                                                               - state.linear_velocity)
                               + 100 * (ref.position - state.position))
    err = a[3:] + 22 * state.angular_velocity  # the orientation part, kp * log3(R_ref R^T)
    np.testing.assert_allclose(pin.exp3(err / 100.0) @ rot, ref.rotation, atol=1e-12)


def _simulate(robot, controller, tracker, q, v, duration, dt=1e-3):
    """Semi-implicit Euler on pin.aba, torques held over each 1 ms step."""
    m, d = robot.model, robot.model.createData()
    errors = []
    for k in range(int(round(duration / dt))):
        t = k * dt
        res = tracker.step(t, q, v)
        a = pin.aba(m, d, q, v, res.applied_force())
        v = v + dt * a
        q = pin.integrate(m, q, dt * v)
        states = controller.task_state(q, v)
        errors.append(np.concatenate([s.position - r(t + dt).position
                                      for s, r in zip(states, tracker.references,
                                                      strict=True)]))
    return np.array(errors)


def test_exact_ct_makes_the_error_a_second_order_system():
    """Full-order CT on the exact plant: e'' + 22 e' + 100 e = 0 in every task row."""
    robot = ffct.load("planar-two-arm")
    ctrl = FullOrderController(robot, endpoint_tasks(robot))
    q = ffct.ready_configuration(robot)
    v = np.zeros(robot.nv)
    start = [s.position for s in ctrl.task_state(q, v)]
    offset = np.array([0.01, -0.005, 0.0])
    tracker = Tracker(ctrl, [HoldPoint(start[0] + offset), HoldPoint(start[1])])
    err = _simulate(robot, ctrl, tracker, q, v, duration=0.6)
    r1, r2 = -11 + math.sqrt(21), -11 - math.sqrt(21)  # roots of s^2 + 22 s + 100
    e0 = -offset[0]
    for k in (99, 299, 599):  # t = 0.1, 0.3, 0.6 s
        t = (k + 1) * 1e-3
        analytic = e0 * (r2 * math.exp(r1 * t) - r1 * math.exp(r2 * t)) / (r2 - r1)
        assert err[k, 0] == pytest.approx(analytic, rel=2e-2)
        assert err[k, 1] == pytest.approx(-offset[1] / e0 * analytic, rel=2e-2)
    assert np.abs(err[:, 2:]).max() < 1e-6  # no coupling into the other arm


def test_tracker_validates_references():
    robot = ffct.load("spacecraft-7dof")
    ctrl = SimplifiedController(robot, [EndpointTask("arm_tool", "pose")])
    with pytest.raises(ffct.TaskError, match="1 tasks .* need as many references, got 2"):
        Tracker(ctrl, [HoldPoint((1, 0, 0)), HoldPoint((1, 0, 0))])
    with pytest.raises(ffct.TaskError, match="controls orientation: its reference needs a rot"):
        Tracker(ctrl, [HoldPoint((1, 0, 0))])
    tracker = Tracker(ctrl, [HoldPoint((1.8, 0.0, 0.1), rotation=np.eye(3))])
    a, samples = tracker.desired(0.0, ffct.ready_configuration(robot), np.zeros(robot.nv))
    assert a.shape == (6,) and len(samples) == 1
