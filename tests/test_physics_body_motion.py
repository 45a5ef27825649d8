"""The simplified controller's assumed body motion (``body_motion=``) against the physics.

A free body that spins while its centre of mass drifts moves in a straight line: in
body axes its twist changes. The paper's Eq. (9) (``"zero"``) takes the body frame's
inertial acceleration as zero; ``"free-drift"`` is the body's own torque-free motion;
``"constant-twist"`` keeps the twist constant in body axes (the earlier behaviour).
The formulas are checked against hand-computed values and against Pinocchio, then
the controllers against the plant with the body 1e6 times heavier, where the body's
own motion is all that is left of its dynamics.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.controllers import (
    BODY_MOTIONS,
    BodyMotion,
    CooperativeSimplifiedController,
    FullOrderController,
    KnownBodyAccelerationController,
    SimplifiedController,
    VelocityNeglectingController,
)
from ffct.simulation.closed_chain import ClosedChainPlant
from ffct.simulation.scenarios.cooperative import cooperative_system
from ffct.tasks import LWA, endpoint_tasks


@pytest.fixture(scope="module")
def robots():
    return {name: ffct.load(name) for name in ("planar-two-arm", "spacecraft-dual-7dof")}


def body_alone(robot):
    """A model of the robot's body only (its inertia, its root joint), no gravity."""
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    joint = pin.JointModelPlanar() if robot.base == "planar" else pin.JointModelFreeFlyer()
    j = model.addJoint(0, joint, pin.SE3.Identity(), "body")
    model.appendBodyToJoint(j, robot.model.inertias[robot.body_joint_id], pin.SE3.Identity())
    return model


def state(robot, rng, body_twist):
    """Near the ready pose, random joint velocities, the given body twist (body frame)."""
    q = pin.integrate(robot.model, ffct.ready_configuration(robot),
                      0.2 * rng.standard_normal(robot.nv))
    v = 0.5 * rng.standard_normal(robot.nv)
    v[: robot.body_nv] = body_twist
    return q, v


def spin_and_drift(robot, spin=1.0, drift=0.5):
    """Body twist (body frame): spinning about body z, the centre of mass drifting along x.

    ``spin`` [rad/s], ``drift`` [m/s]: the drift is perpendicular to the spin.
    """
    if robot.base == "planar":
        com = robot.body_com[:2]
        w = spin
        v_origin = np.array([drift, 0.0]) - w * np.array([-com[1], com[0]])  # v_c - w x c
        return np.r_[v_origin, w]
    omega = np.array([0.0, 0.0, spin])
    return np.r_[np.array([drift, 0.0, 0.0]) - np.cross(omega, robot.body_com), omega]


def tumbling(robot):
    """Body twist of a tumble about a non-principal axis, the centre of mass drifting."""
    omega = np.array([0.3, 0.4, 0.8])  # the bus's principal axes are its body axes
    return np.r_[np.array([0.2, -0.1, 0.3]) - np.cross(omega, robot.body_com), omega]


def endpoint_error(robot, controller, q, v, a_des):
    """Plant (pin.aba, no body force) minus desired task accelerations, LWA."""
    m, d = robot.model, robot.model.createData()
    res = controller.compute(q, v, a_des)
    qdd = pin.aba(m, d, q, v, res.applied_force())
    pin.forwardKinematics(m, d, q, v, qdd)
    acc = np.concatenate([pin.getFrameClassicalAcceleration(m, d, t.frame_id, LWA).vector[
        list(t.rows)] for t in controller.tasks])
    return acc - a_des


