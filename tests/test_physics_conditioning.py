"""Singularity verdicts that do not depend on the units of mass and length.

Scaling every mass by ``k`` leaves every controller's solution unchanged and scales
the momentum rows by ``k``; scaling every length by ``L`` (joint and frame
placements, centres of mass, inertias by ``L^2`` per unit mass) scales rows and
columns by powers of ``L``. The solves factor the equilibrated system
(:mod:`ffct.solve.dense`), so the condition numbers judged, and the verdicts, are
the same at every scale: checked on example-robot-data's allegro hand as a
free-flyer (where the unequilibrated verdicts were singular in 16, 3, 1 and 16 of 20
random states at mass factors 1, 10, 100 and 1e4), and on the cooperative full-order
controller with a body 1e6 times heavier (refused before, condition 8.45e8).
"""

from __future__ import annotations

import math

import example_robot_data as erd
import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.controllers import (
    CooperativeFullOrderController,
    CooperativeSimplifiedController,
    FullOrderController,
    SimplifiedController,
)
from ffct.controllers.units import (
    characteristic_length,
    characteristic_mass,
    column_scale,
    row_scale,
)
from ffct.robot import Robot
from ffct.simulation.closed_chain import ClosedChainPlant
from ffct.simulation.scenarios.cooperative import cooperative_system
from ffct.solve import (
    COND_LIMIT,
    Scaling,
    kkt_scale,
    kkt_solve,
    least_norm,
    lu_inverse,
    lu_solve,
    saddle_solve,
)
from ffct.tasks import LWA, EndpointTask, endpoint_tasks

MASS_FACTORS = (1e-3, 1.0, 10.0, 100.0, 1e4, 1e6)
LENGTH_SCALES = (0.1, 1.0, 10.0)


def scale_lengths(robot: Robot, length: float) -> Robot:
    """The robot with every length multiplied by ``length`` (masses unchanged).

    Joint placements, frame placements and centres of mass scale by ``length``,
    rotational inertias by ``length**2`` (the same mass spread over a larger body).
    """
    model = robot.model.copy()
    for j in range(model.njoints):
        placement = model.jointPlacements[j].copy()
        placement.translation = placement.translation * length
        model.jointPlacements[j] = placement
        inertia = model.inertias[j]
        model.inertias[j] = pin.Inertia(inertia.mass, inertia.lever * length,
                                        inertia.inertia * length**2)
    for frame in model.frames:
        placement = frame.placement.copy()
        placement.translation = placement.translation * length
        frame.placement = placement
        inertia = frame.inertia
        frame.inertia = pin.Inertia(inertia.mass, inertia.lever * length,
                                    inertia.inertia * length**2)
    return Robot(model, robot.base, name=robot.name,
                 endpoints={a.name: a.endpoint for a in robot.arms})


def scaled_q(robot: Robot, q: np.ndarray, length: float) -> np.ndarray:
    """The same configuration on the length-scaled robot (the body's position scaled)."""
    out = np.array(q, dtype=float)
    out[: 2 if robot.base == "planar" else 3 if robot.base == "free-flyer" else 0] *= length
    return out


@pytest.fixture(scope="module")
def allegro() -> Robot:
    path = erd.getModelPath("allegro_hand_description/urdf/allegro_right_hand.urdf")
    return ffct.load_robot(f"{path}/allegro_hand_description/urdf/allegro_right_hand.urdf",
                           "free-flyer")


@pytest.fixture(scope="module")
def allegro_states(allegro):
    """20 random states within the joint limits, and the stretched (singular) neutral one."""
    pin.seed(0)
    states = []
    for _ in range(20):
        q = pin.randomConfiguration(allegro.model)
        q[:3] = [0.1, -0.2, 0.3]
        states.append(q)
    states.append(pin.neutral(allegro.model))
    return states


