"""Thrusters: momentum rate, locked-robot body acceleration, Eqs. (7)-(8) and (13)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ffct.analysis.open_loop import open_loop_error
from ffct.analysis.paper import paper_case
from ffct.analysis.thrusters import (
    OscillatingThrust,
    ThrustPlant,
    locked_body_acceleration,
    momentum_rate_of_body_wrench,
    thrust_experiment,
)
from ffct.catalog import load, ready_configuration
from ffct.controllers import (
    FullOrderController,
    KnownBodyAccelerationController,
    SimplifiedController,
)
from ffct.errors import ConfigurationError
from ffct.simulation.plant import FreeFloatingPlant


@pytest.fixture(scope="module")
def planar():
    case = paper_case()
    return case.setup.robot, case.setup.q, list(case.setup.tasks), case.frame


def _centroidal_rate(robot, q, qdd):
    """Momentum rate A_g qdd at rest (independent of the module under test)."""
    ag = pin.computeCentroidalMap(robot.model, robot.model.createData(), q)
    rate = ag @ qdd
    return rate if robot.base == "free-flyer" else rate[[0, 1, 5]]


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-7dof"])
def test_momentum_rate_is_what_the_plant_does_under_the_wrench(name):
    robot = load(name)
    rng = np.random.default_rng(3)
    q = pin.integrate(robot.model, ready_configuration(robot), 0.3 * rng.standard_normal(robot.nv))
    w = rng.standard_normal(robot.body_nv) * 5.0
    qdd = FreeFloatingPlant(robot).forward_dynamics(q, np.zeros(robot.nv),
                                                   np.zeros(robot.n_joints), w)
    np.testing.assert_allclose(momentum_rate_of_body_wrench(robot, q, w),
                               _centroidal_rate(robot, q, qdd), atol=1e-10)


def test_momentum_rate_and_locked_acceleration_by_hand(planar):
    robot, q, _, _ = planar
    com_x = robot.com(q)[0]
    # a force along world y at the body origin has a moment -10 com_x about the centre of mass
    np.testing.assert_allclose(momentum_rate_of_body_wrench(robot, q, [0.0, 10.0, 0.0]),
                               [0.0, 10.0, -10.0 * com_x], atol=1e-12)
    # along x, through the centre of mass (it lies on the body's x axis): pure translation
    assert abs(robot.com(q)[1]) < 1e-12
    np.testing.assert_allclose(locked_body_acceleration(robot, q, [10.0, 0.0, 0.0]),
                               [10.0 / 54.52, 0.0, 0.0], atol=1e-12)
    with pytest.raises(ConfigurationError, match=r"expected a body wrench of shape \(3,\) for "
                                                 "base 'planar', got \\(6,\\)"):
        ThrustPlant(robot, np.zeros(6))


def test_full_order_residual_is_the_commanded_wrench(planar):
    """Eqs. (7)-(8): momentum rate asked = the thrust's; the body residual is the thrust."""
    robot, q, tasks, _ = planar
    v = np.zeros(robot.nv)
    w = np.array([3.0, -2.0, 0.7])
    full = FullOrderController(robot, tasks)
    rate = momentum_rate_of_body_wrench(robot, q, w)
    res = full.compute(q, v, np.zeros(full.task_dim), momentum_rate=rate)
    np.testing.assert_allclose(res.body_wrench_residual, w, atol=1e-12)
    err = open_loop_error(full, ThrustPlant(robot, w), q, v, compute_kwargs={"momentum_rate": rate})
    np.testing.assert_allclose(err.T, np.eye(full.task_dim), atol=1e-12)
    np.testing.assert_allclose(err.f_nl, 0.0, atol=1e-12)


def test_eq13_removes_most_of_the_thrusts_f_nl(planar):
    robot, q, tasks, frame = planar
    v = np.zeros(robot.nv)
    w = np.array([10.0, 0.0, 0.0])
    plant = ThrustPlant(robot, w)
    eq12 = open_loop_error(SimplifiedController(robot, tasks), plant, q, v).block(frame)
    # at rest with a_des = 0 the simplified controller applies no torque: f_NL is the
    # endpoint's acceleration under the thrust alone
    qdd = FreeFloatingPlant(robot).forward_dynamics(q, v, np.zeros(robot.n_joints), w)
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q, v, qdd)
    alone = pin.getFrameClassicalAcceleration(robot.model, data, robot.frame_id(frame),
                                              pin.LOCAL_WORLD_ALIGNED).linear[:2]
    np.testing.assert_allclose(eq12.f_nl, alone, atol=1e-12)
    eq13 = open_loop_error(KnownBodyAccelerationController(robot, tasks), plant, q, v,
                           compute_kwargs={"body_accel": locked_body_acceleration(robot, q, w)}
                           ).block(frame)
    assert np.linalg.norm(eq13.f_nl) < 0.05 * np.linalg.norm(eq12.f_nl)
    np.testing.assert_allclose(eq13.T, eq12.T, atol=1e-12)


def test_oscillating_thrust():
    w = OscillatingThrust(10.0, 2.0, axis=1, size=3)
    np.testing.assert_allclose(w(0.0), [0.0, 10.0, 0.0])
    np.testing.assert_allclose(w(0.5), [0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(w(1.0), [0.0, -10.0, 0.0])


def test_thrust_experiment_orders_the_controllers():
    runs = thrust_experiment(duration=3.0)
    e = {k: r.max_error() for k, r in runs.items()}
    assert e["simplified, Eq. 13"] < 0.2 * e["simplified, Eq. 12"]
    assert e["full, Eqs. 7-8"] < 0.2 * e["full, thrust not modelled"]
    assert e["full, Eqs. 7-8"] < 2.5 * e["full, no thrust"]
