"""The compiled closed loop gives the Python loop's logs (1e-9) and stops where it stops."""

from __future__ import annotations

import itertools
import warnings
from dataclasses import replace

import numpy as np
import pytest

import ffct
from ffct import _native
from ffct.catalog import example_robot_urdf, urdf_dir
from ffct.controllers import CONTROLLERS
from ffct.errors import ConfigurationError
from ffct.feedback import Circle, HoldPoint, ReferenceSample, Tracker, Trajectory
from ffct.simulation.imperfections import Imperfections, combine
from ffct.simulation.scenarios import scenario
from ffct.simulation.scenarios.paper import paper_pd
from ffct.simulation.scenarios.sizing import plan_endpoint
from ffct.simulation.simulator import Monitor, SimulationSettings, Simulator

pytestmark = [pytest.mark.skipif(not _native.available, reason="no compiled step"),
              pytest.mark.filterwarnings("ignore::ffct.FfctWarning")]

FIELDS = ("t", "q", "v", "tau", "tau_commanded", "position", "rotation", "reference_position",
          "reference_rotation", "body_position", "body_rotation", "momentum", "energy", "work")
#: Every imperfection at once: vision grid, springs and friction, noise on every channel,
#: a one-sample delay, saturated actuators, a 1% mass error in the controller's model.
EVERYTHING = replace(combine("paper,noise,delay"), angle_noise=1e-3, mass_error=0.01, seed=7)
#: Torque limits [N m] that some of a run's actuators reach.
LIMITS = {"planar-two-arm": 0.05, "spacecraft-dual-7dof": 1.0}


def assert_same_logs(a, b, tol=1e-9):
    """Every logged array equal to ``tol`` (relative to its size, at least 1)."""
    for f in FIELDS:
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
        assert x.shape == y.shape, f
        assert np.array_equal(np.isnan(x), np.isnan(y)), f
        if x.size:
            scale = max(1.0, float(np.nanmax(np.abs(x), initial=0.0)))
            assert np.nanmax(np.abs(x - y), initial=0.0) <= tol * scale, f


def both(setup, imp, settings, **kw):
    """The run on the Python loop and on the compiled one, from fresh simulators."""
    out = []
    for backend in ("python", "native"):
        sim = Simulator(setup.plant, setup.tracker.step, setup.monitors, imp,
                        passive=setup.passive, backend=backend, **kw)
        out.append(sim.run(setup.q0, setup.v0, settings))
    assert out[0].meta["loop"] == "python" and out[1].meta["loop"] == "compiled"
    assert out[1].meta["loop_note"] == ""
    return out


ENDPOINT = [(r, c) for r in ("planar-two-arm", "spacecraft-dual-7dof")
            for c in CONTROLLERS if c != "fixed-base"]
COOPERATIVE = [(r, c) for r in ("planar-two-arm", "spacecraft-dual-7dof")
               for c in scenario("cooperative").controllers]


@pytest.mark.parametrize("integrator", ["rk4", "rkmk4", "euler"])
@pytest.mark.parametrize("name,robot,controller",
                         [("endpoint", *rc) for rc in ENDPOINT]
                         + [("cooperative", *rc) for rc in COOPERATIVE])
def test_every_scenario_controller_and_integrator(name, robot, controller, integrator):
    imp = Imperfections()
    setup = scenario(name).build(robot, controller, imp, paper_pd())
    python, compiled = both(setup, imp, SimulationSettings(1.0, 1000.0, 60.0, integrator))
    assert_same_logs(python, compiled)


def test_a_fixed_base_robot():
    robot = ffct.load_robot(urdf_dir() / "planar_two_arm.urdf", base="fixed")
    imp = Imperfections(spring=0.03, viscous=0.005, coulomb=0.002)
    setup = scenario("endpoint").build(robot, "fixed-base", imp, paper_pd())
    python, compiled = both(setup, imp, SimulationSettings(1.0, 1000.0, 60.0))
    assert_same_logs(python, compiled)


@pytest.mark.parametrize("name,robot", [("endpoint", "planar-two-arm"),
                                        ("endpoint", "spacecraft-dual-7dof"),
                                        ("cooperative", "planar-two-arm"),
                                        ("cooperative", "spacecraft-dual-7dof")])
