"""The task types against the plant (pin.aba) and against finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from roundoff import acceleration_scale, assert_paths_agree, inertial_scale, solve_kappa

import ffct
from ffct.catalog import urdf_dir
from ffct.controllers import (
    FixedBaseController,
    FullOrderController,
    Limits,
    SimplifiedController,
)
from ffct.feedback import HoldPoint, Tracker
from ffct.tasks import BodyTask, CenterOfMassTask, EndpointTask, RelativePoseTask

LWA = pin.LOCAL_WORLD_ALIGNED
seeds = st.integers(min_value=0, max_value=2**32 - 1)


@pytest.fixture(scope="module")
def robots():
    return {name: ffct.load(name) for name in ("planar-two-arm", "spacecraft-dual-7dof")}


@pytest.fixture(scope="module")
def fixed():
    return {name: ffct.load_robot(urdf_dir() / f"{name}.urdf", base="fixed")
            for name in ("planar_two_arm", "spacecraft_dual_7dof")}


def random_state(robot, rng, spread=0.3, speed=1.0):
    q0 = ffct.ready_configuration(robot) if robot.base != "fixed" else robot.q_from_angles(
        {j: 40.0 * (-1) ** i for i, j in enumerate(robot.joint_names)}, degrees=True)
    q = pin.integrate(robot.model, q0, spread * rng.standard_normal(robot.nv))
    return q, speed * rng.standard_normal(robot.nv)


def plant(robot, q, v, force):
    """The plant's accelerations for a generalized force (body rows: thrusters)."""
    return pin.aba(robot.model, robot.model.createData(), q, v, force)


# ---------------------------------------------------------------- independent measures
def frame_acceleration(robot, frame, q, v, qdd):
    d = robot.model.createData()
    pin.forwardKinematics(robot.model, d, q, v, qdd)
    return pin.getFrameClassicalAcceleration(robot.model, d, robot.frame_id(frame), LWA).vector


def com_acceleration(robot, q, v, qdd):
    d = robot.model.createData()
    pin.centerOfMass(robot.model, d, q, v, qdd)
    return d.acom[0].copy()


def relative_acceleration(robot, frame, reference, q, v, qdd):
    """d^2/dt^2 of R_ref^T (p_f - p_ref) and d/dt R_ref^T (w_f - w_ref), from full accelerations."""
    m = robot.model
    d = m.createData()
    pin.forwardKinematics(m, d, q, v, qdd)
    f, r = robot.frame_id(frame), robot.frame_id(reference)
    pf, pr = pin.updateFramePlacement(m, d, f), pin.updateFramePlacement(m, d, r)
    vf, vr = pin.getFrameVelocity(m, d, f, LWA), pin.getFrameVelocity(m, d, r, LWA)
    af = pin.getFrameClassicalAcceleration(m, d, f, LWA)
    ar = pin.getFrameClassicalAcceleration(m, d, r, LWA)
    rt, rel, w = pr.rotation.T, pf.translation - pr.translation, vr.angular
    lin = rt @ (af.linear - ar.linear - np.cross(ar.angular, rel)
                - 2 * np.cross(w, vf.linear - vr.linear) + np.cross(w, np.cross(w, rel)))
    ang = rt @ (af.angular - ar.angular - np.cross(w, vf.angular))
    return np.r_[lin, ang]


def measured(robot, tasks, q, v, qdd):
    """Each task's actual acceleration on its rows, stacked."""
    out = []
    for t in tasks:
        rows = list(t.bind(robot).rows)
        if isinstance(t, EndpointTask):
            out.append(frame_acceleration(robot, t.frame, q, v, qdd)[rows])
        elif isinstance(t, BodyTask):
            out.append(frame_acceleration(robot, robot.model.names[1], q, v, qdd)[rows])
        elif isinstance(t, CenterOfMassTask):
            out.append(com_acceleration(robot, q, v, qdd)[rows])
        else:
            out.append(relative_acceleration(robot, t.frame, t.reference, q, v, qdd)[rows])
    return np.concatenate(out)


# ---------------------------------------------------------------- finite differences
def path(robot, q, v, a, t):
    """q(t) = q + v t + a t^2 / 2 on the Lie group, its velocity v + a t (to first order)."""
    return pin.integrate(robot.model, q, v * t + 0.5 * a * t * t), v + a * t


