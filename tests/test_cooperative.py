"""Cooperative controllers against the closed-chain plant: the paper's second task."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ffct
from ffct.analysis.cooperative import object_open_loop
from ffct.controllers import Posture
from ffct.controllers.cooperative import (
    LOAD_SHARING,
    CooperativeFullOrderController,
    CooperativeResult,
    CooperativeSimplifiedController,
)
from ffct.feedback import Circle, Tracker
from ffct.objects import CooperativeSystem, Grasp, RigidObject
from ffct.simulation.closed_chain import ClosedChainPlant
from ffct.simulation.scenarios.paper import PAPER_OBJECT_MASS, paper_cooperative_system
from ffct.simulation.simulator import Monitor, SimulationSettings, Simulator

LWA = pin.LOCAL_WORLD_ALIGNED
seeds = st.integers(min_value=0, max_value=2**32 - 1)

# (system, object task kind): point grasps on the planar robot (the paper's set-up),
# rigid + point there with an "xy" task, and the dual 7-DoF robot rigid and rigid + point
CASES = [("planar", None), ("planar-rigid-point", "xy"), ("dual", None),
         ("dual-rigid-point", None)]


def crate() -> RigidObject:
    """A 20 kg box with an off-centre COM and a tilted (non-diagonal) inertia."""
    rot = pin.utils.rotate("z", 0.4) @ pin.utils.rotate("x", 0.3)
    return RigidObject(20.0, (0.01, -0.02, 0.03),
                       rot @ np.diag([0.35, 0.2, 0.3]) @ rot.T, name="crate")


@pytest.fixture(scope="module")
def systems():
    planar = paper_cooperative_system()
    robot = planar.robot
    q_planar = planar.robot_configuration(planar.q_grasp)
    dual = ffct.load("spacecraft-dual-7dof")
    q_dual = ffct.ready_configuration(dual)
    mid = 0.5 * sum(dual.endpoint_positions(q_dual).values())
    pose = pin.SE3(pin.utils.rotate("z", 0.3) @ pin.utils.rotate("y", -0.2),
                   mid + np.array([0.05, 0.0, 0.02]))
    return {
        "planar": planar,
        "planar-rigid-point": CooperativeSystem.grasping(robot, planar.object, q_planar,
                                                         kinds=("rigid", "point")),
        "dual": CooperativeSystem.grasping(dual, crate(), q_dual, object_pose=pose),
        "dual-rigid-point": CooperativeSystem.grasping(dual, crate(), q_dual,
                                                       kinds=("point", "rigid")),
    }


@pytest.fixture(scope="module")
def plants(systems):
    return {name: ClosedChainPlant(s) for name, s in systems.items()}


def closed_state(system, rng, spread=0.2, speed=1.0):
    """A random state that satisfies the closure (position and velocity)."""
    q = pin.integrate(system.model, system.q_grasp, spread * rng.standard_normal(system.nv))
    return system.project(q, speed * rng.standard_normal(system.nv))


def momentum_rate(system, q, v, qdd):
    d = system.model.createData()
    pin.computeCentroidalMomentumTimeVariation(system.model, d, q, v, qdd)
    return d.dhg.vector.copy()


def in_plane(system):
    return [0, 1, 5] if system.planar else list(range(6))


def object_inertial_wrench(system, q, v, qdd):
    """Newton-Euler of the object from its own mass properties and measured motion.

    Returns (force, moment about the COM, COM position), world axes.
    """
    obj = system.object
    pose = system.object_pose(q)
    twist = system.object_velocity(q, v)
    acc = system.object_acceleration(q, v, qdd)
    com = pose.act(obj.com)
    r = com - pose.translation
    w, alpha = twist[3:], acc[3:]
    a_com = acc[:3] + np.cross(alpha, r) + np.cross(w, np.cross(w, r))
    inertia = pose.rotation @ obj.inertia @ pose.rotation.T
    return obj.mass * a_com, inertia @ alpha + np.cross(w, inertia @ w), com


def wrench_balance_error(system, q, v, qdd, wrenches):
    """Largest mismatch between the hands' wrenches and the object's inertia."""
    force, moment, com = object_inertial_wrench(system, q, v, qdd)
    points = system.grasp_points(q)
    total_f = wrenches[:, :3].sum(axis=0)
    total_m = sum(wrenches[i, 3:] + np.cross(points[i] - com, wrenches[i, :3]) for i in range(2))
    return np.abs(np.r_[total_f - force, total_m - moment][in_plane(system)]).max()


def wrenches_from_torques(system, q, v, qdd, tau):
    """The hands' wrenches on the object that explain the torques, on the bare robot.

    The robot without the object obeys ``rnea(q, v, qdd) = [0; tau] - sum_i J_i^T W_i``
    with ``W_i`` the wrench hand i applies to the object (at its grasp point, world
    axes). Solved by least squares; returns the wrenches and the residual.
    """
    robot = system.robot
    m = robot.model
    d = m.createData()
    qr, vr, ar = q[system.robot_q], v[system.robot_v], qdd[system.robot_v]
    rhs = pin.rnea(m, d, qr, vr, ar)
    rhs[robot.body_nv:] -= tau
    pin.computeJointJacobians(m, d, qr)
    pin.updateFramePlacements(m, d)
    blocks, rows = [], []
    for frame, kind in zip(system.grasp.frames, system.grasp.kinds, strict=True):
        r = ([0, 1, 5] if kind == "rigid" else [0, 1]) if system.planar else (
            list(range(6)) if kind == "rigid" else [0, 1, 2])
        jac = pin.getFrameJacobian(m, d, robot.frame_id(frame), LWA)[r]
        blocks.append(-jac.T)
        rows.append(r)
    a = np.hstack(blocks)
    x = np.linalg.lstsq(a, rhs, rcond=None)[0]
    wrenches = np.zeros((2, 6))
    wrenches[0, rows[0]] = x[: len(rows[0])]
    wrenches[1, rows[1]] = x[len(rows[0]):]
    return wrenches, np.abs(a @ x - rhs).max()


def random_desired(ctrl, rng):
    return rng.standard_normal(ctrl.task_dim)


# ---------------------------------------------------------------- full-order
@pytest.mark.parametrize("name,kind", CASES)
@pytest.mark.parametrize("method", ["augmented", "structured"])
@given(seed=seeds)
def test_full_order_gives_the_desired_object_acceleration(systems, plants, name, kind, method,
                                                          seed):
    system, plant = systems[name], plants[name]
    rng = np.random.default_rng(seed)
    ctrl = CooperativeFullOrderController(system, kind, method=method)
    q, v = closed_state(system, rng)
    a_des = random_desired(ctrl, rng)
    res = ctrl.compute(q, v, a_des)
    out = plant.response(q, v, res.tau)
    acc = plant.object_acceleration(q, v, out.qdd)[list(ctrl.tasks[0].rows)]
    np.testing.assert_allclose(acc, a_des, atol=1e-8)
    mass = system.assembly.total_mass
    rows = list(ctrl.momentum_rows)
    assert np.abs(momentum_rate(system, q, v, out.qdd)[rows]).max() < 1e-8 * mass
    assert np.abs(res.body_wrench_residual).max() < 1e-8 * mass
    np.testing.assert_allclose(out.qdd, res.qdd, atol=1e-8)  # it planned what happens
    scale = max(1.0, np.abs(out.grasp_wrenches).max())
    np.testing.assert_allclose(res.grasp_wrenches, out.grasp_wrenches, atol=1e-8 * scale)


@pytest.mark.parametrize("name,kind", CASES)
@given(seed=seeds)
def test_grasp_wrenches_from_the_torques_balance_the_object_inertia(systems, plants, name, kind,
                                                                     seed):
    system, plant = systems[name], plants[name]
    rng = np.random.default_rng(seed)
    q, v = closed_state(system, rng)
    full = CooperativeFullOrderController(system, kind, squeeze=rng.uniform(-5, 5))
    a_des = random_desired(full, rng)
    res = full.compute(q, v, a_des)
    qdd = plant.forward_dynamics(q, v, res.tau)
    wrenches, residual = wrenches_from_torques(system, q, v, qdd, res.robot_tau)
    scale = max(1.0, np.abs(wrenches).max())
    assert residual < 1e-9 * max(1.0, np.abs(res.tau).max())  # torques = arms + grasp wrenches
    np.testing.assert_allclose(res.grasp_wrenches, wrenches, atol=1e-8 * scale)
    assert wrench_balance_error(system, q, v, qdd, wrenches) < 1e-8 * scale
    assert wrench_balance_error(system, q, v, res.qdd, res.grasp_wrenches) < 1e-8 * scale
    # the simplified controller's torques move the plant differently from its plan,
    # but the wrenches they produce still balance the object's actual motion
    simple = CooperativeSimplifiedController(system, kind)
    res = simple.compute(q, v, a_des)
    out = plant.response(q, v, res.tau)
    wrenches, residual = wrenches_from_torques(system, q, v, out.qdd, res.robot_tau)
    assert residual < 1e-9 * max(1.0, np.abs(res.tau).max())
    np.testing.assert_allclose(out.grasp_wrenches, wrenches, atol=1e-8 * scale)
    assert wrench_balance_error(system, q, v, out.qdd, wrenches) < 1e-8 * scale
    assert wrench_balance_error(system, q, v, res.qdd, res.grasp_wrenches) < 1e-8 * scale


@pytest.mark.parametrize("name", ["planar", "dual"])
def test_internal_forces_are_explicit_and_do_not_move_the_object(systems, plants, name):
    system, plant = systems[name], plants[name]
    rng = np.random.default_rng(4)
    q, v = closed_state(system, rng)
    a_des = rng.standard_normal(3 if system.planar else 6)
    points = system.grasp_points(q)
    u = (points[1] - points[0]) / np.linalg.norm(points[1] - points[0])
    mid = points.mean(axis=0)
    taus, accs = {}, []
    for sharing in LOAD_SHARING:
        for squeeze in (0.0, 7.5):
            ctrl = CooperativeFullOrderController(system, load_sharing=sharing, squeeze=squeeze)
            res = ctrl.compute(q, v, a_des)
            assert isinstance(res, CooperativeResult)
            out = plant.response(q, v, res.tau)
            accs.append(plant.object_acceleration(q, v, out.qdd))
            w = out.grasp_wrenches  # measured on the plant
            assert 0.5 * u @ (w[0, :3] - w[1, :3]) == pytest.approx(squeeze, abs=1e-7)
            assert res.squeeze == pytest.approx(squeeze, abs=1e-9)
            if system.planar:  # point grasps transmit no moment, the pin included
                np.testing.assert_allclose(w[:, 3:], 0.0, atol=1e-9)
                np.testing.assert_allclose(res.grasp_wrenches[:, 3:], 0.0, atol=1e-9)
            if sharing == "equal" and not system.planar:
                # zero internal wrench about the midpoint, apart from the squeeze
                about_mid = [np.r_[w[i, :3], w[i, 3:] + np.cross(points[i] - mid, w[i, :3])]
                             for i in range(2)]
                np.testing.assert_allclose(about_mid[0] - about_mid[1],
                                           np.r_[2.0 * squeeze * u, np.zeros(3)], atol=1e-7)
            taus[sharing, squeeze] = res.tau
    for acc in accs[1:]:  # internal forces do not move a rigid closed chain
        np.testing.assert_allclose(acc, accs[0], atol=1e-8)
    assert np.abs(taus["min-torque", 7.5] - taus["min-torque", 0.0]).max() > 1e-2
    tau_min, tau_equal = taus["min-torque", 0.0], taus["equal", 0.0]
    assert np.linalg.norm(tau_min) <= np.linalg.norm(tau_equal) + 1e-9
    if system.planar:  # two pins and a squeeze leave no freedom: the rules coincide
        np.testing.assert_allclose(tau_min, tau_equal, atol=1e-9)
    else:
        assert np.linalg.norm(tau_min) < 0.99 * np.linalg.norm(tau_equal)


# ---------------------------------------------------------------- simplified
def test_simplified_t_matrix_for_the_table1_robot_and_a_6_9_kg_object():
    """The paper's Eq. (17): T = [[1.0005, 0.0054], [0.0015, 1.0007]] for 6.9 kg."""
    system = paper_cooperative_system()
    assert system.object.mass == PAPER_OBJECT_MASS
    q, v = system.q_grasp, np.zeros(system.nv)
    plant = ClosedChainPlant(system)
    simple = object_open_loop(CooperativeSimplifiedController(system), plant, q, v)
    assert simple.labels == ("x", "y", "rz")
    eye = np.eye(3)
    assert np.abs(simple.t[:2, :2] - eye[:2, :2]).max() < 5e-3  # the block of Eq. (17)
    assert abs(simple.t[2, 2] - 1.0) < 5e-3
    assert simple.deviation() > 1e-4  # not the identity: the simplification shows
    np.testing.assert_allclose(simple.f_nl, 0.0, atol=1e-12)  # at rest
    full = object_open_loop(CooperativeFullOrderController(system), plant, q, v)
    np.testing.assert_allclose(full.t, eye, atol=1e-9)
    # a massive body does not accelerate: the simplified model becomes exact
    heavy = paper_cooperative_system(body_factor=1e6)
    exact = object_open_loop(CooperativeSimplifiedController(heavy), ClosedChainPlant(heavy),
                             q, v)
    np.testing.assert_allclose(exact.t, eye, atol=1e-5)
    # the coupling of y into theta comes from the body's reaction: it shrinks with it
    coupling = [abs(object_open_loop(CooperativeSimplifiedController(s), ClosedChainPlant(s),
                                     q, v).t[2, 1])
                for s in (system, system.with_scaled_masses(body=10.0),
                          system.with_scaled_masses(body=1e3))]
    assert coupling[0] > coupling[1] > coupling[2]


