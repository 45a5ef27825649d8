"""The heavy-body limit, where the paper's argument lives: a body up to 1e12 x heavier.

A joint is judged by the mass it carries (:func:`ffct.robot.inertia.massless_joints`),
so every catalog robot stays valid with its body's mass and inertia scaled by 1e12;
there the simplified controller's open-loop ``T`` tends to the identity (``max |T - I|``
shrinks as ``1/k``: measured 3.25e-3 at ``k = 1``, then 3.57e-6, 3.57e-9, 3.57e-12 and
3.57e-15 at ``k = 1e3 .. 1e12`` on the planar robot), and the full-order controller
still realizes the desired endpoint acceleration on the free-floating plant
(``pin.aba``, no body force).
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.analysis.open_loop import closed_form_error, open_loop_error
from ffct.catalog import names
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.spacecraft import family_name
from ffct.tasks import LWA, endpoint_tasks

EPS = np.finfo(float).eps
#: Catalog robots and the three-arm member of the spacecraft family.
ROBOTS = [*names(), family_name(3)]
HEAVY = 1e12


def load(name: str) -> ffct.Robot:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ffct.FfctWarning)  # e.g. baxter's vendor repairs
        return ffct.load(name)


def kind(robot: ffct.Robot) -> str:
    return "xy" if robot.base == "planar" else "pose"


def deviation(robot: ffct.Robot, factor: float, q: np.ndarray) -> float:
    """``max |T - I|`` of the simplified controller at rest, the body ``factor`` x heavier."""
    heavy = robot.with_scaled_masses(body=factor)
    ctrl = SimplifiedController(heavy, endpoint_tasks(heavy))
    fd = open_loop_error(ctrl, None, q, np.zeros(heavy.nv))  # column by column on pin.aba
    cf = closed_form_error(ctrl, None, q, np.zeros(heavy.nv))  # J* S^-1 M_mm J_m^-1
    cond = ctrl.solve(ctrl.equation(q, np.zeros(heavy.nv), np.zeros(ctrl.task_dim))).cond
    np.testing.assert_allclose(fd.T, cf.T, rtol=0, atol=100 * EPS * cond)
    return cf.max_deviation


@pytest.mark.parametrize("name", ROBOTS)
def test_a_body_1e12_heavier_is_a_valid_robot_and_t_tends_to_the_identity(name):
    robot = load(name)
    q = ffct.ready_configuration(robot)
    dev = {k: deviation(robot, k, q) for k in (1.0, 1e3, 1e6, HEAVY)}
    assert 1e-4 < dev[1.0] < 0.1  # the paper's effect at nominal mass (0.3-3.5 % here)
    # T - I is the body's reaction: it falls as 1/k once the body dominates ...
    assert dev[1e6] == pytest.approx(dev[1e3] / 1e3, rel=1e-2)
    # ... and at 1e12 it is below its nominal value and, at 1e-14 .. 1e-13, round-off
    assert dev[HEAVY] < min(dev[1.0], 1e-6)
    assert dev[HEAVY] < 1e-3 * dev[1e6]


@pytest.mark.parametrize("name", ROBOTS)
def test_the_full_order_controller_is_exact_with_a_body_1e12_heavier(name):
    """Desired endpoint accelerations realized on pin.aba to round-off x conditioning."""
    heavy = load(name).with_scaled_masses(body=HEAVY)
    ctrl = FullOrderController(heavy, endpoint_tasks(heavy, kind(heavy)))
    model, data = heavy.model, heavy.model.createData()
    rng = np.random.default_rng(12)
    for _ in range(3):
        q = pin.integrate(model, ffct.ready_configuration(heavy),
                          0.3 * rng.standard_normal(heavy.nv))
        v = 0.5 * rng.standard_normal(heavy.nv)
        a_des = rng.standard_normal(ctrl.task_dim)
        res = ctrl.compute(q, v, a_des)
        cond = ctrl.solve(ctrl.equation(q, v, a_des)).cond
        assert cond < 1e5  # scale-free: the nominal robot's conditioning
        tau = np.r_[np.zeros(heavy.body_nv), res.tau]  # no body force
        qdd = pin.aba(model, data, q, v, tau)
        pin.forwardKinematics(model, data, q, v, qdd)
        pin.updateFramePlacements(model, data)
        actual = []
        for task in ctrl.tasks:  # classical (linear) and angular, world axes at the frame
            accel = pin.getFrameClassicalAcceleration(model, data, task.frame_id, LWA)
            actual.append(accel.vector[list(task.rows)])
        err = np.abs(np.concatenate(actual) - a_des).max()
        scale = max(1.0, np.abs(a_des).max(), np.abs(v).max() ** 2)
        assert err <= 100 * EPS * cond * scale, (err, cond)
