"""The compiled step's physics is the reference's (what the physics work added).

Scale-free singularity verdicts and condition numbers (the nondimensional scalings of
every factored matrix, the solve by arms included), the body motions of the simplified
controllers, the arm-inertia ratio and its warning, and the unit-norm check of q: the
same on ``backend="native"`` as on ``backend="python"``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from roundoff import EPS, ESTIMATE_FACTOR, PATH_C, assert_paths_agree, inertial_scale, kappa
from test_native_equality import both, outcome
from test_physics_conditioning import (  # noqa: F401  (fixtures)
    allegro,
    allegro_states,
    scale_lengths,
    scaled_q,
)
from test_physics_inputs import ur5, ur5_pose  # noqa: F401  (fixture)

import ffct
from ffct import _native
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.controllers.cooperative import CooperativeSimplifiedController
from ffct.errors import ModelErrorWarning
from ffct.simulation.scenarios.cooperative import cooperative_system
from ffct.spacecraft import family_name
from ffct.tasks import endpoint_tasks

pytestmark = pytest.mark.skipif(not _native.available, reason=_native.reason)

MAKERS = {
    "simplified": SimplifiedController,
    "full-augmented": FullOrderController,
    "full-structured": lambda r, t, **o: FullOrderController(r, t, method="structured", **o),
}


def assert_same(ref, nat, q, v, a):
    """Round-off x conditioning, against the size of the inertia forces (:mod:`roundoff`).

    (With the body 1e6 x heavier, its zero force is a difference of terms 1e6 x larger
    than the joint torques: both backends give zero to that round-off.)
    """
    r, n = ref.compute(q, v, a), nat.compute(q, v, a)
    k = kappa(ref, ref.solve(ref.equation(q, v, a)).cond)
    scale = inertial_scale(ref.model, q, v, r.qdd, r.generalized_force)
    assert_paths_agree(n.generalized_force, r.generalized_force, k, scale, "torque")
    assert_paths_agree(n.qdd, r.qdd, k, max(1.0, np.abs(r.qdd).max()), "qdd")


def verdicts(ref, nat, states):
    """Both backends' outcome on each state: "solved", or the same error and message.

    At an exactly singular state the verdict is asserted (the error class and the
    message up to its number), never the number: the condition estimate there is
    round-off (an exact zero pivot gives inf on one host, 1e10 on another).
    """
    out = []
    for q in states:
        v, a = np.zeros(ref.nv), np.zeros(ref.task_dim)
        verdict = outcome(ref, q, v, a)
        assert outcome(nat, q, v, a) == verdict
        if verdict[0] == "solved":
            assert_same(ref, nat, q, v, a)
        else:  # refused by both, each above its limit (inf, or a number that round-off sets)
            for c in (ref, nat):
                with pytest.raises(ffct.SingularConfigurationError) as info:
                    c.compute(q, v, a)
                assert not info.value.condition_number <= c.cond_limit
        out.append(verdict[0])
    return out


@pytest.mark.filterwarnings("ignore::ffct.errors.ModelErrorWarning")  # a hand on a palm
@pytest.mark.parametrize("which", list(MAKERS))
def test_scale_free_verdicts_on_the_compiled_step(allegro, allegro_states, which):  # noqa: F811
    """The allegro hand's stretched neutral pose is singular at every unit of mass and length."""
    tasks = endpoint_tasks(allegro)
    states = allegro_states[:4] + allegro_states[-1:]
    expected = None
    for k in (1.0, 1e6):
        for length in (0.1, 1.0, 10.0):
            robot = scale_lengths(allegro.with_scaled_masses(body=k, arms=k), length)
            ref, nat = both(MAKERS[which], robot, tasks)
            got = verdicts(ref, nat, [scaled_q(robot, q, length) for q in states])
            expected = expected or got
            assert got == expected
    assert expected[:-1] == ["solved"] * 4 and expected[-1] == "SingularConfigurationError"