@pytest.mark.parametrize("name,kind", [("planar-rigid-point", "xy"), ("dual", None)])
def test_simplified_t_matrix_is_the_identity_for_a_massive_body(systems, name, kind):
    system = systems[name]
    q, v = system.q_grasp, np.zeros(system.nv)
    nominal = object_open_loop(CooperativeSimplifiedController(system, kind),
                               ClosedChainPlant(system), q, v)
    assert 1e-4 < nominal.deviation()
    if system.planar:
        assert nominal.deviation() < 1e-2
    heavy = system.with_scaled_masses(body=1e6)
    exact = object_open_loop(CooperativeSimplifiedController(heavy, kind),
                             ClosedChainPlant(heavy), q, v)
    np.testing.assert_allclose(exact.t, np.eye(exact.t.shape[0]), atol=1e-5)


def spinning_state(system, rng, spin):
    """A closed state with the (heavy) body spinning about a principal axis, COM at rest."""
    q, v = closed_state(system, rng)
    nb = system.body_nv
    if system.planar:
        v[:nb] = 0.0, 0.0, spin
    else:
        eigvec = np.linalg.eigh(system.robot.body_inertia)[1]
        omega = spin * eigvec[:, rng.integers(3)]
        v[:6] = np.r_[-np.cross(omega, system.robot.body_com), omega]
    jac = system.closure_jacobian(q)
    v[nb:] -= np.linalg.pinv(jac[:, nb:]) @ (jac @ v)
    return q, v


