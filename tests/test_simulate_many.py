"""Many runs at once: simulate_many stacks the one-by-one runs' logs, bit for bit."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct import _native
from ffct.errors import ConfigurationError
from ffct.simulation.batch import STACKED, simulate_many
from ffct.simulation.imperfections import Imperfections
from ffct.simulation.scenarios import scenario
from ffct.simulation.scenarios.paper import paper_pd
from ffct.simulation.simulator import SimulationSettings, Simulator

pytestmark = [pytest.mark.skipif(not _native.available, reason="no compiled step"),
              pytest.mark.filterwarnings("ignore::ffct.FfctWarning")]

NOISE = Imperfections(position_noise=1e-3, rate_noise=2e-3, seed=4)


def starts(robot, q0, n, seed=0):
    rng = np.random.default_rng(seed)
    return np.array([pin.integrate(robot.model, q0, 0.02 * rng.standard_normal(robot.nv))
                     for _ in range(n)])


def one_by_one(make, q0s, v0, settings):
    sim = make()
    out = []
    for q in q0s:
        try:
            out.append((sim.run(q, v0, settings), None))
        except ffct.SimulationDivergedError as exc:
            out.append((exc.log, exc))
    return out


def assert_batch_is(batch, runs):
    assert len(batch) == len(runs)
    for i, (log, err) in enumerate(runs):
        assert batch.lengths[i] == len(log.t)
        for f in STACKED:
            got = getattr(batch, f)[i]
            assert np.array_equal(got[:len(log.t)], getattr(log, f), equal_nan=True), f
            assert np.all(np.isnan(got[len(log.t):]))
        assert (batch.errors[i] is None) == (err is None)
        if err is not None:
            assert str(batch.errors[i]) == str(err)


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_one_simulator_many_starts_with_noise(threads):
    """The sensor's generator is drawn from in run order, as by successive runs."""
    setup = scenario("endpoint").build("spacecraft-dual-7dof", "simplified", NOISE, paper_pd())
    q0s = starts(setup.plant.robot, setup.q0, 5)
    settings = SimulationSettings(1.0, 1000.0, 60.0)

    def make():
        return Simulator(setup.plant, setup.tracker.step, setup.monitors, NOISE)

    runs = one_by_one(make, q0s, setup.v0, settings)
    batch = simulate_many(make(), q0s, setup.v0, settings, threads=threads)
    assert_batch_is(batch, runs)
    assert batch.t.shape == (61,) and batch.q.shape == (5, 61, setup.plant.robot.model.nq)
    assert all(log.meta["loop"] == "compiled" for log in batch.logs)


def test_runs_that_stop_are_kept_and_the_noise_stays_in_order():
    """Every run diverges (10 Hz control): each is handed to Python, the others redone."""
    paper = ffct.catalog.load("planar-two-arm")
    model = paper.model.copy()
    model.velocityLimit[:] = np.inf
    robot = ffct.Robot(model, "planar", endpoints=paper.endpoints)
    setup = scenario("endpoint").build(robot, "full", NOISE, paper_pd())
    q0s = starts(robot, setup.q0, 3)
    settings = SimulationSettings(6.0, 1000.0, 10.0)

    def make():
        return Simulator(setup.plant, setup.tracker.step, setup.monitors, NOISE)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        runs = one_by_one(make, q0s, setup.v0, settings)
        done = []
        batch = simulate_many(make(), q0s, setup.v0, settings, threads=2,
                              progress=lambda k, n: done.append((k, n)))
    assert all(err is not None for _, err in runs)
    assert_batch_is(batch, runs)
    assert done == [(1, 3), (2, 3), (3, 3)]


def test_different_simulators_compiled_or_not():
    setup = scenario("endpoint").build("planar-two-arm", "full", Imperfections(), paper_pd())
    settings = SimulationSettings(0.5, 1000.0, 60.0)
    sims = [Simulator(setup.plant, setup.tracker.step, setup.monitors),
            Simulator(setup.plant, lambda t, q, v: setup.tracker.step(t, q, v), setup.monitors),
            Simulator(setup.plant, setup.tracker.step, setup.monitors, backend="python")]
    batch = simulate_many(sims, setup.q0, setup.v0, settings, threads=2)
    assert [log.meta["loop"] for log in batch.logs] == ["compiled", "python", "python"]
    for i, sim in enumerate(sims):
        assert np.array_equal(batch.q[i], sim.run(setup.q0, setup.v0, settings).q)


def test_bad_batches_are_refused():
    setup = scenario("endpoint").build("planar-two-arm", "full", Imperfections(), paper_pd())
    sim = Simulator(setup.plant, setup.tracker.step, setup.monitors)
    with pytest.raises(ConfigurationError, match=r"2 simulators for 3 runs"):
        simulate_many([sim, sim], np.tile(setup.q0, (3, 1)))
    with pytest.raises(ConfigurationError, match=r"q0: expected shape \(8,\) or"):
        simulate_many(sim, np.zeros((2, 5)))
    with pytest.raises(ConfigurationError, match="threads: must be an integer >= 1"):
        simulate_many(sim, setup.q0, threads=0)
