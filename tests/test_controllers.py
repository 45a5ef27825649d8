"""Controllers against the physics: Pinocchio's forward dynamics is the plant."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st
from roundoff import acceleration_scale, assert_paths_agree, inertial_scale, solve_kappa

import ffct
from ffct.catalog import urdf_dir
from ffct.controllers import (
    FixedBaseController,
    FullOrderController,
    KnownBodyAccelerationController,
    Limits,
    Posture,
    SimplifiedController,
    VelocityNeglectingController,
    make_controller,
)
from ffct.tasks import LWA, EndpointTask, endpoint_tasks

seeds = st.integers(min_value=0, max_value=2**32 - 1)

CASES = [("planar-two-arm", "xy"), ("spacecraft-7dof", "pose"), ("spacecraft-7dof", "position"),
         ("spacecraft-dual-7dof", "pose"), ("spacecraft-dual-7dof", "position")]


@pytest.fixture(scope="module")
def robots():
    return {name: ffct.load(name) for name in {c[0] for c in CASES}}


def random_state(robot, rng, spread=0.3, speed=1.0):
    """A configuration near the ready pose (away from singularities) and a velocity."""
    q0 = ffct.ready_configuration(robot)
    q = pin.integrate(robot.model, q0, spread * rng.standard_normal(robot.nv))
    return q, speed * rng.standard_normal(robot.nv)


def plant_response(robot, q, v, tau_full, tasks, body_force=None):
    """Task accelerations and momentum rate of the free-floating plant (pin.aba)."""
    m = robot.model
    d = m.createData()
    if body_force is None:
        qdd = pin.aba(m, d, q, v, tau_full)
    else:
        fext = pin.StdVec_Force()
        for _ in range(m.njoints):
            fext.append(pin.Force.Zero())
        fext[1] = pin.Force(body_force)
        qdd = pin.aba(m, d, q, v, tau_full, fext)
    pin.forwardKinematics(m, d, q, v, qdd)
    acc = np.concatenate([pin.getFrameClassicalAcceleration(m, d, robot.frame_id(t.frame),
                                                            LWA).vector[list(t.bind(robot).rows)]
                          for t in tasks])
    pin.computeCentroidalMomentumTimeVariation(m, d, q, v, qdd)
    return acc, d.dhg.vector.copy(), qdd


# ---------------------------------------------------------------- full-order
@pytest.mark.parametrize("name,kind", CASES)
@pytest.mark.parametrize("method", ["augmented", "structured"])
@given(seed=seeds)
def test_full_order_is_exact_on_the_free_floating_plant(robots, name, kind, method, seed):
    robot = robots[name]
    rng = np.random.default_rng(seed)
    tasks = endpoint_tasks(robot, kind)
    ctrl = FullOrderController(robot, tasks, method=method)
    q, v = random_state(robot, rng)
    a_des = rng.standard_normal(ctrl.task_dim)
    res = ctrl.compute(q, v, a_des)
    acc, hdot, qdd = plant_response(robot, q, v, res.applied_force(), tasks)
    k, scale = solve_kappa(ctrl, q, v, a_des), acceleration_scale(a_des, res.qdd, v=v)
    assert_paths_agree(acc, a_des, k, scale, "task accelerations on the plant")
    assert_paths_agree(qdd, res.qdd, k, scale, "plan on the plant")  # it planned what happens
    force = inertial_scale(robot.model, q, v, res.qdd)
    assert_paths_agree(hdot[list(ctrl.momentum_rows)], 0.0, k, force, "momentum rate")
    assert_paths_agree(res.body_wrench_residual, 0.0, k, force, "body wrench")


@pytest.mark.parametrize("name,kind", CASES)
@given(seed=seeds)
def test_augmented_and_structured_solves_agree(robots, name, kind, seed):
    robot = robots[name]
    rng = np.random.default_rng(seed)
    tasks = endpoint_tasks(robot, kind)
    q, v = random_state(robot, rng)
    for kwargs in ({}, {"damping": 0.05},
                   {"posture": Posture(ffct.ready_configuration(robot), kp=4.0, kv=3.0)}):
        aug = FullOrderController(robot, tasks, **kwargs)
        struct = FullOrderController(robot, tasks, method="structured", **kwargs)
        a_des = rng.standard_normal(aug.task_dim)
        ta, ts = aug.compute(q, v, a_des), struct.compute(q, v, a_des)
        k = max(solve_kappa(aug, q, v, a_des), solve_kappa(struct, q, v, a_des))
        assert_paths_agree(ts.generalized_force, ta.generalized_force, k,
                           inertial_scale(robot.model, q, v, ta.qdd, ta.generalized_force),
                           "structured - augmented torque")
        assert_paths_agree(ts.qdd, ta.qdd, k, acceleration_scale(ta.qdd), "qdd")


@pytest.mark.parametrize("name,kind", [("planar-two-arm", "xy"), ("spacecraft-dual-7dof", "pose")])
def test_commanded_momentum_rate_with_thrusters(robots, name, kind):
    """A momentum-rate objective is met when the body receives the residual wrench."""
    robot = robots[name]
    rng = np.random.default_rng(3)
    tasks = endpoint_tasks(robot, kind)
    ctrl = FullOrderController(robot, tasks)
    q, v = random_state(robot, rng)
    a_des = rng.standard_normal(ctrl.task_dim)
    rate = rng.standard_normal(robot.body_nv) * 5.0
    res = ctrl.compute(q, v, a_des, momentum_rate=rate)
    assert np.abs(res.body_wrench_residual).max() > 1.0  # the thrusters must push
    force = np.zeros(6)
    force[list(ctrl.momentum_rows)] = res.body_wrench_residual
    acc, hdot, _ = plant_response(robot, q, v, res.applied_force(), tasks, body_force=force)
    np.testing.assert_allclose(acc, a_des, atol=1e-8)
    np.testing.assert_allclose(hdot[list(ctrl.momentum_rows)], rate, atol=1e-8)


# ---------------------------------------------------------------- simplified
@pytest.mark.parametrize("path,kind", [("planar_two_arm.urdf", "xy"),
                                       ("spacecraft_dual_7dof.urdf", "position"),
                                       ("spacecraft_dual_7dof.urdf", "pose")])
@given(seed=seeds)
def test_simplified_equals_fixed_base_controller_on_a_fixed_base(path, kind, seed):
    rng = np.random.default_rng(seed)
    if True:
        robot = ffct.load_robot(urdf_dir() / path, base="fixed")
        tasks = endpoint_tasks(robot, kind)
        q = pin.integrate(robot.model, robot.q_from_angles(
            {j: 40.0 * (-1) ** i for i, j in enumerate(robot.joint_names)}, degrees=True),
            0.2 * rng.standard_normal(robot.nv))
        v = rng.standard_normal(robot.nv)
        a_des = rng.standard_normal(sum(t.bind(robot).dim for t in tasks))
        ctrl = FixedBaseController(robot, tasks)
        simplified = SimplifiedController(robot, tasks).compute(q, v, a_des)
        fixed = ctrl.compute(q, v, a_des)
        k = solve_kappa(ctrl, q, v, a_des)
        assert_paths_agree(simplified.tau, fixed.tau, k,
                           inertial_scale(robot.model, q, v, fixed.qdd, fixed.tau), "tau")
        assert simplified.body_wrench_residual.shape == (0,)
        # and the fixed-base controller is exact on its plant
        acc, _, _ = plant_response(robot, q, v, fixed.applied_force(), tasks)
        assert_paths_agree(acc, a_des, k, acceleration_scale(a_des, fixed.qdd, v=v), "plant")


def heavy_spinning_state(robot, rng, spin, body_factor=1e6):
    """Heavy body spinning about a principal axis with its centre of mass at rest.

    Only then does a torque-free body keep a constant twist in body axes
    (``body_motion="constant-twist"`` exact); its torque-free motion
    (``"free-drift"``) is exact for any spin, drift and tumbling (see
    tests/test_physics_body_motion.py). With the centre of mass off the body origin
    (the 3D bus) the origin circles the centre of mass, so ``"zero"`` (no inertial
    acceleration of the origin) is not exact here.
    """
    heavy = robot.with_scaled_masses(body=body_factor)
    q, v = random_state(heavy, rng)
    if robot.base == "planar":
        v[:3] = 0.0, 0.0, spin
    else:
        eigval, eigvec = np.linalg.eigh(heavy.body_inertia)
        omega = spin * eigvec[:, rng.integers(3)]
        v[3:6] = omega
        v[0:3] = -np.cross(omega, heavy.body_com)  # COM at rest
    return heavy, q, v


@pytest.mark.parametrize("motion", ["free-drift", "constant-twist"])
@pytest.mark.parametrize("name,kind", CASES)
@given(seed=seeds)
def test_simplified_is_exact_for_a_massive_spinning_body(robots, name, kind, motion, seed):
    rng = np.random.default_rng(seed)
    tasks = endpoint_tasks(robots[name], kind)
    heavy, q, v = heavy_spinning_state(robots[name], rng, spin=1.5)
    ctrl = SimplifiedController(heavy, tasks, body_motion=motion)
    a_des = rng.standard_normal(ctrl.task_dim)
    acc, _, _ = plant_response(heavy, q, v, ctrl.compute(q, v, a_des).applied_force(), tasks)
    np.testing.assert_allclose(acc, a_des, atol=1e-5)


@pytest.mark.parametrize("name,kind", [("planar-two-arm", "xy"), ("spacecraft-dual-7dof", "pose")])
def test_body_velocity_matters(robots, name, kind):
    """Neglecting body velocity leaves an error that body mass does not cure."""
    tasks = endpoint_tasks(robots[name], kind)
    a_des = np.random.default_rng(7).standard_normal(sum(
        t.bind(robots[name]).dim for t in tasks))

    def errors(spin, factor):
        heavy, q, v = heavy_spinning_state(robots[name], np.random.default_rng(11), spin, factor)
        out = []
        for ctrl in (SimplifiedController(heavy, tasks, body_motion="free-drift"),
                     VelocityNeglectingController(heavy, tasks)):
            res = ctrl.compute(q, v, a_des)
            acc, _, _ = plant_response(heavy, q, v, res.applied_force(), tasks)
            out.append(np.abs(acc - a_des).max())
        return out

    simp1, abl1 = errors(1.0, 1e6)
    simp2, abl2 = errors(2.0, 1e6)
    _, abl_lighter = errors(1.0, 1e3)
    assert simp1 < 1e-5 and simp2 < 1e-5
    assert abl1 > 1e-2                              # a real error ...
    assert abl2 > 2.0 * abl1                         # ... growing with the body's spin
    assert abl1 == pytest.approx(abl_lighter, rel=1e-2)  # ... and not with its mass


@pytest.mark.parametrize("name,kind", CASES[:4])
@given(seed=seeds)
def test_known_body_acceleration_is_exact_when_the_body_follows_it(robots, name, kind, seed):
    robot = robots[name]
    rng = np.random.default_rng(seed)
    tasks = endpoint_tasks(robot, kind)
    q, v = random_state(robot, rng)
    body_accel = rng.standard_normal(robot.body_nv)
    ctrl = KnownBodyAccelerationController(robot, tasks, body_accel=body_accel)
    a_des = rng.standard_normal(ctrl.task_dim)
    res = ctrl.compute(q, v, a_des)
    # plant: the body is driven (by whatever wrench it takes) with body_accel; the arms
    # respond to the torques: M_mm qdd_m = tau - h_m - M_mb qdd_b
    m, d, nb = robot.model, robot.model.createData(), robot.body_nv
    mass = pin.crba(m, d, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    bias = pin.nonLinearEffects(m, d, q, v)
    qdd_m = np.linalg.solve(mass[nb:, nb:], res.tau - bias[nb:] - mass[nb:, :nb] @ body_accel)
    qdd = np.r_[body_accel, qdd_m]
    pin.forwardKinematics(m, d, q, v, qdd)
    acc = np.concatenate([pin.getFrameClassicalAcceleration(m, d, t.frame_id, LWA).vector[
        list(t.rows)] for t in ctrl.tasks])
    k, scale = solve_kappa(ctrl, q, v, a_des), acceleration_scale(a_des, res.qdd, v=v)
    assert_paths_agree(acc, a_des, k, scale, "plant")
    assert_paths_agree(res.qdd, qdd, k, scale, "plan")
    # per-step override of the constant: qdd_b = 0 is the constant-twist assumption
    res2 = ctrl.compute(q, v, a_des, body_accel=np.zeros(nb))
    twist = SimplifiedController(robot, tasks, body_motion="constant-twist")
    assert_paths_agree(res2.tau, twist.compute(q, v, a_des).tau, k,
                       inertial_scale(robot.model, q, v, res2.qdd, res2.tau), "tau")


# ---------------------------------------------------------------- redundancy
def test_redundant_tasks_take_the_least_norm_posture_solution(robots):
    robot = robots["spacecraft-dual-7dof"]
    rng = np.random.default_rng(5)
    tasks = endpoint_tasks(robot, "pose")
    q, v = random_state(robot, rng)
    posture = Posture(ffct.ready_configuration(robot), kp=9.0, kv=6.0)
    ctrl = SimplifiedController(robot, tasks, posture=posture)
    a_des = rng.standard_normal(12)
    res = ctrl.compute(q, v, a_des)
    # reference: x = x0 + pinv(J) (b - J x0) per arm, with numpy
    d = robot.model.createData()
    pin.computeJointJacobiansTimeVariation(robot.model, d, q, v)
    x0 = 9.0 * pin.difference(robot.model, q, posture.q_ref) - 6.0 * v
    # the body as Eq. (9) assumes it: no inertial acceleration, qdd_b = [-w x v, 0]
    qdd_b = np.r_[-np.cross(v[3:6], v[:3]), np.zeros(3)]
    for arm, sl in zip(robot.arms, (slice(0, 6), slice(6, 12)), strict=True):
        jac = pin.getFrameJacobian(robot.model, d, arm.endpoint_id, LWA)
        djac = pin.getFrameJacobianTimeVariation(robot.model, d, arm.endpoint_id, LWA)
        cols = list(arm.v_indices)
        b = a_des[sl] - djac @ v - jac[:, :6] @ qdd_b
        x = x0[cols] + np.linalg.pinv(jac[:, cols]) @ (b - jac[:, cols] @ x0[cols])
        np.testing.assert_allclose(res.qdd[cols], x, atol=1e-9)
    # the full-order controller resolves it the same way, and stays exact on the plant
    full = FullOrderController(robot, tasks, posture=posture).compute(q, v, a_des)
    acc, _, _ = plant_response(robot, q, v, full.applied_force(), tasks)
    np.testing.assert_allclose(acc, a_des, atol=1e-8)


def test_joints_without_tasks_follow_the_posture(robots):
    robot = robots["spacecraft-dual-7dof"]
    q, v = random_state(robot, np.random.default_rng(2))
    ctrl = SimplifiedController(robot, [EndpointTask("left_tool", "position")],
                                posture=Posture(kv=3.0))
    res = ctrl.compute(q, v, np.zeros(3))
    right = list(robot.arm("right").v_indices)
    np.testing.assert_allclose(res.qdd[right], -3.0 * v[right], atol=1e-12)


# ---------------------------------------------------------------- QP with limits
def test_qp_without_active_limits_matches_the_linear_solve(robots):
    robot = robots["spacecraft-dual-7dof"]
    q, v = random_state(robot, np.random.default_rng(8))
    tasks = endpoint_tasks(robot, "pose")
    a_des = np.random.default_rng(9).standard_normal(12)
    for cls in (SimplifiedController, FullOrderController):
        ref = cls(robot, tasks).compute(q, v, a_des)
        qp = cls(robot, tasks, limits=Limits(accel=1e4, torque=1e5)).compute(q, v, a_des)
        np.testing.assert_allclose(qp.qdd, ref.qdd, atol=1e-6)


def test_torque_limits_are_respected_or_reported(robots):
    robot = robots["spacecraft-7dof"]
    q, v = random_state(robot, np.random.default_rng(4))
    tasks = endpoint_tasks(robot, "position")
    a_des = np.array([30.0, -20.0, 25.0])  # a hard push: torques of hundreds of N m
    free = SimplifiedController(robot, tasks).compute(q, v, a_des)
    limit = 0.3 * np.abs(free.tau).max()
    soft = SimplifiedController(robot, tasks, limits=Limits(torque=limit, soft_tasks=True))
    res = soft.compute(q, v, a_des)
    assert np.abs(res.tau).max() <= limit * (1 + 1e-6)
    hard = SimplifiedController(robot, tasks, limits=Limits(torque=limit))
    with pytest.raises(ffct.InfeasibleError, match="no acceleration meets the tasks"):
        hard.compute(q, v, a_des)
    model_limits = SimplifiedController(robot, tasks, limits=Limits(torque="model"))
    assert np.all(model_limits._qp_bounds[1] == robot.model.effortLimit[6:])
    with pytest.raises(ffct.TaskError, match="limits.torque must be"):
        SimplifiedController(robot, tasks, limits=Limits(torque="urdf"))


# ---------------------------------------------------------------- errors
def test_bad_inputs_raise_configuration_errors(robots):
    robot = robots["planar-two-arm"]
    ctrl = SimplifiedController(robot, endpoint_tasks(robot))
    q, v = random_state(robot, np.random.default_rng(0))
    with pytest.raises(ffct.ConfigurationError, match=r"desired_accel: expected shape \(4,\)"):
        ctrl.compute(q, v, np.zeros(3))
    with pytest.raises(ffct.ConfigurationError, match=r"q: expected shape \(8,\)"):
        ctrl.compute(q[:7], v, np.zeros(4))
    with pytest.raises(ffct.ConfigurationError, match=r"v: expected shape \(7,\)"):
        ctrl.compute(q, v[:6], np.zeros(4))
    bad = v.copy()
    bad[4] = np.inf
    for c in (ctrl, FullOrderController(robot, endpoint_tasks(robot))):
        with pytest.raises(ffct.ConfigurationError, match=r"v: entries \[4\] are NaN"):
            c.compute(q, bad, np.zeros(4))
        with pytest.raises(ffct.ConfigurationError, match=r"desired_accel: entries \[1\]"):
            c.compute(q, v, np.array([0.0, np.nan, 0.0, 0.0]))
    qn = q.copy()
    qn[0] = np.nan
    with pytest.raises(ffct.ConfigurationError, match=r"q: entries \[0\]"):
        ctrl.compute(qn, v, np.zeros(4))
    full = FullOrderController(robot, endpoint_tasks(robot))
    with pytest.raises(ffct.ConfigurationError, match=r"momentum_rate: expected shape \(3,\)"):
        full.compute(q, v, np.zeros(4), momentum_rate=np.zeros(6))


def test_singular_configuration(robots):
    robot = robots["planar-two-arm"]
    angles = {"left_shoulder": 30, "left_elbow": 0, "right_shoulder": -45, "right_elbow": 90}
    q = robot.q_from_angles(angles, degrees=True)  # left arm stretched out: J singular
    v = np.zeros(7)
    tasks = endpoint_tasks(robot)
    with pytest.raises(ffct.SingularConfigurationError,
                       match=r"arm Jacobian is singular or nearly so \(condition number .* > "
                             r"limit 1e\+08\); .* damping > 0"):
        SimplifiedController(robot, tasks).compute(q, v, np.ones(4))
    res = SimplifiedController(robot, tasks, damping=0.05).compute(q, v, np.ones(4))
    assert np.all(np.isfinite(res.tau)) and np.abs(res.qdd).max() < 1e3
    near = robot.q_from_angles({**angles, "left_elbow": 1e-3}, degrees=True)
    with pytest.raises(ffct.SingularConfigurationError) as info:
        SimplifiedController(robot, tasks, cond_limit=1e4).compute(near, v, np.ones(4))
    assert info.value.condition_number > 1e4 and info.value.limit == 1e4


def test_free_floating_singularities_differ_from_fixed_base_ones(robots):
    """At the arm's kinematic singularity the generalized Jacobian keeps full rank.

    The body's reaction gives the endpoint the direction the stretched arm lacks
    (Papadopoulos and Dubowsky's dynamic singularities are elsewhere), so the
    full-order controller still solves, while the simplified one cannot.
    """
    robot = robots["planar-two-arm"]
    q = robot.q_from_angles({"left_shoulder": 30, "left_elbow": 0, "right_shoulder": -45,
                             "right_elbow": 90}, degrees=True)
    tasks = endpoint_tasks(robot)
    full = FullOrderController(robot, tasks, method="structured")
    res = full.compute(q, np.zeros(7), np.ones(4))
    acc, _, _ = plant_response(robot, q, np.zeros(7), res.applied_force(), tasks)
    np.testing.assert_allclose(acc, np.ones(4), atol=1e-8)
    with pytest.raises(ffct.SingularConfigurationError,
                       match="full-order controller: generalized Jacobian J"):
        FullOrderController(robot, tasks, method="structured", cond_limit=100.0).compute(
            q, np.zeros(7), np.ones(4))


def test_invalid_task_sets(robots):
    planar, dual = robots["planar-two-arm"], robots["spacecraft-dual-7dof"]
    with pytest.raises(ffct.TaskError, match="over-determined, 3 task rows for 2 joint"):
        SimplifiedController(planar, [EndpointTask("left_tip", "xytheta")])
    with pytest.raises(ffct.TaskError, match="planar robot cannot move"):
        SimplifiedController(planar, [EndpointTask("left_tip", "pose")])
    with pytest.raises(ffct.TaskError, match="unknown task kind 'xyz'.*xy, xytheta"):
        SimplifiedController(planar, [EndpointTask("left_tip", "xyz")])
    with pytest.raises(ffct.FrameNotFoundError, match="frame 'hand' not found"):
        FullOrderController(planar, [EndpointTask("hand", "xy")])
    with pytest.raises(ffct.TaskError, match="appear in several tasks"):
        SimplifiedController(dual, [EndpointTask("left_tool"), EndpointTask("left_tool", "pose")])
    with pytest.raises(ffct.TaskError, match="not moved by any joint"):
        SimplifiedController(dual, [EndpointTask("body")])
    with pytest.raises(ffct.TaskError, match="at least one task"):
        SimplifiedController(dual, [])
    with pytest.raises(ffct.BaseKindError, match="use FixedBaseController"):
        FullOrderController(ffct.load_robot(urdf_dir() / "planar_two_arm.urdf", base="fixed"),
                            [EndpointTask("left_tip", "xy")])
    with pytest.raises(ffct.BaseKindError, match="needs base='fixed'"):
        FixedBaseController(planar, endpoint_tasks(planar))
    with pytest.raises(ffct.TaskError, match="unknown full-order method 'lu'"):
        FullOrderController(planar, endpoint_tasks(planar), method="lu")
    with pytest.raises(ffct.TaskError, match="unknown controller 'exact'.*simplified"):
        make_controller("exact", planar, endpoint_tasks(planar))


def test_tasks_sharing_joints_are_solved_together(robots):
    """Two tasks on one arm (tool position, wrist orientation) form one block."""
    robot = robots["spacecraft-dual-7dof"].with_scaled_masses(body=1e6)
    tasks = [EndpointTask("left_tool", "position"), EndpointTask("right_tool", "position"),
             EndpointTask("left_link7", "orientation")]
    ctrl = SimplifiedController(robot, tasks)
    assert sorted(b.shape for b in ctrl.blocks) == [(3, 7), (6, 7)]
    rng = np.random.default_rng(1)
    q, v = random_state(robot, rng)
    v[:6] = 0.0
    a_des = rng.standard_normal(9)
    acc, _, _ = plant_response(robot, q, v, ctrl.compute(q, v, a_des).applied_force(), tasks)
    np.testing.assert_allclose(acc, a_des, atol=1e-5)
