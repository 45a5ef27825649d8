"""Batched control steps: compute_many gives the one-by-one calls' numbers, bit for bit."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct import _native
from ffct.errors import ConfigurationError
from ffct.simulation.imperfections import Imperfections
from ffct.simulation.scenarios import scenario
from ffct.simulation.scenarios.paper import paper_pd

pytestmark = pytest.mark.filterwarnings("ignore::ffct.FfctWarning")

CASES = [("endpoint", "spacecraft-dual-7dof", "simplified"),
         ("endpoint", "spacecraft-dual-7dof", "full"),
         ("endpoint", "planar-two-arm", "full-structured"),
         ("endpoint", "planar-two-arm", "known-body-accel"),
         ("cooperative", "planar-two-arm", "full"),
         ("cooperative", "spacecraft-dual-7dof", "simplified")]


def states(controller, q0, n, seed=0):
    rng = np.random.default_rng(seed)
    qs = np.array([pin.integrate(controller.model, q0, 0.05 * rng.standard_normal(controller.nv))
                   for _ in range(n)])
    return qs, 0.1 * rng.standard_normal((n, controller.nv)), \
        rng.standard_normal((n, controller.task_dim))


def one_by_one(controller, qs, vs, a, **inputs):
    out = []
    for i in range(len(qs)):
        r = controller.compute(qs[i], vs[i], a[i], **{k: x[i] for k, x in inputs.items()})
        out.append((r, controller.last_condition))
    return out


@pytest.mark.parametrize("name,robot,controller", CASES)
def test_compute_many_is_the_one_by_one_calls(name, robot, controller):
    setup = scenario(name).build(robot, controller, Imperfections(), paper_pd())
    c = setup.controller
    qs, vs, a = states(c, setup.q0, 60)
    ref = one_by_one(c, qs, vs, a)
    for threads in (1, 2, 3):
        batch = c.compute_many(qs, vs, a, threads=threads)
        assert isinstance(batch, ffct.controllers.ControlBatch)  # the name, loaded on first use
        assert len(batch) == 60
        assert np.array_equal(batch.generalized_force, np.stack([r.generalized_force
                                                                 for r, _ in ref]))
        assert np.array_equal(batch.qdd, np.stack([r.qdd for r, _ in ref]))
        assert np.array_equal(batch.tau, np.stack([r.tau for r, _ in ref]))
        assert np.array_equal(batch.condition, [cond for _, cond in ref])
        if ref[0][0].arm_inertia_ratio is None:
            assert batch.arm_inertia_ratio is None
        else:
            assert np.array_equal(batch.arm_inertia_ratio, [r.arm_inertia_ratio for r, _ in ref])
        if hasattr(ref[0][0], "grasp_wrenches"):
            assert np.array_equal(batch.grasp_wrenches, np.stack([r.grasp_wrenches
                                                                  for r, _ in ref]))
            assert np.array_equal(batch.squeeze, [r.squeeze for r, _ in ref])


def test_extra_inputs_one_row_per_state():
    setup = scenario("endpoint").build("planar-two-arm", "known-body-accel", Imperfections(),
                                       paper_pd())
    c = setup.controller
    qs, vs, a = states(c, setup.q0, 20)
    accel = np.random.default_rng(1).standard_normal((20, c.nb))
    ref = one_by_one(c, qs, vs, a, body_accel=accel)
    batch = c.compute_many(qs, vs, a, body_accel=accel)
    assert np.array_equal(batch.generalized_force, np.stack([r.generalized_force for r, _ in ref]))
    with pytest.raises(ConfigurationError, match=r"body_accel: expected one row per state"):
        c.compute_many(qs, vs, a, body_accel=accel[:3])


def test_the_python_backend_gives_the_same_rows():
    setup = scenario("endpoint").build("planar-two-arm", "simplified", Imperfections(),
                                       paper_pd())
    native = setup.controller
    python = ffct.make_controller("simplified", native.robot, [t.task for t in native.tasks],
                                  backend="python")
    qs, vs, a = states(native, setup.q0, 10)
    b_py, b_nat = python.compute_many(qs, vs, a), native.compute_many(qs, vs, a)
    assert np.allclose(b_py.generalized_force, b_nat.generalized_force, rtol=1e-12, atol=1e-12)
    assert np.array_equal(b_py.generalized_force,
                          np.stack([r.generalized_force for r, _ in one_by_one(python, qs, vs, a)]))


def test_a_refused_state_raises_the_one_by_one_error():
    """Straight arms are singular for the simplified controller: the call's own error."""
    setup = scenario("endpoint").build("planar-two-arm", "simplified", Imperfections(),
                                       paper_pd())
    c = setup.controller
    qs, vs, a = states(c, setup.q0, 5)
    qs[3] = [0, 0, 1, 0, 0, 0, 0, 0]
    with pytest.raises(ffct.SingularConfigurationError) as batch:
        c.compute_many(qs, vs, a)
    with pytest.raises(ffct.SingularConfigurationError) as single:
        c.compute(qs[3], vs[3], a[3])
    assert str(batch.value) == str(single.value)
    qs[3, 2] = 2.0  # a (cos, sin) pair of norm 2
    with pytest.raises(ConfigurationError, match="unit"):
        c.compute_many(qs, vs, a)


def test_shapes_and_threads_are_checked():
    setup = scenario("endpoint").build("planar-two-arm", "full", Imperfections(), paper_pd())
    c = setup.controller
    qs, vs, a = states(c, setup.q0, 4)
    with pytest.raises(ConfigurationError, match=r"v: expected shape \(4, 7\), got \(3, 7\)"):
        c.compute_many(qs, vs[:3], a)
    with pytest.raises(ConfigurationError, match=r"q: expected shape \(N, 8\)"):
        c.compute_many(qs[0], vs, a)
    with pytest.raises(ConfigurationError, match="threads: must be an integer >= 1, got 0"):
        c.compute_many(qs, vs, a, threads=0)
    empty = c.compute_many(qs[:0], vs[:0], a[:0])
    assert len(empty) == 0 and empty.tau.shape == (0, c.nv - c.nb)


@pytest.mark.skipif(not _native.available, reason="no compiled step")
def test_a_pickled_controller_batches_too():
    import pickle

    setup = scenario("endpoint").build("spacecraft-dual-7dof", "simplified", Imperfections(),
                                       paper_pd())
    c = setup.controller
    qs, vs, a = states(c, setup.q0, 8)
    before = c.compute_many(qs, vs, a, threads=2)
    copy = pickle.loads(pickle.dumps(c))
    assert copy.backend == "native"
    assert np.array_equal(copy.compute_many(qs, vs, a, threads=2).generalized_force,
                          before.generalized_force)
