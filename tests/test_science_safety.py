"""The safety campaign: T over mass ratio and reach, first order, rule of thumb, Dask."""

from __future__ import annotations

import numpy as np
import pytest

from ffct.analysis.open_loop import open_loop_error
from ffct.analysis.safety import (
    SafetyCampaign,
    first_order_deviation,
    fit_rule_of_thumb,
    linear_deviation,
    safety_campaign,
)
from ffct.analysis.scaling import arm_to_body_ratio, scale_arms
from ffct.catalog import load, ready_configuration
from ffct.controllers import SimplifiedController
from ffct.errors import AnalysisError
from ffct.simulation.scenarios import compare_model_errors
from ffct.simulation.scenarios.endpoint import endpoint_tasks


def test_linear_deviation_ignores_angular_rows():
    t = np.array([[1.01, 0.002, 5.0], [0.003, 0.99, 0.0], [7.0, 0.0, 1.5]])
    assert linear_deviation(t, ("tip.x", "tip.y", "tip.rz")) == pytest.approx(0.01)


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-7dof"])
def test_first_order_is_exact_in_the_light_arm_limit(name):
    errors = []
    for ratio in (1e-3, 1e-4):
        robot = scale_arms(load(name), ratio)
        q = ready_configuration(robot)
        ctrl = SimplifiedController(robot, endpoint_tasks(robot))
        err = open_loop_error(ctrl, None, q, np.zeros(robot.nv))
        exact = linear_deviation(err.T, err.labels)
        errors.append(abs(first_order_deviation(ctrl, q) / exact - 1.0))
    assert errors[0] < 0.02
    assert errors[1] < errors[0] / 5  # the error of the first order falls with the ratio


def _synthetic(c: float, b: float) -> SafetyCampaign:
    ratios, reaches = np.logspace(-3, -1, 5), np.array([0.5, 1.0, 2.0])
    dev = c * ratios[None, :] * reaches[:, None] ** b
    return SafetyCampaign(("r",), ratios, reaches, {"r": np.stack([dev, dev], -1)}, (),
                          np.array([]), np.array([]), {}, 1.0)


def test_rule_of_thumb_recovers_a_known_law():
    rule = fit_rule_of_thumb(_synthetic(0.3, 0.5), "r")
    assert rule.c == pytest.approx(0.3) and rule.b == pytest.approx(0.5)
    assert rule.max_factor == pytest.approx(1.0) and rule.points == 15
    assert rule.safe_ratio(1.0) == pytest.approx(0.01 / 0.3)
    assert rule.safe_ratio(4.0) == pytest.approx(0.01 / (0.3 * 2.0))
    with pytest.raises(AnalysisError, match="only 0 points with max \\|T - I\\| <= 0.05"):
        fit_rule_of_thumb(_synthetic(100.0, 0.5), "r")


def test_closed_loop_point_at_the_nominal_masses_is_the_scenarios_comparison():
    """At the robot's own mass ratio and reach, the campaign's runs are the scenario's."""
    robot = load("planar-two-arm")
    camp = safety_campaign(["planar-two-arm"], [0.1], [1.0], closed_robots=["planar-two-arm"],
                           closed_ratios=[arm_to_body_ratio(robot)], closed_reaches=[1.0],
                           duration=3.0)
    cmp = compare_model_errors("endpoint", "planar-two-arm", 3.0)
    c = camp.closed_loop["planar-two-arm"][0, 0]
    np.testing.assert_allclose(c[3:], [cmp.simplification_effect, cmp.mass_error_effect],
                               rtol=1e-9)
    assert camp.effect_ratio("planar-two-arm")[0, 0] == pytest.approx(
        cmp.simplification_effect / cmp.mass_error_effect, rel=1e-9)


def test_a_small_campaign_on_a_local_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    grid = (["planar-two-arm", "spacecraft-7dof"], [1e-3, 0.03, 1.0], [0.5, 2.0])
    serial = safety_campaign(*grid, chunk_size=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        done = []
        on_dask = safety_campaign(*grid, chunk_size=2, executor=client,
                                  progress=lambda d, t: done.append((d, t)))
    for r in grid[0]:
        np.testing.assert_allclose(on_dask.open_loop[r], serial.open_loop[r], rtol=1e-12)
    assert done[-1] == (6, 6) and on_dask.points == 12
    o, c = on_dask.to_csv(tmp_path / "open.csv", tmp_path / "closed.csv")
    assert len(o.read_text().splitlines()) == 13
    # T grows with the arms' mass and with their reach
    dev = serial.deviation("spacecraft-7dof")
    assert np.all(np.diff(dev, axis=1) > 0) and np.all(dev[1] > dev[0])


def test_closed_loop_crossing_by_hand():
    from ffct.report.safety import _crossing

    # effect 0.5 at dev 1e-3, 2 at dev 4e-3: log-linear crossing of 1 at dev 2e-3
    assert _crossing(np.array([1e-3, 4e-3]), np.array([0.5, 2.0])) == pytest.approx(2e-3)
    assert np.isnan(_crossing(np.array([1e-3, 4e-3]), np.array([0.5, 0.9])))