@pytest.mark.parametrize("motion", ["free-drift", "constant-twist"])
@pytest.mark.parametrize("name,kind", CASES)
@given(seed=seeds)
def test_simplified_is_exact_for_a_massive_spinning_body(systems, name, kind, motion, seed):
    """A heavy body spinning about a principal axis through its resting centre of mass.

    Its twist is then constant in body axes ("constant-twist", qdd_b = 0), which is
    its torque-free motion ("free-drift"); with the centre of mass off the body
    origin (the 3D bus) the origin circles it, so "zero" is not exact here.
    """
    rng = np.random.default_rng(seed)
    heavy = systems[name].with_scaled_masses(body=1e6)
    q, v = spinning_state(heavy, rng, spin=1.5)
    ctrl = CooperativeSimplifiedController(heavy, kind, body_motion=motion)
    a_des = random_desired(ctrl, rng)
    res = ctrl.compute(q, v, a_des)
    plant = ClosedChainPlant(heavy)
    acc = plant.object_acceleration(q, v, plant.forward_dynamics(q, v, res.tau))
    np.testing.assert_allclose(acc[list(ctrl.tasks[0].rows)], a_des, atol=1e-5)
    np.testing.assert_allclose(res.qdd[: heavy.body_nv], 0.0, atol=1e-12)  # constant twist