@pytest.mark.parametrize("integrator", ["rk4", "rkmk4"])
def test_every_imperfection(name, robot, integrator):
    """Grid, springs, friction, noise, delay, saturation, mass error: the same logs."""
    imp = replace(EVERYTHING, torque_limit=LIMITS[robot])
    setup = scenario(name).build(robot, "simplified", imp, paper_pd())
    settings = SimulationSettings(2.0, 1000.0, 60.0, integrator)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        python, compiled = both(setup, imp, settings)
    assert_same_logs(python, compiled)
    assert np.any(python.tau != python.tau_commanded)  # the limits were reached


def test_the_noise_continues_across_runs_of_one_simulator():
    """The sensor's generator ends where the Python loop leaves it: run 2 sees the same noise."""
    imp = Imperfections(position_noise=1e-3, rate_noise=2e-3, quantization=(4e-3, 1e-2), seed=3)
    setup = scenario("endpoint").build("planar-two-arm", "full", imp, paper_pd())
    settings = SimulationSettings(0.5, 1000.0, 60.0)
    logs = {}
    for backend in ("python", "native"):
        sim = Simulator(setup.plant, setup.tracker.step, setup.monitors, imp, backend=backend)
        logs[backend] = [sim.run(setup.q0, setup.v0, settings) for _ in range(2)]
    for a, b in zip(logs["python"], logs["native"], strict=True):
        assert_same_logs(a, b)
    assert not np.allclose(logs["python"][0].tau, logs["python"][1].tau)  # new noise


def test_any_reference_is_sampled_up_front():
    """A user's trajectory (not a HoldPoint or Circle) is compiled too, from samples."""
    setup = scenario("endpoint").build("planar-two-arm", "full", Imperfections(), paper_pd())
    held, circle = setup.tracker.references
    assert isinstance(held, HoldPoint) and isinstance(circle, Circle)

    def wobble(t: float) -> ReferenceSample:
        s = circle(t)
        return ReferenceSample(s.position + 0.01 * np.sin(3 * t), s.velocity, s.acceleration)

    tracker = Tracker(setup.controller, [held, Trajectory(wobble)], paper_pd())
    monitors = [setup.monitors[0], Monitor("wobble", setup.monitors[1].frame,
                                           tracker.references[1])]
    logs = [Simulator(setup.plant, tracker.step, monitors, backend=b).run(
        setup.q0, setup.v0, SimulationSettings(1.0, 1000.0, 60.0)) for b in ("python", "auto")]
    assert logs[1].meta["loop"] == "compiled"
    assert_same_logs(*logs)


def test_what_stays_on_python_and_why():
    setup = scenario("endpoint").build("planar-two-arm", "full", Imperfections(), paper_pd())
    settings = SimulationSettings(0.2, 1000.0, 60.0)
    cases = {
        "a user's control law": Simulator(setup.plant, lambda t, q, v: setup.tracker.step(t, q, v),
                                          setup.monitors),
        "body wrench": Simulator(setup.plant, setup.tracker.step, setup.monitors,
                                 body_wrench=lambda t, r: np.zeros(3)),
    }
    python_ctrl = ffct.make_controller("full", setup.controller.robot,
                                       [t.task for t in setup.controller.tasks],
                                       backend="python")
    tracker = Tracker(python_ctrl, setup.tracker.references, paper_pd())
    cases["backend='python'"] = Simulator(setup.plant, tracker.step, setup.monitors)
    for why, sim in cases.items():
        log = sim.run(setup.q0, setup.v0, settings)
        assert log.meta["loop"] == "python"
        assert why in log.meta["loop_note"]
        with pytest.raises(ConfigurationError, match="the compiled loop cannot run this: .*"
                           + why.replace("(", r"\(").replace(")", r"\)")):
            Simulator(sim.plant, sim.control, setup.monitors, body_wrench=sim.body_wrench,
                      backend="native")
    with pytest.raises(ConfigurationError, match="unknown 'fast'; backends are: auto, native, "
                       "python"):
        Simulator(setup.plant, setup.tracker.step, backend="fast")


