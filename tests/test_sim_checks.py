"""Bad settings refused, the sampled loop checked, divergence stopped, saturation reported."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import ffct
from ffct.cli import main
from ffct.controllers.base import ControlResult
from ffct.errors import (
    ConfigurationError,
    FfctWarning,
    SampledLoopWarning,
    SaturationWarning,
    SimulationDivergedError,
)
from ffct.feedback import TaskSpacePD
from ffct.simulation import FreeFloatingPlant
from ffct.simulation.checks import (
    DivergenceCriterion,
    DivergenceWatch,
    Watched,
    check_gains,
    sampled_pd_spectral_radius,
)
from ffct.simulation.imperfections import Imperfections, JointDisturbance, combine
from ffct.simulation.scenarios import run_scenario, scenario
from ffct.simulation.simulator import SimulationSettings, Simulator

# ---------------------------------------------------------------- refused at construction


@pytest.mark.parametrize(("kp", "kv", "bad"), [(-100.0, 22.0, "kp"), (0.0, 22.0, "kp"),
                                               (100.0, 0.0, "kv"), (math.nan, 22.0, "kp"),
                                               (100.0, math.inf, "kv")])
def test_gains_that_no_rate_can_make_work_are_refused(kp, kv, bad):
    with pytest.raises(ConfigurationError, match=rf"TaskSpacePD\.{bad}: must be finite and "
                       r"positive .* the paper uses kp = 100, kv = 22"):
        check_gains(kp, kv)
    # the feedback law refuses them when it is built, so no run can start with them
    with pytest.raises(ConfigurationError, match=rf"TaskSpacePD\.{bad}: must be finite and "
                       r"positive .* the paper uses kp = 100, kv = 22"):
        TaskSpacePD(kp, kv)
    # and the simulator checks the gains of a Tracker again before running
    setup = scenario("endpoint").build("planar-two-arm", "full", Imperfections(),
                                       TaskSpacePD())
    object.__setattr__(setup.tracker.pd, bad, kp if bad == "kp" else kv)
    with pytest.raises(ConfigurationError, match=rf"TaskSpacePD\.{bad}"):
        Simulator(setup.plant, setup.tracker.step, setup.monitors)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"duration": math.nan}, r"SimulationSettings\.duration: must be finite and positive"),
    ({"duration": -1.0}, r"SimulationSettings\.duration: must be finite and positive"),
    ({"duration": 0.01}, r"0\.01 s is shorter than one control period \(0\.01667 s at 60 Hz\)"),
    ({"physics_rate": math.inf}, r"SimulationSettings\.physics_rate: must be finite"),
    ({"control_rate": 0.0}, r"SimulationSettings\.control_rate: must be finite and positive"),
    ({"control_rate": 2000.0}, r"cannot exceed the physics rate \(2000 Hz > 1000 Hz\)"),
    ({"integrator": "leapfrog"}, r"unknown 'leapfrog'; integrators are: rk4, rkmk4, euler"),
])
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ConfigurationError, match=message):
        SimulationSettings(**kwargs)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"torque_limit": 0.0}, r"torque_limit: must be a finite positive torque \[N m\], got 0\.0"),
    ({"torque_limit": -5.0}, r"torque_limit: must be a finite positive"),
    ({"torque_limit": math.inf}, r"torque_limit: .* got inf; None for no limit"),
    ({"quantization": (0.004, math.nan)}, r"quantization: grid steps must be 1 to 3 finite"),
    ({"quantization": (0.004, 0.0)}, r"quantization: grid steps"),
    ({"quantization": 0.004}, r"quantization: grid steps"),
    ({"spring": -1.0}, r"Imperfections\.spring: must be >= 0"),
    ({"coulomb": math.nan}, r"Imperfections\.coulomb: must be >= 0"),
    ({"delay": 1}, r"Imperfections\.delay: must be True or False, got 1"),
    ({"seed": 1.5}, r"Imperfections\.seed: must be an integer >= 0 .*, got 1\.5"),
    ({"seed": -1}, r"Imperfections\.seed: must be an integer >= 0 \(numpy's random "
                   r"generators take no negative seed\), got -1"),
])
def test_bad_imperfections_are_refused(kwargs, message):
    with pytest.raises(ConfigurationError, match=message):
        Imperfections(**kwargs)


def test_bad_criterion_and_saturation_threshold_are_refused():
    with pytest.raises(ConfigurationError, match=r"DivergenceCriterion\.growth: need window "
                       r"> 0, growth > 1"):
        DivergenceCriterion(growth=1.0)
    with pytest.raises(ConfigurationError, match=r"DivergenceCriterion\.windows"):
        DivergenceCriterion(windows=0)
    setup = scenario("endpoint").build("planar-two-arm", "full", Imperfections(), TaskSpacePD())
    with pytest.raises(ConfigurationError, match=r"saturation_warning: must be a fraction in "
                       r"\[0, 1\], got 5"):
        Simulator(setup.plant, setup.tracker.step, setup.monitors, saturation_warning=5)


# ---------------------------------------------------------------- the sampled loop


def test_sampled_pd_loop_radius_matches_its_closed_form():
    """Without delay the loop matrix is 2x2: eigenvalues from its trace and determinant."""
    for rate in (10.0, 30.0, 60.0, 240.0):
        t, kp, kv = 1.0 / rate, 100.0, 22.0
        trace = 2.0 - kp * t * t / 2.0 - kv * t
        det = (1.0 - kp * t * t / 2.0) * (1.0 - kv * t) + (t - kv * t * t / 2.0) * kp * t
        roots = np.roots([1.0, -trace, det])
        assert sampled_pd_spectral_radius(kp, kv, rate) == pytest.approx(np.abs(roots).max(),
                                                                         rel=1e-12)
    assert sampled_pd_spectral_radius(100.0, 22.0, 60.0) == pytest.approx(0.9015, abs=1e-4)
    assert sampled_pd_spectral_radius(100.0, 22.0, 10.0) == pytest.approx(1.2569, abs=1e-4)
    # a one-sample delay: z X = A X + B U / z with U = -K X, so det(z^2 I - z A + B K) = 0
    for rate in (30.0, 60.0):
        t, kp, kv = 1.0 / rate, 100.0, 22.0
        p11, p12 = np.array([1.0, -1.0, kp * t * t / 2]), np.array([-t, kv * t * t / 2])
        p21, p22 = np.array([kp * t]), np.array([1.0, -1.0, kv * t])
        char = np.polysub(np.polymul(p11, p22), np.polymul(p12, p21))
        radius = np.abs(np.roots(char)).max()
        assert sampled_pd_spectral_radius(kp, kv, rate, delay=True) == pytest.approx(radius,
                                                                                     rel=1e-9)
    assert sampled_pd_spectral_radius(100.0, 22.0, 60.0, delay=True) > 0.905  # less margin
    assert sampled_pd_spectral_radius(100.0, 22.0, 1e5) < 1.0


# ---------------------------------------------------------------- divergence


@pytest.mark.parametrize(("robot", "controller", "duration"), [
    ("planar-two-arm", "simplified", 4.5), ("planar-two-arm", "full", 10.0),
    ("spacecraft-dual-7dof", "simplified", 10.0)])
def test_a_10_hz_loop_is_warned_about_and_stopped_when_it_diverges(robot, controller,
                                                                   duration):
    """The paper's gains at 10 Hz: the error grows x1.26 per sample until it blows up.

    Without the check the 4.5 s planar simplified run ended silently with a 77 mm
    error; longer runs reach a non-finite state at about 4.9 s.
    """
    settings = SimulationSettings(duration, 1000.0, 10.0)
    with pytest.warns(SampledLoopWarning, match=r"kp = 100, kv = 22 at 10 Hz make the sampled "
                      r"loop unstable even on an exact model \(spectral radius 1\.26 >= 1"), \
            pytest.raises(SimulationDivergedError) as info:
        run_scenario("endpoint", robot, controller, duration, settings=settings)
    err = info.value
    assert 2.5 <= err.time < 5.0  # growth starts after ~2 s; the state overflows at ~4.9 s
    # named: the sampling's instability, stopped by whichever check fires first (the
    # tracking error's growth, or a joint past its 6 rad/s velocity limit)
    assert isinstance(err, ffct.ControlInstabilityError)
    assert (f"lost stability at t = {err.time:.3f} s: the PD loop is unstable at this control "
            "rate (spectral radius 1.26 >= 1 per control period") in str(err)
    assert ("grew from" in err.what and "consecutive 0.5 s windows; floor 1 mm" in err.what) \
        or "above its velocity limit" in err.what
    assert "raise the control rate (--control-rate)" in str(err)
    log = err.log  # the run up to the divergence, for plots
    assert err.time - 1.0 / 10.0 - 1e-9 <= log.t[-1] <= err.time + 1e-9
    assert np.nanmax(np.linalg.norm(log.position_error[-1], axis=1)) >= 1e-3


def test_the_cli_exits_with_an_error_on_a_diverging_run(tmp_path, capsys):
    with pytest.warns(SampledLoopWarning):
        code = main(["simulate", "--controller", "full", "--control-rate", "10", "--duration",
                     "6", "--out", str(tmp_path), "--no-plots", "--quiet"])
    assert code == 2
    err = capsys.readouterr().err
    assert "the full-order controller lost stability at t = 4.200 s: the PD loop is unstable" \
        in err and "raise the control rate" in err


@pytest.mark.parametrize("name", ["endpoint", "cooperative"])
@pytest.mark.parametrize("robot", ["planar-two-arm", "spacecraft-dual-7dof"])
@pytest.mark.parametrize("imperfections", ["none", "paper"])
def test_the_papers_runs_neither_diverge_nor_warn(name, robot, imperfections):
    with warnings.catch_warnings():
        warnings.simplefilter("error", FfctWarning)
        res = run_scenario(name, robot, "simplified", 8.0, combine(imperfections))
    assert res.log.t[-1] == pytest.approx(8.0)
    assert res.log.meta["sampled_loop_radius"] == pytest.approx(0.9015, abs=1e-4)


def _watch(criterion=None, rate=60.0, energy=False):
    criterion = criterion or DivergenceCriterion()
    return DivergenceWatch(criterion, rate, [Watched("position error of 'tip'",
                                                     criterion.position_floor, "mm", 1e3)],
                           energy)


def _feed(watch, values, rate=60.0, energy=None, work=None):
    for k, e in enumerate(values):
        errors = [e] if watch.quantities else []
        found = watch.update(k / rate, errors, 0.0 if energy is None else energy[k],
                             0.0 if work is None else work[k])
        if found is not None:
            return found
    return None


def test_exponential_growth_is_caught_three_doublings_after_it_starts():
    t = np.arange(0, 6, 1 / 60)
    e = 1e-5 * np.exp(np.log(3.0) / 0.5 * np.clip(t - 2.0, 0, None))  # x3 per 0.5 s from 2 s
    found = _feed(_watch(), e)
    assert found is not None and found.quantity == "position error of 'tip'"
    # windows end at 29/60 + k/2 s; growth from the window ending at 2.48 s on, and
    # the error passes the 1 mm floor in the window ending at 4.48 s
    assert found.time == pytest.approx(4 + 29 / 60)
    assert "at least x2 its running maximum in each of" in found.reason
    # with a 3 mm floor: one window later
    late = _feed(_watch(DivergenceCriterion(position_floor=3e-3)), e)
    assert late.time == pytest.approx(found.time + 0.5)


def test_bounded_steps_and_start_up_transients_are_not_divergence():
    t = np.arange(0, 10, 1 / 60)
    ramp = 4e-3 * np.minimum(t, 1.0) ** 5 + 2e-3 * np.clip(t - 1.0, 0, 1.5)  # t^5, then t
    steps = 1e-4 + 5e-3 * (t > 3.0) + 4e-3 * (t > 6.0)                     # a grid crossed
    wave = 3e-3 * np.abs(np.sin(2 * np.pi * t / 5.0))
    for e in (ramp, steps, wave, ramp + wave):
        assert _feed(_watch(), e) is None
    # a t^5 rise over 2 s counted from t = 0 would be taken for a divergence
    rise = 1e-2 * np.minimum(t, 2.0) ** 5
    assert _feed(_watch(), rise) is None
    assert _feed(_watch(DivergenceCriterion(start=0.0)), rise) is not None


def test_non_finite_and_unexplained_energy_stop_the_watch():
    found = _feed(_watch(), [1e-4, 1e-4, math.nan])
    assert found.quantity == "position error of 'tip'" and found.reason == "is not finite"
    assert found.time == pytest.approx(2 / 60)
    watch = DivergenceWatch(DivergenceCriterion(), 60.0, [], energy=True)
    energy = [1.0, 1.2, 1.5, 3.0]  # joules appear ...
    work = [0.0, 0.2, 0.5, 0.6]    # ... the actuators supplied only part of the last 1.5 J
    found = _feed(watch, [0.0] * 4, energy=energy, work=work)
    assert found.quantity == "mechanical energy" and found.value == pytest.approx(1.4)
    assert "exceeds what the actuators supplied by 1.4 J" in found.reason
    # energy explained by work, and energy lost (friction), are fine
    assert _feed(DivergenceWatch(DivergenceCriterion(), 60.0, [], energy=True), [0.0] * 4,
                 energy=[1.0, 1.2, 1.5, 1.0], work=[0.0, 0.2, 0.5, 0.6]) is None


def test_an_unstable_integration_is_caught_by_the_energy_balance(planar):
    """Stiff springs at a 60 Hz Euler step: omega dt > 2, the integration blows up."""
    plant = FreeFloatingPlant(planar)
    zero = ControlResult(np.zeros(planar.nv), np.zeros(planar.nv), planar.body_nv)
    imp = Imperfections(spring=500.0)
    q0 = ffct.ready_configuration(planar)
    v0 = np.r_[0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0]
    sim = Simulator(plant, lambda t, q, v: zero, (), imp)
    with pytest.raises(SimulationDivergedError, match=r"the mechanical energy exceeds what "
                       r"the actuators supplied by .* the integration is unstable") as info:
        sim.run(q0, v0, SimulationSettings(5.0, 60.0, 60.0, "euler"))
    assert info.value.time < 1.0
    # the same springs with the fourth-order method at 1 kHz conserve energy: no stop
    log = sim.run(q0, v0, SimulationSettings(1.0, 1000.0, 60.0))
    springs = JointDisturbance(planar, imp, q0)
    total = log.energy + np.array([springs.potential(q) for q in log.q])
    assert np.ptp(total) < 1e-3 * total[0]


# ---------------------------------------------------------------- saturation


def test_a_tiny_torque_limit_is_reported_as_saturation(planar):
    with pytest.warns(SaturationWarning, match=r"saturated at the torque limit 0\.0001 N m in "
                      r"more than 5% of the control samples: right_shoulder \d+%, right_elbow "
                      r"\d+%; the computed torque does not linearize the loop there \(raise the "
                      r"limit"):
        res = run_scenario("endpoint", "planar-two-arm", "full", 2.0,
                           Imperfections(torque_limit=1e-4))
    sat = np.array(res.metrics.saturation)
    assert sat.shape == (planar.n_joints,) and np.all(sat[2:] > 0.9)  # the circling arm
    assert np.all(sat[:2] <= 0.05)  # the holding arm needs less than 0.1 mN m most of the time
    log = res.log
    assert np.abs(log.tau).max() == pytest.approx(1e-4)
    assert np.all((log.tau != log.tau_commanded) == (np.abs(log.tau_commanded) > 1e-4))


def test_no_limit_means_no_saturation():
    res = run_scenario("endpoint", "planar-two-arm", "full", 1.0)
    assert res.metrics.saturation == (0.0,) * 4
    np.testing.assert_array_equal(res.log.tau, res.log.tau_commanded)