def test_the_heavy_body_solve_by_arms_is_scale_free():
    """Four arms, the bus 1e6 x heavier: by arms, the reference's verdicts at its limit."""
    robot = ffct.load(family_name(4))
    heavy = robot.with_scaled_masses(body=1e6)
    tasks = endpoint_tasks(heavy, "pose")
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = pin.integrate(heavy.model, ffct.ready_configuration(heavy),
                          0.3 * rng.standard_normal(heavy.nv))
        v, a = 0.5 * rng.standard_normal(heavy.nv), rng.standard_normal(24)
        ref = MAKERS["full-structured"](heavy, tasks, backend="python")
        cond = ref.solve(ref.equation(q, v, a)).cond
        assert cond < 1e6  # unscaled, this matrix's condition number is ~1e12
        for limit, fails in ((cond / ESTIMATE_FACTOR, True), (cond * ESTIMATE_FACTOR, False)):
            r, n = both(MAKERS["full-structured"], heavy, tasks, cond_limit=limit)
            assert _native.step_for(n).solver == "hub/least-norm"
            assert outcome(n, q, v, a)[0] == outcome(r, q, v, a)[0] == \
                ("SingularConfigurationError" if fails else "solved")
            if not fails:
                assert_same(r, n, q, v, a)


@pytest.mark.parametrize("motion", ["zero", "free-drift", "constant-twist"])
@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof", "baxter-free-flyer"])
def test_body_motions_are_the_references(name, motion):
    robot = ffct.load(name)
    ref, nat = both(lambda r, t, **o: SimplifiedController(r, t, body_motion=motion, **o),
                    robot, endpoint_tasks(robot))
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = pin.integrate(robot.model, ffct.ready_configuration(robot),
                          0.3 * rng.standard_normal(robot.nv))
        v = rng.standard_normal(robot.nv)
        v[: robot.body_nv] *= 3.0  # spinning and drifting
        assert_same(ref, nat, q, v, rng.standard_normal(ref.task_dim))


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof", "panda-spacecraft"])
def test_the_arm_inertia_ratio_is_the_references(name):
    robot = ffct.load(name)
    ref, nat = both(SimplifiedController, robot, endpoint_tasks(robot))
    rng = np.random.default_rng(9)
    for _ in range(3):
        q = pin.integrate(robot.model, ffct.ready_configuration(robot),
                          0.5 * rng.standard_normal(robot.nv))
        v, a = rng.standard_normal(robot.nv), rng.standard_normal(ref.task_dim)
        r, n = ref.compute(q, v, a), nat.compute(q, v, a)
        # trace(Y_b^-1 M_bb) - body_nv: round-off of a sum of terms of size body_nv + ratio
        assert n.arm_inertia_ratio == pytest.approx(
            r.arm_inertia_ratio, rel=0, abs=PATH_C * EPS * (robot.body_nv + r.arm_inertia_ratio))
    full = FullOrderController(robot, endpoint_tasks(robot))
    assert full.backend == "native" and full.compute(q, v, a).arm_inertia_ratio is None


def test_the_cooperative_indicator_is_the_references():
    system = cooperative_system("spacecraft-dual-7dof")
    ref = CooperativeSimplifiedController(system, backend="python")
    nat = CooperativeSimplifiedController(system)
    assert nat.backend == "native"
    v, a = np.zeros(system.nv), np.zeros(ref.task_dim)
    ratio = ref.compute(system.q_grasp, v, a).arm_inertia_ratio
    assert nat.compute(system.q_grasp, v, a).arm_inertia_ratio == pytest.approx(
        ratio, rel=0, abs=PATH_C * EPS * (system.body_nv + ratio))


def test_the_ur5_warns_once_on_the_compiled_step(ur5):  # noqa: F811
    nat = SimplifiedController(ur5, endpoint_tasks(ur5))
    assert nat.backend == "native"
    q, v = ur5_pose(ur5), np.zeros(ur5.nv)
    with pytest.warns(ModelErrorWarning, match="arm_inertia_ratio") as record:
        nat.compute(q, v, np.zeros(nat.task_dim))
        nat.compute(q, v, np.zeros(nat.task_dim))
    assert len(record) == 1


@pytest.mark.parametrize("maker", list(MAKERS))
def test_non_unit_quaternions_are_refused_alike(maker):
    robot = ffct.load("spacecraft-dual-7dof")
    ref, nat = both(MAKERS[maker], robot, endpoint_tasks(robot))
    q, v = ffct.ready_configuration(robot), np.zeros(robot.nv)
    a = np.zeros(ref.task_dim)
    for factor, refused in ((2.0, True), (1.0 + 2e-6, True), (1.0 + 5e-7, False)):
        bad = q.copy()
        bad[3:7] *= factor
        verdict = outcome(ref, bad, v, a)
        assert outcome(nat, bad, v, a) == verdict
        assert (verdict[0] == "ConfigurationError") is refused
        if refused:
            assert "must have unit norm" in verdict[1]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        nat.compute(q, v, a)  # and a unit one passes silently