@pytest.mark.parametrize("name,task", [
    ("spacecraft-dual-7dof", RelativePoseTask("right_tool", "left_tool", "pose")),
    ("spacecraft-dual-7dof", RelativePoseTask("left_link4", "right_tool", "pose")),
    ("planar-two-arm", RelativePoseTask("right_tip", "left_tip", "xytheta")),
    ("spacecraft-dual-7dof", CenterOfMassTask("position")),
    ("planar-two-arm", CenterOfMassTask("xy")),
    ("spacecraft-dual-7dof", BodyTask("pose")),
])
def test_rows_and_state_match_finite_differences_of_the_measured_state(robots, name, task):
    robot = robots[name]
    rng = np.random.default_rng(3)
    q, v = random_state(robot, rng)
    a = rng.standard_normal(robot.nv)
    ctrl = FullOrderController(robot, [task], thrusters=True)
    eq = ctrl.equation(q, v, np.zeros(ctrl.task_dim))
    predicted = eq.task.jacobian @ a + eq.task.drift  # J qdd + drift on the task's rows
    full = np.zeros(6)
    full[list(ctrl.tasks[0].rows)] = predicted

    def state(t):
        return ctrl.task_state(*path(robot, q, v, a, t))[0]

    h = 1e-4
    s_m, s_0, s_p = state(-h), state(0.0), state(h)
    # velocities of the state are the derivatives of its pose
    np.testing.assert_allclose((s_p.position - s_m.position) / (2 * h), s_0.linear_velocity,
                               atol=1e-6)
    omega = pin.log3(s_p.rotation @ s_m.rotation.T) / (2 * h)
    np.testing.assert_allclose(omega, s_0.angular_velocity, atol=1e-6)
    # the rows are the derivatives of the velocities, and the second of the position
    accel = np.r_[(s_p.linear_velocity - s_m.linear_velocity) / (2 * h),
                  (s_p.angular_velocity - s_m.angular_velocity) / (2 * h)]
    rows = list(ctrl.tasks[0].rows)
    np.testing.assert_allclose(full[rows], accel[rows], atol=1e-6)
    second = (s_p.position - 2 * s_0.position + s_m.position) / h**2
    lin = [r for r in rows if r < 3]
    np.testing.assert_allclose(full[lin], second[lin], atol=1e-4)
    # and the independent measure from the full accelerations agrees to round-off
    np.testing.assert_allclose(predicted, measured(robot, [task], q, v, a), atol=1e-10)


# ---------------------------------------------------------------- full order
@pytest.mark.parametrize("name,tasks", [
    ("planar-two-arm", [CenterOfMassTask("xy"), EndpointTask("left_tip", "xy"),
                        EndpointTask("right_tip", "xy")]),
    ("spacecraft-dual-7dof", [CenterOfMassTask(), EndpointTask("left_tool", "pose"),
                              EndpointTask("right_tool", "pose")]),
])
@settings(max_examples=30, deadline=None)
@given(seed=seeds)
def test_centre_of_mass_with_thrusters_is_exact_on_the_plant(robots, name, tasks, seed):
    robot = robots[name]
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    ctrl = FullOrderController(robot, tasks, thrusters=True)
    a_des = rng.standard_normal(ctrl.task_dim)
    res = ctrl.compute(q, v, a_des)
    qdd = plant(robot, q, v, res.generalized_force)  # the thrusters apply the body rows
    np.testing.assert_allclose(measured(robot, tasks, q, v, qdd), a_des, atol=1e-8)
    np.testing.assert_allclose(qdd, res.qdd, atol=1e-8)
    # the external force the thrusters apply is the total mass times the CoM acceleration
    d = robot.model.createData()
    pin.computeCentroidalMomentumTimeVariation(robot.model, d, q, v, qdd)
    com_rows = list(ctrl.tasks[0].rows)
    np.testing.assert_allclose(d.dhg.linear[com_rows], robot.total_mass * a_des[:len(com_rows)],
                               atol=1e-8 * robot.total_mass)


def test_centre_of_mass_rows_are_refused_on_the_momentum_rows(robots):
    robot = robots["spacecraft-dual-7dof"]
    with pytest.raises(ffct.TaskError, match=r"task com\[position\] cannot be stacked on the "
                                             r"momentum-rate rows: .*linear momentum-rate rows "
                                             r"divided by the total mass; use "
                                             r"FullOrderController\(\.\.\., thrusters=True\)"):
        FullOrderController(robot, [CenterOfMassTask(), EndpointTask("left_tool")])


@pytest.mark.parametrize("name,task", [
    ("spacecraft-dual-7dof", RelativePoseTask("right_tool", "left_tool", "pose")),
    ("spacecraft-dual-7dof", RelativePoseTask("right_tool", "left_tool", "position")),
    ("planar-two-arm", RelativePoseTask("right_tip", "left_tip", "xytheta")),
])
@pytest.mark.parametrize("method", ["augmented", "structured"])
@settings(max_examples=30, deadline=None)
@given(seed=seeds)
def test_relative_pose_full_order_is_exact_on_the_plant(robots, name, task, method, seed):
    robot = robots[name]
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    ctrl = FullOrderController(robot, [task], method=method)
    a_des = rng.standard_normal(ctrl.task_dim)
    res = ctrl.compute(q, v, a_des)
    qdd = plant(robot, q, v, res.applied_force())  # no body force
    np.testing.assert_allclose(measured(robot, [task], q, v, qdd), a_des, atol=1e-8)
    np.testing.assert_allclose(qdd, res.qdd, atol=1e-8)
    assert np.abs(res.body_wrench_residual).max() < 1e-8 * robot.total_mass


