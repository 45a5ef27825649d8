"""Open-loop error T and f_NL (Eq. 14): two independent computations, and the physics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st
from roundoff import EPS, acceleration_scale, assert_paths_agree, solve_kappa

import ffct
from ffct.analysis.closed_loop import closed_loop_prediction
from ffct.analysis.open_loop import OpenLoopError, closed_form_error, open_loop_error
from ffct.analysis.paper import PAPER_T_ENDPOINT, Convention, paper_case
from ffct.controllers import (
    FullOrderController,
    KnownBodyAccelerationController,
    Limits,
    SimplifiedController,
    VelocityNeglectingController,
)
from ffct.errors import ClosedFormUnavailableError, ConfigurationError, NotAffineError
from ffct.simulation.passive import PassiveJointsPlant
from ffct.simulation.plant import FreeFloatingPlant
from ffct.tasks import EndpointTask, endpoint_tasks

seeds = st.integers(min_value=0, max_value=2**32 - 1)
CASES = [("planar-two-arm", "xy"), ("spacecraft-7dof", "position"), ("spacecraft-7dof", "pose"),
         ("spacecraft-dual-7dof", "position")]


@pytest.fixture(scope="module")
def robots():
    return {name: ffct.load(name) for name in {c[0] for c in CASES}}


def random_state(robot, rng, spread=0.3, speed=1.0):
    q = pin.integrate(robot.model, ffct.ready_configuration(robot),
                      spread * rng.standard_normal(robot.nv))
    return q, speed * rng.standard_normal(robot.nv)


def make(cls, robot, tasks, rng):
    if cls is KnownBodyAccelerationController:
        return cls(robot, tasks, body_accel=rng.standard_normal(robot.body_nv))
    return cls(robot, tasks)


# ---------------------------------------------------------------- cross-checks
@pytest.mark.parametrize("name,kind", CASES)
@pytest.mark.parametrize("cls", [SimplifiedController, VelocityNeglectingController,
                                 KnownBodyAccelerationController])
@given(seed=seeds)
def test_forward_dynamics_and_closed_form_agree(robots, name, kind, cls, seed):
    """Column-by-column T from pin.aba equals J* S^-1 M P, also with a wrong model."""
    robot = robots[name]
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    truth = robot.with_scaled_masses(body=float(rng.uniform(0.3, 3.0)),
                                     arms=float(rng.uniform(0.5, 2.0)))
    ctrl = make(cls, robot, endpoint_tasks(robot, kind), rng)
    k = solve_kappa(ctrl, q, v, np.zeros(ctrl.task_dim))
    for plant_robot in (robot, truth):
        fd = open_loop_error(ctrl, FreeFloatingPlant(plant_robot), q, v)
        cf = closed_form_error(ctrl, plant_robot, q, v)
        assert fd.T.shape == (ctrl.task_dim, ctrl.task_dim)
        assert_fd_is_closed_form(fd, cf, k, v)
        assert fd.affinity_residual <= 1e4 * EPS * k * acceleration_scale(fd.T, fd.f_nl, v=v)
        assert fd.labels == cf.labels


def assert_fd_is_closed_form(fd, cf, k, v):
    """Two computations of T and f_NL: round-off x the plan's conditioning (and the plant's).

    The plant's mass matrix (its Schur complement, the body block) adds its own
    conditioning, which ``k`` does not hold: measured at most 131 EPS k on 3,600 states
    of these cases (150 seeds each), hence 1e4.
    """
    assert_paths_agree(fd.T, cf.T, k, acceleration_scale(cf.T), "T", c=1e4)
    assert_paths_agree(fd.f_nl, cf.f_nl, k, acceleration_scale(cf.f_nl, v=v), "f_NL", c=1e4)


@pytest.mark.parametrize("name,kind", [("planar-two-arm", "xy"), ("spacecraft-7dof", "pose"),
                                       ("spacecraft-dual-7dof", "pose")])
@given(seed=seeds)
def test_full_order_controller_has_identity_T(robots, name, kind, seed):
    robot = robots[name]
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    ctrl = FullOrderController(robot, endpoint_tasks(robot, kind))
    fd = open_loop_error(ctrl, None, q, v)
    np.testing.assert_allclose(fd.T, np.eye(ctrl.task_dim), atol=1e-9)
    np.testing.assert_allclose(fd.f_nl, 0.0, atol=1e-9)
    cf = closed_form_error(ctrl, None, q, v)
    np.testing.assert_allclose(cf.T, np.eye(ctrl.task_dim), atol=1e-9)


def test_simplified_is_not_exact_but_tends_to_identity_as_the_body_grows(robots):
    for name, kind in CASES:
        robot = robots[name]
        q, v = random_state(robot, np.random.default_rng(3))
        tasks = endpoint_tasks(robot, kind)
        devs = []
        for k in (1.0, 10.0, 1e2, 1e4, 1e6):
            heavy = robot.with_scaled_masses(body=k)
            devs.append(closed_form_error(SimplifiedController(heavy, tasks), heavy, q,
                                          v).max_deviation)
        assert devs[0] > 1e-4, name  # neglecting body acceleration does cost something
        assert all(b < a for a, b in zip(devs, devs[1:], strict=False)), (name, devs)
        assert devs[-1] < 1e-5, (name, devs)


def test_T_depends_on_configuration_and_mass_ratios_only(robots):
    robot = robots["planar-two-arm"]
    rng = np.random.default_rng(5)
    q, v = random_state(robot, rng)
    tasks = endpoint_tasks(robot)
    at_rest = closed_form_error(SimplifiedController(robot, tasks), None, q, 0 * v)
    moving = closed_form_error(SimplifiedController(robot, tasks), None, q, v)
    np.testing.assert_allclose(moving.T, at_rest.T, atol=1e-12)  # T independent of v
    np.testing.assert_allclose(at_rest.f_nl, 0.0, atol=1e-14)  # no gravity, at rest
    for k in (0.01, 100.0):  # a body factor k is an arm factor 1/k
        a = robot.with_scaled_masses(body=k)
        b = robot.with_scaled_masses(arms=1.0 / k)
        ta = closed_form_error(SimplifiedController(a, tasks), a, q, v).T
        tb = closed_form_error(SimplifiedController(b, tasks), b, q, v).T
        np.testing.assert_allclose(ta, tb, atol=1e-12)


def test_uniform_model_mass_error_is_a_loop_gain(robots):
    """Paper: loop gain 1.004 is equivalent to a 0.4% error in the mass estimates."""
    robot = robots["planar-two-arm"]
    q, v = ffct.ready_configuration(robot), np.zeros(robot.nv)
    tasks = endpoint_tasks(robot)
    for eps in (0.004, -0.02):
        model = robot.with_scaled_masses(body=1 + eps, arms=1 + eps)
        err = open_loop_error(FullOrderController(model, tasks), FreeFloatingPlant(robot), q, v)
        np.testing.assert_allclose(err.T, (1 + eps) * np.eye(4), atol=1e-12)


# ---------------------------------------------------------------- the paper's robot
def test_nominal_table1_T_is_within_a_percent_of_identity():
    err = paper_case().error()
    assert err.labels == ("right_tip.x", "right_tip.y")
    assert err.max_deviation < 0.01
    assert max(abs(err.T[0, 1]), abs(err.T[1, 0])) < 0.01
    assert err.max_deviation > 1e-3  # the simplification's effect is visible
    # same order of magnitude and signs as Eq. (16)
    assert np.all(np.sign(err.T - np.eye(2))[[0, 0, 1], [0, 1, 0]] ==
                  np.sign(PAPER_T_ENDPOINT - np.eye(2))[[0, 0, 1], [0, 1, 0]])


def test_left_arm_T_is_the_mirror_image_of_the_right():
    right = paper_case(Convention(arm="right")).error().T
    left = paper_case(Convention(arm="left")).error().T
    mirror = np.diag([1.0, -1.0])
    np.testing.assert_allclose(left, mirror @ right @ mirror, atol=1e-12)


def test_at_rest_the_other_arm_conventions_task_posture_passive_coincide():
    ts = {k: paper_case(Convention(other_arm=k)).error().T
          for k in ("task", "posture", "passive", "locked")}
    np.testing.assert_allclose(ts["posture"], ts["task"], atol=1e-13)
    np.testing.assert_allclose(ts["passive"], ts["task"], atol=1e-13)
    assert np.abs(ts["locked"] - ts["task"]).max() > 1e-5  # a rigid arm is different


def test_velocity_ablation_error_does_not_vanish_with_a_heavy_body(planar):
    v = np.zeros(planar.nv)
    v[2] = 0.5  # body angular rate [rad/s], arms at rest relative to the body
    keep = paper_case(v=v)
    drop = paper_case(v=v, controller="no-body-velocity")
    f_keep, f_drop = [], []
    for k in (1.0, 1e4, 1e6):
        heavy = keep.setup.robot.with_scaled_masses(body=k)
        f_keep.append(np.linalg.norm(keep.error(heavy).f_nl))
        f_drop.append(np.linalg.norm(drop.error(heavy).f_nl))
    assert f_drop[0] > 50 * f_keep[0]
    assert f_keep[2] < 1e-8  # keeping body velocity: exact for a heavy body
    assert f_drop[2] > 1e-2  # neglecting it: an error that a heavy body does not remove
    assert f_drop[2] == pytest.approx(f_drop[1], rel=1e-3)
    np.testing.assert_allclose(keep.error().T, drop.error().T, atol=1e-13)


# ---------------------------------------------------------------- the generic measure
def test_generic_measure_is_linear_in_what_it_measures(planar):
    """A measure of the midpoint of the tips gives the mean of the endpoint T rows."""
    ctrl = SimplifiedController(planar, endpoint_tasks(planar))
    q, v = random_state(planar, np.random.default_rng(2))
    plant = FreeFloatingPlant(planar.with_scaled_masses(body=0.2))
    frames = [planar.frame_id("left_tip"), planar.frame_id("right_tip")]
    data = planar.model.createData()

    def midpoint(q, v, qdd):
        pin.forwardKinematics(planar.model, data, q, v, qdd)
        return sum(pin.getFrameClassicalAcceleration(planar.model, data, f,
                                                     pin.LOCAL_WORLD_ALIGNED).linear[:2]
                   for f in frames) / 2

    mid = open_loop_error(ctrl, plant, q, v, measure=midpoint, labels=["mid.x", "mid.y"])
    ends = open_loop_error(ctrl, plant, q, v)
    np.testing.assert_allclose(mid.T, (ends.T[0:2] + ends.T[2:4]) / 2, atol=1e-12)
    np.testing.assert_allclose(mid.f_nl, (ends.f_nl[0:2] + ends.f_nl[2:4]) / 2, atol=1e-12)
    assert mid.T.shape == (2, 4) and not mid.square
    with pytest.raises(ConfigurationError, match="no identity to compare with"):
        mid.max_deviation  # noqa: B018


def test_passive_plant_applies_no_torque_to_its_joints(planar):
    plant = PassiveJointsPlant(planar, ["left_shoulder", "left_elbow"])
    q, v = random_state(planar, np.random.default_rng(4))
    tau = np.arange(1.0, 5.0)
    expected = FreeFloatingPlant(planar).forward_dynamics(q, v, np.array([0, 0, 3.0, 4.0]))
    np.testing.assert_allclose(plant.forward_dynamics(q, v, tau), expected, atol=1e-14)
    np.testing.assert_allclose(plant.momentum(q, v), planar.momentum(q, v))


# ---------------------------------------------------------------- errors
def test_limits_make_the_map_non_affine(planar):
    ctrl = SimplifiedController(planar, endpoint_tasks(planar),
                                limits=Limits(torque=1e-3, soft_tasks=True))
    q = ffct.ready_configuration(planar)
    with pytest.raises(NotAffineError, match="not affine in a_des"):
        open_loop_error(ctrl, None, q, np.zeros(planar.nv))
    with pytest.raises(ClosedFormUnavailableError, match="which is not affine in a_des"):
        closed_form_error(ctrl, None, q, np.zeros(planar.nv))


@given(seed=seeds)
def test_closed_form_of_redundant_and_damped_full_order(sc7, seed):
    rng = np.random.default_rng(seed)
    q, v = random_state(sc7, rng)
    truth = sc7.with_scaled_masses(body=0.5, arms=1.5)
    for ctrl in (FullOrderController(sc7, [EndpointTask("arm_tool", "position")]),
                 FullOrderController(sc7, [EndpointTask("arm_tool", "pose")], damping=0.1)):
        fd = open_loop_error(ctrl, FreeFloatingPlant(truth), q, v)
        cf = closed_form_error(ctrl, truth, q, v)
        assert_fd_is_closed_form(fd, cf, solve_kappa(ctrl, q, v, np.zeros(ctrl.task_dim)), v)


class HalfGainController(SimplifiedController):
    """A user controller: the simplified one asked for half the desired acceleration."""

    name = "half-gain"

    def equation(self, q, v, desired, **inputs):
        return super().equation(q, v, 0.5 * desired, **inputs)


class TorqueScalingController(SimplifiedController):
    """A user controller whose torques are not RNEA at its plan."""

    name = "torque-scaling"

    def _finish(self, force, qdd, eq):
        return super()._finish(0.5 * force, qdd, eq)


def test_any_controller_works_by_forward_dynamics_and_equations_give_closed_forms(planar):
    tasks = endpoint_tasks(planar)
    q, v = random_state(planar, np.random.default_rng(8))
    half = open_loop_error(HalfGainController(planar, tasks), None, q, v)
    full = open_loop_error(SimplifiedController(planar, tasks), None, q, v)
    np.testing.assert_allclose(half.T, 0.5 * full.T, atol=1e-12)
    np.testing.assert_allclose(half.f_nl, full.f_nl, atol=1e-12)
    closed = closed_form_error(HalfGainController(planar, tasks), None, q, v)
    np.testing.assert_allclose(closed.T, half.T, atol=1e-12)
    np.testing.assert_allclose(closed.f_nl, half.f_nl, atol=1e-12)
    scaled = open_loop_error(TorqueScalingController(planar, tasks), None, q, v)
    assert np.abs(scaled.T - full.T).max() > 0.1
    with pytest.raises(ClosedFormUnavailableError, match="closed forms exist for"):
        closed_form_error(TorqueScalingController(planar, tasks), None, q, v)


def test_block_lists_frames_on_a_bad_name():
    err = paper_case().setup.error()
    assert err.block("left_tip").labels == ("left_tip.x", "left_tip.y")
    with pytest.raises(ConfigurationError, match="frames are: left_tip, right_tip"):
        err.block("hand")


def test_results_are_read_only():
    err = paper_case().error()
    with pytest.raises(ValueError):
        err.T[0, 0] = 2.0


# ---------------------------------------------------------------- closed loop
def test_closed_loop_prediction_eqs_18_to_20():
    pred = closed_loop_prediction(PAPER_T_ENDPOINT, kp=100.0, kv=22.0)
    assert pred.omega == pytest.approx(10.0) and pred.zeta == pytest.approx(1.1)
    np.testing.assert_allclose(pred.omega_new, np.sqrt([1.004, 1.0]) * 10.0)  # Eq. (18)
    np.testing.assert_allclose(pred.zeta_new, np.sqrt([1.004, 1.0]) * 1.1)  # Eq. (19)
    np.testing.assert_allclose(pred.cross_coupling_error([0.0, 2.0]), [0.016, 0.0])  # (20)
    np.testing.assert_allclose(pred.equivalent_mass_error, [0.004, 0.0], atol=1e-15)
    diag = closed_loop_prediction(np.diag([1.01, 0.98]))
    np.testing.assert_allclose(np.sort(diag.mode_omega), np.sort(diag.omega_new))
    np.testing.assert_allclose(closed_loop_prediction(np.eye(2)).error_response(3.0), 0.0)


def test_closed_loop_modes_are_the_coupled_systems_poles():
    t = np.array([[1.02, 0.05], [0.01, 0.97]])
    pred = closed_loop_prediction(t, kp=100.0, kv=22.0)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-100.0 * t, -22.0 * t]])
    poles = np.linalg.eigvals(a)
    # each mode s^2 + lambda kv s + lambda kp: product of its two poles is omega^2
    for w, z in zip(pred.mode_omega, pred.mode_zeta, strict=True):
        roots = np.roots([1.0, 2 * z * w, w * w])
        for r in roots:
            assert np.min(np.abs(poles - r)) < 1e-8


def test_closed_loop_prediction_rejects_non_square():
    with pytest.raises(ConfigurationError, match="must be square"):
        closed_loop_prediction(np.ones((2, 3)))
    with pytest.raises(ConfigurationError, match="kp and kv must be positive"):
        closed_loop_prediction(np.eye(2), kp=-1.0)
    err = OpenLoopError(np.eye(2)[:1], np.zeros(1), ("a.x",), ("a.x", "a.y"), "test")
    with pytest.raises(ConfigurationError, match="need the desired rows measured"):
        closed_loop_prediction(err)


def test_row_labels_of_tasks_that_are_not_endpoint_tasks():
    from types import SimpleNamespace

    from ffct.analysis.open_loop import row_labels

    obj = SimpleNamespace(label="object", dim=3)
    tip = EndpointTask("left_tip", "xy").bind(ffct.load("planar-two-arm"))
    assert row_labels([tip, obj]) == ("left_tip.x", "left_tip.y", "object.0", "object.1",
                                      "object.2")
