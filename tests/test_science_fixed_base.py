"""Eqs. (1)-(5): the fixed-base twin and the free-floating controllers' heavy-body limit."""

from __future__ import annotations

import numpy as np
import pytest

from ffct.analysis.fixed_base_limit import fixed_base_limit, fixed_base_twin
from ffct.analysis.paper import paper_case
from ffct.errors import BaseKindError

A = np.array([0.1, -0.05, 0.2, 0.1])


@pytest.fixture(scope="module")
def case():
    c = paper_case()
    return c.setup.robot, c.setup.q, list(c.setup.tasks)


def test_twin_is_the_arm_bolted_where_the_body_stands(case):
    robot, q, _ = case
    twin = fixed_base_twin(robot, q)
    assert twin.base == "fixed" and twin.nq == 4 and twin.nv == 4
    ours, theirs = twin.endpoint_positions(q[4:]), robot.endpoint_positions(q)
    for arm in ("left", "right"):
        np.testing.assert_allclose(ours[arm], theirs[arm], atol=1e-14)
    assert twin.total_mass == pytest.approx(robot.total_mass - robot.body_mass)
    with pytest.raises(BaseKindError, match="fixed_base_twin needs a free-floating robot"):
        fixed_base_twin(twin, q[4:])


def test_simplified_equals_fixed_base_with_the_body_at_rest(case):
    robot, q, tasks = case
    v = np.zeros(robot.nv)
    v[3:] = [0.3, -0.2, 0.4, 0.1]  # arms moving, body at rest
    limit = fixed_base_limit(robot, tasks, q, v, A, factors=(1.0, 1e3))
    assert limit.simplified_torque.max() < 1e-12
    assert limit.fixed_t < 1e-12
    turning = np.zeros(robot.nv)
    turning[2] = 0.3
    spun = fixed_base_limit(robot, tasks, q, turning, A, factors=(1.0, 1e6))
    # the body-velocity terms: the same at every body mass
    assert spun.simplified_torque[0] > 0.01
    assert spun.simplified_torque[1] == pytest.approx(spun.simplified_torque[0], rel=1e-9)


def test_full_order_tends_to_fixed_base_as_one_over_k(case):
    robot, q, tasks = case
    limit = fixed_base_limit(robot, tasks, q, np.zeros(robot.nv), A,
                             factors=tuple(10.0 ** k for k in range(2, 7)))
    # one decade of body mass, one decade less difference
    np.testing.assert_allclose(limit.full_torque[:-1] / limit.full_torque[1:], 10.0, rtol=1e-3)
    np.testing.assert_allclose(limit.simplified_t[:-1] / limit.simplified_t[1:], 10.0, rtol=1e-3)
    assert limit.slope("full_torque") == pytest.approx(-1.0, abs=1e-3)
    assert limit.full_t.max() < 1e-12