@pytest.mark.parametrize("name,tasks", [
    ("spacecraft-dual-7dof", [BodyTask("pose"), EndpointTask("left_tool", "pose"),
                              EndpointTask("right_tool", "position")]),
    ("spacecraft-dual-7dof", [BodyTask("orientation"), EndpointTask("left_tool", "pose"),
                              EndpointTask("right_tool", "pose")]),
    ("planar-two-arm", [BodyTask("xytheta"), EndpointTask("left_tip", "xy"),
                        EndpointTask("right_tip", "xy")]),
])
@settings(max_examples=30, deadline=None)
@given(seed=seeds)
def test_station_keeping_and_arm_tasks_in_one_call(robots, name, tasks, seed):
    """Body attitude or pose with the thrusters, arm tasks with the joints: exact."""
    robot = robots[name]
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    ctrl = FullOrderController(robot, tasks, thrusters=True)
    a_des = rng.standard_normal(ctrl.task_dim)
    res = ctrl.compute(q, v, a_des)
    qdd = plant(robot, q, v, res.generalized_force)
    np.testing.assert_allclose(measured(robot, tasks, q, v, qdd), a_des, atol=1e-8)
    np.testing.assert_allclose(qdd, res.qdd, atol=1e-8)
    # without the thrusters' wrench the body does not do what was asked
    drifting = plant(robot, q, v, res.applied_force())
    assert np.abs(measured(robot, tasks[:1], q, v, drifting) - a_des[:tasks[0].bind(
        robot).dim]).max() > 1e-3


# ---------------------------------------------------------------- simplified, fixed base
@pytest.mark.parametrize("name,tasks", [
    ("planar_two_arm", [CenterOfMassTask("xy")]),
    ("planar_two_arm", [RelativePoseTask("right_tip", "left_tip", "xytheta")]),
    ("spacecraft_dual_7dof", [CenterOfMassTask("position"),
                              RelativePoseTask("right_tool", "left_tool", "pose")]),
    ("spacecraft_dual_7dof", [CenterOfMassTask("position"), EndpointTask("left_tool", "pose")]),
])
@settings(max_examples=20, deadline=None)
@given(seed=seeds)
def test_new_tasks_through_the_simplified_controller_on_a_fixed_base(fixed, name, tasks, seed):
    robot = fixed[name]
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng, spread=0.2)
    simplified = SimplifiedController(robot, tasks)
    a_des = rng.standard_normal(simplified.task_dim)
    res = simplified.compute(q, v, a_des)
    fixed_base = FixedBaseController(robot, tasks)
    ref = fixed_base.compute(q, v, a_des)
    k = solve_kappa(fixed_base, q, v, a_des)
    assert_paths_agree(res.tau, ref.tau, k, inertial_scale(robot.model, q, v, ref.qdd, ref.tau),
                       "simplified - fixed-base torque")
    qdd = plant(robot, q, v, res.tau)
    assert_paths_agree(measured(robot, tasks, q, v, qdd), a_des, k,
                       acceleration_scale(a_des, qdd, v=v), "plant")


def test_relative_pose_on_a_free_flyer_is_only_approximate_for_the_simplified_model(robots):
    """Body columns of the rows are zero, but the body's reaction still moves the hands."""
    robot = robots["spacecraft-dual-7dof"]
    task = RelativePoseTask("right_tool", "left_tool", "pose")
    rng = np.random.default_rng(5)
    q, v = random_state(robot, rng)
    v[:6] = 0.0  # a heavy body at rest stays at rest: the simplified model's assumption
    ctrl = SimplifiedController(robot, [task])
    eq = ctrl.equation(q, v, np.zeros(6))
    assert np.abs(eq.task.jacobian[:, :6]).max() < 1e-12
    a_des = rng.standard_normal(6)
    heavy = robot.with_scaled_masses(body=1e6)
    errors = []
    for r in (robot, heavy):
        res = SimplifiedController(r, [task]).compute(q, v, a_des)
        errors.append(np.abs(measured(r, [task], q, v, plant(r, q, v, res.applied_force()))
                             - a_des).max())
    assert errors[0] > 1e-3 and errors[1] < 1e-5


