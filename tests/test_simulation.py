"""The plant, the integrators, the closed loop and the imperfections."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.cli import main
from ffct.simulation import FreeFloatingPlant
from ffct.simulation.imperfections import (
    PAPER_QUANTIZATION,
    Imperfections,
    JointDisturbance,
    Sensor,
    combine,
)
from ffct.simulation.integrators import RKMK4, SemiImplicitEuler
from ffct.simulation.scenarios import compare_model_errors, run_scenario
from ffct.simulation.simulator import SimulationLog, SimulationSettings


def free_run(robot, integrator, dt, duration, seed=0):
    plant = FreeFloatingPlant(robot)
    rng = np.random.default_rng(seed)
    q = ffct.ready_configuration(robot)
    v = 0.5 * rng.standard_normal(robot.nv)
    tau = np.zeros(robot.n_joints)
    step = integrator(robot.model, robot.body_nv)
    h0 = plant.momentum(q, v)
    for _ in range(int(round(duration / dt))):
        q, v = step.step(lambda qs, vs: plant.forward_dynamics(qs, vs, tau), q, v, dt)
    return plant, q, v, h0


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_free_run_conserves_momentum(name):
    robot = ffct.load(name)
    plant, q, v, h0 = free_run(robot, RKMK4, 1e-3, 10.0)
    h = plant.momentum(q, v)
    scale = np.abs(h0).max()
    assert scale > 1.0  # a real motion: the arms flail for 10 s
    assert np.abs(h[:3] - h0[:3]).max() < 1e-9 * scale
    assert np.abs(h[3:] - h0[3:]).max() < 1e-9 * scale
    # a first-order integrator does not (this is why the simulator uses RKMK4)
    plant_e, qe, ve, _ = free_run(robot, SemiImplicitEuler, 1e-3, 10.0)
    assert np.abs(plant_e.momentum(qe, ve) - h0).max() > 1e-6 * scale


def test_rkmk4_converges_with_fourth_order():
    robot = ffct.load("spacecraft-7dof")
    ref = free_run(robot, RKMK4, 1e-3 / 8, 0.5)
    errors = []
    for dt in (1e-2, 5e-3, 2.5e-3):
        _, q, v, _ = free_run(robot, RKMK4, dt, 0.5)
        errors.append(np.abs(pin.difference(robot.model, ref[1], q)).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.5), (errors, orders)


def test_body_wrench_moves_the_momentum():
    """A thruster wrench on the body changes the momentum as Newton says."""
    robot = ffct.load("spacecraft-dual-7dof")
    plant = FreeFloatingPlant(robot)
    q, v = ffct.ready_configuration(robot), np.zeros(robot.nv)
    force = np.array([10.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # 10 N along body x, at the origin
    qdd = plant.forward_dynamics(q, v, np.zeros(14), force)
    m, d = robot.model, robot.model.createData()
    pin.computeCentroidalMomentumTimeVariation(m, d, q, v, qdd)
    np.testing.assert_allclose(d.dhg.linear, [10.0, 0.0, 0.0], atol=1e-9)


def test_exact_full_order_error_is_the_zero_order_hold():
    """The full-order error falls as the hold period; the simplified one keeps a floor."""
    out = {}
    for rate in (60.0, 240.0):
        s = SimulationSettings(5.0, 1000.0, rate)
        out[rate] = [run_scenario("endpoint", "planar-two-arm", c, 5.0, settings=s).metrics
                     for c in ("full", "simplified")]
    full60, simp60 = out[60.0]
    full240, simp240 = out[240.0]
    assert full60.worst() < 1e-4  # tens of micrometres at 60 Hz
    assert full60.worst() / full240.worst() == pytest.approx(4.0, rel=0.1)  # first order
    assert simp240.worst() > full240.worst()  # the simplification's own error remains
    assert full60.momentum_drift[0] < 1e-12 and full60.momentum_drift[1] < 1e-12


def test_the_papers_claim_simplification_below_one_percent_mass_error():
    c = compare_model_errors("endpoint", "planar-two-arm", duration=6.0)
    assert c.simplification_effect > 0  # the simplification does change something ...
    assert c.holds and c.simplification_effect < c.mass_error_effect  # ... less than 1% mass
    assert c.simplified_error < 1e-4


def _sampled_pd_response(measurement_error, disturbance, rate, kp=100.0, kv=22.0):
    """Error of one task row of an exact CT loop: ``e'' = a_dist - kp (e + d) - kv e'``.

    The PD acts at the control instants on the *measured* error ``e + d`` and its
    output is held for a period (the simulator's zero-order hold); the disturbance
    acceleration is taken at the control instants too.
    """
    t = 1.0 / rate
    a = np.array([[1.0, t], [0.0, 1.0]])
    b = np.array([t * t / 2.0, t])
    x, out = np.zeros(2), []
    for d, f in zip(measurement_error, disturbance, strict=True):
        out.append(x[0])
        x = a @ x + b * (f - kp * (x[0] + d) - kv * x[1])
    return np.array(out)


def _predicted_error(run, exact, monitor, imperfections):
    """What the model implies for ``run``'s position error of one monitor (N, 2) [m].

    With an exact CT controller every task row is the linear PD loop above, so the
    run's error is the exact run's (the zero-order hold's, tens of micrometres) plus
    the loop's response to (1) the sensing error of the endpoint, which is the body
    position's: the vision grid rounds the body position, and every frame moves with
    it, ``d = round((p - o) / s) s + o - p`` per axis (grid step s, origin o); and
    (2) the acceleration the unmodelled springs and friction give the endpoint,
    ``J M^-1 [0; tau_dist]`` on the free-floating plant.
    """
    robot = run.setup.plant.robot
    model, data = robot.model, robot.model.createData()
    sensor = Sensor(robot, imperfections)
    steps, offset = sensor.grid_steps, sensor.grid_offset
    body = run.log.body_position[:, :2]
    sensing = np.round((body - offset) / steps) * steps + offset - body
    springs = JointDisturbance(robot, imperfections, run.log.q[0])
    frame = robot.frame_id(run.setup.monitors[monitor].frame)
    accel = []
    for q, v in zip(run.log.q, run.log.v, strict=True):
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        force = np.r_[np.zeros(robot.body_nv), springs.torque(q, v)]
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        accel.append(jac[:2] @ np.linalg.solve(mass, force))
    accel = np.array(accel)
    return np.stack([exact.log.position_error[:, monitor, a]
                     + _sampled_pd_response(sensing[:, a], accel[:, a], 60.0)
                     for a in range(2)], axis=1)


def test_sensing_and_springs_give_the_mm_errors_the_model_implies():
    """Peak-to-peak errors of the circling endpoint as the PD loop predicts them.

    The paper: about 5 mm peak to peak, the same for both controllers. With its
    imperfections (a 4 x 10 mm vision grid, joint springs and friction), the
    linear-loop prediction of :func:`_predicted_error` matches the simulated error
    to 0.05 mm over the whole trajectory and its peak to peak to 2%, so the test
    pins the value to what the sensing and the springs imply: x 5.45 mm, y 1.73 mm
    at seed 0. Sensing alone gives x 3.5 mm (the body, moving 2.4 mm in x after the
    spin-up, crosses a 4 mm grid line: the sensed position jumps by a step) and y
    1.5 mm (it moves 1.5 mm in y, inside one 10 mm cell); the springs add the rest.
    """
    imp = combine("paper")
    assert imp.quantization == PAPER_QUANTIZATION and imp.spring > 0
    window = slice(120, None)  # t >= 2 s, the metrics' settle time
    p2p = {}
    for controller in ("full", "simplified"):
        run = run_scenario("endpoint", "planar-two-arm", controller, 8.0, imp)
        exact = run_scenario("endpoint", "planar-two-arm", controller, 8.0)
        assert run.metrics.settle == pytest.approx(run.log.t[window][0])
        error = run.log.position_error[:, 1, :2]
        predicted = _predicted_error(run, exact, 1, imp)
        assert np.abs(error - predicted)[window].max() < 5e-5  # [m]
        p2p[controller] = [run.metrics.position["right endpoint (circle)"][a].peak_to_peak
                           for a in "xy"]
        np.testing.assert_allclose(p2p[controller], np.ptp(predicted[window], axis=0),
                                   rtol=0.02)
    np.testing.assert_allclose(p2p["full"], [5.45e-3, 1.73e-3], rtol=0.02)
    np.testing.assert_allclose(p2p["simplified"], p2p["full"], rtol=0.005)  # alike


def test_3d_endpoint_scenario_runs():
    res = run_scenario("endpoint", "spacecraft-dual-7dof", "simplified", 3.0)
    assert res.log.position.shape == (181, 2, 3)
    assert res.metrics.worst() < 1e-3
    assert res.metrics.momentum_drift[1] < 1e-10


def test_sensor_quantizes_the_body_position():
    robot = ffct.load("planar-two-arm")
    sensor = Sensor(robot, Imperfections(quantization=(0.004, 0.01), seed=3))
    q = robot.q_from_angles({}, body=(0.0123, -0.0456, 0.1))
    q_m, v_m = sensor.measure(q, np.ones(7))
    steps = np.array([0.004, 0.01])
    grid = (q_m[:2] - sensor._offset) / steps
    np.testing.assert_allclose(grid, np.round(grid), atol=1e-9)
    assert np.all(np.abs(q_m[:2] - q[:2]) <= steps / 2 + 1e-12)
    np.testing.assert_array_equal(q_m[2:], q[2:])


def test_springs_push_back_and_limits_clip():
    robot = ffct.load("planar-two-arm")
    q0 = ffct.ready_configuration(robot)
    dist = JointDisturbance(robot, Imperfections(spring=2.0, viscous=0.5), q0)
    q = q0.copy()
    q[4] += 0.1  # left shoulder +0.1 rad
    tau = dist.torque(q, np.zeros(7))
    np.testing.assert_allclose(tau, [-0.2, 0, 0, 0], atol=1e-12)
    res = run_scenario("endpoint", "planar-two-arm", "simplified", 1.0,
                       Imperfections(torque_limit=0.05))
    assert np.abs(res.log.tau).max() <= 0.05 + 1e-15


def test_one_sample_delay_shifts_the_torques():
    ideal = run_scenario("endpoint", "planar-two-arm", "full", 1.0)
    late = run_scenario("endpoint", "planar-two-arm", "full", 1.0, Imperfections(delay=True))
    np.testing.assert_allclose(late.log.tau[1], ideal.log.tau[0], atol=1e-12)
    assert late.metrics.worst() > ideal.metrics.worst()


def test_logs_round_trip(tmp_path):
    res = run_scenario("endpoint", "planar-two-arm", "simplified", 0.5)
    path = res.log.save_npz(tmp_path / "log.npz")
    back = SimulationLog.load_npz(path)
    np.testing.assert_array_equal(back.position, res.log.position)
    assert back.labels == res.log.labels
    for key in ("robot", "scenario", "controller"):  # the metadata comes back as fields
        assert back.meta[key] == res.log.meta[key]
    assert back.meta["wall_time"] == pytest.approx(res.log.meta["wall_time"])
    csv_path = res.log.save_csv(tmp_path / "log.csv")
    lines = csv_path.read_text().splitlines()
    assert lines[0].startswith("t [s],left_endpoint_(held)_x [m]")
    assert len(lines) == 1 + res.log.t.size


def test_bad_settings_and_names():
    with pytest.raises(ffct.ConfigurationError, match="unknown scenario 'warp'"):
        run_scenario("warp")
    with pytest.raises(ffct.ConfigurationError, match="defined for planar-two-arm"):
        run_scenario("cooperative", robot="spacecraft-7dof")
    with pytest.raises(ffct.ConfigurationError, match="unknown controller 'exact'"):
        run_scenario("endpoint", controller="exact")
    with pytest.raises(ffct.ConfigurationError, match="cannot exceed the physics rate"):
        SimulationSettings(1.0, 100.0, 200.0)
    with pytest.raises(ffct.ConfigurationError, match="unknown preset 'dust'"):
        combine("sensing,dust")
    with pytest.raises(ffct.ConfigurationError, match="mass_error: must be > -1"):
        Imperfections(mass_error=-2.0)


def test_simulate_command_writes_logs_metrics_and_figures(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "--duration", "1", "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "simplification < 1% mass error" in text
    for name in ("log_full.npz", "log_simplified.csv", "metrics.json",
                 "errors_full_vs_simplified.png", "tracking_simplified.png",
                 "snapshots_full.png"):
        assert (out / name).stat().st_size > 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) >= {"full", "simplified", "claim"}
    assert main(["simulate", "--scenario", "warp", "--out", str(out)]) == 2


@pytest.mark.parametrize("robot", ["planar-two-arm", "spacecraft-dual-7dof"])
def test_cooperative_scenario_tracks_the_object_and_keeps_the_grasp(robot):
    res = run_scenario("cooperative", robot, "simplified", 4.0)
    system = res.setup.plant.system
    closure = max(np.abs(system.closure_error(q)).max() for q in res.log.q)
    assert closure < 1e-8  # the grasp holds (Baumgarte on the constraint dynamics)
    assert res.metrics.position["object (circle)"]["x"].max < 1e-4  # [m]
    assert res.metrics.orientation["object (circle)"].max < 1e-3  # [rad]: orientation held
    assert res.metrics.momentum_drift[0] < 1e-9 and res.metrics.momentum_drift[1] < 1e-9
    travel = np.ptp(res.log.position[:, 0, :], axis=0).max()
    assert travel > 0.05  # it really moved the object around (circle radius 0.05 m)


def test_cooperative_claim_and_passive_pin_without_springs():
    c = compare_model_errors("cooperative", "planar-two-arm", duration=5.0)
    assert c.holds and 0 < c.simplification_effect < c.mass_error_effect
    res = run_scenario("cooperative", "planar-two-arm", "full", 2.0, combine("springs"))
    assert res.setup.passive  # the two point grasps leave a passive pin joint ...
    dist = JointDisturbance(res.setup.plant.robot, combine("springs"), res.log.q[0],
                            np.array(res.setup.passive))
    q = res.log.q[-1]
    v = res.log.v[-1]
    assert np.all(dist.torque(q, v)[np.array(res.setup.passive) - 3] == 0.0)  # ... unsprung
    with pytest.raises(ffct.ConfigurationError, match="cooperative scenario runs full"):
        run_scenario("cooperative", "planar-two-arm", "no-body-velocity", 1.0)
