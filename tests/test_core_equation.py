"""The Equation, its reference solve and the controller interface around it."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from roundoff import acceleration_scale, assert_paths_agree, inertial_scale, solve_kappa

import ffct
from ffct.bench import pinocchio_floor
from ffct.catalog import urdf_dir
from ffct.controllers import (
    CONTROLLERS,
    COOPERATIVE_CONTROLLERS,
    Controller,
    FixedBaseController,
    FullOrderController,
    KnownBodyAccelerationController,
    Posture,
    SimplifiedController,
    VelocityNeglectingController,
    make_controller,
)
from ffct.controllers.cooperative import (
    CooperativeFullOrderController,
    CooperativeSimplifiedController,
)
from ffct.objects import CooperativeSystem, RigidObject
from ffct.simulation.scenarios.paper import paper_cooperative_system
from ffct.solve import Equation, Structure, lu_solve, solve_equation, solve_square
from ffct.tasks import CenterOfMassTask, EndpointTask, RelativePoseTask, Rows, endpoint_tasks

LWA = pin.LOCAL_WORLD_ALIGNED
seeds = st.integers(min_value=0, max_value=2**32 - 1)


@pytest.fixture(scope="module")
def robots():
    return {name: ffct.load(name) for name in ("planar-two-arm", "spacecraft-dual-7dof")}


def random_state(robot, rng, spread=0.3, speed=1.0):
    q = pin.integrate(robot.model, ffct.ready_configuration(robot),
                      spread * rng.standard_normal(robot.nv))
    return q, speed * rng.standard_normal(robot.nv)


# ---------------------------------------------------------------- rows
@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_drifts_are_j_dot_v(robots, name):
    """Classical accelerations at qdd = 0 equal J-dot v; the momentum drift is A_g-dot v."""
    robot = robots[name]
    q, v = random_state(robot, np.random.default_rng(1))
    tasks = endpoint_tasks(robot, "xy" if robot.base == "planar" else "pose")
    for ctrl in (SimplifiedController(robot, tasks), FullOrderController(robot, tasks)):
        eq = ctrl.equation(q, v, np.zeros(ctrl.task_dim))
        d = robot.model.createData()
        pin.computeCentroidalMapTimeVariation(robot.model, d, q, v)
        jdot = np.vstack([pin.getFrameJacobianTimeVariation(robot.model, d, t.frame_id, LWA)[
            list(t.rows)] for t in ctrl.tasks])
        jac = np.vstack([pin.getFrameJacobian(robot.model, d, t.frame_id, LWA)[list(t.rows)]
                         for t in ctrl.tasks])
        np.testing.assert_allclose(eq.task.drift, jdot @ v, atol=1e-12)
        np.testing.assert_allclose(eq.task.jacobian, jac, atol=1e-14)
        if ctrl.momentum_rows:
            rows = list(ctrl.momentum_rows)
            np.testing.assert_allclose(eq.hard.jacobian, d.Ag[rows], atol=1e-12)
            np.testing.assert_allclose(eq.hard.drift, (d.dAg @ v)[rows],
                                       atol=1e-12 * robot.total_mass)


@pytest.mark.parametrize("cls", [SimplifiedController, FullOrderController,
                                 KnownBodyAccelerationController, VelocityNeglectingController])
def test_compute_is_equation_solve_rnea(robots, cls):
    robot = robots["spacecraft-dual-7dof"]
    rng = np.random.default_rng(2)
    q, v = random_state(robot, rng)
    ctrl = cls(robot, endpoint_tasks(robot, "pose"), backend="python")  # the reference's compute
    a = rng.standard_normal(ctrl.task_dim)
    eq = ctrl.equation(q, v, a)
    sol = ctrl.solve(eq)
    res = ctrl.compute(q, v, a)
    np.testing.assert_array_equal(res.qdd, sol.qdd)
    np.testing.assert_allclose(res.generalized_force,
                               pin.rnea(robot.model, robot.model.createData(), q, eq.v_model,
                                        sol.qdd), atol=1e-12)
    np.testing.assert_allclose(eq.task.jacobian @ sol.qdd, eq.task_rhs, atol=1e-9)
    np.testing.assert_allclose(eq.hard.jacobian @ sol.qdd, eq.hard_rhs, atol=1e-9)
    if not ctrl.solves_body:  # the body block is what the controller assumed
        np.testing.assert_array_equal(sol.qdd[:6], eq.fixed[:6])
    assert 1.0 <= sol.cond < 1e8
    if cls is VelocityNeglectingController:
        np.testing.assert_array_equal(eq.v_model[:6], 0.0)


# ---------------------------------------------------------------- the solution rule
def kkt_reference(h_mat, h, j_mat, t, x0, w, damping):
    """Minimize sum w (x - x0)^2 + |J x - t|^2 / d^2 s.t. H x = h, by one numpy solve."""
    n, nh, m = x0.size, h.size, t.size
    k = np.zeros((n + nh + m,) * 2)
    k[:n, :n] = np.diag(w)
    k[n:n + nh, :n], k[:n, n:n + nh] = h_mat, h_mat.T
    k[n + nh:, :n], k[:n, n + nh:] = j_mat, j_mat.T
    k[n + nh:, n + nh:] = -damping**2 * np.eye(m)
    return np.linalg.solve(k, np.r_[w * x0, h, t])[:n]


@pytest.mark.parametrize("damping", [0.0, 0.1])
@pytest.mark.parametrize("structured", [False, True])
@given(seed=seeds)
def test_solve_equation_follows_the_solution_rule(damping, structured, seed):
    """Two blocks (one with momentum-like rows over zero-weight columns), a fixed column."""
    rng = np.random.default_rng(seed)
    nv = 9
    weights = np.r_[0.0, 0.0, np.ones(7)]
    # block 1: columns 0-5, two hard rows determining columns 0, 1; three task rows
    # block 2: columns 6-7, one task row; column 8 fixed
    structure = Structure.build(nv, range(8), weights, 2,
                                [((0, 1), (0, 1, 2), range(6)), ((), (3,), (6, 7))])
    assert structure.blocks[0].eliminate == 2 and structure.blocks[1].eliminate == 0
    hard = np.zeros((2, nv))
    hard[:, :6] = rng.standard_normal((2, 6))
    hard[:, :2] += 3 * np.eye(2)
    hard[:, 8] = rng.standard_normal(2)
    task = np.zeros((4, nv))
    task[:3, :6] = rng.standard_normal((3, 6))
    task[3, 6:8] = rng.standard_normal(2)
    task[:, 8] = rng.standard_normal(4)
    fixed = np.zeros(nv)
    fixed[8] = rng.standard_normal()
    x0 = np.r_[0.0, 0.0, rng.standard_normal(7)]
    eq = Equation(structure, Rows(hard, rng.standard_normal(2)), rng.standard_normal(2),
                  Rows(task, rng.standard_normal(4)), rng.standard_normal(4), fixed, x0,
                  np.zeros(nv))
    sol = solve_equation(eq, damping, structured)
    h = eq.hard_rhs - hard[:, 8] * fixed[8]
    t = eq.task_rhs - task[:, 8] * fixed[8]
    ref1 = kkt_reference(hard[:, :6], h, task[:3, :6], t[:3], x0[:6], weights[:6], damping)
    ref2 = kkt_reference(np.zeros((0, 2)), np.zeros(0), task[3:, 6:8], t[3:], x0[6:8],
                         weights[6:8], damping)
    np.testing.assert_allclose(sol.qdd, np.r_[ref1, ref2, fixed[8]], atol=1e-9)
    assert math.isfinite(sol.cond) and sol.cond >= 1.0


def test_solve_reports_singular_and_non_finite_systems():
    singular = np.array([[1.0, 2.0], [2.0, 4.0]])
    assert lu_solve(singular, np.ones(2))[1] == math.inf
    assert math.isnan(lu_solve(np.array([[1.0, np.nan], [0.0, 1.0]]), np.ones(2))[1])
    a = np.array([[2.0, 1.0], [0.5, 3.0]])
    x, cond = lu_solve(a, np.array([1.0, 2.0]))
    np.testing.assert_allclose(a @ x, [1.0, 2.0])
    exact = np.linalg.cond(a, 1)
    assert exact / 3 <= cond <= exact * (1 + 1e-12)
    with pytest.raises(ffct.SingularConfigurationError, match="condition number inf"):
        solve_square(singular, np.ones(2))
    with pytest.raises(ffct.ConfigurationError, match="not finite"):
        solve_square(a, [np.nan, 1.0])


# ---------------------------------------------------------------- augmented == structured
def dual_system():
    dual = ffct.load("spacecraft-dual-7dof")
    q = ffct.ready_configuration(dual)
    return CooperativeSystem.grasping(dual, RigidObject(20.0, (0.01, -0.02, 0.03),
                                                        np.diag([0.35, 0.2, 0.3])), q)


@pytest.mark.parametrize("name,tasks", [
    ("spacecraft-dual-7dof", [RelativePoseTask("right_tool", "left_tool", "pose")]),
    ("spacecraft-dual-7dof", [RelativePoseTask("right_tool", "left_tool", "position"),
                              EndpointTask("left_tool", "pose")]),
    ("planar-two-arm", [RelativePoseTask("right_tip", "left_tip", "xytheta")]),
    ("planar-two-arm", endpoint_tasks(ffct.load("planar-two-arm"))),
])
@settings(max_examples=25, deadline=None)
@given(seed=seeds)
def test_augmented_equals_structured(robots, name, tasks, seed):
    robot = robots[name]
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    for kwargs in ({}, {"damping": 0.05},
                   {"posture": Posture(ffct.ready_configuration(robot), kp=4.0, kv=3.0)}):
        aug = FullOrderController(robot, tasks, **kwargs)
        struct = FullOrderController(robot, tasks, method="structured", **kwargs)
        a = rng.standard_normal(aug.task_dim)
        ra, rs = aug.compute(q, v, a), struct.compute(q, v, a)
        k = max(solve_kappa(aug, q, v, a), solve_kappa(struct, q, v, a))
        assert_paths_agree(rs.qdd, ra.qdd, k, acceleration_scale(ra.qdd), "qdd")
        assert_paths_agree(rs.generalized_force, ra.generalized_force, k,
                           inertial_scale(robot.model, q, v, ra.qdd, ra.generalized_force),
                           "structured - augmented torque")


@pytest.mark.parametrize("system", [paper_cooperative_system(), dual_system()])
def test_cooperative_augmented_equals_structured(system):
    rng = np.random.default_rng(4)
    q = pin.integrate(system.model, system.q_grasp, 0.1 * rng.standard_normal(system.nv))
    q, v = system.project(q, rng.standard_normal(system.nv))
    for kwargs in ({}, {"damping": 0.05}):
        aug = CooperativeFullOrderController(system, **kwargs)
        struct = CooperativeFullOrderController(system, method="structured", **kwargs)
        a = rng.standard_normal(aug.task_dim)
        ra, rs = aug.compute(q, v, a), struct.compute(q, v, a)
        k = max(solve_kappa(aug, q, v, a), solve_kappa(struct, q, v, a))
        assert_paths_agree(rs.qdd, ra.qdd, k, acceleration_scale(ra.qdd), "qdd")
        assert_paths_agree(rs.tau, ra.tau, k,
                           inertial_scale(system.model, q, v, ra.qdd, ra.tau), "tau")
        # damped or not, the closure rows are hard: the plan keeps the chain closed
        eq = aug.equation(q, v, a)
        np.testing.assert_allclose(eq.hard.jacobian @ ra.qdd, eq.hard_rhs, atol=1e-8)


# ---------------------------------------------------------------- inputs
def test_compute_accepts_array_likes(robots):
    robot = robots["planar-two-arm"]
    q, v = random_state(robot, np.random.default_rng(0))
    a = np.array([0.1, -0.2, 0.3, 0.4])
    for ctrl, extra in ((SimplifiedController(robot, endpoint_tasks(robot)),
                         {"body_accel": (0.1, 0.0, -0.2)}),
                        (FullOrderController(robot, endpoint_tasks(robot)),
                         {"momentum_rate": [1.0, 2.0, 0.5]})):
        ref = ctrl.compute(q, v, a, **{k: np.asarray(x) for k, x in extra.items()})
        res = ctrl.compute(q.tolist(), tuple(v), a.tolist(), **extra)
        np.testing.assert_array_equal(res.generalized_force, ref.generalized_force)
        res = ctrl.compute(q.astype(np.float32).astype(float), v.astype(int), [0, 0, 0, 0])
        assert np.all(np.isfinite(res.tau))


def test_bad_inputs_say_what_is_wrong(robots):
    robot = robots["planar-two-arm"]
    q, v = random_state(robot, np.random.default_rng(0))
    simple = SimplifiedController(robot, endpoint_tasks(robot))
    full = FullOrderController(robot, endpoint_tasks(robot))
    cases = [
        (simple, (q.tolist()[:5], v, np.zeros(4)), {}, r"q: expected shape \(8,\)"),
        (simple, (["a"] * 8, v, np.zeros(4)), {}, "q: not a numeric vector"),
        (simple, (q, v, ["x"] * 4), {}, "desired_accel: expected numbers"),
        (simple, (q, v, np.zeros(4)), {"momentum_rate": np.zeros(3)},
         "momentum_rate: the simplified controller takes no 'momentum_rate' input; its inputs "
         "are: body_accel"),
        (full, (q, v, np.zeros(4)), {"body_accel": np.zeros(3)},
         "takes no 'body_accel' input; its inputs are: momentum_rate"),
        (FullOrderController(robot, endpoint_tasks(robot), thrusters=True), (q, v, np.zeros(4)),
         {"momentum_rate": np.zeros(3)},
         "momentum_rate: with thrusters=True the body is actuated and there are no momentum "
         "rows"),
        (FixedBaseController(ffct.load_robot(urdf_dir() / "planar_two_arm.urdf", base="fixed"),
                             endpoint_tasks(robot)), (q[4:], v[3:], np.zeros(4)),
         {"momentum_rate": 0}, "its inputs are: none"),
    ]
    for ctrl, args, kwargs, match in cases:
        with pytest.raises(ffct.ConfigurationError, match=match) as info:
            ctrl.compute(*args, **kwargs)
        assert "Python argument types" not in str(info.value)


def test_strings_and_other_non_tasks_are_refused(robots):
    robot = robots["spacecraft-dual-7dof"]
    assert ffct.EndpointTask is EndpointTask  # the name the messages give
    with pytest.raises(ffct.TaskError, match=r"got the string 'tool0'; for a frame use "
                                             r"ffct\.EndpointTask\('tool0', kind\)"):
        SimplifiedController(robot, "tool0")
    with pytest.raises(ffct.TaskError, match=r"not a task: 'left_tool'; use "
                                             r"ffct\.EndpointTask\(frame, kind\)"):
        FullOrderController(robot, ["left_tool"])
    with pytest.raises(ffct.TaskError, match=r"got int; use ffct\.EndpointTask"):
        SimplifiedController(robot, 3)


def test_controller_options_are_checked(robots):
    dual = robots["spacecraft-dual-7dof"]
    fixed = ffct.load_robot(urdf_dir() / "planar_two_arm.urdf", base="fixed")
    with pytest.raises(ffct.TaskError, match="method='structured' eliminates the body through "
                                             "the momentum rows, which thrusters=True removes"):
        FullOrderController(dual, endpoint_tasks(dual), method="structured", thrusters=True)
    many = [EndpointTask("left_tool", "pose"), EndpointTask("right_tool", "pose"),
            EndpointTask("left_link4", "pose"), EndpointTask("right_link4", "pose")]
    with pytest.raises(ffct.TaskError, match=r"full-order Jacobian \(thrusters\): "
                                             r"over-determined, 24 task rows for 20 columns"):
        FullOrderController(dual, many, thrusters=True)
    xytheta = [EndpointTask("left_tip", "xytheta"), EndpointTask("right_tip", "xytheta")]
    with pytest.raises(ffct.TaskError, match="controller Jacobian: over-determined, 6 task rows "
                                             "for 4 columns"):
        Controller(fixed, xytheta)
    tasks = endpoint_tasks(fixed, "xy")
    q = fixed.q_from_angles({"left_elbow": 60.0, "right_elbow": -60.0}, degrees=True)
    v = np.linspace(-1.0, 1.0, fixed.nv)
    np.testing.assert_array_equal(Controller(fixed, tasks).compute(q, v, np.ones(4)).tau,
                                  FixedBaseController(fixed, tasks).compute(q, v, np.ones(4)).tau)


# ---------------------------------------------------------------- registries and bench hooks
def test_registries_are_immutable_and_complete(robots):
    with pytest.raises(TypeError):
        CONTROLLERS["mine"] = SimplifiedController  # type: ignore[index]
    with pytest.raises(TypeError):
        del COOPERATIVE_CONTROLLERS["cooperative-full"]  # type: ignore[attr-defined]
    planar = robots["planar-two-arm"]
    ctrl = make_controller("full-structured", planar, endpoint_tasks(planar))
    assert isinstance(ctrl, FullOrderController) and ctrl.method == "structured"
    assert list(CONTROLLERS) == ["full", "simplified", "known-body-accel", "no-body-velocity",
                                 "fixed-base", "full-structured"]
    with pytest.raises(ffct.TaskError, match="controllers are: full, simplified, .*, "
                                             "full-structured$"):
        make_controller("exact", planar, endpoint_tasks(planar))
    with pytest.raises(TypeError, match=r"no floor for task com\[xy\]"):
        pinocchio_floor(FullOrderController(planar, [CenterOfMassTask("xy")], thrusters=True),
                        *random_state(planar, np.random.default_rng(0)))


def test_cooperative_simplified_keeps_the_body_block(robots):
    system = paper_cooperative_system()
    ctrl = CooperativeSimplifiedController(system)
    res = ctrl.compute(system.q_grasp, np.zeros(system.nv), np.array([0.1, 0.0, 0.2]))
    np.testing.assert_array_equal(res.qdd[: system.body_nv], 0.0)
    assert len(ctrl.blocks) == 1 and ctrl.blocks[0].shape == (5, 5)
    assert COOPERATIVE_CONTROLLERS["cooperative-simplified"] is CooperativeSimplifiedController


def test_a_backend_replaces_the_solver(robots):
    robot = robots["spacecraft-dual-7dof"]
    q, v = random_state(robot, np.random.default_rng(6))
    ctrl = FullOrderController(robot, endpoint_tasks(robot, "pose"), method="structured",
                               backend="python")
    a = np.ones(ctrl.task_dim)
    ref = ctrl.compute(q, v, a)
    calls = []

    def backend(eq, damping, structured):
        calls.append((eq.structure is ctrl.structure, damping, structured))
        return solve_equation(eq, damping, structured)

    ctrl.solver = backend
    np.testing.assert_array_equal(ctrl.compute(q, v, a).generalized_force,
                                  ref.generalized_force)
    assert calls == [(True, 0.0, True)]