# ---------------------------------------------------------------- the formulas
def test_zero_is_eq_9_planar_hand_computed(robots):
    motion = BodyMotion(robots["planar-two-arm"], "zero")
    v = np.array([0.3, -0.4, 0.7, 1.0, 2.0, 3.0, 4.0])
    # [w vy, -w vx, 0] = [0.7 * -0.4, -0.7 * 0.3, 0]
    np.testing.assert_allclose(motion(v), [-0.28, -0.21, 0.0], atol=1e-15)


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_zero_means_no_inertial_acceleration_of_the_body_frame(robots, name):
    """Pinocchio's classical acceleration of the body frame, world axes, is zero."""
    robot = robots[name]
    q, v = state(robot, np.random.default_rng(1), tumbling(robot) if robot.base != "planar"
                 else np.array([0.3, -0.4, 0.7]))
    qdd = np.zeros(robot.nv)
    qdd[: robot.body_nv] = BodyMotion(robot, "zero")(v)
    m, d = robot.model, robot.model.createData()
    pin.forwardKinematics(m, d, q, v, qdd)
    root = m.getFrameId(m.names[robot.body_joint_id])
    np.testing.assert_allclose(pin.getFrameClassicalAcceleration(m, d, root, LWA).vector,
                               0.0, atol=1e-14)
    if robot.base != "planar":
        np.testing.assert_allclose(BodyMotion(robot, "zero")(v)[:3],
                                   -np.cross(v[3:6], v[:3]), atol=1e-15)


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_free_drift_is_the_torque_free_motion_of_the_body_alone(robots, name):
    """Against pin.aba on a model of the body alone, and the centre-of-mass closed form."""
    robot = robots[name]
    rng = np.random.default_rng(2)
    body = body_alone(robot)
    inertia = robot.model.inertias[robot.body_joint_id]
    c, ic = inertia.lever, inertia.inertia
    motion = BodyMotion(robot, "free-drift")
    for _ in range(5):
        v = rng.standard_normal(robot.nv)
        nb = robot.body_nv
        got = motion(v)
        expected = pin.aba(body, body.createData(), pin.neutral(body), v[:nb], np.zeros(nb))
        np.testing.assert_allclose(got, expected, atol=1e-12)
        if robot.base == "planar":  # [w vy + w^2 c_x, -w vx + w^2 c_y, 0]
            vx, vy, w = v[:3]
            closed = [w * vy + w * w * c[0], -w * vx + w * w * c[1], 0.0]
        else:  # Euler about the centre of mass; the centre of mass at constant velocity
            vo, w = v[:3], v[3:6]
            dw = -np.linalg.solve(ic, np.cross(w, ic @ w))
            closed = np.r_[-np.cross(w, vo + np.cross(w, c)) - np.cross(dw, c), dw]
        np.testing.assert_allclose(got, closed, atol=1e-12)


def test_planar_free_drift_hand_computed(robots):
    """A planar body with its centre of mass at (0.1, -0.05) m, turning at 2 rad/s."""
    model = robots["planar-two-arm"].model.copy()
    model.inertias[1] = pin.Inertia(10.0, np.array([0.1, -0.05, 0.0]), np.diag([1.0, 1.0, 0.5]))
    robot = ffct.Robot(model, "planar")
    v = np.r_[1.0, 0.3, 2.0, np.zeros(4)]
    # [w vy + w^2 cx, -w vx + w^2 cy, 0] = [2 * 0.3 + 4 * 0.1, -2 * 1 - 4 * 0.05, 0]
    np.testing.assert_allclose(BodyMotion(robot, "free-drift")(v), [1.0, -2.2, 0.0],
                               atol=1e-14)
    # Eq. (9): [w vy, -w vx, 0], whatever the centre of mass
    np.testing.assert_allclose(BodyMotion(robot, "zero")(v), [0.6, -2.0, 0.0], atol=1e-15)


def test_constant_twist_and_the_choices():
    assert tuple(BODY_MOTIONS) == ("zero", "free-drift", "constant-twist")
    robot = ffct.load("spacecraft-7dof")
    np.testing.assert_array_equal(BodyMotion(robot, "constant-twist")(np.ones(robot.nv)), 0.0)
    with pytest.raises(ffct.TaskError, match="unknown body_motion 'still'; choose one of: "
                                             "zero, free-drift, constant-twist"):
        SimplifiedController(robot, endpoint_tasks(robot), body_motion="still")
    with pytest.raises(TypeError, match="body_motion"):
        KnownBodyAccelerationController(robot, endpoint_tasks(robot), body_motion="zero")