@pytest.mark.parametrize("name,kind", CASES)
def test_simplified_with_the_true_body_acceleration_is_the_full_order_plan(systems, name, kind):
    """Eq. (13) with the full-order plan's body acceleration gives the full-order plan.

    The simplified controller's joint accelerations and torques are then the
    full-order ones (square systems; redundant ones still meet the task).
    """
    system = systems[name]
    rng = np.random.default_rng(12)
    q, v = closed_state(system, rng)
    full = CooperativeFullOrderController(system, kind)
    a_des = random_desired(full, rng)
    ref = full.compute(q, v, a_des)
    simple = CooperativeSimplifiedController(system, kind)
    res = simple.compute(q, v, a_des, body_accel=ref.qdd[: system.body_nv])
    scale = max(1.0, np.abs(ref.qdd).max())
    if full.redundant:  # the two resolve redundancy over different columns
        rows = list(simple.tasks[0].rows)
        acc = system.object_acceleration(q, v, res.qdd)[rows]
        np.testing.assert_allclose(acc, a_des, atol=1e-9 * scale)
        return
    np.testing.assert_allclose(res.qdd, ref.qdd, atol=1e-9 * scale)
    np.testing.assert_allclose(res.tau, ref.tau, atol=1e-9 * max(1.0, np.abs(ref.tau).max()))
    np.testing.assert_allclose(res.body_wrench_residual, 0.0, atol=1e-9 * scale)


