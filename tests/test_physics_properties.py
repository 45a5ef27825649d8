"""Invariants over many random states (hypothesis): at least 1000 per robot and task kind.

For every catalog robot and task kind, against Pinocchio's forward dynamics
(``pin.aba``, no body force) as the plant:

- the full-order controller is exact (task accelerations to 1e-8) and keeps the
  momentum constant (momentum rate zero);
- its augmented and structured solves agree to 1e-10;
- every body-motion choice of the simplified controller is exact in its limit (the
  body 1e6 times heavier): ``"free-drift"`` for any spin, drift and tumbling;
  ``"zero"`` when the body frame's free motion has no inertial acceleration (a planar
  body, whose centre of mass is at its origin; a 3D body drifting without turning);
  ``"constant-twist"`` for a spin about a principal axis with the centre of mass at
  rest.

Slow (about a minute per property on this machine): ``pytest -m slow``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from roundoff import acceleration_scale, assert_paths_agree, inertial_scale, solve_kappa

import ffct
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.tasks import LWA, endpoint_tasks

pytestmark = pytest.mark.slow

EXAMPLES = 1000
seeds = st.integers(min_value=0, max_value=2**32 - 1)

#: Every catalog robot with its task kinds (planar: xy; 3D: position, and pose).
CASES = [("planar-two-arm", "xy"),
         ("spacecraft-7dof", "position"), ("spacecraft-7dof", "pose"),
         ("spacecraft-dual-7dof", "position"), ("spacecraft-dual-7dof", "pose"),
         ("panda-spacecraft", "position"), ("panda-spacecraft", "pose"),
         ("baxter-free-flyer", "position"), ("baxter-free-flyer", "pose")]


@pytest.fixture(scope="module")
def robots():
    out = {}
    for name in dict.fromkeys(c[0] for c in CASES):
        robot = ffct.load(name)
        out[name] = (robot, robot.with_scaled_masses(body=1e6))
    return out


@pytest.fixture(scope="module")
def controllers(robots):
    """Controllers built once per case (their compute has no memory between steps)."""
    out = {}
    for name, kind in CASES:
        robot, heavy = robots[name]
        tasks = endpoint_tasks(robot, kind)
        out[name, kind] = {
            "augmented": FullOrderController(robot, tasks),
            "structured": FullOrderController(robot, tasks, method="structured"),
            **{motion: SimplifiedController(heavy, tasks, body_motion=motion)
               for motion in ("zero", "free-drift", "constant-twist")},
        }
    return out


def random_state(robot, rng):
    """Near the ready pose (0.4 rad spread), random velocities, unit-scale accelerations."""
    q = pin.integrate(robot.model, ffct.ready_configuration(robot),
                      0.4 * rng.standard_normal(robot.nv))
    return q, rng.standard_normal(robot.nv)


def plant(robot, controller, q, v, a_des):
    """Task accelerations and momentum rate on the plant, or None if singular."""
    try:
        res = controller.compute(q, v, a_des)
    except ffct.SingularConfigurationError:
        return None
    m, d = robot.model, robot.model.createData()
    qdd = pin.aba(m, d, q, v, res.applied_force())
    pin.forwardKinematics(m, d, q, v, qdd)
    acc = np.concatenate([pin.getFrameClassicalAcceleration(m, d, t.frame_id, LWA).vector[
        list(t.rows)] for t in controller.tasks])
    pin.computeCentroidalMomentumTimeVariation(m, d, q, v, qdd)
    return acc, d.dhg.vector.copy(), res


@pytest.mark.parametrize("name,kind", CASES)
@settings(max_examples=EXAMPLES)
@given(seed=seeds)
def test_full_order_is_exact_and_conserves_momentum(robots, controllers, name, kind, seed):
    robot = robots[name][0]
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    aug = controllers[name, kind]["augmented"]
    a_des = rng.standard_normal(aug.task_dim)
    out = plant(robot, aug, q, v, a_des)
    assume(out is not None)
    acc, momentum_rate, res = out
    k = solve_kappa(aug, q, v, a_des)
    assert_paths_agree(acc, a_des, k, acceleration_scale(a_des, res.qdd, v=v), "plant")
    assert_paths_agree(momentum_rate, 0.0, k, inertial_scale(robot.model, q, v, res.qdd),
                       "momentum rate")


@pytest.mark.parametrize("name,kind", CASES)
@settings(max_examples=EXAMPLES)
@given(seed=seeds)
def test_augmented_equals_structured(robots, controllers, name, kind, seed):
    robot = robots[name][0]
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    aug, struct = controllers[name, kind]["augmented"], controllers[name, kind]["structured"]
    a_des = rng.standard_normal(aug.task_dim)
    try:
        ra, rs = aug.compute(q, v, a_des), struct.compute(q, v, a_des)
    except ffct.SingularConfigurationError:
        assume(False)
    k = max(solve_kappa(aug, q, v, a_des), solve_kappa(struct, q, v, a_des))
    assert_paths_agree(rs.qdd, ra.qdd, k, acceleration_scale(ra.qdd), "qdd")
    assert_paths_agree(rs.generalized_force, ra.generalized_force, k,
                       inertial_scale(robot.model, q, v, ra.qdd, ra.generalized_force),
                       "structured - augmented torque")


def limit_twist(heavy, motion, rng):
    """A body twist (body frame) in the limit where ``motion`` is exact (module docstring)."""
    if motion == "free-drift":
        return rng.standard_normal(heavy.body_nv)
    if heavy.base == "planar":  # the centre of mass is at the origin
        if motion == "zero":
            return rng.standard_normal(3)  # any spin and drift
        return np.r_[0.0, 0.0, rng.standard_normal()]  # spinning in place
    if motion == "zero":
        return np.r_[rng.standard_normal(3), np.zeros(3)]  # drifting without turning
    eigvec = np.linalg.eigh(heavy.body_inertia)[1]
    omega = rng.standard_normal() * eigvec[:, rng.integers(3)]
    return np.r_[-np.cross(omega, heavy.body_com), omega]  # principal spin, COM at rest


@pytest.mark.parametrize("motion", ["zero", "free-drift", "constant-twist"])
@pytest.mark.parametrize("name,kind", CASES)
@settings(max_examples=EXAMPLES)
@given(seed=seeds)
def test_every_body_motion_is_exact_in_its_limit(robots, controllers, name, kind, motion,
                                                 seed):
    heavy = robots[name][1]
    rng = np.random.default_rng(seed)
    q, v = random_state(heavy, rng)
    v[: heavy.body_nv] = limit_twist(heavy, motion, rng)
    ctrl = controllers[name, kind][motion]
    a_des = rng.standard_normal(ctrl.task_dim)
    out = plant(heavy, ctrl, q, v, a_des)
    assume(out is not None)
    # what a finite (x1e6) body leaves is its reaction to the arms, which the indicator
    # bounds in joint space (|qdd - qdd^|_M <= rho_tr |qdd^|_M): near a kinematic
    # singularity the planned joint accelerations, and with them this rest, grow
    res = out[2]
    rest = res.arm_inertia_ratio * float(np.abs(res.qdd[heavy.body_nv:]).max())
    np.testing.assert_allclose(out[0], a_des,
                               atol=(1e-5 if heavy.base == "planar" else 1e-4) + rest)
