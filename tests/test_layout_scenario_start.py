"""The endpoint scenario from a start configuration of the caller's choosing (``q0``)."""

from __future__ import annotations

import numpy as np
import pytest

from ffct import catalog
from ffct.errors import ConfigurationError, FfctError, SingularConfigurationError
from ffct.feedback import HoldPoint
from ffct.simulation.scenarios import SCENARIOS, compare_model_errors, run_scenario

PLANAR = catalog.load("planar-two-arm")
#: body moved and turned by 0.3 rad, both arms bent away from the ready configuration
Q0 = np.array([0.05, -0.02, np.cos(0.3), np.sin(0.3), 0.7, -1.5, -0.7, 1.2])


def test_endpoint_starts_at_q0_with_its_references_placed_from_there():
    res = run_scenario("endpoint", "planar-two-arm", "full", 0.5, q0=Q0)
    np.testing.assert_array_equal(res.setup.q0, Q0)
    np.testing.assert_array_equal(res.log.q[0], Q0)
    assert res.log.meta["q0"] == Q0.tolist()
    tips = PLANAR.endpoint_positions(Q0)
    held, circle = (m.reference for m in res.setup.monitors)
    assert isinstance(held, HoldPoint)
    np.testing.assert_allclose(held(0.3).position, tips["left"], atol=1e-12)
    np.testing.assert_allclose(circle.center, tips["right"] - [0.10, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(res.log.reference_position[0, 1], tips["right"], atol=1e-12)
    # not the ready configuration's circle
    ready_tip = PLANAR.endpoint_positions(catalog.ready_configuration(PLANAR))["right"]
    assert np.linalg.norm(tips["right"] - ready_tip) > 0.05
    assert res.metrics.worst() < 1e-3  # tracked from there [m]


def test_default_start_is_the_ready_configuration_and_q0_is_copied():
    ready = catalog.ready_configuration(PLANAR)
    res = run_scenario("endpoint", "planar-two-arm", "simplified", 0.1)
    np.testing.assert_array_equal(res.log.q[0], ready)
    q0 = Q0.copy()
    res = run_scenario("endpoint", "planar-two-arm", "simplified", 0.1, q0=q0)
    q0[0] = 9.0  # the caller's array changed after the build does not move the run
    assert res.setup.q0[0] == Q0[0]


def test_3d_start_rotated_body():
    robot = catalog.load("spacecraft-7dof")
    q0 = catalog.ready_configuration(robot).copy()
    half = 0.2
    q0[3:7] = [0.0, 0.0, np.sin(half), np.cos(half)]  # body turned 0.4 rad about z
    res = run_scenario("endpoint", "spacecraft-7dof", "full", 0.3, q0=q0)
    np.testing.assert_allclose(res.log.q[0], q0)
    tip = robot.endpoint_positions(q0)["arm"]
    np.testing.assert_allclose(res.log.reference_position[0, 0], tip, atol=1e-12)
    assert res.metrics.worst() < 1e-3


def test_model_error_comparison_starts_every_run_at_q0():
    claim = compare_model_errors("endpoint", "planar-two-arm", 0.2, q0=Q0)
    for run in claim.runs.values():
        np.testing.assert_array_equal(run.log.q[0], Q0)


@pytest.mark.parametrize(("q0", "message"), [
    (np.zeros(3), "q0: expected shape (8,), got (3,)"),
    (np.r_[Q0[:2], 1.0, 1.0, Q0[4:]], "q0: the body orientation (cos, sin) q[2:4] must "
     "have unit norm (tolerance 1e-06), got norm 1.41421 from (1, 1); normalize it"),
    (np.r_[Q0[:7], np.nan], "q0: entries [7] are NaN or infinite"),
])
def test_bad_q0_is_a_configuration_error(q0, message):
    with pytest.raises(ConfigurationError) as info:
        run_scenario("endpoint", "planar-two-arm", "full", 0.1, q0=q0)
    assert str(info.value).startswith(message)
    assert "\n" not in str(info.value)


def test_the_cooperative_scenario_refuses_q0():
    assert SCENARIOS["cooperative"].fixed_start == "grasp configuration"
    assert SCENARIOS["endpoint"].fixed_start is None
    with pytest.raises(ConfigurationError, match=r"^q0: the cooperative scenario starts at "
                       r"its grasp configuration; q0 applies to the endpoint scenario$"):
        run_scenario("cooperative", "planar-two-arm", "full", 0.1, q0=Q0)
    with pytest.raises(ConfigurationError, match="starts at its grasp"):  # built directly
        SCENARIOS["cooperative"].build("planar-two-arm", "full", None, None, None, Q0)


def test_singular_start_raises_the_controllers_error():
    straight = np.r_[Q0[:4], 0.0, 0.0, 0.0, 0.0]
    with pytest.raises(SingularConfigurationError) as info:
        run_scenario("endpoint", "planar-two-arm", "simplified", 0.1, q0=straight)
    assert isinstance(info.value, FfctError)
    assert "simplified controller: arm Jacobian is singular" in str(info.value)