# ---------------------------------------------------------------- redundancy
def test_redundancy_is_resolved_with_the_posture(systems, plants):
    """Dual 7-DoF arms, 6D object task, 6D closure: 2 redundant columns."""
    system = systems["dual"]
    rng = np.random.default_rng(6)
    q, v = closed_state(system, rng)
    a_des = rng.standard_normal(6)
    model, nb, nv = system.model, system.body_nv, system.nv
    posture = Posture(system.q_grasp, kp=9.0, kv=6.0)
    x0 = 9.0 * pin.difference(model, q, system.q_grasp) - 6.0 * v
    d = model.createData()
    pin.computeCentroidalMapTimeVariation(model, d, q, v)
    hand, site = system.closing_frame_id, system.site_frame_id
    rows = [(pin.getFrameJacobian(model, d, f, LWA), pin.getFrameJacobianTimeVariation(
        model, d, f, LWA)) for f in (system.object_frame_id, hand, site)]
    (jo, djo), (jh, djh), (js, djs) = rows
    a_task = np.vstack([jo, jh - js])
    b_task = np.r_[a_des - djo @ v, -(djh - djs) @ v]
    # full-order: min |qdd_m - x0_m|^2, body columns free, momentum and task rows exact
    a = np.vstack([d.Ag, a_task])
    b = np.r_[-d.dAg @ v, b_task]
    weight = np.diag(np.r_[np.zeros(nb), np.ones(nv - nb)])
    kkt = np.block([[weight, a.T], [a, np.zeros((a.shape[0],) * 2)]])
    ref_full = np.linalg.solve(kkt, np.r_[weight @ x0, b])[:nv]
    # simplified: no inertial body acceleration (Eq. 9: qdd_b = [-w x v, 0] in body
    # axes), least change from the posture
    qdd_b = np.r_[-np.cross(v[3:6], v[:3]), np.zeros(3)]
    am = a_task[:, nb:]
    b_simple = b_task - a_task[:, :nb] @ qdd_b
    ref_simple = np.r_[qdd_b, x0[nb:] + np.linalg.pinv(am) @ (b_simple - am @ x0[nb:])]
    for cls, ref in ((CooperativeFullOrderController, ref_full),
                     (CooperativeSimplifiedController, ref_simple)):
        res = cls(system, posture=posture).compute(q, v, a_des)
        np.testing.assert_allclose(res.qdd, ref, atol=1e-8 * max(1.0, np.abs(ref).max()))
        eq = cls(system, posture=posture).equation(q, v, a_des)  # the rows it solved
        for a_rows, b_rows in ((eq.hard.jacobian, eq.hard_rhs), (eq.task.jacobian, eq.task_rhs)):
            np.testing.assert_allclose(a_rows @ res.qdd, b_rows, atol=1e-8)
        other = cls(system, posture=Posture(kv=1.0)).compute(q, v, a_des)
        assert np.abs(other.qdd - res.qdd).max() > 1e-3  # the redundancy is real
    full = CooperativeFullOrderController(system, posture=posture).compute(q, v, a_des)
    plant = plants["dual"]
    acc = plant.object_acceleration(q, v, plant.forward_dynamics(q, v, full.tau))
    np.testing.assert_allclose(acc, a_des, atol=1e-8)