# ---------------------------------------------------------------- runs that stop
def stops(make, settings, **kw):
    """The error each loop raises; the compiled run says it was handed over."""
    errors = []
    for backend in ("python", "native"):
        sim = make(backend)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with pytest.raises(ffct.SimulationDivergedError) as info:
                sim.run(*kw["start"], settings)
        errors.append(info.value)
    python, compiled = errors
    assert type(python) is type(compiled)
    assert str(python) == str(compiled)
    assert_same_logs(python.log, compiled.log)
    assert compiled.log.meta["loop"] == "compiled"
    assert compiled.log.meta["loop_note"].startswith("handed to the Python loop at t = ")
    return python


@pytest.fixture(scope="module")
def ur5():
    return ffct.load_robot(example_robot_urdf("ur5"))


def _setup(robot, controller, plan):
    return scenario("endpoint").build(robot, controller, Imperfections(), paper_pd(), None, None,
                                      plan)


def test_a_dynamic_singularity_stops_both_loops_at_the_same_step(ur5):
    model = ur5.model.copy()
    model.velocityLimit[:] = np.inf  # the speeds alone do not stop it
    free = ffct.Robot(model, "free-flyer", endpoints=ur5.endpoints)
    setup = _setup(free, "full", plan_endpoint(free, task="position", radius=0.10, period=5.0))
    err = stops(lambda b: Simulator(setup.plant, setup.tracker.step, setup.monitors, backend=b),
                SimulationSettings(10.0, 1000.0, 60.0), start=(setup.q0, setup.v0))
    assert isinstance(err, ffct.DynamicSingularityError)


def test_damping_takes_over_in_both_loops(ur5):
    model = ur5.model.copy()
    model.velocityLimit[:] = np.inf
    free = ffct.Robot(model, "free-flyer", endpoints=ur5.endpoints)
    plan = plan_endpoint(free, task="position", radius=0.10, period=5.0)
    logs = []
    for backend in ("python", "native"):
        setup = _setup(free, "full", plan)  # a fresh tracker: damping replaces its controller
        sim = Simulator(setup.plant, setup.tracker.step, setup.monitors, backend=backend,
                        on_singular="damp")
        logs.append(sim.run(setup.q0, setup.v0, SimulationSettings(4.0, 1000.0, 60.0)))
    assert logs[0].meta["damped"] == logs[1].meta["damped"] != []
    assert_same_logs(*logs)


def test_a_joint_over_its_speed_limit_stops_both_loops():
    kinova = ffct.load_robot(example_robot_urdf("kinova"))
    setup = _setup(kinova, "simplified", plan_endpoint(kinova))
    err = stops(lambda b: Simulator(setup.plant, setup.tracker.step, setup.monitors, backend=b),
                SimulationSettings(2.0, 1000.0, 60.0), start=(setup.q0, setup.v0))
    assert isinstance(err, (ffct.JointSpeedLimitError, ffct.ControlInstabilityError))


def test_a_growing_error_stops_both_loops():
    """The paper's gains at 10 Hz: the sampled loop is unstable, the watch sees it grow."""
    paper = ffct.catalog.load("planar-two-arm")
    model = paper.model.copy()
    model.velocityLimit[:] = np.inf  # the speeds alone do not stop it
    robot = ffct.Robot(model, "planar", endpoints=paper.endpoints)
    setup = scenario("endpoint").build(robot, "full", Imperfections(), paper_pd())
    err = stops(lambda b: Simulator(setup.plant, setup.tracker.step, setup.monitors, backend=b),
                SimulationSettings(10.0, 1000.0, 10.0), start=(setup.q0, setup.v0))
    assert isinstance(err, ffct.ControlInstabilityError)
    assert "grew from" in str(err)


def test_an_overflow_stops_both_loops():
    """Stiff joint springs under semi-implicit Euler overflow within one control period."""
    imp = Imperfections(spring=1e9)
    setup = scenario("endpoint").build("planar-two-arm", "full", imp, paper_pd())
    err = stops(lambda b: Simulator(setup.plant, setup.tracker.step, setup.monitors, imp,
                                    backend=b),
                SimulationSettings(2.0, 1000.0, 10.0, "euler"), start=(setup.q0, setup.v0))
    assert "the motion ran away between two control steps" in str(err)


