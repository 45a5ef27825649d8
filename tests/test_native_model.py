"""The compiled step uses exactly the model the Python side holds."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from roundoff import assert_paths_agree, inertial_scale

import ffct
from ffct import _native
from ffct.controllers import SimplifiedController
from ffct.tasks import endpoint_tasks

pytestmark = pytest.mark.skipif(not _native.available, reason=_native.reason)


def _variants() -> list[tuple[str, ffct.Robot]]:
    dual = ffct.load("spacecraft-dual-7dof")
    out = [(name, ffct.load(name)) for name in ffct.names()]
    out.append(("dual+payload", dual.with_payload(dual.arms[0].endpoint, mass=6.9)))
    out.append(("dual scaled", dual.with_scaled_masses(body=0.1)))
    return out


VARIANTS = _variants()


def _copy(robot: ffct.Robot) -> object:
    return _native.step_for(SimplifiedController(robot, endpoint_tasks(robot))).model_check


def _random_state(robot: ffct.Robot, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    q = pin.integrate(robot.model, ffct.ready_configuration(robot),
                      0.5 * rng.standard_normal(robot.nv))
    return q, rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)


@pytest.mark.parametrize(("label", "robot"), VARIANTS, ids=[v[0] for v in VARIANTS])
def test_same_inertias_and_placements(label: str, robot: ffct.Robot) -> None:
    model = robot.model
    expected = []
    for j in range(model.njoints):
        y, p = model.inertias[j], model.jointPlacements[j]
        expected += [y.mass, *y.lever, *y.inertia.ravel(), *p.rotation.ravel(),
                     *p.translation]
    copy = _copy(robot)
    assert (copy.nq, copy.nv) == (model.nq, model.nv)
    np.testing.assert_array_equal(copy.inertias_and_placements(), expected)


@pytest.mark.parametrize(("label", "robot"), VARIANTS, ids=[v[0] for v in VARIANTS])
def test_same_dynamics(label: str, robot: ffct.Robot) -> None:
    copy, data = _copy(robot), robot.model.createData()
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, v, a = _random_state(robot, rng)
        tau = pin.rnea(robot.model, data, q, v, a)
        # the same algorithms compiled twice (Pinocchio's bindings, the extension): no
        # solve, so round-off of the terms' size (x PATH_C), the inertia forces
        scale = inertial_scale(robot.model, q, v, a, tau)
        assert_paths_agree(copy.rnea(q, v, a), tau, 1.0, scale, "rnea")
        mass = pin.crba(robot.model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        assert_paths_agree(copy.crba(q), mass, 1.0, np.abs(mass).max(), "crba")


def test_payload_changes_the_copy() -> None:
    """A payload the Python model carries is in the copy (not a reload of the URDF)."""
    dual = ffct.load("spacecraft-dual-7dof")
    heavy = dual.with_payload(dual.arms[0].endpoint, mass=6.9)
    q, v, a = _random_state(dual, np.random.default_rng(3))
    assert np.abs(_copy(heavy).rnea(q, v, a) - _copy(dual).rnea(q, v, a)).max() > 1e-3


def test_not_a_model() -> None:
    spec = _native._ext.StepSpec()
    with pytest.raises(ValueError, match="expected a pinocchio.Model"):
        _native._ext.Step(object(), spec)