# ---------------------------------------------------------------- closed loop
@pytest.mark.parametrize("name,radius", [("planar", 0.05), ("dual", 0.1)])
def test_closure_holds_over_a_10_s_closed_loop_run(systems, name, radius):
    """1 kHz semi-implicit Euler plant, full-order controller at 60 Hz, the paper's PD.

    The object's centre follows a circle while its orientation is held (Fig. 8).
    """
    system = systems[name]
    plant = ClosedChainPlant(system)  # Baumgarte gains tuned for 1 ms
    ctrl = CooperativeFullOrderController(system)
    q, v = system.q_grasp.copy(), np.zeros(system.nv)
    start = ctrl.task_state(q, v)[0]
    reference = Circle(start.position - np.array([radius, 0.0, 0.0]), radius, period=4.0,
                       ramp=1.0, rotation=start.rotation)
    tracker = Tracker(ctrl, [reference])
    dt, steps, control_period = 1e-3, 10_000, 1.0 / 60.0
    h0 = plant.momentum(q, v)
    next_control, closure, tracking = 0.0, 0.0, 0.0
    for k in range(steps):
        t = k * dt
        if t >= next_control - 1e-12:  # zero-order hold at 60 Hz
            tau = tracker.step(t, q, v).tau
            next_control += control_period
        qdd = plant.forward_dynamics(q, v, tau)
        v = v + dt * qdd
        q = pin.integrate(plant.model, q, dt * v)
        if k % 10 == 9:
            closure = max(closure, np.abs(plant.closure_error(q)).max())
            if t > 2.0:
                target = reference(t + dt).position
                tracking = max(tracking,
                               np.linalg.norm(plant.object_pose(q).translation - target))
    assert closure < 1e-6  # [m] (and [rad] for the rigid closure)
    assert tracking < 1e-3  # [m]: the object really went around the circle
    assert np.linalg.norm(plant.object_pose(q).translation - start.position) > radius / 10
    # momentum is conserved, up to the integration error of the semi-implicit Euler step
    np.testing.assert_allclose(plant.momentum(q, v), h0, atol=1e-4 * system.assembly.total_mass)


def test_the_simulator_runs_the_closed_chain_plant(systems):
    """The closed-loop simulator (RKMK4, 1 kHz, 60 Hz zero-order hold) on this plant."""
    system = systems["planar"]
    plant = ClosedChainPlant(system)
    ctrl = CooperativeSimplifiedController(system)
    q, v = system.q_grasp, np.zeros(system.nv)
    start = ctrl.task_state(q, v)[0]
    reference = Circle(start.position - np.array([0.05, 0.0, 0.0]), 0.05, period=4.0,
                       ramp=1.0, rotation=start.rotation)
    sim = Simulator(plant, Tracker(ctrl, [reference]).step,
                    [Monitor("object", system.object_frame, reference)])
    log = sim.run(q, v, SimulationSettings(duration=10.0))
    assert log.q.shape[1] == system.nq
    assert max(np.abs(system.closure_error(x)).max() for x in log.q) < 1e-6
    assert np.abs(log.position_error[2 * 60:]).max() < 1e-3  # after the ramp [m]
    np.testing.assert_allclose(log.momentum, np.zeros_like(log.momentum), atol=1e-8)


