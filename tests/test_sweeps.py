"""Mass sweeps (Figs. 1 and 2), executors (serial, processes, Dask) and Monte Carlo."""

from __future__ import annotations

import os

import numpy as np
import pytest

import ffct
from ffct.analysis.monte_carlo import monte_carlo, perturbed_robot
from ffct.analysis.paper import Convention, paper_case
from ffct.analysis.sweeps import (
    OpenLoopSetup,
    SweepResult,
    configuration_grid,
    default_factors,
    mass_sweep,
    scaled_robot,
)
from ffct.errors import AnalysisError, ExecutorError, InvalidMassError, SweepFileError
from ffct.executor import (
    DaskExecutor,
    FuturesExecutor,
    ProcessExecutor,
    SerialExecutor,
    as_executor,
    chunk,
)

FACTORS = default_factors(13)


@pytest.fixture(scope="module")
def case():
    return paper_case()


@pytest.fixture(scope="module")
def body(case):
    return mass_sweep(case.setup, "body", FACTORS)


def test_default_factors_span_six_decades_through_one():
    f = default_factors()
    assert len(f) == 61 and f[0] == pytest.approx(1e-3) and f[-1] == pytest.approx(1e3)
    assert np.min(np.abs(f - 1.0)) < 1e-12
    assert np.allclose(np.diff(np.log10(f)), 0.1)
    with pytest.raises(AnalysisError, match="needs >= 2 points"):
        default_factors(1)


def test_body_sweep_shape_of_fig1(case, body):
    right = body.select("right_tip")
    assert right.T.shape == (13, 2, 2) and right.labels == ("right_tip.x", "right_tip.y")
    dev = right.max_deviation
    assert dev[-1] < 1e-5  # T -> I as the body grows heavy
    assert np.all(np.diff(dev[right.factors >= 0.1]) < 0)  # monotone above 0.1
    assert dev[0] > 0.03  # and no longer within 3% for a 50 g body
    k = right.nominal_point()
    assert right.factors[k] == pytest.approx(1.0)
    np.testing.assert_allclose(right.T[k], case.error().T, atol=1e-14)
    np.testing.assert_array_equal(body.f_nl, 0.0)  # at rest, no gravity


def test_within_gives_the_contiguous_range_around_nominal(body):
    right = body.select("right_tip")
    lo, hi = right.within(0.03)
    dev, f = right.max_deviation, right.factors
    inside = (f >= lo) & (f <= hi)
    assert np.all(dev[inside] <= 0.03)
    assert hi == f[-1] and dev[np.flatnonzero(f == lo)[0] - 1] > 0.03
    assert right.within(1e-9) is None


def test_closed_form_sweep_equals_forward_dynamics_sweep(case, body):
    s = case.setup
    cf = mass_sweep(OpenLoopSetup(s.robot, s.tasks, s.q, s.v, method="closed-form"), "body",
                    FACTORS)
    np.testing.assert_allclose(cf.T, body.T, atol=1e-10)


def test_body_mass_and_inertia_scaling_variants(case, planar):
    both = scaled_robot(planar, "body", 0.01)
    assert both.body_mass == pytest.approx(0.5) and both.body_inertia[2, 2] == pytest.approx(0.032)
    mass = scaled_robot(planar, "body-mass", 0.01)
    assert mass.body_mass == pytest.approx(0.5) and mass.body_inertia[2, 2] == pytest.approx(3.2)
    inertia = scaled_robot(planar, "body-inertia", 0.01)
    assert inertia.body_mass == pytest.approx(50.0)
    assert inertia.body_inertia[2, 2] == pytest.approx(0.032)
    errs = {p: case.setup.error(scaled_robot(planar, p, 1e-3)).block("right_tip").max_deviation
            for p in ("body", "body-mass", "body-inertia")}
    assert errs["body"] > errs["body-inertia"] > errs["body-mass"]  # both matter, together most
    with pytest.raises(AnalysisError, match="parameters are: body, body-mass"):
        scaled_robot(planar, "base", 2.0)
    with pytest.raises(InvalidMassError, match="positive and finite"):
        scaled_robot(planar, "body", -1.0)
    with pytest.raises(AnalysisError, match="has no payload to scale"):
        scaled_robot(planar, "payload", 2.0)


