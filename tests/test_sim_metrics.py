"""Metrics against hand-computed values, and every imperfection against its definition."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.controllers.base import ControlResult
from ffct.simulation import FreeFloatingPlant
from ffct.simulation.imperfections import Imperfections, JointDisturbance, Sensor
from ffct.simulation.log import SimulationLog
from ffct.simulation.metrics import compute_metrics
from ffct.simulation.scenarios import run_scenario
from ffct.simulation.simulator import SimulationSettings, Simulator


def synthetic_log(err_x, err_y, angles, momentum, energy, work, tau, tau_commanded=None):
    """A log with one monitor: position errors in x and y, an orientation error about z."""
    n = len(err_x)
    t = np.arange(n, dtype=float)
    ref = np.tile([0.3, -0.2, 0.0], (n, 1))
    pos = ref + np.c_[err_x, err_y, np.zeros(n)]
    ref_rot = np.tile([0.0, 0.0, 0.4], (n, 1))
    rot = np.array([pin.log3(pin.exp3(np.array([0.0, 0.0, a])) @ pin.exp3(r))
                    for a, r in zip(angles, ref_rot, strict=True)])
    tau = np.asarray(tau, dtype=float)
    return SimulationLog(
        t=t, q=np.zeros((n, 4)), v=np.zeros((n, 3)), tau=tau, position=pos[:, None],
        rotation=rot[:, None], reference_position=ref[:, None],
        reference_rotation=ref_rot[:, None], body_position=np.zeros((n, 3)),
        body_rotation=np.zeros((n, 3)), momentum=np.asarray(momentum, dtype=float),
        energy=np.asarray(energy, dtype=float), work=np.asarray(work, dtype=float),
        labels=("tip",), tau_commanded=None if tau_commanded is None else
        np.asarray(tau_commanded, dtype=float))


@pytest.fixture
def log():
    momentum = np.zeros((5, 6))
    momentum[:, 0] = [1.0, 1.0, 1.5, 0.8, 1.0]    # linear x: drifts by +0.5, -0.2
    momentum[:, 5] = [2.0, 2.0, 2.0, 2.0, 1.7]    # angular z: drifts by -0.3
    return synthetic_log(
        err_x=[9.0, -9.0, 1.0, 3.0, -2.0],        # before t = 2: not part of the window
        err_y=[7.0, 0.0, -4.0, -1.0, -2.0],
        angles=[0.9, 0.9, 0.1, 0.3, 0.2],
        momentum=momentum, energy=[0.0, 2.0, 5.0, 4.0, 3.0], work=[0.0, 2.0, 5.0, 6.0, 7.5],
        tau=[[1.0, -2.0], [1.0, -2.0], [0.5, -2.0], [0.5, 0.3], [0.2, 0.1]],
        tau_commanded=[[1.0, -2.0], [1.0, -3.0], [0.7, -2.5], [0.5, 0.3], [0.2, 0.1]])


def test_tracking_metrics_by_hand_after_the_settle_time(log):
    m = compute_metrics(log, settle=2.0, wall_time=2.0)
    x, y = m.position["tip"]["x"], m.position["tip"]["y"]
    assert set(m.position["tip"]) == {"x", "y"}  # z never moves: no z metrics
    # window t >= 2: x = (1, 3, -2), y = (-4, -1, -2)
    assert x.rms == pytest.approx(math.sqrt((1 + 9 + 4) / 3), rel=1e-12)
    assert x.max == pytest.approx(3.0)
    assert x.peak_to_peak == pytest.approx(5.0)  # max - min, not max |e|
    assert y.rms == pytest.approx(math.sqrt((16 + 1 + 4) / 3), rel=1e-12)
    assert y.max == pytest.approx(4.0)
    assert y.peak_to_peak == pytest.approx(3.0)
    theta = m.orientation["tip"]  # angles 0.1, 0.3, 0.2
    assert theta.rms == pytest.approx(math.sqrt((0.01 + 0.09 + 0.04) / 3), rel=1e-9)
    assert theta.max == pytest.approx(0.3, rel=1e-9)
    assert theta.peak_to_peak == pytest.approx(0.2, rel=1e-9)
    assert m.worst() == pytest.approx(4.0) and m.settle == 2.0
    # the whole run when settle is 0: the early 9's count
    assert compute_metrics(log, 0.0, 1.0).position["tip"]["x"].peak_to_peak == pytest.approx(18)


def test_run_metrics_by_hand(log):
    m = compute_metrics(log, settle=2.0, wall_time=2.0)
    assert m.momentum_drift == pytest.approx((0.5, 0.3))  # over the whole run
    assert m.momentum_scale == pytest.approx((1.5, 2.0))
    assert m.max_kinetic_energy == pytest.approx(5.0)
    assert m.work == pytest.approx(7.5)
    assert m.wall_time == 2.0 and m.real_time_factor == pytest.approx(4.0 / 2.0)
    assert m.saturation == pytest.approx((1 / 5, 2 / 5))  # samples with applied != commanded
    old = synthetic_log([0.0] * 3, [0.0] * 3, [0.0] * 3, np.zeros((3, 6)), [0.0] * 3,
                        [0.0] * 3, np.zeros((3, 2)))  # a log without commanded torques
    assert compute_metrics(old, 0.0, 1.0).saturation == ()
    with pytest.raises(ffct.ConfigurationError, match=r"settle: no samples after 9\.0 s \(run ends "
                       r"at 4 s\)"):
        compute_metrics(log, 9.0, 1.0)


def test_commanded_torques_survive_the_files(tmp_path, log):
    back = SimulationLog.load_npz(log.save_npz(tmp_path / "log.npz"))
    np.testing.assert_array_equal(back.tau_commanded, log.tau_commanded)
    header = log.save_csv(tmp_path / "log.csv").read_text().splitlines()[0]
    assert header.endswith("tau0 [N m],tau1 [N m],tau_commanded0 [N m],tau_commanded1 [N m]")


@pytest.mark.parametrize("robot", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_actuator_work_is_the_change_of_kinetic_energy(robot):
    """No springs, no gravity: the held torques' work is all the energy the robot gains."""
    res = run_scenario("endpoint", robot, "full", 3.0)
    log = res.log
    assert log.work[-1] > 1e-3  # the arms really were driven
    np.testing.assert_allclose(log.energy - log.energy[0], log.work, rtol=0,
                               atol=1e-9 * log.work.max())
    assert res.metrics.work == log.work[-1]