def test_report_section_puts_our_t_beside_eq_17(tmp_path):
    from ffct import report

    res = report.generate_report(tmp_path, fast=True, only=["cooperative"], log=lambda m: None)
    text = res.path.read_text().split("## Cooperative T beside Eq. (17)", 1)[1]
    text = text.split("\n## ", 1)[0]
    system = paper_cooperative_system()
    t = object_open_loop(CooperativeSimplifiedController(system), ClosedChainPlant(system),
                         system.q_grasp, np.zeros(system.nv)).t
    assert "[[1.0005, 0.0054], [0.0015, 1.0007]]" in text  # Eq. (17), quoted
    assert f"[[{t[0, 0]:.4f}, " in text and f"{t[1, 1]:.4f}]]" in text  # ours, computed
    assert (tmp_path / "cooperative_t.csv").read_text().startswith("parameter,factor,T_xx")
    claims = {r["id"]: r["verdict"] for r in report.claims(res) if r["section"] == "cooperative"}
    # Eq. (17) entry by entry (in part, as Eq. 16), within 1%, the full-order exactness (a
    # part of the augmentation sentence), within 3% over body masses (in part)
    assert claims == {"eq17": "holds in part", "eq17-small": "holds",
                      "augmentation-momentum-cooperative": "holds",
                      "cooperative-similar": "holds in part"}


# ---------------------------------------------------------------- results and errors
def test_result_layout(systems):
    system = systems["planar"]
    res = CooperativeSimplifiedController(system).compute(system.q_grasp, np.zeros(system.nv),
                                                         np.array([0.1, 0.0, 0.2]))
    nb = system.body_nv
    assert res.tau.shape == (system.nv - nb,) == (system.assembly.n_joints,)  # the plant's
    assert res.robot_tau.shape == (system.robot.n_joints,)
    assert res.tau[system.passive_v - nb] == pytest.approx(0.0, abs=1e-12)  # the free pin
    np.testing.assert_array_equal(res.tau[system.robot_v[nb:] - nb], res.robot_tau)
    assert res.qdd.shape == res.generalized_force.shape == (system.nv,)
    assert res.grasp_wrenches.shape == (2, 6)
    assert np.all(res.applied_force()[:nb] == 0.0)
    np.testing.assert_array_equal(res.applied_force()[nb:], res.tau)


