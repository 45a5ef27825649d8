"""Inputs to ``compute`` and the simplified controller's a-priori model-error indicator.

- A quaternion or (cos, sin) pair in q whose norm is off 1 silently scales the
  rotation it stands for; every ``compute`` refuses it, naming the entries.
- ``ControlResult.arm_inertia_ratio`` (:class:`~ffct.controllers.ArmInertiaRatio`)
  bounds the simplified model's joint-space error; a controller warns once when it
  is large (UR5 on its 4 kg base), not for the paper's robot or the catalog's bus.
"""

from __future__ import annotations

import warnings

import example_robot_data as erd
import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

import ffct
from ffct.analysis.open_loop import closed_form_error
from ffct.controllers import (
    ARM_INERTIA_WARNING,
    CooperativeFullOrderController,
    CooperativeSimplifiedController,
    FixedBaseController,
    FullOrderController,
    KnownBodyAccelerationController,
    SimplifiedController,
    VelocityNeglectingController,
)
from ffct.errors import ModelErrorWarning
from ffct.simulation.scenarios.cooperative import cooperative_system
from ffct.tasks import EndpointTask, endpoint_tasks


@pytest.fixture(scope="module")
def ur5():
    path = erd.getModelPath("ur_description/urdf/ur5_robot.urdf")
    return ffct.load_robot(f"{path}/ur_description/urdf/ur5_robot.urdf", "free-flyer")


@pytest.fixture(scope="module")
def robots(ur5):
    out = {name: ffct.load(name) for name in ("planar-two-arm", "spacecraft-7dof",
                                              "spacecraft-dual-7dof", "panda-spacecraft",
                                              "baxter-free-flyer")}
    out["ur5"] = ur5
    return out


def ur5_pose(robot):
    """A UR5 configuration away from its singularities (elbow bent, wrist pitched)."""
    return robot.q_from_angles({"shoulder_lift_joint": -45.0, "elbow_joint": 90.0,
                                "wrist_1_joint": -45.0}, degrees=True)


def near_ready(robot, rng, spread=0.3):
    return pin.integrate(robot.model, ffct.ready_configuration(robot),
                         spread * rng.standard_normal(robot.nv))


# ---------------------------------------------------------------- unit blocks of q
@pytest.mark.parametrize("factory", [SimplifiedController, FullOrderController,
                                     VelocityNeglectingController])
def test_a_non_unit_quaternion_is_refused_by_compute(robots, factory):
    robot = robots["spacecraft-dual-7dof"]
    ctrl = factory(robot, endpoint_tasks(robot))
    q, v = ffct.ready_configuration(robot), np.zeros(robot.nv)
    ctrl.compute(q, v, np.zeros(ctrl.task_dim))
    doubled = q.copy()
    doubled[3:7] *= 2.0  # the case: 0.45 N m change on a 0.73 N m torque
    with pytest.raises(ffct.ConfigurationError,
                       match=r"q: the body orientation quaternion q\[3:7\] must have unit norm "
                             r"\(tolerance 1e-06\), got norm 2 from \(0, 0, 0, 2\); normalize "
                             "it"):
        ctrl.compute(doubled, v, np.zeros(ctrl.task_dim))
    slightly = q.copy()
    slightly[3:7] *= 1.0 + 5e-7  # within the tolerance: accepted
    ctrl.compute(slightly, v, np.zeros(ctrl.task_dim))
    off = q.copy()
    off[3:7] *= 1.0 + 2e-6
    with pytest.raises(ffct.ConfigurationError, match="got norm 1"):
        ctrl.compute(off, v, np.zeros(ctrl.task_dim))


def test_a_non_unit_planar_pair_is_refused_by_compute(robots):
    robot = robots["planar-two-arm"]
    q = ffct.ready_configuration(robot)
    q[2:4] *= 2.0  # the case: it halved every torque
    for ctrl in (SimplifiedController(robot, endpoint_tasks(robot)),
                 FullOrderController(robot, endpoint_tasks(robot)),
                 KnownBodyAccelerationController(robot, endpoint_tasks(robot))):
        with pytest.raises(ffct.ConfigurationError,
                           match=r"the body orientation \(cos, sin\) q\[2:4\] must have unit "
                                 r"norm \(tolerance 1e-06\), got norm 2 from \(2, 0\)"):
            ctrl.compute(q, np.zeros(7), np.zeros(4))


