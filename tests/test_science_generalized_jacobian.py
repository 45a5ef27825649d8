"""The generalized-Jacobian controller: the full-order controller by another route."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ffct.analysis.experiments import named_controller, run_endpoint, trajectory_deviation
from ffct.analysis.generalized_jacobian import GeneralizedJacobianController
from ffct.bench.baselines.generalized_jacobian import GeneralizedJacobianBaseline
from ffct.catalog import load, ready_configuration
from ffct.controllers import FullOrderController
from ffct.errors import BaseKindError, TaskError
from ffct.simulation.scenarios.endpoint import endpoint_tasks
from ffct.tasks import EndpointTask


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_torques_equal_the_full_order_and_the_benchmark_baseline(name):
    robot = load(name)
    tasks = endpoint_tasks(robot)  # pose tasks on 7-DoF arms: redundant
    ours = GeneralizedJacobianController(robot, tasks)
    full = FullOrderController(robot, tasks)
    bench = GeneralizedJacobianBaseline(robot, tasks)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = pin.integrate(robot.model, ready_configuration(robot),
                          0.2 * rng.standard_normal(robot.nv))
        v = 0.5 * rng.standard_normal(robot.nv)
        a = rng.standard_normal(full.task_dim)
        res = ours.compute(q, v, a)
        np.testing.assert_allclose(res.tau, full.compute(q, v, a).tau, atol=1e-9)
        np.testing.assert_allclose(res.tau, bench.compute(q, v, a).tau, atol=1e-9)
        np.testing.assert_allclose(res.body_wrench_residual, 0.0, atol=1e-9)  # no thrust


def test_it_tracks_as_the_full_order_controller():
    a = run_endpoint("planar-two-arm", named_controller("full"), duration=2.5)
    b = run_endpoint("planar-two-arm", GeneralizedJacobianController, duration=2.5)
    assert trajectory_deviation(a, b) < 1e-12
    assert a.max_error() > 1e-6


def test_bad_robots_and_tasks():
    fixed = load("planar-two-arm")
    from ffct.analysis.fixed_base_limit import fixed_base_twin

    twin = fixed_base_twin(fixed, ready_configuration(fixed))
    with pytest.raises(BaseKindError, match="the generalized-Jacobian controller needs a "
                                            "free-floating base"):
        GeneralizedJacobianController(twin, [EndpointTask("left_tip", "xy")])
    with pytest.raises(TaskError, match="generalized Jacobian: 6 task rows for 4 joint columns"):
        GeneralizedJacobianController(fixed, [EndpointTask("left_tip", "xytheta"),
                                              EndpointTask("right_tip", "xytheta")])