@pytest.mark.parametrize("motion", list(BODY_MOTIONS))
def test_the_plan_carries_the_assumed_body_acceleration(robots, motion):
    robot = robots["spacecraft-dual-7dof"]
    q, v = state(robot, np.random.default_rng(3), tumbling(robot))
    ctrl = SimplifiedController(robot, endpoint_tasks(robot), body_motion=motion)
    res = ctrl.compute(q, v, np.zeros(ctrl.task_dim))
    np.testing.assert_allclose(res.qdd[:6], BodyMotion(robot, motion)(v), atol=1e-15)
    # the velocity ablation's model has the body at rest: every choice gives zero
    abl = VelocityNeglectingController(robot, endpoint_tasks(robot), body_motion=motion)
    np.testing.assert_array_equal(abl.compute(q, v, np.zeros(6)).qdd[:6], 0.0)


# ---------------------------------------------------------------- against the plant
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_planar_spin_and_drift_heavy_body(robots, seed):
    """Body x1e6 spinning at 1 rad/s, drifting at 0.5 m/s: "zero" and "free-drift" exact."""
    heavy = robots["planar-two-arm"].with_scaled_masses(body=1e6)
    rng = np.random.default_rng(seed)
    q, v = state(heavy, rng, spin_and_drift(heavy))
    tasks = endpoint_tasks(heavy)
    a_des = rng.standard_normal(4)
    errors = {m: np.abs(endpoint_error(heavy, SimplifiedController(heavy, tasks, body_motion=m),
                                       q, v, a_des)).max() for m in BODY_MOTIONS}
    assert errors["zero"] < 1e-5
    assert errors["free-drift"] < 1e-4
    assert errors["constant-twist"] > 1e-2  # the earlier assumption: a circle


@pytest.mark.parametrize("twist", ["spin-and-drift", "tumbling"])
@pytest.mark.parametrize("seed", [0, 1])
def test_3d_heavy_body_free_drift_exact(robots, twist, seed):
    """The bus x1e6 (centre of mass off its origin): "free-drift" exact, the others not."""
    heavy = robots["spacecraft-dual-7dof"].with_scaled_masses(body=1e6)
    rng = np.random.default_rng(seed)
    body = spin_and_drift(heavy) if twist == "spin-and-drift" else tumbling(heavy)
    q, v = state(heavy, rng, body)
    tasks = endpoint_tasks(heavy, "pose")
    a_des = rng.standard_normal(12)
    errors = {m: np.abs(endpoint_error(heavy, SimplifiedController(heavy, tasks, body_motion=m),
                                       q, v, a_des)).max() for m in BODY_MOTIONS}
    assert errors["free-drift"] < 1e-4
    assert errors["zero"] > 1e-3 and errors["constant-twist"] > 1e-3


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_full_order_plans_the_free_drift_in_the_heavy_limit(robots, name):
    """The full-order controller solves for the body: x1e6, its plan is the free drift."""
    heavy = robots[name].with_scaled_masses(body=1e6)
    q, v = state(heavy, np.random.default_rng(4), tumbling(heavy) if heavy.base != "planar"
                 else spin_and_drift(heavy))
    tasks = endpoint_tasks(heavy)
    full = FullOrderController(heavy, tasks).compute(q, v, np.ones(len(tasks) * (
        2 if heavy.base == "planar" else 3)))
    np.testing.assert_allclose(full.qdd[: heavy.body_nv],
                               BodyMotion(heavy, "free-drift")(v), atol=1e-5)