def test_body_tasks_need_body_columns(robots, fixed):
    with pytest.raises(ffct.TaskError, match="task 0 is not moved by any joint column"):
        SimplifiedController(robots["spacecraft-dual-7dof"], [BodyTask("orientation")])
    with pytest.raises(ffct.TaskError, match="a body task needs a free-floating robot"):
        FixedBaseController(fixed["planar_two_arm"], [BodyTask("xy")])


# ---------------------------------------------------------------- QP path
@pytest.mark.parametrize("make", [
    lambda r: FullOrderController(r, [CenterOfMassTask(), BodyTask("orientation"),
                                      EndpointTask("left_tool", "pose")], thrusters=True,
                                  limits=Limits(accel=1e4, torque=1e5)),
    lambda r: FullOrderController(r, [RelativePoseTask("right_tool", "left_tool")],
                                  limits=Limits(accel=1e4, torque=1e5)),
    lambda r: SimplifiedController(r, [RelativePoseTask("right_tool", "left_tool"),
                                       CenterOfMassTask()],
                                   limits=Limits(accel=1e4, torque=1e5)),
])
def test_new_tasks_through_the_qp_path(robots, make):
    robot = robots["spacecraft-dual-7dof"]
    rng = np.random.default_rng(8)
    q, v = random_state(robot, rng)
    qp = make(robot)
    plain = make(robot)
    plain.limits, plain._qp = None, None  # the same controller without limits
    a_des = rng.standard_normal(qp.task_dim)
    np.testing.assert_allclose(qp.compute(q, v, a_des).qdd, plain.compute(q, v, a_des).qdd,
                               atol=1e-6)


def test_torque_limits_with_a_relative_pose_task(robots):
    robot = robots["spacecraft-dual-7dof"]
    rng = np.random.default_rng(4)
    q, v = random_state(robot, rng)
    task = [RelativePoseTask("right_tool", "left_tool", "position")]
    a_des = np.array([40.0, -30.0, 35.0])
    free = SimplifiedController(robot, task).compute(q, v, a_des)
    limit = 0.3 * np.abs(free.tau).max()
    res = SimplifiedController(robot, task, limits=Limits(torque=limit, soft_tasks=True)).compute(
        q, v, a_des)
    assert np.abs(res.tau).max() <= limit * (1 + 1e-6)


# ---------------------------------------------------------------- feedback
def test_feedback_holds_a_relative_pose(robots):
    """The paper's PD law on a relative pose task, in the reference's axes, converges."""
    robot = robots["spacecraft-dual-7dof"]
    task = RelativePoseTask("right_tool", "left_tool", "pose")
    ctrl = FullOrderController(robot, [task])
    q0 = ffct.ready_configuration(robot)
    target = ctrl.task_state(q0, np.zeros(robot.nv))[0]
    q = pin.integrate(robot.model, q0, 0.05 * np.random.default_rng(1).standard_normal(robot.nv))
    v = np.zeros(robot.nv)
    tracker = Tracker(ctrl, [HoldPoint(target.position, target.rotation)])

    def error(q, v):
        s = ctrl.task_state(q, v)[0]
        return np.linalg.norm(np.r_[s.position - target.position,
                                    pin.log3(target.rotation @ s.rotation.T)])

    e0, dt = error(q, v), 2e-3
    for k in range(500):  # 1 s: the error obeys e'' + 22 e' + 100 e = 0
        qdd = plant(robot, q, v, tracker.step(k * dt, q, v).applied_force())
        v = v + dt * qdd
        q = pin.integrate(robot.model, q, dt * v)
    assert e0 > 1e-2 and error(q, v) < 0.02 * e0


# ---------------------------------------------------------------- errors
def test_task_errors(robots):
    planar, dual = robots["planar-two-arm"], robots["spacecraft-dual-7dof"]
    with pytest.raises(ffct.TaskError, match="frame and reference are both 'left_tool'"):
        RelativePoseTask("left_tool", "left_tool").bind(dual)
    with pytest.raises(ffct.TaskError, match=r"task 'position' on the centre of mass has rows a "
                                             r"planar robot cannot move; use 'xy'"):
        CenterOfMassTask().bind(planar)
    with pytest.raises(ffct.TaskError, match="unknown task kind 'pose' for the centre of mass; "
                                             "kinds are: position, xy"):
        CenterOfMassTask("pose").bind(dual)
    with pytest.raises(ffct.TaskError, match="'left_tip' relative to 'right_tip' has rows a "
                                             "planar robot cannot move; use 'xy' or 'xytheta'"):
        RelativePoseTask("left_tip", "right_tip", "pose").bind(planar)
    with pytest.raises(ffct.FrameNotFoundError, match="frame 'hand' not found"):
        RelativePoseTask("hand", "left_tool").bind(dual)
    with pytest.raises(ffct.TaskError, match="unknown task kind 'twist' for the robot body"):
        BodyTask("twist").bind(dual)