# ---------------------------------------------------------------- imperfections one by one


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof", "spacecraft-7dof"])
def test_mass_error_scales_every_link_the_body_included(name):
    truth = ffct.load(name)
    model = Imperfections(mass_error=0.01).controller_robot(truth)
    assert model.body_mass == pytest.approx(1.01 * truth.body_mass, rel=1e-12)
    for j in range(1, truth.model.njoints):
        a, b = truth.model.inertias[j], model.model.inertias[j]
        assert b.mass == pytest.approx(1.01 * a.mass, rel=1e-12), truth.model.names[j]
        np.testing.assert_allclose(b.inertia, 1.01 * a.inertia, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(b.lever, a.lever, atol=1e-15)  # centres of mass kept
    assert Imperfections().controller_robot(truth) is truth


def test_joint_springs_and_friction_follow_their_definitions(planar):
    q0 = ffct.ready_configuration(planar)
    q = q0.copy()
    q[4:8] += [0.1, -0.2, 0.0, 0.05]  # the four joints (planar body: q[:4])
    v = np.zeros(7)
    v[3:] = [2.0, -3.0, 0.004, 0.0]
    spring = JointDisturbance(planar, Imperfections(spring=2.0), q0)
    np.testing.assert_allclose(spring.torque(q, v), [-0.2, 0.4, 0.0, -0.1], atol=1e-12)
    assert spring.potential(q) == pytest.approx(0.5 * 2.0 * (0.01 + 0.04 + 0.0025))
    viscous = JointDisturbance(planar, Imperfections(viscous=0.5), q0)
    np.testing.assert_allclose(viscous.torque(q, v), [-1.0, 1.5, -0.002, 0.0], atol=1e-12)
    coulomb = JointDisturbance(planar, Imperfections(coulomb=0.3), q0)
    tau = coulomb.torque(q, v)
    # opposes the velocity, full size above ~0.01 rad/s, smoothed (tanh) below it
    np.testing.assert_allclose(tau, -0.3 * np.tanh(v[3:] / 0.01), atol=1e-15)
    assert tau[0] == pytest.approx(-0.3) and tau[1] == pytest.approx(0.3)
    assert -0.3 < tau[2] < 0 and tau[3] == 0.0
    both = JointDisturbance(planar, Imperfections(spring=2.0, viscous=0.5, coulomb=0.3), q0,
                            passive=np.array([4]))  # v index 4 (left elbow) unsprung
    expected = spring.torque(q, v) + viscous.torque(q, v) + tau
    expected[1] = 0.0
    np.testing.assert_allclose(both.torque(q, v), expected, atol=1e-12)


@pytest.mark.parametrize(("robot", "steps"), [("planar-two-arm", (0.004, 0.010)),
                                              ("spacecraft-dual-7dof", (0.001, 0.002, 0.003))])
def test_quantization_steps_per_axis(robot, steps):
    r = ffct.load(robot)
    sensor = Sensor(r, Imperfections(quantization=steps, seed=7))
    q0 = ffct.ready_configuration(r)
    v = np.ones(r.nv)
    off = sensor.grid_offset
    assert np.all((0 <= off) & (off < np.array(steps)))
    n = len(steps)  # body position coordinates: q[:n]
    for axis, step in enumerate(steps):
        measured = []
        others = [i for i in range(n) if i != axis]
        still = sensor.measure(q0, v)[0][others]  # the other axes' grid points
        for x in np.linspace(0.0, 0.05, 2001):  # the body slides along one axis
            q = q0.copy()
            q[axis] = x
            q_m, v_m = sensor.measure(q, v)
            assert abs(q_m[axis] - x) <= step / 2 + 1e-12
            np.testing.assert_array_equal(q_m[n:], q[n:])  # angles exact
            np.testing.assert_array_equal(v_m, v)  # rates exact
            np.testing.assert_array_equal(q_m[others], still)
            measured.append(q_m[axis])
        levels = np.unique(np.round(np.array(measured), 12))
        np.testing.assert_allclose(np.diff(levels), step, rtol=1e-9)
        np.testing.assert_allclose((levels - off[axis]) / step, np.round((levels - off[axis])
                                                                         / step), atol=1e-9)
    # the grid origin comes from the seed
    assert np.array_equal(Sensor(r, Imperfections(quantization=steps, seed=7)).grid_offset, off)
    assert not np.array_equal(Sensor(r, Imperfections(quantization=steps, seed=8)).grid_offset,
                              off)


def test_noise_statistics_and_seed(planar):
    imp = Imperfections(position_noise=0.002, angle_noise=0.01, rate_noise=0.05, seed=3)
    q = ffct.ready_configuration(planar)
    v = np.linspace(-1.0, 1.0, planar.nv)
    n = 4000

    def draws(imperfections):
        sensor = Sensor(planar, imperfections)
        qs, vs = zip(*(sensor.measure(q, v) for _ in range(n)), strict=True)
        dq = np.array([pin.difference(planar.model, q, qm) for qm in qs])
        return dq, np.array(vs) - v

    dq, dv = draws(imp)
    # body x, y: position noise; body angle and joints: angle noise; all rates: rate noise
    sigma = np.r_[0.002, 0.002, 0.01, 0.01, 0.01, 0.01, 0.01]
    np.testing.assert_allclose(dq.std(axis=0), sigma, rtol=0.05)
    assert np.all(np.abs(dq.mean(axis=0)) < 4 * sigma / np.sqrt(n))
    np.testing.assert_allclose(dv.std(axis=0), 0.05, rtol=0.05)
    assert np.all(np.abs(dv.mean(axis=0)) < 4 * 0.05 / np.sqrt(n))
    again, _ = draws(imp)
    np.testing.assert_array_equal(again, dq)  # the seed fixes the noise
    other, _ = draws(Imperfections(position_noise=0.002, angle_noise=0.01, rate_noise=0.05,
                                   seed=4))
    assert not np.allclose(other, dq)
    exact_angles, _ = draws(Imperfections(position_noise=0.002))
    assert np.all(exact_angles[:, 2:] == 0.0)  # without angle noise, angles are exact


def test_one_sample_delay_applies_the_previous_output(planar):
    res = run_scenario("endpoint", "planar-two-arm", "full", 0.5)
    outputs = []
    setup = res.setup

    def control(t, q, v):
        out = setup.tracker.step(t, q, v)
        outputs.append(out.tau.copy())
        return out

    log = Simulator(setup.plant, control, setup.monitors, Imperfections(delay=True)).run(
        setup.q0, setup.v0, SimulationSettings(0.5))
    outputs = np.array(outputs)
    np.testing.assert_array_equal(log.tau[0], outputs[0])   # nothing pending at t = 0
    np.testing.assert_array_equal(log.tau[1:], outputs[:-1])  # then exactly one sample late
    np.testing.assert_array_equal(log.tau[:2], res.log.tau[[0, 0]])
    np.testing.assert_allclose(log.tau[2], res.log.tau[1], rtol=1e-12)  # same state at 1/60 s


def test_saturation_clips_both_signs_at_the_limit(planar):
    plant = FreeFloatingPlant(planar)
    force = np.r_[0.0, 0.0, 0.0, 3.0, -3.0, 0.01, -0.01]
    command = ControlResult(force, np.zeros(7), 3)
    log = Simulator(plant, lambda t, q, v: command, (), Imperfections(torque_limit=0.5),
                    saturation_warning=1.0).run(ffct.ready_configuration(planar),
                                                np.zeros(7), SimulationSettings(0.1))
    np.testing.assert_array_equal(log.tau, np.tile([0.5, -0.5, 0.01, -0.01], (7, 1)))
    np.testing.assert_array_equal(log.tau_commanded, np.tile(force[3:], (7, 1)))