def test_payload_sweep_shape_of_fig2(planar):
    loaded = paper_case(Convention(payload="tip"))
    res = mass_sweep(loaded.setup, "payload", FACTORS).select("right_tip")
    no_payload = paper_case().error().T
    np.testing.assert_allclose(res.T[0], no_payload, atol=1e-5)  # 6.9 g: as if no payload
    np.testing.assert_allclose(res.T[-1], res.T[-2], atol=1e-4)  # saturates when heavy
    assert np.all(res.max_deviation < 0.01)  # "less than a percent"
    err = np.abs(res.T - np.eye(2))
    assert err[-1, 0, 0] < err[0, 0, 0] and err[-1, 1, 0] < err[0, 1, 0]  # these decrease
    # a massless arm transmits the controller's force to a point payload exactly
    light = paper_case(Convention(payload="tip"), robot=planar.with_scaled_masses(arms=1e-4))
    light_res = mass_sweep(light.setup, "payload", FACTORS)
    assert np.all(light_res.select("right_tip").max_deviation < 1e-5)
    # ... but the body takes the payload's reaction, which drags the held endpoint along:
    # its acceleration per unit commanded acceleration grows with the payload mass
    full = mass_sweep(loaded.setup, "payload", FACTORS)
    cross = np.abs(full.T[:, 0:2, 2:4]).reshape(len(full), -1).max(axis=1)
    assert np.all(np.diff(cross) > 0) and cross[-1] > 10 * cross[len(cross) // 2]


def test_controller_on_the_nominal_model_turns_a_sweep_into_a_mass_error_study(case):
    s = case.setup
    wrong = OpenLoopSetup(s.robot, s.tasks, s.q, controller="full",
                          controller_knows_masses=False)
    res = mass_sweep(wrong, "arms", [0.5, 1.0, 2.0])
    # a full-order controller modelling arms twice too light: T deviates, exact at 1
    np.testing.assert_allclose(res.T[1], np.eye(4), atol=1e-12)
    assert res.max_deviation[0] > 0.01 and res.max_deviation[2] > 0.01


def test_csv_round_trip(tmp_path, body):
    path = body.to_csv(tmp_path / "sub" / "body.csv")
    back = SweepResult.from_csv(path)
    for name in ("factors", "config_index", "T", "f_nl", "configurations"):
        np.testing.assert_array_equal(getattr(back, name), getattr(body, name))
    assert (back.labels, back.parameter, back.robot, back.controller, back.config_labels) == \
        (body.labels, "body", "planar-two-arm", "simplified", ("nominal",))
    text = path.read_text()
    assert "T[right_tip.x;right_tip.y]" in text and "max_deviation" in text


def test_csv_errors(tmp_path):
    with pytest.raises(SweepFileError, match="file not found"):
        SweepResult.from_csv(tmp_path / "missing.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("factor,T\n1,2\n")
    with pytest.raises(SweepFileError, match="missing the '# ffct sweep' first line"):
        SweepResult.from_csv(bad)
    bad.write_text("# ffct sweep\n# parameter: body\n# labels: a.x\nfactor,config\n1,0\n")
    with pytest.raises(SweepFileError, match="expected 5 columns for 1 labels"):
        SweepResult.from_csv(bad)


def test_configuration_grid_and_singular_points(case, planar):
    qs, labels = configuration_grid(planar, {"right_shoulder": [-45, 30],
                                             "right_elbow": [0, 90]},
                                    mirror={"left_shoulder": "right_shoulder",
                                            "left_elbow": "right_elbow"})
    assert qs.shape == (4, planar.nq)
    assert labels[1] == "right_shoulder=-45,right_elbow=90"
    np.testing.assert_allclose(qs[1], case.setup.q)  # the paper's configuration
    res = mass_sweep(case.setup, "configuration", configurations=qs, config_labels=labels)
    dev = res.max_deviation
    assert np.isnan(dev[0]) and np.isnan(dev[2])  # straight elbow: singular, reported NaN
    assert dev[1] == pytest.approx(case.setup.error().max_deviation)
    with pytest.raises(ffct.ConfigurationError, match="which is not a grid axis"):
        configuration_grid(planar, {"right_elbow": [90]}, mirror={"left_elbow": "x"})


def test_mass_sweep_over_configurations_is_factor_major(case, planar):
    qs, labels = configuration_grid(planar, {"right_elbow": [60, 90]},
                                    mirror={"left_elbow": "right_elbow"})
    res = mass_sweep(case.setup, "body", [0.1, 1.0, 10.0], configurations=qs,
                     config_labels=labels)
    assert list(res.config_index) == [0, 1, 0, 1, 0, 1]
    sub = res.at_config(1)
    np.testing.assert_allclose(sub.factors, [0.1, 1.0, 10.0])
    assert sub.nominal_point(1) == 1


# ---------------------------------------------------------------- executors
def test_process_pool_gives_the_same_numbers(case, body):
    res = mass_sweep(case.setup, "body", FACTORS, executor=2)
    np.testing.assert_array_equal(res.T, body.T)
    assert isinstance(as_executor(2), ProcessExecutor)


def test_dask_local_cluster_gives_the_same_numbers(case, body):
    if os.environ.get("CI"):
        import distributed  # the dask extra is part of `make test`: never skip in CI
    else:
        distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        ex = as_executor(client)
        assert isinstance(ex, DaskExecutor) and ex.workers == 2
        seen = []
        res = mass_sweep(case.setup, "body", FACTORS, executor=client,
                         progress=lambda done, total: seen.append((done, total)))
        mc = monte_carlo(case.setup, 6, seed=3, executor=ex)
    np.testing.assert_array_equal(res.T, body.T)
    assert seen and seen[-1][0] == seen[-1][1]
    serial = monte_carlo(case.setup, 6, seed=3)
    np.testing.assert_array_equal(mc.simplification, serial.simplification)
    np.testing.assert_array_equal(mc.mass_error, serial.mass_error)


def test_as_executor_accepts_and_rejects():
    from concurrent.futures import ThreadPoolExecutor

    assert isinstance(as_executor(None), SerialExecutor)
    assert isinstance(as_executor(1), SerialExecutor)
    with ThreadPoolExecutor(2) as pool:
        ex = as_executor(pool)
        assert isinstance(ex, FuturesExecutor) and ex.workers == 2
        assert ex.map(abs, [-1, -2, 3]) == [1, 2, 3]
    with pytest.raises(ExecutorError, match="pass None \\(serial\\), a number of jobs"):
        as_executor("fast")
    with pytest.raises(ExecutorError, match="jobs must be >= 0"):
        as_executor(-2)
    with pytest.raises(ExecutorError, match="expected a dask.distributed Client"):
        DaskExecutor(object())


def test_chunks_cover_items_in_order():
    items = list(range(10))
    assert chunk(items, SerialExecutor()) == [[i] for i in items]  # progress item by item
    parts = chunk(items, ProcessExecutor(2))
    assert sum(parts, []) == items and 2 <= len(parts) <= 8
    assert max(map(len, parts)) - min(map(len, parts)) <= 1


# ---------------------------------------------------------------- Monte Carlo
def test_monte_carlo_separates_simplification_and_mass_errors(case):
    mc = monte_carlo(case.setup, 8, seed=1)
    assert len(mc) == 8 and mc.simplification.shape == (8, 4, 4) and mc.valid.all()
    right = mc.select("right_tip")
    assert right.simplification.shape == (8, 2, 2)
    assert np.all(right.simplification_error < 0.02)
    assert np.all(right.mass_error_error > 0)
    exact = monte_carlo(case.setup, 4, seed=1, mass_sigma=0.0)  # no mass error
    np.testing.assert_allclose(exact.mass_error, np.broadcast_to(np.eye(4), (4, 4, 4)),
                               atol=1e-12)
    np.testing.assert_allclose(exact.both, exact.simplification, atol=1e-12)
    np.testing.assert_array_equal(monte_carlo(case.setup, 8, seed=1).q, mc.q)  # seeded


def test_perturbed_robot_scales_each_joint(planar):
    factors = np.array([2.0, 1.0, 1.0, 0.5, 1.0])
    p = perturbed_robot(planar, factors)
    assert p.body_mass == pytest.approx(100.0)
    assert p.link_masses()["right_shoulder"] == pytest.approx(0.96)
    with pytest.raises(InvalidMassError, match="need 5 positive factors"):
        perturbed_robot(planar, [1.0])


def test_sweep_command_writes_csv_and_plots(tmp_path, capsys):
    from ffct.cli import main

    assert main(["sweep", "planar-two-arm", "--points", "5", "--out", str(tmp_path)]) == 0
    back = SweepResult.from_csv(tmp_path / "planar-two-arm_body.csv")
    assert len(back) == 5 and back.parameter == "body"
    assert (tmp_path / "planar-two-arm_body_right_tip.png").is_file()
    assert "<= 3% for factors" in capsys.readouterr().out
    assert main(["sweep", "planar-two-arm", "--parameter", "payload", "--payload",
                 "right_tip=heavy", "--out", str(tmp_path)]) == 2
    assert "--payload expects FRAME=KG" in capsys.readouterr().err