def test_bad_objects_and_grasps_raise_clear_errors(systems):
    planar = systems["planar"]
    robot = planar.robot
    q = planar.robot_configuration(planar.q_grasp)
    obj = planar.object
    with pytest.raises(ffct.InvalidMassError, match="object 'object': mass must be positive"):
        RigidObject(0.0)
    with pytest.raises(ffct.InvalidMassError, match="mass must be positive"):
        RigidObject(-6.9)
    with pytest.raises(ffct.InvalidMassError, match="mass must be a number"):
        RigidObject("heavy")
    with pytest.raises(ffct.InvalidMassError, match="positive semi-definite"):
        RigidObject(1.0, inertia=np.diag([1.0, -1.0, 1.0]))
    with pytest.raises(ffct.FrameNotFoundError, match="frame 'hand' not found.*'left_tip'"):
        Grasp.at_configuration(robot, q, frames=("left_tip", "hand"))
    grasp = Grasp.at_configuration(robot, q)
    with pytest.raises(ffct.FrameNotFoundError, match="frame 'hand' not found"):
        CooperativeSystem(robot, obj, Grasp(("left_tip", "hand"), grasp.placements))
    with pytest.raises(ffct.GraspError, match="grasp kinds must be two of rigid, point"):
        Grasp(grasp.frames, grasp.placements, ("rigid", "glued"))
    with pytest.raises(ffct.GraspError, match="both hands grasp with frame 'left_tip'"):
        Grasp(("left_tip", "left_tip"), grasp.placements)
    with pytest.raises(ffct.GraspError, match="on the same arm"):
        CooperativeSystem(robot, obj, Grasp.at_configuration(
            robot, q, frames=("left_tip", "left_lower_arm")))
    with pytest.raises(ffct.GraspError, match="attached to the robot body"):
        CooperativeSystem(robot, obj, Grasp.at_configuration(robot, q,
                                                             frames=("body", "right_tip")))
    with pytest.raises(ffct.GraspError, match="grasp points are 0 m apart"):
        CooperativeSystem(robot, obj, Grasp(grasp.frames, (grasp.placements[0],) * 2))
    tilted = pin.SE3(pin.utils.rotate("x", 0.2), np.zeros(3)) * grasp.placements[0]
    with pytest.raises(ffct.GraspError, match="turns out of the plane"):
        CooperativeSystem(robot, obj, Grasp(grasp.frames, (tilted, grasp.placements[1])))
    with pytest.raises(ffct.GraspError, match="clashes with a frame of the robot"):
        CooperativeSystem(robot, RigidObject(1.0, name="left_tip"), grasp)
    # the hands are not where the grasp says
    moved = robot.q_from_angles({"left_elbow": -80.0}, degrees=True, q0=q)
    with pytest.raises(ffct.GraspError, match=r"hand 'left_tip' is not where the grasp places "
                                              r"it \(position error 0.0\d+ m"):
        CooperativeSystem(robot, obj, grasp, q_grasp=moved)
    with pytest.raises(ffct.GraspError, match="not where the grasp places it"):
        planar.configuration(moved)
    dual = systems["dual"]
    q_dual = dual.robot_configuration(dual.q_grasp)
    bent = dual.robot.q_from_angles({"right_joint7": 10.0}, degrees=True, q0=q_dual)
    with pytest.raises(ffct.GraspError, match=r"orientation error 10 deg"):
        dual.configuration(bent)
    with pytest.raises(ffct.GraspError, match="two point grasps cannot hold a 3D object"):
        CooperativeSystem.grasping(dual.robot, crate(), q_dual, kinds="point")
    with pytest.raises(ffct.GraspError, match="has 1 arm"):
        CooperativeSystem.grasping(ffct.load("spacecraft-7dof"), crate(),
                                   ffct.ready_configuration(ffct.load("spacecraft-7dof")))
    with pytest.raises(ffct.InvalidMassError, match="no inertia about its pin"):
        CooperativeSystem(robot, RigidObject(1.0, com=grasp.placements[1].translation), grasp)


def test_bad_controller_options_raise_clear_errors(systems):
    planar, dual = systems["planar"], systems["dual"]
    robot = planar.robot
    q = planar.robot_configuration(planar.q_grasp)
    rigid = CooperativeSystem.grasping(robot, planar.object, q, kinds="rigid")
    for cls, what in ((CooperativeFullOrderController, r"3 momentum \+ 3 object \('xytheta'\) "
                                                       r"\+ 3 closure rows for 7 columns"),
                      (CooperativeSimplifiedController, r"3 object \('xytheta'\) \+ 3 closure "
                                                        r"rows for 4 columns")):
        with pytest.raises(ffct.TaskError, match=f"over-determined, {what}"):
            cls(rigid)
        with pytest.raises(ffct.TaskError, match="expected an ffct.objects.CooperativeSystem"):
            cls(robot)
        with pytest.raises(ffct.TaskError, match="unknown load sharing 'half'.*min-torque, equal"):
            cls(planar, load_sharing="half")
        with pytest.raises(ffct.TaskError, match="squeeze must be finite"):
            cls(planar, squeeze=float("nan"))
        with pytest.raises(ffct.TaskError, match="unknown task kind 'xyz'"):
            cls(planar, "xyz")
    ctrl = CooperativeSimplifiedController(planar)
    with pytest.raises(ffct.ConfigurationError, match=r"q: expected shape \(9,\)"):
        ctrl.compute(q, np.zeros(8), np.zeros(3))
    with pytest.raises(ffct.ConfigurationError, match=r"desired_accel: expected shape \(3,\)"):
        ctrl.compute(planar.q_grasp, np.zeros(8), np.zeros(6))
    with pytest.raises(ffct.ConfigurationError, match="the plant has nv=20"):
        object_open_loop(ctrl, ClosedChainPlant(dual), planar.q_grasp, np.zeros(8))
