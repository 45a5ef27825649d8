"""The camera of Figs. 7 and 10: quantization, measured errors, peak-to-peak over grids."""

from __future__ import annotations

import numpy as np
import pytest

from ffct.analysis.sensor import (
    grid_origins,
    measured_error,
    peak_to_peak_over_origins,
    quantize,
    sensed_points,
)
from ffct.errors import ConfigurationError
from ffct.simulation.scenarios import run_scenario

RES = (0.004, 0.010)


def test_quantize_by_hand():
    p = np.array([0.0061, 0.0149, 0.3])
    np.testing.assert_allclose(quantize(p, RES), [0.008, 0.010, 0.3], atol=1e-15)
    # origin (1, 2) mm: x 6.1 -> 1 + 4 = 5 mm, y 14.9 -> 2 + 10 = 12 mm
    np.testing.assert_allclose(quantize(p, RES, (0.001, 0.002)), [0.005, 0.012, 0.3],
                               atol=1e-15)
    with pytest.raises(ConfigurationError, match="expected two positive grid steps"):
        quantize(p, (0.004, 0.0))


def test_measured_error_is_the_mean_of_quantized_points_minus_the_reference():
    pts = np.array([[[0.0061, 0.0149, 0.0], [0.0139, -0.0051, 0.0]]])  # one sample, 2 points
    ref = np.array([[0.01, 0.0, 0.0]])
    # quantized: (8, 10) and (12, -10) mm; mean (10, 0) mm; minus (10, 0) mm
    np.testing.assert_allclose(measured_error(pts, ref, RES), [[0.0, 0.0, 0.0]], atol=1e-15)
    with pytest.raises(ConfigurationError, match=r"expected \(N, k, 3\) with N = 2"):
        measured_error(pts, np.zeros((2, 3)), RES)


def test_peak_to_peak_over_origins_on_a_ramp():
    n = 401
    pts = np.zeros((n, 1, 3))
    pts[:, 0, 0] = np.linspace(0.0, 0.02, n)  # x ramps 20 mm, y stays 0.3 mm
    pts[:, 0, 1] = 0.0003
    ref = np.zeros((n, 3))
    origins = np.array([[0.0, 0.0], [0.001, 0.005]])
    pp = peak_to_peak_over_origins(pts, ref, RES, origins)
    # grid at 0: x quantizes 0 .. 20 mm exactly, y stays in one cell
    np.testing.assert_allclose(pp[0], [0.020, 0.0], atol=1e-15)
    # grid at (1, 5) mm: x 0 -> 1 mm, 20 -> 21 mm (p-p 20 mm); y 0.3 mm -> 5 mm throughout
    np.testing.assert_allclose(pp[1], [0.020, 0.0], atol=1e-15)
    # a 2 mm shift of the grid: 0 and 20 mm fall on half cells, 2 .. 18 mm (numpy rounds
    # halves to even): the peak-to-peak of a quantized signal depends on the grid
    shifted = peak_to_peak_over_origins(pts, ref, RES, np.array([[0.002, 0.0]]))
    assert shifted[0, 0] == pytest.approx(0.016)
    o = grid_origins(RES, 1000, 4)
    assert o.shape == (1000, 2) and np.all((o >= 0) & (o < RES))
    np.testing.assert_array_equal(o, grid_origins(RES, 1000, 4))


def test_sensed_points_follow_the_log():
    run = run_scenario("endpoint", "planar-two-arm", "full", 1.0)
    pts = sensed_points(run.log, run.setup.plant.robot, ["right_tip"])
    j = run.log.labels.index("right endpoint (circle)")
    np.testing.assert_allclose(pts[:, 0], run.log.position[:, j], atol=1e-15)
