"""The closed-chain plant and the cooperative system model, against hand-built physics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ffct
from ffct.objects import CooperativeSystem, RigidObject
from ffct.simulation.closed_chain import ClosedChainPlant, baumgarte_gains
from ffct.simulation.plant import Plant
from ffct.simulation.scenarios.paper import paper_cooperative_system

LWA = pin.LOCAL_WORLD_ALIGNED
seeds = st.integers(min_value=0, max_value=2**32 - 1)
NAMES = ["planar", "planar-rigid-point", "dual", "dual-rigid-point"]


@pytest.fixture(scope="module")
def systems():
    planar = paper_cooperative_system()
    q_planar = planar.robot_configuration(planar.q_grasp)
    dual = ffct.load("spacecraft-dual-7dof")
    q_dual = ffct.ready_configuration(dual)
    box = RigidObject.box(12.0, (0.15, 0.5, 0.2), com=(0.0, 0.02, -0.01), name="box")
    return {
        "planar": planar,
        "planar-rigid-point": CooperativeSystem.grasping(planar.robot, planar.object, q_planar,
                                                         kinds=("rigid", "point")),
        "dual": CooperativeSystem.grasping(dual, box, q_dual),
        "dual-rigid-point": CooperativeSystem.grasping(dual, box, q_dual,
                                                       kinds=("rigid", "point")),
    }


def closed_state(system, rng, spread=0.2, speed=1.0):
    q = pin.integrate(system.model, system.q_grasp, spread * rng.standard_normal(system.nv))
    return system.project(q, speed * rng.standard_normal(system.nv))


def random_torques(system, rng, scale=1.0):
    """Torques in system coordinates (the plant's input) and the generalized force.

    The pin joint's entry is random too: the plant must ignore it.
    """
    tau = scale * rng.standard_normal(system.assembly.n_joints)
    force = np.zeros(system.nv)
    force[system.body_nv:] = tau
    force[system.passive_v] = 0.0
    return tau, force


def kkt_dynamics(system, q, v, force, kp=0.0, kd=0.0):
    """``M qdd + h = force + J_c^T lambda``, ``J_c qdd = -J_c-dot v - Kp e - Kd e-dot``.

    Written from crba, the bias forces and the two frames' Jacobians on the closure
    rows only (a planar robot's out-of-plane rows are identically zero), solved with
    numpy. Returns qdd and lambda (the wrench the object applies to the closing hand).
    """
    model = system.model
    d = model.createData()
    mass = pin.crba(model, d, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    bias = pin.nonLinearEffects(model, d, q, v)
    rows = list(system.closure_rows)
    pin.forwardKinematics(model, d, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, d, q)
    pin.updateFramePlacements(model, d)
    hand, site = system.closing_frame_id, system.site_frame_id
    jac = (pin.getFrameJacobian(model, d, hand, LWA) - pin.getFrameJacobian(model, d, site, LWA))
    drift = (pin.getFrameClassicalAcceleration(model, d, hand, LWA).vector
             - pin.getFrameClassicalAcceleration(model, d, site, LWA).vector)
    jac, drift = jac[rows], drift[rows]
    err, derr = system.closure_error(q), jac @ v
    c = len(rows)
    kkt = np.block([[mass, -jac.T], [jac, np.zeros((c, c))]])
    sol = np.linalg.solve(kkt, np.r_[force - bias, -drift - kp * err - kd * derr])
    return sol[: model.nv], sol[model.nv:]


@pytest.mark.parametrize("name", NAMES)
@given(seed=seeds)
def test_plant_matches_a_hand_built_constrained_dynamics(systems, name, seed):
    system = systems[name]
    plant = ClosedChainPlant(system)
    rng = np.random.default_rng(seed)
    q, v = closed_state(system, rng)
    tau, force = random_torques(system, rng, 5.0)
    qdd_ref, lam_ref = kkt_dynamics(system, q, v, force)
    out = plant.response(q, v, tau)
    scale = max(1.0, np.abs(qdd_ref).max())
    np.testing.assert_allclose(out.qdd, qdd_ref, atol=1e-9 * scale)
    np.testing.assert_allclose(out.closure_force, lam_ref, atol=1e-8 * max(1.0, np.abs(
        lam_ref).max()))
    # the relative acceleration of the grasp is zero, the momentum rate too
    d = system.model.createData()
    pin.forwardKinematics(system.model, d, q, v, out.qdd)
    rel = (pin.getFrameClassicalAcceleration(system.model, d, system.closing_frame_id, LWA).vector
           - pin.getFrameClassicalAcceleration(system.model, d, system.site_frame_id,
                                               LWA).vector)
    assert np.abs(rel[list(system.closure_rows)]).max() < 1e-9 * scale
    pin.computeCentroidalMomentumTimeVariation(system.model, d, q, v, out.qdd)
    rows = [0, 1, 5] if system.planar else list(range(6))
    assert np.abs(d.dhg.vector[rows]).max() < 1e-9 * system.assembly.total_mass


@pytest.mark.parametrize("name", ["planar", "planar-rigid-point", "dual-rigid-point"])
def test_baumgarte_term_of_a_point_closure(systems, name):
    """Off the closure, the point constraint asks for ``-Kp e - Kd e-dot``, world axes."""
    system = systems[name]
    kp, kd = 400.0, 30.0
    plant = ClosedChainPlant(system, baumgarte=(kp, kd))
    rng = np.random.default_rng(2)
    q, v = closed_state(system, rng)
    q = pin.integrate(system.model, q, 1e-3 * rng.standard_normal(system.nv))  # off by ~1 mm
    assert np.abs(system.closure_error(q)).max() > 1e-5
    tau, force = random_torques(system, rng)
    qdd_ref, _ = kkt_dynamics(system, q, v, force, kp, kd)
    np.testing.assert_allclose(plant.forward_dynamics(q, v, tau), qdd_ref,
                               atol=1e-9 * max(1.0, np.abs(qdd_ref).max()))


@pytest.mark.parametrize("name", NAMES)
def test_baumgarte_pulls_a_violated_closure_back(systems, name):
    """A 1 mm / 1 mrad closure error decays as e'' + Kd e' + Kp e = 0 (omega 20, zeta 0.75).

    (For a weld, Pinocchio writes the error as ``log6`` in the hand's frame; to first
    order it is the world-axes error of :meth:`CooperativeSystem.closure_error`.)
    """
    system = systems[name]
    plant = ClosedChainPlant(system, baumgarte=(400.0, 30.0))
    rng = np.random.default_rng(8)
    q, _ = closed_state(system, rng)
    q = pin.integrate(system.model, q, 1e-3 * rng.standard_normal(system.nv))
    v = np.zeros(system.nv)
    e0 = np.abs(system.closure_error(q)).max()
    tau = np.zeros(system.assembly.n_joints)
    dt = 1e-3
    for _ in range(1000):  # 1 s
        v = v + dt * plant.forward_dynamics(q, v, tau)
        q = pin.integrate(system.model, q, dt * v)
    assert np.abs(system.closure_error(q)).max() < 1e-4 * e0  # exp(-15) in exact arithmetic


@pytest.mark.parametrize("name", NAMES)
def test_constraint_forces_do_no_work(systems, name):
    """Power balance: dE/dt = tau . (joint velocities); the closure adds nothing."""
    system = systems[name]
    plant = ClosedChainPlant(system)
    rng = np.random.default_rng(9)
    q, v = closed_state(system, rng)
    tau, force = random_torques(system, rng, 3.0)
    qdd = plant.forward_dynamics(q, v, tau)
    h = 1e-5
    plus = plant.energy(pin.integrate(system.model, q, h * v), v + h * qdd)
    minus = plant.energy(pin.integrate(system.model, q, -h * v), v - h * qdd)
    power = force @ v  # the motors' power; the pin and the closure do no work
    assert (plus - minus) / (2 * h) == pytest.approx(power, abs=1e-6 * max(1.0, abs(power)))
    assert abs(power) > 1e-2


@pytest.mark.parametrize("name", ["planar", "dual"])
def test_body_wrench_changes_the_momentum_as_an_external_force(systems, name):
    system = systems[name]
    plant = ClosedChainPlant(system)
    rng = np.random.default_rng(3)
    q, v = closed_state(system, rng)
    tau, _ = random_torques(system, rng)
    nb = system.body_nv
    wrench = rng.standard_normal(nb) * 10.0
    qdd = plant.forward_dynamics(q, v, tau, body_wrench=wrench)
    d = system.model.createData()
    pin.computeCentroidalMomentumTimeVariation(system.model, d, q, v, qdd)
    body = system.robot.body_pose(system.robot_configuration(q))
    full = np.zeros(6)
    full[[0, 1, 5] if system.planar else list(range(6))] = wrench
    force = body.rotation @ full[:3]
    com = pin.centerOfMass(system.model, d, q)
    moment = body.rotation @ full[3:] + np.cross(body.translation - com, force)
    rows = [0, 1, 5] if system.planar else list(range(6))
    np.testing.assert_allclose(d.dhg.vector[rows], np.r_[force, moment][rows], atol=1e-9)


@pytest.mark.parametrize("name,speed", [("planar", 0.3), ("dual", 0.2)])
def test_free_motion_keeps_the_grasp_closed_for_10_s(systems, name, speed):
    """Zero torques, random initial motion, 1 kHz semi-implicit Euler, default gains."""
    system = systems[name]
    rng = np.random.default_rng(5)
    q0, v0 = closed_state(system, rng, speed=speed)
    tau = np.zeros(system.assembly.n_joints)
    dt = 1e-3

    def run(plant):
        q, v = q0.copy(), v0.copy()
        worst = 0.0
        for k in range(10_000):
            v = v + dt * plant.forward_dynamics(q, v, tau)
            q = pin.integrate(plant.model, q, dt * v)
            if k % 10 == 9:
                worst = max(worst, np.abs(plant.closure_error(q)[:2]).max())
        return worst, q, v

    plant = ClosedChainPlant(system)
    worst, q, v = run(plant)
    assert worst < 1e-6  # [m]
    # energy and momentum are conserved up to the semi-implicit Euler step's error
    energy0 = plant.energy(q0, v0)
    assert abs(plant.energy(q, v) - energy0) < 5e-3 * energy0
    np.testing.assert_allclose(plant.momentum(q, v), plant.momentum(q0, v0),
                               atol=1e-4 * system.assembly.total_mass)
    drift, _, _ = run(ClosedChainPlant(system, baumgarte=(0.0, 0.0)))
    assert drift > 10 * worst  # without stabilisation the grasp drifts apart


def test_object_measurements_match_finite_differences(systems):
    system = systems["dual"]
    plant = ClosedChainPlant(system)
    rng = np.random.default_rng(7)
    q, v = closed_state(system, rng)
    qdd = plant.forward_dynamics(q, v, random_torques(system, rng)[0])
    h = 1e-6
    q_plus = pin.integrate(system.model, q, h * v)
    v_plus = v + h * qdd
    q_plus2 = pin.integrate(system.model, q, h * v + 0.5 * h * h * qdd)
    pose, pose_plus = plant.object_pose(q), plant.object_pose(q_plus)
    twist = plant.object_velocity(q, v)
    np.testing.assert_allclose((pose_plus.translation - pose.translation) / h, twist[:3],
                               atol=1e-5)
    np.testing.assert_allclose(pin.log3(pose_plus.rotation @ pose.rotation.T) / h, twist[3:],
                               atol=1e-5)
    acc = plant.object_acceleration(q, v, qdd)
    lin_plus = plant.object_velocity(q_plus2, v_plus)
    np.testing.assert_allclose((lin_plus - twist) / h, acc, atol=1e-3)
    np.testing.assert_allclose(system.grasp_points(q)[system.closing],
                               pin.updateFramePlacement(system.model, system.data,
                                                        system.site_frame_id).translation,
                               atol=1e-12)


def test_system_coordinates_and_grasp_geometry(systems):
    planar = systems["planar"]
    robot = planar.robot
    assert (planar.nq, planar.nv) == (robot.nq + 1, robot.nv + 1)  # the object's pin
    assert planar.passive_v.tolist() == [robot.nv]
    q_robot = planar.robot_configuration(planar.q_grasp)
    np.testing.assert_array_equal(planar.configuration(q_robot), planar.q_grasp)
    tips = robot.endpoint_positions(q_robot)
    pose = planar.object_pose(planar.q_grasp)
    np.testing.assert_allclose(pose.translation, 0.5 * (tips["left"] + tips["right"]),
                               atol=1e-12)
    np.testing.assert_allclose(pose.rotation, np.eye(3), atol=1e-12)
    # the pin angle follows the hands: turn the body, the object turns with it
    turned = robot.q_from_angles({}, body=(0.1, -0.2, 30.0), degrees=True, q0=q_robot)
    q = planar.configuration(turned)
    angle = pin.log3(planar.object_pose(q).rotation)[2]
    assert np.degrees(angle) == pytest.approx(30.0, abs=1e-9)
    dual = systems["dual"]
    assert (dual.nq, dual.nv) == (dual.robot.nq, dual.robot.nv)  # welded: no new coordinate
    assert dual.passive_v.size == 0
    heavier = dual.with_scaled_masses(body=2.0, obj=3.0)
    assert heavier.object.mass == pytest.approx(3.0 * dual.object.mass)
    assert heavier.assembly.total_mass == pytest.approx(dual.assembly.total_mass
                                                        + dual.robot.body_mass
                                                        + 2.0 * dual.object.mass)
    # the model's inertia of the object: total mass and COM
    d = dual.model.createData()
    com = pin.centerOfMass(dual.model, d, dual.q_grasp)
    robot_com = dual.robot.com(dual.robot_configuration(dual.q_grasp))
    obj_com = dual.object_pose(dual.q_grasp).act(dual.object.com)
    m_r, m_o = dual.robot.total_mass, dual.object.mass
    np.testing.assert_allclose(com, (m_r * robot_com + m_o * obj_com) / (m_r + m_o), atol=1e-12)


def test_plant_protocol_and_errors(systems):
    system = systems["planar"]
    plant = ClosedChainPlant(system)
    assert isinstance(plant, Plant)
    assert (plant.nq, plant.nv) == (system.nq, system.nv)
    assert baumgarte_gains(1e-3) == pytest.approx((9e4, 60.0))
    kp, kd = baumgarte_gains(2e-3, bandwidth=0.5, damping_ratio=0.7)
    assert kp == pytest.approx(250.0 ** 2) and kd == pytest.approx(2 * 0.7 * 250.0)
    with pytest.raises(ffct.ConfigurationError, match="baumgarte_gains: need dt > 0"):
        baumgarte_gains(0.0)
    with pytest.raises(ffct.ConfigurationError, match="gains must be finite and >= 0"):
        ClosedChainPlant(system, baumgarte=(-1.0, 0.0))
    with pytest.raises(ffct.ConfigurationError, match="expected an ffct.objects.Cooperative"):
        ClosedChainPlant(system.robot)
    assert plant.robot is system.assembly and plant.robot.n_joints == 5  # the pin included
    with pytest.raises(ffct.ConfigurationError, match=r"tau: expected a finite vector of "
                                                      r"shape \(5,\)"):
        plant.response(system.q_grasp, np.zeros(system.nv), np.zeros(4))
    with pytest.raises(ffct.ConfigurationError, match=r"q: expected shape \(9,\)"):
        plant.response(system.q_grasp[:8], np.zeros(system.nv), np.zeros(5))
    with pytest.raises(ffct.ConfigurationError, match=r"body_wrench: expected shape \(3,\)"):
        plant.response(system.q_grasp, np.zeros(system.nv), np.zeros(5), np.zeros(6))