def test_constant_twist_error_is_the_body_drift_seen_by_the_arms(robots):
    """The earlier behaviour's error, computed independently from the mass matrix.

    With qdd_b assumed 0 while the heavy body follows its free drift a_b, the arms'
    torques (unchanged) give qdd_m = plan - M_mm^-1 M_mb a_b, so the endpoint error is
    (J_b - J_m M_mm^-1 M_mb) a_b: 0.083 m/s^2 for the planar robot spinning at 1 rad/s
    and drifting at 0.5 m/s at the ready pose, arms at rest, whatever the body mass.
    """
    for factor in (1e6, 1e8):
        heavy = robots["planar-two-arm"].with_scaled_masses(body=factor)
        q = ffct.ready_configuration(heavy)
        v = np.zeros(heavy.nv)
        v[:3] = spin_and_drift(heavy)
        tasks = endpoint_tasks(heavy)
        ctrl = SimplifiedController(heavy, tasks, body_motion="constant-twist")
        err = endpoint_error(heavy, ctrl, q, v, np.zeros(4))
        m, d = heavy.model, heavy.model.createData()
        mass = pin.crba(m, d, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        jac = np.vstack([pin.computeFrameJacobian(m, d, q, t.frame_id, LWA)[list(t.rows)]
                         for t in ctrl.tasks])
        drift = np.array([v[2] * v[1], -v[2] * v[0], 0.0])  # the body at origin = CoM
        k = jac[:, :3] - jac[:, 3:] @ np.linalg.solve(mass[3:, 3:], mass[3:, :3])
        np.testing.assert_allclose(err, k @ drift, atol=1e-6)
        assert np.abs(err).max() == pytest.approx(0.0828, abs=5e-4)


def test_constant_twist_is_the_earlier_behaviour(robots):
    """qdd_b = 0: the same torques as Eq. (13) with a zero body acceleration."""
    robot = robots["spacecraft-dual-7dof"]
    q, v = state(robot, np.random.default_rng(5), tumbling(robot))
    tasks = endpoint_tasks(robot, "pose")
    a_des = np.random.default_rng(6).standard_normal(12)
    old = KnownBodyAccelerationController(robot, tasks, body_accel=np.zeros(6))
    new = SimplifiedController(robot, tasks, body_motion="constant-twist")
    np.testing.assert_allclose(new.compute(q, v, a_des).tau, old.compute(q, v, a_des).tau,
                               atol=1e-12)
    zero = SimplifiedController(robot, tasks).compute(q, v, a_des)
    assert np.abs(zero.tau - old.compute(q, v, a_des).tau).max() > 1e-3


@pytest.mark.parametrize("robot_name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_cooperative_free_drift_exact_on_a_tumbling_heavy_body(robot_name):
    system = cooperative_system(robot_name).with_scaled_masses(body=1e6)
    q, v = system.q_grasp.copy(), np.zeros(system.nv)
    nb = system.body_nv
    v[:nb] = spin_and_drift(system.robot) if system.planar else tumbling(system.robot)
    jac = system.closure_jacobian(q)
    rng = np.random.default_rng(7)
    v[nb:] = 0.2 * rng.standard_normal(system.nv - nb)
    v[nb:] -= np.linalg.pinv(jac[:, nb:]) @ (jac @ v)  # a velocity that keeps the grasp
    plant = ClosedChainPlant(system)
    errors = {}
    for motion in BODY_MOTIONS:
        ctrl = CooperativeSimplifiedController(system, body_motion=motion)
        rows = list(ctrl.tasks[0].rows)
        a_des = np.linspace(-1.0, 1.0, len(rows))
        res = ctrl.compute(q, v, a_des)
        acc = plant.object_acceleration(q, v, plant.forward_dynamics(q, v, res.tau))[rows]
        errors[motion] = np.abs(acc - a_des).max()
    assert errors["free-drift"] < 1e-4
    if system.planar:
        assert errors["zero"] < 1e-5
    assert errors["constant-twist"] > 1e-3
