"""Closed-loop Monte Carlo: per-link perturbations, reproducibility, one sample recomputed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ffct.analysis.closed_loop_mc import (
    COLUMNS,
    NOISE,
    closed_loop_monte_carlo,
    draw_link_factors,
    perturbed_links,
)
from ffct.analysis.experiments import named_controller, run_endpoint, trajectory_deviation
from ffct.catalog import load
from ffct.errors import AnalysisError, InvalidMassError
from ffct.executor import ProcessExecutor


def test_perturbed_links_scales_mass_and_inertia_separately():
    robot = load("planar-two-arm")
    mass = np.array([1.0, 1.02, 1.0, 0.99, 1.0])
    inertia = np.array([1.0, 1.0, 0.97, 1.0, 1.0])
    model = perturbed_links(robot, mass, inertia).model
    upper, lower = model.inertias[2], model.inertias[3]
    assert upper.mass == pytest.approx(1.92 * 1.02)
    assert upper.inertia[2, 2] == pytest.approx(0.02)  # about its centre of mass, kept
    assert lower.inertia[2, 2] == pytest.approx(0.012 * 0.97)
    np.testing.assert_allclose(upper.lever, [0.059, 0.002, 0.0])
    assert model.inertias[4].mass == pytest.approx(1.92 * 0.99)
    with pytest.raises(InvalidMassError, match="need 5 positive mass and 5 positive inertia"):
        perturbed_links(robot, mass[:4], inertia)


def test_draw_is_reproducible_and_normal():
    m, i, s = draw_link_factors(5, 4000, 0.01, 11)
    m2, i2, s2 = draw_link_factors(5, 4000, 0.01, 11)
    np.testing.assert_array_equal(m, m2)
    np.testing.assert_array_equal(s, s2)
    assert abs(m.mean() - 1.0) < 5e-4 and abs(m.std() - 0.01) < 5e-4
    assert abs(np.corrcoef(m.ravel(), i.ravel())[0, 1]) < 0.05  # independent


@pytest.fixture(scope="module")
def small():
    return closed_loop_monte_carlo("planar-two-arm", 3, seed=5, duration=2.5, chunk_size=2)


def test_a_sample_recomputed_by_hand(small):
    """Sample 1 from its recorded factors and seed, through run_endpoint directly."""
    robot = load("planar-two-arm")
    imp = replace(NOISE, seed=int(small.seeds[1]))
    model = perturbed_links(robot, small.mass_factors[1], small.inertia_factors[1])
    a = run_endpoint(robot, named_controller("full"), duration=2.5, imperfections=imp)
    b = run_endpoint(robot, named_controller("simplified"), duration=2.5, imperfections=imp)
    c = run_endpoint(robot, named_controller("full"), model=model, duration=2.5,
                     imperfections=imp)
    expected = [a.max_error(), b.max_error(), c.max_error(), trajectory_deviation(b, a),
                trajectory_deviation(c, a)]
    np.testing.assert_allclose(small.table[1], expected, rtol=1e-12)
    assert small.simplification_smaller == int(np.sum(small.column("d_simplification")
                                                      < small.column("d_mass_error")))


def test_results_do_not_depend_on_the_executor(small, tmp_path):
    again = closed_loop_monte_carlo("planar-two-arm", 3, seed=5, duration=2.5, chunk_size=2,
                                    executor=ProcessExecutor(2))
    np.testing.assert_allclose(again.table, small.table, rtol=1e-12)
    path = small.to_csv(tmp_path / "mc.csv")
    lines = path.read_text().splitlines()
    assert len(lines) == 4 and lines[0].startswith("sample,noise_seed,mass_factor_0")
    assert lines[0].endswith(",".join(f"{c} [m]" for c in COLUMNS))


def test_bad_arguments():
    with pytest.raises(AnalysisError, match="need samples >= 1, chunk_size >= 1 and 0 <= sigma"):
        closed_loop_monte_carlo(samples=0)
    with pytest.raises(AnalysisError, match="unknown column 'x'; columns are: error_full"):
        closed_loop_monte_carlo("planar-two-arm", 1, duration=0.5).column("x")


def test_a_local_dask_cluster_gives_the_serial_table_bit_for_bit(small):
    """Two worker processes, the robot loaded by name there, then a robot object scattered."""
    distributed = pytest.importorskip("distributed")
    robot = load("planar-two-arm")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        by_name = closed_loop_monte_carlo("planar-two-arm", 3, seed=5, duration=2.5,
                                          chunk_size=1, executor=client)
        shipped = closed_loop_monte_carlo(robot, 3, seed=5, duration=2.5, chunk_size=2,
                                          executor=client)
    np.testing.assert_array_equal(by_name.table, small.table)
    np.testing.assert_array_equal(shipped.table, small.table)
    assert shipped.robot == "planar-two-arm"


def test_a_robot_object_reaches_each_process_once(small):
    robot = load("planar-two-arm")
    again = closed_loop_monte_carlo(robot, 3, seed=5, duration=2.5, chunk_size=1,
                                    executor=ProcessExecutor(2))
    np.testing.assert_array_equal(again.table, small.table)