def test_continuous_joints_and_cooperative_systems_are_checked_too():
    system = cooperative_system("planar-two-arm")
    q = system.q_grasp.copy()
    q[2:4] *= 1.5
    for cls in (CooperativeFullOrderController, CooperativeSimplifiedController):
        with pytest.raises(ffct.ConfigurationError, match=r"q\[2:4\] must have unit norm"):
            cls(system).compute(q, np.zeros(system.nv), np.zeros(3))
    # a continuous (unbounded) joint stores (cos, sin) as well
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    link = pin.Inertia(1.0, np.array([0.5, 0.0, 0.0]), np.eye(3) * 0.1)
    j = model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "wheel")
    model.appendBodyToJoint(j, link, pin.SE3.Identity())
    k = model.addJoint(j, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([1.0, 0.0, 0.0])),
                       "elbow")
    model.appendBodyToJoint(k, link, pin.SE3.Identity())
    model.addFrame(pin.Frame("tip", k, 0, pin.SE3(np.eye(3), np.array([1.0, 0.0, 0.0])),
                             pin.FrameType.OP_FRAME))
    robot = ffct.Robot(model, "fixed", endpoints=["tip"])
    ctrl = FixedBaseController(robot, [EndpointTask("tip", "xy")])
    ctrl.compute(np.array([0.6, 0.8, 1.0]), np.zeros(2), np.zeros(2))
    with pytest.raises(ffct.ConfigurationError,
                       match=r"joint 'wheel' \(cos, sin\) q\[0:2\] must have unit norm"):
        ctrl.compute(np.array([0.9, 0.9, 1.0]), np.zeros(2), np.zeros(2))


# ---------------------------------------------------------------- the indicator
def ratios(robot, q):
    """Independently: rho_tr = trace(Y_b^-1 (M_bb - Y_b)) and rho = lambda_max, from crba."""
    mass = pin.crba(robot.model, robot.model.createData(), q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    nb = robot.body_nv
    select = np.eye(6)[:, [0, 1, 5]] if robot.base == "planar" else np.eye(6)
    body = select.T @ robot.model.inertias[robot.body_joint_id].matrix() @ select
    arms = mass[:nb, :nb] - body
    return (float(np.trace(np.linalg.solve(body, arms))),
            float(scipy.linalg.eigh(arms, body, eigvals_only=True).max()), mass)


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof", "baxter-free-flyer",
                                  "ur5"])
def test_the_indicator_is_the_trace_ratio_of_the_mass_matrix(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(0)
    ctrl = SimplifiedController(robot, endpoint_tasks(robot))
    for _ in range(5):
        q = near_ready(robot, rng)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelErrorWarning)
            res = ctrl.compute(q, rng.standard_normal(robot.nv), np.zeros(ctrl.task_dim))
        rho_tr, rho, _ = ratios(robot, q)
        assert res.arm_inertia_ratio == pytest.approx(rho_tr, rel=1e-10)
        assert rho <= rho_tr <= robot.body_nv * rho * (1 + 1e-12)


@pytest.mark.parametrize("name", list(("planar-two-arm", "spacecraft-7dof",
                                       "spacecraft-dual-7dof", "panda-spacecraft",
                                       "baxter-free-flyer", "ur5")))
def test_the_indicator_bounds_the_joint_space_error(robots, name):
    """|qdd - qdd^|_M <= rho |qdd^|_M, E's eigenvalues in [0, rho / (1 + rho)].

    qdd^ is the simplified plan at rest on the exact model, qdd the plant's joint
    accelerations under its torques (pin.aba, no body force); M = M_mm.
    """
    robot = robots[name]
    rng = np.random.default_rng(1)
    nb = robot.body_nv
    ctrl = SimplifiedController(robot, endpoint_tasks(robot))
    for _ in range(10):
        q = pin.randomConfiguration(robot.model) if name == "ur5" else near_ready(robot, rng)
        if robot.base == "free-flyer":
            q[:3] = 0.0
        rho_tr, rho, mass = ratios(robot, q)
        mmm, mmb, mbb = mass[nb:, nb:], mass[nb:, :nb], mass[:nb, :nb]
        e = np.linalg.solve(mmm, mmb @ np.linalg.solve(mbb, mmb.T))
        eig = np.linalg.eigvals(e)
        assert np.all(eig.real > -1e-12) and np.abs(eig.imag).max() < 1e-9
        assert eig.real.max() <= rho / (1 + rho) + 1e-12
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelErrorWarning)
            try:
                res = ctrl.compute(q, np.zeros(robot.nv), rng.standard_normal(ctrl.task_dim))
            except ffct.SingularConfigurationError:
                continue
        planned = res.qdd[nb:]
        actual = pin.aba(robot.model, robot.model.createData(), q, np.zeros(robot.nv),
                         res.applied_force())

        def norm(x, metric=mmm):
            return float(np.sqrt(x @ metric @ x))

        assert norm(actual[nb:] - planned) <= rho * norm(planned) * (1 + 1e-9)
        assert norm(actual[nb:] - planned) <= res.arm_inertia_ratio * norm(planned)
        body = actual[:nb]
        assert np.sqrt(body @ mbb @ body) <= np.sqrt(rho / (1 + rho)) * (1 + rho) * norm(
            planned) * (1 + 1e-9)


