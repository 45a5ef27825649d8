"""The body-motion report section: every number it publishes, computed independently.

The section measures ``|f_NL|`` with the forward-dynamics method
(:func:`~ffct.analysis.open_loop.open_loop_error`); here each of its points is
recomputed from the mass-matrix closed form
(:func:`~ffct.analysis.open_loop.closed_form_error`), and the heavy-body values of
the constant twist from the body's free drift seen through the arms, by hand.
"""

from __future__ import annotations

import csv

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.analysis.open_loop import closed_form_error
from ffct.controllers import SimplifiedController, VelocityNeglectingController
from ffct.report import body_motion
from ffct.report.context import ReportContext
from ffct.report.formatting import sci
from ffct.tasks import LWA, endpoint_tasks


@pytest.fixture(scope="module")
def points():
    return body_motion.study(3)


def closed_form(point):
    robot = ffct.load(point.robot)
    if point.body_factor != 1.0:
        robot = robot.with_scaled_masses(body=point.body_factor)
    tasks = endpoint_tasks(robot)
    ctrl = (VelocityNeglectingController(robot, tasks) if point.choice == "no-body-velocity"
            else SimplifiedController(robot, tasks, body_motion=point.choice))
    q = ffct.ready_configuration(robot)
    v = np.zeros(robot.nv)
    v[: robot.body_nv] = body_motion.body_twist(robot, point.sweep, point.x)
    return float(np.linalg.norm(closed_form_error(ctrl, robot, q, v).f_nl))


def test_every_point_equals_the_closed_form(points):
    assert len(points) == 2 * 2 * 2 * 3 * 4  # robots, factors, sweeps, abscissae, choices
    for p in points:
        assert p.f_nl == pytest.approx(closed_form(p), rel=1e-6, abs=1e-9), p


def test_body_twists_are_what_the_section_says():
    planar, bus = ffct.load("planar-two-arm"), ffct.load("spacecraft-dual-7dof")
    np.testing.assert_allclose(body_motion.body_twist(planar, "drift", 0.5), [0.5, 0.0, 0.3])
    np.testing.assert_allclose(body_motion.body_twist(planar, "tumble", 0.7), [0.0, 0.0, 0.7])
    twist = body_motion.body_twist(bus, "drift", 0.5)
    # the centre of mass (origin velocity + w x c) drifts at 0.5 m/s along x
    np.testing.assert_allclose(twist[:3] + np.cross(twist[3:], bus.body_com), [0.5, 0, 0],
                               atol=1e-15)
    twist = body_motion.body_twist(bus, "tumble", 1.0)
    np.testing.assert_allclose(twist[:3] + np.cross(twist[3:], bus.body_com), 0.0, atol=1e-15)
    assert np.linalg.norm(twist[3:]) == pytest.approx(1.0)
    # not a principal axis of the bus: its angular momentum is not along w
    ic = bus.body_inertia
    assert np.linalg.norm(np.cross(twist[3:], ic @ twist[3:])) > 1.0


def test_heavy_constant_twist_is_the_free_drift_through_the_arms(points):
    """By hand: (J_b - J_m M_mm^-1 M_mb) [w vy, -w vx, 0] for the planar robot x1e6."""
    robot = ffct.load("planar-two-arm").with_scaled_masses(body=1e6)
    q = ffct.ready_configuration(robot)
    m, d = robot.model, robot.model.createData()
    mass = pin.crba(m, d, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    jac = np.vstack([pin.computeFrameJacobian(m, d, q, robot.frame_id(t.frame), LWA)[[0, 1]]
                     for t in endpoint_tasks(robot)])
    k = jac[:, :3] - jac[:, 3:] @ np.linalg.solve(mass[3:, 3:], mass[3:, :3])
    for p in points:
        if (p.robot, p.body_factor, p.choice) != ("planar-two-arm", 1e6, "constant-twist"):
            continue
        vx, vy, w = body_motion.body_twist(robot, p.sweep, p.x)
        assert p.f_nl == pytest.approx(np.linalg.norm(k @ [w * vy, -w * vx, 0.0]), rel=1e-5,
                                       abs=1e-8)
        if p.sweep == "drift" and p.x > 0:  # w |v| = 0.3 x 0.5, seen through the arms
            assert p.f_nl > 0.1 * 0.3 * p.x
    heavy_exact = [p.f_nl for p in points if p.body_factor == 1e6 and (
        p.choice == "free-drift" or (p.robot == "planar-two-arm" and p.choice == "zero"))]
    assert max(heavy_exact) < 1e-6


def test_the_section_publishes_these_numbers(tmp_path, monkeypatch, points):
    monkeypatch.setattr(body_motion, "study", lambda n, progress=None: points)
    ctx = ReportContext(tmp_path, fast=True, log=lambda s: None)
    out = body_motion.build(ctx)
    with (tmp_path / "data" / "body_motion.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(points)
    for row, p in zip(rows, points, strict=True):
        assert (row["robot"], row["sweep"], row["choice"]) == (p.robot, p.sweep, p.choice)
        assert float(row["f_nl"]) == pytest.approx(p.f_nl, rel=1e-6)
    for p in points:  # the table: the largest drift and tumbling rate of each curve
        if p.x in (body_motion.MAX_DRIFT, body_motion.MAX_RATE):
            assert sci(p.f_nl) in out.markdown
    assert "Components of f_NL are zero if the robot body's angular velocity" in out.markdown
    pngs = [f for f in out.files if f.suffix == ".png"]
    assert len(pngs) == 4 and all(f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in pngs)
    verdict = ctx.claims[0].verdict  # the heavy body's f_NL falls at least as 1/mass
    assert verdict.word == "holds", verdict.reason
    assert "planar: holds" in verdict.reason and "bus: holds" in verdict.reason
