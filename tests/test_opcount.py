"""Tests of ffct.analysis.opcount: instrumented counts, closed forms, the paper's numbers."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ffct.analysis.opcount import (
    STRUCTURAL_ONE,
    STRUCTURAL_ZERO,
    CountingScalar,
    OpCount,
    OpTally,
    PlanarDynamics,
    PlanarRobotParams,
    PlanarState,
    block_diagonal_count,
    block_diagonal_solve,
    cholesky_solve,
    cholesky_solve_count,
    convention_table,
    conventions_matching,
    count_planar_dynamics,
    format_paper_comparison,
    gauss_jordan_count,
    gauss_jordan_solve,
    gaussian_elimination_count,
    gaussian_elimination_solve,
    inverse_multiply_count,
    inverse_multiply_solve,
    lu_solve,
    lu_solve_count,
    paper_comparison,
    paper_convention,
    paper_planar_robot,
    paper_solve_count,
    planar_dynamics,
    random_planar_state,
    structured_full_order_count,
    structured_full_order_solve,
    velocity_term_cost,
)


def _system(rng: np.random.Generator, n: int, k: int | None = None) -> tuple[np.ndarray, ...]:
    a = rng.standard_normal((n, n)) + (n + 1) * np.eye(n)
    b = rng.standard_normal(n if k is None else (n, k))
    return a, b


# --- OpCount and the counting scalar ----------------------------------------------------


def test_opcount_algebra():
    a, b = OpCount(1, 2, 3, 4), OpCount(10, 20, 30, 40)
    assert a + b == OpCount(11, 22, 33, 44)
    assert b - a == OpCount(9, 18, 27, 36)
    assert 3 * a == a * 3 == OpCount(3, 6, 9, 12)
    assert (a.total, a.mul_div, a.add_sub) == (10, 3, 7)
    assert paper_convention(a) == 6
    with pytest.raises(ValueError, match="OpCount.mul must be an int"):
        OpCount(1.5, 0, 0, 0)  # type: ignore[arg-type]


def test_counting_scalar_counts_and_simplifies():
    t = OpTally()
    x, y = t.variable(2.0), t.variable(3.0)
    z = (x * y + x) / y - x
    assert z.value == pytest.approx((2 * 3 + 2) / 3 - 2)
    assert t.ops == OpCount(mul=1, div=1, add=1, sub=1)
    # Structural zeros and ones, negation and constant folding are free.
    assert (x * STRUCTURAL_ZERO).is_zero and (STRUCTURAL_ZERO / x).is_zero
    assert (x + STRUCTURAL_ZERO) is x and (x * STRUCTURAL_ONE) is x and (x / 1.0) is x
    assert (STRUCTURAL_ZERO - x).value == -2.0
    assert (2.0 * CountingScalar.constant(3.0)).exact
    assert (x * -1.0).value == -2.0
    assert t.ops == OpCount(mul=1, div=1, add=1, sub=1)
    # A non-trivial constant times a variable is a real multiplication.
    _ = 0.5 * x
    assert t.ops.mul == 2
    s = x.sin() + x.cos()
    assert s.value == pytest.approx(math.sin(2.0) + math.cos(2.0))
    assert (t.sin, t.cos, t.add) == (1, 1, 2)
    assert CountingScalar.constant(0.3).sin().exact  # folded, not counted
    assert t.sin == 1
    with pytest.raises(ZeroDivisionError):
        _ = x / STRUCTURAL_ZERO
    with pytest.raises(ValueError, match="different tallies"):
        _ = x + OpTally().variable(1.0)


# --- dense solvers: instrumented == closed form, and correct -----------------------------


def test_gaussian_elimination_hand_count_n2():
    # l = a10/a00; a11 -= l a01; b1 -= l b0; x1 = b1/a11; x0 = (b0 - a01 x1)/a00
    r = gaussian_elimination_solve([[4.0, 1.0], [2.0, 3.0]], [1.0, 2.0])
    assert r.ops == OpCount(mul=3, div=3, add=0, sub=3)
    np.testing.assert_allclose(r.x, np.linalg.solve([[4.0, 1.0], [2.0, 3.0]], [1.0, 2.0]))


@pytest.mark.parametrize("n", range(1, 31))
def test_gaussian_elimination_matches_closed_form(n):
    rng = np.random.default_rng(n)
    a, b = _system(rng, n)
    r = gaussian_elimination_solve(a, b)
    np.testing.assert_allclose(r.x, np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)
    assert r.ops == gaussian_elimination_count(n)
    # The classical polynomial, exactly.
    assert r.ops.mul_div == Fraction(n**3, 3) + n**2 - Fraction(n, 3)
    assert r.ops.add_sub == Fraction(n**3, 3) + Fraction(n**2, 2) - Fraction(5 * n, 6)
    assert paper_convention(r.ops) == paper_solve_count(n)


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8, 13])
@pytest.mark.parametrize("k", [1, 2, 4])
@pytest.mark.parametrize("reciprocal", [False, True])
def test_gaussian_elimination_variants(n, k, reciprocal):
    rng = np.random.default_rng(100 * n + k)
    a, b = _system(rng, n, k)
    expected = gaussian_elimination_count(n, k, reciprocal_pivots=reciprocal)
    for pivoting in (False, True):
        r = gaussian_elimination_solve(a, b, pivoting=pivoting, reciprocal_pivots=reciprocal)
        np.testing.assert_allclose(r.x, np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)
        assert r.ops == expected
    if reciprocal:
        assert expected.div == n


def test_partial_pivoting_solves_what_plain_elimination_cannot():
    a = np.array([[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]])
    b = np.array([1.0, 2.0, 3.0])
    with pytest.raises(np.linalg.LinAlgError, match="zero pivot 0"):
        gaussian_elimination_solve(a, b)
    r = gaussian_elimination_solve(a, b, pivoting=True)
    np.testing.assert_allclose(r.x, np.linalg.solve(a, b))
    assert r.ops == gaussian_elimination_count(3)


@pytest.mark.parametrize("n", range(1, 13))
def test_other_solvers_match_closed_forms(n):
    rng = np.random.default_rng(7 * n)
    a, b = _system(rng, n, 2)
    x = np.linalg.solve(a, b)
    r = lu_solve(a, b)
    np.testing.assert_allclose(r.x, x, rtol=1e-10, atol=1e-12)
    assert r.ops == lu_solve_count(n, 2) == gaussian_elimination_count(n, 2)
    r = gauss_jordan_solve(a, b)
    np.testing.assert_allclose(r.x, x, rtol=1e-10, atol=1e-12)
    assert r.ops == gauss_jordan_count(n, 2)
    r = inverse_multiply_solve(a, b[:, 0])
    np.testing.assert_allclose(r.x, x[:, 0], rtol=1e-10, atol=1e-12)
    assert r.ops == inverse_multiply_count(n)
    assert r.ops.mul_div - n**2 == n**3  # the inversion alone: n^3 mul/div
    spd = a @ a.T + np.eye(n)
    r = cholesky_solve(spd, b)
    np.testing.assert_allclose(r.x, np.linalg.solve(spd, b), rtol=1e-10, atol=1e-12)
    assert r.ops == cholesky_solve_count(n, 2)
    assert r.sqrt == n


def test_bad_arguments_raise_value_error():
    with pytest.raises(ValueError, match="n must be an integer >= 1"):
        gaussian_elimination_count(0)
    with pytest.raises(ValueError, match="n_rhs must be an integer >= 1"):
        gaussian_elimination_count(3, 0)
    with pytest.raises(ValueError, match="square matrix"):
        gaussian_elimination_solve(np.ones((2, 3)), np.ones(2))
    with pytest.raises(ValueError, match=r"b must have shape \(2,\)"):
        gaussian_elimination_solve(np.eye(2), np.ones(3))
    with pytest.raises(ValueError, match=r"n_task \(8\) must not exceed n_arm \(7\)"):
        structured_full_order_count(6, 7, 8)
    with pytest.raises(ValueError, match="at least one block"):
        block_diagonal_count([])
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        cholesky_solve(-np.eye(2), np.ones(2))


# --- the paper's numbers -----------------------------------------------------------------


def test_paper_numbers_reproduced():
    # "Computational Savings": 1794 (n = 6 + 7), 322 (n = 7), 644 (2 x 7).
    assert paper_solve_count(13) == 1794
    assert paper_solve_count(7) == 322
    assert paper_convention(block_diagonal_count([7, 7])) == 644
    # The paper prints 6132 for n = 20; the same convention gives 6120.
    assert paper_solve_count(20) == 6120
    # Planar robot: full order n = 3 + 2 + 2 and 3 + 2, simplified 2 x 2.
    assert paper_solve_count(7) == 322
    assert paper_solve_count(5) == 130
    assert paper_convention(block_diagonal_count([2, 2])) == 24
    assert paper_solve_count(2) == 12


def test_no_standard_convention_gives_6132():
    assert conventions_matching(6132) == []
    assert [(r.convention, r.n) for r in conventions_matching(1794)] == [
        ("paper: 2 x GE+BS mul+div", 13)
    ]
    matches_322 = [(r.convention, r.n) for r in conventions_matching(322)]
    assert ("paper: 2 x GE+BS mul+div", 7) in matches_322


def test_convention_polynomials_equal_exact_counts():
    rows = convention_table(range(1, 31))
    exact = [r for r in rows if r.counted is not None]
    assert len(exact) > 10 * 30
    for r in exact:
        assert r.value == r.counted, r


def test_paper_comparison_rows():
    rows = {r.case: r for r in paper_comparison()}
    one_full = rows["3D, one 7-DoF arm, full order"]
    assert (one_full.n, one_full.paper_convention, one_full.matches) == (13, 1794, True)
    assert one_full.ops == gaussian_elimination_count(13)
    assert rows["3D, one 7-DoF arm, simplified"].paper_convention == 322
    assert rows["3D, one 7-DoF arm, simplified"].matches is True
    assert rows["3D, two 7-DoF arms, simplified, decoupled"].paper_convention == 644
    assert rows["3D, two 7-DoF arms, simplified, decoupled"].matches is True
    two_full = rows["3D, two 7-DoF arms, full order"]
    assert (two_full.paper, two_full.paper_convention, two_full.matches) == (6132, 6120, False)
    assert rows["planar, two 2-link arms, full order"].paper_convention == 322
    assert rows["planar, two 2-link arms, simplified, decoupled"].paper_convention == 24
    assert rows["planar, one 2-link arm, full order"].paper_convention == 130
    assert rows["planar, one 2-link arm, simplified"].paper_convention == 12
    for r in rows.values():
        assert (r.matches is None) == (r.paper is None)
    text = format_paper_comparison(list(rows.values()))
    assert "6132" in text and "6120" in text


# --- the solves ffct uses ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("nb", "na", "m"),
    [(6, 7, 7), (6, 14, 14), (3, 2, 2), (3, 4, 4), (6, 7, 6), (6, 7, 1), (1, 1, 1), (2, 5, 3)],
)
def test_structured_full_order_solve(nb, na, m):
    rng = np.random.default_rng(nb * 100 + na * 10 + m)
    a = rng.standard_normal((nb + m, nb + na))
    a[:nb, :nb] += 10 * np.eye(nb)
    a[nb:, nb : nb + m] += 10 * np.eye(m)
    b = rng.standard_normal(nb + m)
    r = structured_full_order_solve(a, b, nb)
    assert r.ops == structured_full_order_count(nb, na, m)
    np.testing.assert_allclose(a @ r.x, b, atol=1e-10)
    if m == na:
        np.testing.assert_allclose(r.x, np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)
        # Block elimination through the body block is Gaussian elimination reordered:
        # exactly the dense count (dot products turn some subtractions into additions).
        dense = gaussian_elimination_count(nb + na)
        assert (r.ops.mul, r.ops.div, r.ops.add_sub) == (dense.mul, dense.div, dense.add_sub)
    else:
        h_b, h_bm, j_b, j_m = a[:nb, :nb], a[:nb, nb:], a[nb:, :nb], a[nb:, nb:]
        j_star = j_m - j_b @ np.linalg.solve(h_b, h_bm)
        e_star = b[nb:] - j_b @ np.linalg.solve(h_b, b[:nb])
        np.testing.assert_allclose(r.x[nb:], np.linalg.pinv(j_star) @ e_star, atol=1e-10)


def test_structured_solve_rejects_bad_shapes():
    with pytest.raises(ValueError, match="1 <= task rows <= arm columns"):
        structured_full_order_solve(np.eye(5), np.ones(5), 6)
    with pytest.raises(ValueError, match="n_body must be an integer >= 1"):
        structured_full_order_solve(np.eye(5), np.ones(5), 0)


def test_block_diagonal_solve():
    rng = np.random.default_rng(3)
    blocks = [_system(rng, 7), _system(rng, 7), _system(rng, 2)]
    r = block_diagonal_solve(blocks)
    np.testing.assert_allclose(r.x, np.concatenate([np.linalg.solve(a, b) for a, b in blocks]))
    assert (
        r.ops
        == block_diagonal_count([7, 7, 2])
        == 2 * gaussian_elimination_count(7) + (gaussian_elimination_count(2))
    )


# --- planar recursive kinematics and inverse dynamics ------------------------------------


def _pin_model(robot: PlanarRobotParams) -> tuple[pin.Model, list[int], list[list[int]]]:
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    body = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "body")
    model.appendBodyToJoint(
        body,
        pin.Inertia(robot.base_mass, np.zeros(3), robot.base_inertia * np.eye(3)),
        pin.SE3.Identity(),
    )
    frames, joints = [], []
    for i, arm in enumerate(robot.arms):
        parent, ids = body, []
        for k, link in enumerate(arm.links):
            placement = pin.SE3(np.eye(3), np.array([*link.joint_offset, 0.0]))
            j = model.addJoint(parent, pin.JointModelRZ(), placement, f"arm{i}_joint{k}")
            inertia = pin.Inertia(link.mass, np.array([*link.com, 0.0]), link.inertia * np.eye(3))
            model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
            ids.append(j)
            parent = j
        tip = pin.SE3(np.eye(3), np.array([*arm.endpoint, 0.0]))
        frame = pin.Frame(f"arm{i}_end", parent, 0, tip, pin.FrameType.OP_FRAME)
        frames.append(model.addFrame(frame))
        joints.append(ids)
    return model, frames, joints


def _check_against_pinocchio(robot: PlanarRobotParams, s: PlanarState, out: PlanarDynamics):
    model, frames, joints = _pin_model(robot)
    data = model.createData()
    x, y, th = s.body_pose
    c, sn = math.cos(th), math.sin(th)
    rot = np.array([[c, -sn], [sn, c]])
    v_local = rot.T @ np.array(s.body_velocity[:2])
    om = s.body_velocity[2]
    # Pinocchio's planar ddq is the derivative of the body-frame velocity components.
    a_local = rot.T @ np.array(s.body_acceleration[:2]) - om * np.array([-v_local[1], v_local[0]])
    q = np.zeros(model.nq)
    v = np.zeros(model.nv)
    a = np.zeros(model.nv)
    q[:4] = [x, y, c, sn]
    v[:3] = [*v_local, om]
    a[:3] = [*a_local, s.body_acceleration[2]]
    for ids, qa, qda, qdda in zip(joints, s.q, s.qd, s.qdd, strict=True):
        for j, qi, qdi, qddi in zip(ids, qa, qda, qdda, strict=True):
            q[model.joints[j].idx_q] = qi
            v[model.joints[j].idx_v] = qdi
            a[model.joints[j].idx_v] = qddi
    tau = pin.rnea(model, data, q, v, a)
    np.testing.assert_allclose(rot @ tau[:2], out.body_force, atol=1e-10)
    assert out.body_torque == pytest.approx(tau[2], abs=1e-10)
    for ids, taus in zip(joints, out.joint_torque, strict=True):
        np.testing.assert_allclose([tau[model.joints[j].idx_v] for j in ids], taus, atol=1e-10)
    pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    world = pin.LOCAL_WORLD_ALIGNED
    for i, f in enumerate(frames):
        pos = data.oMf[f].translation[:2]
        np.testing.assert_allclose(pos, out.endpoint_position[i], atol=1e-10)
        vel = pin.getFrameVelocity(model, data, f, world).linear[:2]
        np.testing.assert_allclose(vel, out.endpoint_velocity[i], atol=1e-10)
        acc = pin.getFrameClassicalAcceleration(model, data, f, world).linear[:2]
        np.testing.assert_allclose(acc, out.endpoint_acceleration[i], atol=1e-10)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), formulation=st.sampled_from(["inertial", "body"]))
def test_planar_dynamics_matches_pinocchio(seed, formulation):
    robot = paper_planar_robot()
    s = random_planar_state(robot, np.random.default_rng(seed))
    _check_against_pinocchio(robot, s, planar_dynamics(robot, s, formulation=formulation))


@pytest.mark.parametrize("formulation", ["inertial", "body"])
@pytest.mark.parametrize("constants", [True, False])
def test_counted_evaluation_computes_the_same_numbers(formulation, constants):
    robot = paper_planar_robot()
    s = random_planar_state(robot, np.random.default_rng(11))
    counted = count_planar_dynamics(
        robot, s, formulation=formulation, parameters_are_constants=constants
    )
    plain = planar_dynamics(robot, s, formulation=formulation)
    np.testing.assert_allclose(
        np.hstack(counted.values.joint_torque), np.hstack(plain.joint_torque), atol=1e-12
    )
    np.testing.assert_allclose(counted.values.body_force, plain.body_force, atol=1e-12)
    np.testing.assert_allclose(
        np.ravel(counted.values.endpoint_acceleration),
        np.ravel(plain.endpoint_acceleration),
        atol=1e-12,
    )
    _check_against_pinocchio(robot, s, counted.values)
    # With the body angular velocity a structural zero, it is the omega = 0 robot.
    zero = count_planar_dynamics(
        robot,
        s,
        formulation=formulation,
        body_angular_velocity=False,
        parameters_are_constants=constants,
    )
    s0 = PlanarState(
        s.body_pose, (*s.body_velocity[:2], 0.0), s.body_acceleration, s.q, s.qd, s.qdd
    )
    _check_against_pinocchio(robot, s0, zero.values)


@pytest.mark.parametrize("formulation", ["inertial", "body"])
def test_velocity_term_cost(formulation):
    robot = paper_planar_robot()
    cost = velocity_term_cost(robot, formulation=formulation)
    with_w = count_planar_dynamics(robot, formulation=formulation, body_angular_velocity=True)
    without = count_planar_dynamics(robot, formulation=formulation, body_angular_velocity=False)
    assert cost.delta == with_w.ops - without.ops
    assert cost.delta.total > 0
    assert min(cost.delta.mul, cost.delta.add_sub) > 0 and cost.delta.div == 0
    # Trigonometry does not depend on the body angular velocity: 5 angles, sin + cos.
    assert (with_w.sin, with_w.cos) == (without.sin, without.cos) == (5, 5)
    # Counts do not depend on the values, only on the algorithm.
    other = random_planar_state(robot, np.random.default_rng(99))
    assert count_planar_dynamics(robot, other, formulation=formulation).ops == with_w.ops


def test_velocity_term_cost_values_for_table1_robot():
    # Regression values of this module's algorithms (paper: 47 of 265, its own algorithm).
    inertial = velocity_term_cost()
    assert (inertial.with_velocity.ops.total, inertial.without_velocity.ops.total) == (228, 209)
    assert inertial.delta == OpCount(mul=9, div=0, add=4, sub=6)
    body = velocity_term_cost(formulation="body")
    assert (body.with_velocity.ops.total, body.without_velocity.ops.total) == (343, 273)
    assert body.delta.total == 70
    variable = velocity_term_cost(parameters_are_constants=False)
    assert variable.with_velocity.ops.total == 252  # zero offsets no longer skipped
    assert variable.delta == inertial.delta


def test_planar_dynamics_rejects_bad_input():
    robot = paper_planar_robot()
    s = random_planar_state(robot, np.random.default_rng(0))
    with pytest.raises(ValueError, match="valid formulations are: 'inertial', 'body'"):
        planar_dynamics(robot, s, formulation="spatial")
    short = PlanarState(s.body_pose, s.body_velocity, s.body_acceleration, s.q[:1], s.qd, s.qdd)
    with pytest.raises(ValueError, match=r"state.q has \(2,\) joints per arm"):
        planar_dynamics(robot, short)
    with pytest.raises(ValueError, match="base mass and inertia must be positive"):
        PlanarRobotParams(0.0, 1.0, robot.arms)