# ---------------------------------------------------------------- the length helper
def test_scale_lengths_scales_geometry_and_inertia_as_it_says(allegro):
    length = 3.0
    big = scale_lengths(allegro, length)
    q = pin.randomConfiguration(allegro.model)
    q[:3] = [0.1, -0.2, 0.3]
    qb = scaled_q(big, q, length)
    assert big.total_mass == pytest.approx(allegro.total_mass, rel=1e-12)
    for arm in allegro.arms:
        np.testing.assert_allclose(big.frame_placement(qb, arm.endpoint).translation,
                                   length * allegro.frame_placement(q, arm.endpoint).translation,
                                   rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(big.com(qb), length * allegro.com(q), rtol=1e-12, atol=1e-14)
    # mass matrix: linear-linear entries unchanged, linear-angular x L, angular-angular x L^2
    m_small = pin.crba(allegro.model, allegro.model.createData(), q)
    m_big = pin.crba(big.model, big.model.createData(), qb)
    power = np.r_[0.0, 0.0, 0.0, np.ones(allegro.nv - 3)]
    expected = np.triu(m_small) * length ** np.add.outer(power, power)
    np.testing.assert_allclose(np.triu(m_big), expected, rtol=1e-10, atol=1e-14)
    # the characteristic length scales with it, and the column scale with it
    assert characteristic_length(big.model) == pytest.approx(
        length * characteristic_length(allegro.model), rel=1e-12)
    np.testing.assert_allclose(column_scale(big.model)[:3], length * column_scale(
        allegro.model)[:3], rtol=1e-12)
    np.testing.assert_array_equal(column_scale(big.model)[3:], 1.0)


# ---------------------------------------------------------------- the verdicts
def condition_numbers(robot, tasks, states, factory, length=1.0):
    ctrl = factory(robot, tasks)
    zero = np.zeros(ctrl.task_dim)
    return np.array([ctrl.solve(ctrl.equation(scaled_q(robot, q, length), np.zeros(robot.nv),
                                              zero)).cond for q in states])


def scaled_kkt(robot, tasks, q):
    """The full-order controller's KKT matrix (one block), scaled as its solve scales it."""
    ctrl = FullOrderController(robot, tasks)
    eq = ctrl.equation(q, np.zeros(robot.nv), np.zeros(ctrl.task_dim))
    a = np.vstack([eq.hard.jacobian, eq.task.jacobian])
    m = a.shape[0]
    kkt = np.block([[np.diag(ctrl.structure.weights), a.T], [a, np.zeros((m, m))]])
    return kkt * ctrl.structure.blocks[0].kkt_scaling.matrix


FACTORIES = {
    "full-order": FullOrderController,
    "full-order structured": lambda r, t: FullOrderController(r, t, method="structured"),
    "simplified": SimplifiedController,
    "full-order pose": lambda r, t: FullOrderController(r, t[:2] + [EndpointTask(
        r.arms[2].endpoint, "pose")]),
}


@pytest.mark.parametrize("which", list(FACTORIES))
def test_allegro_verdicts_do_not_depend_on_mass_or_length_units(allegro, allegro_states, which):
    tasks = endpoint_tasks(allegro)
    factory = FACTORIES[which]
    reference = condition_numbers(allegro, tasks, allegro_states, factory)
    reference_exact = [np.linalg.cond(scaled_kkt(allegro, tasks, q), 1)
                       for q in allegro_states[:5]]
    verdict = ~(reference <= COND_LIMIT)
    assert not verdict[:20].any()  # the random states are regular ...
    assert verdict[20]  # ... the stretched hand is not
    for k in MASS_FACTORS:
        for length in LENGTH_SCALES:
            robot = scale_lengths(allegro.with_scaled_masses(body=k, arms=k), length)
            conds = condition_numbers(robot, tasks, allegro_states, factory, length)
            np.testing.assert_array_equal(~(conds <= COND_LIMIT), verdict)
            # and the numbers of the regular states: LAPACK's estimates (within a factor
            # of 3 of the truth; a rounding-level change can move the estimator's path),
            # and the exact condition of the scaled KKT matrix the augmented solve
            # factors. At the singular state only the verdict: its estimate is round-off
            # (an exact zero pivot, inf, on one host; 1e10 on another)
            ratio = conds[~verdict] / reference[~verdict]
            assert np.all((ratio > 1 / 3) & (ratio < 3)), ratio
            if which == "full-order":
                exact = [np.linalg.cond(scaled_kkt(robot, tasks, scaled_q(robot, q, length)),
                                        1) for q in allegro_states[:5]]
                np.testing.assert_allclose(exact, reference_exact, rtol=1e-6)


def test_the_unequilibrated_verdicts_did_depend_on_the_units(allegro, allegro_states):
    """Why: the raw augmented KKT matrix, at mass factors 1 and 1e4, is judged singular."""
    tasks = endpoint_tasks(allegro)
    raw = {}
    for k in (1.0, 100.0, 1e4):
        ctrl = FullOrderController(allegro.with_scaled_masses(body=k, arms=k), tasks)
        out = []
        for q in allegro_states[:20]:
            eq = ctrl.equation(q, np.zeros(allegro.nv), np.zeros(ctrl.task_dim))
            a = np.vstack([eq.hard.jacobian, eq.task.jacobian])
            m = a.shape[0]
            kkt = np.block([[np.diag(ctrl.structure.weights), a.T], [a, np.zeros((m, m))]])
            out.append(np.linalg.cond(kkt, 1))
        raw[k] = np.array(out)
    assert (raw[1.0] > COND_LIMIT).sum() >= 10 and (raw[1e4] > COND_LIMIT).sum() >= 10
    assert (raw[100.0] > COND_LIMIT).sum() <= 5


@pytest.mark.parametrize("robot_name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_cooperative_full_order_solves_with_a_body_1e6_heavier(robot_name):
    system = cooperative_system(robot_name)
    heavy = system.with_scaled_masses(body=1e6)
    q, v = heavy.q_grasp.copy(), np.zeros(heavy.nv)
    conds = []
    for sys_ in (system, heavy):
        for method in ("augmented", "structured"):
            ctrl = CooperativeFullOrderController(sys_, method=method)
            a_des = np.linspace(-0.5, 0.5, ctrl.task_dim)
            res = ctrl.compute(q, v, a_des)  # refused before: condition 8.45e8 > 1e8
            plant = ClosedChainPlant(sys_)
            acc = plant.object_acceleration(q, v, plant.forward_dynamics(q, v, res.tau))
            np.testing.assert_allclose(acc[list(ctrl.tasks[0].rows)], a_des, atol=1e-7)
            conds.append(ctrl.solve(ctrl.equation(q, v, a_des)).cond)
    assert max(conds) < 1e4
    # every mass scaled alike: the same condition numbers, simplified ones too
    for k in (1e-3, 1e3, 1e6):
        scaled = system.with_scaled_masses(body=k, arms=k, obj=k)
        for cls in (CooperativeFullOrderController, CooperativeSimplifiedController):
            ref, new = cls(system), cls(scaled)
            zero = np.zeros(ref.task_dim)
            ratio = new.solve(new.equation(q, v, zero)).cond / ref.solve(
                ref.equation(q, v, zero)).cond
            assert 1 / 3 < ratio < 3  # the same matrix: LAPACK's estimates within 3x


def test_catalog_ready_poses_stay_well_conditioned():
    """The equilibrated numbers at the catalog's ready poses, for the record."""
    for name in ("planar-two-arm", "spacecraft-dual-7dof", "baxter-free-flyer"):
        robot = ffct.load(name)
        q = ffct.ready_configuration(robot)
        for factory in (FullOrderController, SimplifiedController):
            ctrl = factory(robot, endpoint_tasks(robot))
            cond = ctrl.solve(ctrl.equation(q, np.zeros(robot.nv),
                                            np.zeros(ctrl.task_dim))).cond
            assert 1.0 <= cond < 1e4, (name, factory.__name__, cond)


def test_singular_arm_is_still_singular_at_every_scale():
    robot = ffct.load("planar-two-arm")
    angles = {"left_shoulder": 30, "left_elbow": 0, "right_shoulder": -45, "right_elbow": 90}
    q = robot.q_from_angles(angles, degrees=True)  # left arm stretched out
    for k in (1e-3, 1.0, 1e6):
        for length in LENGTH_SCALES:
            scaled = scale_lengths(robot.with_scaled_masses(body=k, arms=k), length)
            ctrl = SimplifiedController(scaled, endpoint_tasks(scaled))
            with pytest.raises(ffct.SingularConfigurationError, match="arm Jacobian"):
                ctrl.compute(scaled_q(scaled, q, length), np.zeros(7), np.ones(4))


# ---------------------------------------------------------------- the dense solves
def test_lu_condition_is_that_of_the_scaled_matrix():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((7, 7))
    b = rng.standard_normal(7)
    r, s = np.exp(rng.uniform(-2, 2, 7)), np.exp(rng.uniform(-2, 2, 7))
    scaling = Scaling.of(r, s)
    x, cond = lu_solve(a, b, scaling)
    np.testing.assert_allclose(a @ x, b, atol=1e-10)
    exact = np.linalg.cond(r[:, None] * a * s, 1)
    assert exact / 3 <= cond <= exact * (1 + 1e-9)  # LAPACK's estimate: a lower bound
    inverse, cond_inv = lu_inverse(a, scaling)
    np.testing.assert_allclose(inverse @ a, np.eye(7), atol=1e-10)
    assert cond_inv == cond
    assert Scaling.of(np.full(3, 2.0), np.full(4, 5.0)) is None  # common factors: none
    with pytest.raises(ValueError, match="scale factors must be positive and finite"):
        Scaling.of([1.0, 0.0], [1.0])


def test_dense_solves_are_scale_free():
    """``E_r A E_c`` with the scales absorbing ``E_r``, ``E_c``: the same condition number."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.standard_normal((6, 6))
        b = rng.standard_normal(6)
        r, s = np.exp(rng.uniform(-1, 1, 6)), np.exp(rng.uniform(-1, 1, 6))
        er, ec = np.exp(rng.uniform(-8, 8, 6)), np.exp(rng.uniform(-8, 8, 6))
        x, cond = lu_solve(a, b, Scaling.of(r, s))
        x2, cond2 = lu_solve(er[:, None] * a * ec, er * b, Scaling.of(r / er, s / ec))
        np.testing.assert_allclose(ec * x2, x, rtol=1e-8)
        assert cond2 == pytest.approx(cond, rel=1e-9)
        # least norm: a row scaling changes neither the solution nor the condition
        w = rng.standard_normal((4, 7))
        rhs = rng.standard_normal(4)
        y, c1 = least_norm(w, rhs, 0.0, r[:4])
        y2, c2 = least_norm(er[:4, None] * w, er[:4] * rhs, 0.0, r[:4] / er[:4])
        np.testing.assert_allclose(y2, y, rtol=1e-8, atol=1e-12)
        assert c2 == pytest.approx(c1, rel=1e-9)
        scaled = r[:4, None] * w
        exact = np.sqrt(np.linalg.cond(scaled @ scaled.T, 1))
        assert exact / 3 <= c1 <= exact * (1 + 1e-9)
        # damped: the same damped solution with or without the scale
        np.testing.assert_allclose(least_norm(w, rhs, 0.01, r[:4])[0], least_norm(
            w, rhs, 0.01)[0], rtol=1e-9, atol=1e-12)


def test_kkt_and_saddle_solves_are_scale_free():
    rng = np.random.default_rng(2)
    n, nh, m = 9, 3, 4
    weights = np.r_[0.0, 0.0, 0.0, np.ones(n - 3)]  # body columns the hard rows determine
    x0 = rng.standard_normal(n)
    hard, task = rng.standard_normal((nh, n)), rng.standard_normal((m, n))
    h, t = rng.standard_normal(nh), rng.standard_normal(m)
    s = np.r_[np.full(3, 0.5), np.ones(n - 3)]
    rows = np.r_[np.full(nh, 0.01), np.full(m, 2.0)]
    x, cond = kkt_solve(weights, x0, hard, h, task, t, 0.0, kkt_scale(weights, s, rows))
    np.testing.assert_allclose(hard @ x, h, atol=1e-10)
    np.testing.assert_allclose(task @ x, t, atol=1e-10)
    # hard rows in other units (x1e6), the columns in other units (x = ec y, the weights
    # w ec^2: uniform on the weighted columns), both absorbed by the scales
    ec = np.r_[np.full(3, 1e-3), np.full(n - 3, 7.0)]
    w2 = weights * ec**2
    x2, cond2 = kkt_solve(w2, x0 / ec, 1e6 * hard * ec, 1e6 * h, task * ec, t, 0.0,
                          kkt_scale(w2, s / ec, np.r_[rows[:nh] / 1e6, rows[nh:]]))
    np.testing.assert_allclose(ec * x2, x, rtol=1e-7, atol=1e-10)
    assert cond2 == pytest.approx(cond, rel=1e-7)
    g = rng.standard_normal((5, 5))
    g = g @ g.T
    p = rng.standard_normal((5, 2))
    f, k = rng.standard_normal(5), rng.standard_normal(2)
    sol, c1 = saddle_solve(g, p, f, k, Scaling.symmetric(np.r_[np.full(5, 0.3), 2.0, 4.0]))
    np.testing.assert_allclose(np.block([[g, p], [p.T, np.zeros((2, 2))]]) @ sol,
                               np.r_[f, k], atol=1e-10)
    d, e = np.exp(rng.uniform(-6, 6, 5)), np.exp(rng.uniform(-6, 6, 2))
    sol2, c2 = saddle_solve(g * np.outer(d, d), d[:, None] * p * e, d * f, e * k,
                            Scaling.symmetric(np.r_[np.full(5, 0.3) / d, np.r_[2.0, 4.0] / e]))
    np.testing.assert_allclose(np.r_[d, e] * sol2, sol, rtol=1e-7, atol=1e-10)
    assert c2 == pytest.approx(c1, rel=1e-7)


def test_singular_and_non_finite_matrices_are_reported():
    singular = np.array([[1.0, 2.0], [2.0, 4.0]])
    scaling = Scaling.of([1.0, 3.0], [2.0, 1.0])
    assert lu_solve(singular, np.ones(2), scaling)[1] == math.inf
    assert lu_solve(np.array([[0.0, 0.0], [1.0, 1.0]]), np.ones(2), scaling)[1] == math.inf
    assert math.isnan(lu_solve(np.array([[1.0, np.nan], [0.0, 1.0]]), np.ones(2), scaling)[1])
    assert math.isnan(lu_solve(np.array([[1.0, np.inf], [0.0, 1.0]]), np.ones(2))[1])
    zero_row = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    assert least_norm(zero_row, np.ones(2), 0.0, np.array([1e3, 1.0]))[1] == math.inf
    assert math.isnan(least_norm(np.array([[np.nan, 0.0, 0.0]]), np.ones(1))[1])
    assert math.isnan(lu_inverse(np.array([[np.nan, 0.0], [0.0, 1.0]]), scaling)[1])
    assert kkt_solve(np.ones(3), np.zeros(3), np.zeros((1, 3)), np.ones(1), np.ones((1, 3)),
                     np.ones(1), 0.0)[1] == math.inf


def test_a_row_that_is_zero_up_to_rounding_stays_singular():
    """Why the scales are the units', not each row's size (LAPACK xGEEQU).

    A planar arm stretched along world x cannot move its tip along x: that row of the
    Jacobian is zero up to rounding. Dividing each row by its largest entry would blow
    the rounding up to unit size and call the configuration regular.
    """
    robot = ffct.load("planar-two-arm")
    ctrl = SimplifiedController(robot, [EndpointTask("left_tip", "xy")])
    for shoulder in (90.0, -90.0):  # the left arm stretched along world x
        q = robot.q_from_angles({"left_shoulder": shoulder, "left_elbow": 0.0}, degrees=True)
        jac = ctrl.equation(q, np.zeros(7), np.zeros(2)).task.jacobian[:, 3:5]
        assert 0.0 < np.abs(jac[1]).max() < 1e-15  # the y row: rounding
        rowwise = jac / np.abs(jac).max(axis=1, keepdims=True)  # what xGEEQU would factor
        assert np.linalg.cond(rowwise, 1) < 1e3  # ... and call regular
        for k, length in ((1.0, 1.0), (1e6, 10.0), (1e-3, 0.1)):
            scaled = scale_lengths(robot.with_scaled_masses(body=k, arms=k), length)
            c = SimplifiedController(scaled, [EndpointTask("left_tip", "xy")])
            with pytest.raises(ffct.SingularConfigurationError, match="condition number"):
                c.compute(scaled_q(scaled, q, length), np.zeros(7), np.ones(2))


def test_scale_lengths_scales_frame_jacobians_by_their_units(allegro):
    """LWA frame Jacobians: linear rows x L, linear (body) columns / L, angular ones not."""
    q = pin.neutral(allegro.model)
    big = scale_lengths(allegro, 10.0)
    frame = allegro.arms[0].endpoint
    small_j = pin.computeFrameJacobian(allegro.model, allegro.model.createData(), q,
                                       allegro.frame_id(frame), LWA)
    big_j = pin.computeFrameJacobian(big.model, big.model.createData(), q,
                                     big.frame_id(frame), LWA)
    row_power = np.r_[1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    col_power = np.r_[-1.0, -1.0, -1.0, np.zeros(allegro.nv - 3)]
    np.testing.assert_allclose(big_j, small_j * 10.0 ** np.add.outer(row_power, col_power),
                               rtol=1e-10, atol=1e-13)


def test_row_and_column_scales_make_the_entries_dimensionless():
    """Hand-computed factors: l = 0.5 m, m = 4 kg (module table of ffct.solve.dense)."""
    np.testing.assert_allclose(row_scale((0, 1, 5), 0.5), [2.0, 2.0, 1.0])
    np.testing.assert_allclose(row_scale((0, 3), 0.5, 4.0), [0.5, 1.0])  # 1/(m l), 1/(m l^2)
    planar = ffct.load("planar-two-arm")
    length = characteristic_length(planar.model)
    np.testing.assert_allclose(column_scale(planar.model), [length, length, 1, 1, 1, 1, 1])
    # the total mass (54.52 kg) and the radius of gyration at the neutral pose
    assert characteristic_mass(planar.model) == pytest.approx(54.52)
    data = planar.model.createData()
    pin.ccrba(planar.model, data, pin.neutral(planar.model), np.zeros(7))
    assert length == pytest.approx(np.sqrt(np.trace(data.Ig.inertia) / (2 * 54.52)))


@pytest.mark.parametrize("robot_name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_cooperative_verdicts_do_not_depend_on_length_units(robot_name, monkeypatch):
    """The closure, momentum and object rows, and the grasp-wrench KKT, at 0.1 .. 10 x."""
    from ffct.controllers import wrenches
    from ffct.objects import CooperativeSystem, RigidObject

    seen = []
    real = wrenches.saddle_solve

    def recording(*args):
        sol, cond = real(*args)
        seen.append(cond)
        return sol, cond

    monkeypatch.setattr(wrenches, "saddle_solve", recording)
    nominal = ffct.load(robot_name)
    results = {}
    for length in LENGTH_SCALES:
        robot = scale_lengths(nominal, length)
        q = scaled_q(robot, ffct.ready_configuration(nominal), length)
        tips = list(robot.endpoint_positions(q).values())
        box = RigidObject.box(6.9, (0.10 * length, float(np.linalg.norm(tips[0] - tips[1])),
                                    0.05 * length))
        system = CooperativeSystem.grasping(robot, box, q)
        conds = []
        for cls in (CooperativeFullOrderController, CooperativeSimplifiedController):
            ctrl = cls(system, backend="python")  # the reference's saddle solve, recorded
            seen.clear()
            ctrl.compute(system.q_grasp, np.zeros(system.nv), np.zeros(ctrl.task_dim))
            conds += [ctrl.solve(ctrl.equation(system.q_grasp, np.zeros(system.nv),
                                               np.zeros(ctrl.task_dim))).cond, seen[0]]
        results[length] = np.array(conds)
    for length in LENGTH_SCALES:  # LAPACK's estimates: within its factor of 3
        ratio = results[length] / results[1.0]
        assert np.all((ratio > 1 / 3) & (ratio < 3)), ratio
    assert results[1.0].max() < 1e6