def test_the_indicator_against_the_measured_t_at_the_ready_poses(robots):
    """Away from singularities |T - I| is well below the indicator; it orders the robots."""
    measured, indicator = {}, {}
    for name, robot in robots.items():
        q = ur5_pose(robot) if name == "ur5" else ffct.ready_configuration(robot)
        ctrl = SimplifiedController(robot, endpoint_tasks(robot))
        measured[name] = closed_form_error(ctrl, robot, q, np.zeros(robot.nv)).max_deviation
        indicator[name] = ratios(robot, q)[0]
        assert measured[name] <= indicator[name]
    assert indicator["planar-two-arm"] == pytest.approx(0.352, abs=1e-3)
    assert indicator["spacecraft-dual-7dof"] < ARM_INERTIA_WARNING < indicator["ur5"]
    assert measured["ur5"] > 0.2 and measured["planar-two-arm"] < 0.01


def test_ur5_on_its_4_kg_base_warns_once(ur5):
    ctrl = SimplifiedController(ur5, endpoint_tasks(ur5))
    q, v = ur5_pose(ur5), np.zeros(ur5.nv)
    with pytest.warns(ModelErrorWarning, match=(
            r"simplified controller on robot 'ur5': the arms' inertia is large against the "
            r"body's \(arm_inertia_ratio .* > 20\), so the body accelerations this "
            r"controller neglects are of the order of the arms' own .* use "
            r"FullOrderController")) as record:
        res = ctrl.compute(q, v, np.zeros(ctrl.task_dim))
        ctrl.compute(q, v, np.zeros(ctrl.task_dim))  # once per controller
    assert len(record) == 1
    assert res.arm_inertia_ratio > 50 * ARM_INERTIA_WARNING
    # the plant then misses the target by a large fraction of it
    acc_err = closed_form_error(ctrl, ur5, q, v).max_deviation
    assert acc_err > 0.2


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_the_papers_robot_and_the_dual_arm_bus_do_not_warn(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelErrorWarning)
        for kind in ((None,) if robot.base == "planar" else ("position", "pose")):
            ctrl = SimplifiedController(robot, endpoint_tasks(robot, kind))
            for _ in range(50):
                res = ctrl.compute(near_ready(robot, rng, 0.5), rng.standard_normal(robot.nv),
                                   np.zeros(ctrl.task_dim))
                assert 0.0 < res.arm_inertia_ratio < ARM_INERTIA_WARNING / 4
        system = cooperative_system(name)
        res = CooperativeSimplifiedController(system).compute(
            system.q_grasp, np.zeros(system.nv), np.zeros(3 if system.planar else 6))
        assert 0.0 < res.arm_inertia_ratio < ARM_INERTIA_WARNING


def test_only_the_simplified_controllers_carry_the_indicator(robots):
    robot = robots["spacecraft-7dof"]
    q, v = ffct.ready_configuration(robot), np.zeros(robot.nv)
    tasks = endpoint_tasks(robot)
    assert FullOrderController(robot, tasks).compute(q, v, np.zeros(3)).arm_inertia_ratio is None
    for cls in (SimplifiedController, KnownBodyAccelerationController,
                VelocityNeglectingController):
        assert cls(robot, tasks).compute(q, v, np.zeros(3)).arm_inertia_ratio == pytest.approx(
            ratios(robot, q)[0], rel=1e-10)
    fixed = ffct.load_robot(ffct.catalog.urdf_dir() / "spacecraft_7dof.urdf", base="fixed")
    bent = fixed.q_from_angles({"arm_joint2": 45.0, "arm_joint4": -90.0}, degrees=True)
    res = SimplifiedController(fixed, endpoint_tasks(fixed)).compute(
        bent, np.zeros(fixed.nv), np.zeros(3))
    assert res.arm_inertia_ratio is None