@pytest.mark.parametrize("delay", [False, True])
def test_unstable_integration_stops_both_loops_by_the_energy(delay):
    """Semi-implicit Euler at 20 Hz physics on the paper's robot: energy from nowhere."""
    imp = Imperfections(delay=delay)
    setup = scenario("endpoint").build("spacecraft-dual-7dof", "simplified", imp, paper_pd())
    settings = SimulationSettings(10.0, 20.0, 20.0, "euler")
    results = []
    for backend in ("python", "native"):
        sim = Simulator(setup.plant, setup.tracker.step, setup.monitors, imp, backend=backend)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                results.append(sim.run(setup.q0, setup.v0, settings))
            except ffct.SimulationDivergedError as exc:
                results.append(exc)
    python, compiled = results
    assert type(python) is type(compiled)
    if isinstance(python, Exception):
        assert str(python) == str(compiled)
        python, compiled = python.log, compiled.log
    assert_same_logs(python, compiled)


def test_the_progress_callback_sees_the_same_last_time():
    setup = scenario("endpoint").build("planar-two-arm", "full", Imperfections(), paper_pd())
    seen = {}
    for backend in ("python", "native"):
        times: list[float] = []
        Simulator(setup.plant, setup.tracker.step, setup.monitors, backend=backend).run(
            setup.q0, setup.v0, SimulationSettings(1.0, 1000.0, 60.0), progress=times.append)
        seen[backend] = times
    assert seen["native"][-1] == seen["python"][-1] == pytest.approx(1.0)  # the time reached
    assert set(seen["native"]) <= set(seen["python"])


@pytest.mark.parametrize("every", [1, 7])
def test_a_log_of_every_nth_sample(every):
    """log_every: the same rows, and the same stop, in both loops."""
    imp = Imperfections(position_noise=1e-3, seed=2)
    setup = scenario("endpoint").build("planar-two-arm", "full", imp, paper_pd())
    settings = SimulationSettings(2.0, 1000.0, 60.0, log_every=every)
    python, compiled = both(setup, imp, settings)
    assert len(python.t) == 120 // every + (1 if 120 % every else 0) + 1
    assert_same_logs(python, compiled)
    paper = ffct.catalog.load("planar-two-arm")
    model = paper.model.copy()
    model.velocityLimit[:] = np.inf
    robot = ffct.Robot(model, "planar", endpoints=paper.endpoints)
    setup = scenario("endpoint").build(robot, "full", imp, paper_pd())
    err = stops(lambda b: Simulator(setup.plant, setup.tracker.step, setup.monitors, imp,
                                    backend=b),
                SimulationSettings(10.0, 1000.0, 10.0, log_every=every),
                start=(setup.q0, setup.v0))
    assert 0.0 <= err.time - err.log.t[-1] <= every / 10.0 + 1e-9  # the last row logged


def test_a_log_too_large_for_memory_stays_on_python():
    setup = scenario("endpoint").build("spacecraft-dual-7dof", "full", Imperfections(),
                                       paper_pd())
    sim = Simulator(setup.plant, setup.tracker.step, setup.monitors)
    loop, note = sim._loop_choice(None, SimulationSettings(3e4, 1000.0, 60.0))
    assert loop == "python"
    assert note.startswith("its log (") and "spooled to disk by the Python loop" in note
    assert sim._loop_choice(None, SimulationSettings(3e4, 1000.0, 60.0, log_every=100))[0] == \
        "compiled"


@pytest.mark.parametrize("robot,controller", list(itertools.islice(ENDPOINT, 0, None, 3)))
def test_a_mass_error_is_the_controllers_model(robot, controller):
    imp = Imperfections(mass_error=0.05)
    setup = scenario("endpoint").build(robot, controller, imp, paper_pd())
    assert setup.controller.robot is not setup.plant.robot
    python, compiled = both(setup, imp, SimulationSettings(1.0, 1000.0, 60.0))
    assert_same_logs(python, compiled)
