"""Figures that read at a glance: shared scales, curves told apart, snapshots, Fig. 3."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from ffct.analysis.plots import coincident_with, plot_curves, shared_half_range  # noqa: E402
from ffct.simulation import plots  # noqa: E402
from ffct.viz import plot_block_diagram  # noqa: E402


def _pixels(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"), dtype=float)


def test_sweep_panels_share_a_scale_at_least_the_band():
    eye = np.eye(2)
    flat = eye + np.array([[6e-5, 3e-4], [2e-4, 1e-5]])  # T of Fig. 2: barely moves
    assert shared_half_range([flat[None]], eye, 0.01) == pytest.approx(0.015)
    wide = eye + np.array([[0.09, 0.0], [0.07, 0.0]])  # T of Fig. 1 at a light body
    assert shared_half_range([flat[None], wide[None]], eye, 0.01) == pytest.approx(0.09 * 1.12)


def test_coincident_curves_are_named_in_the_legend(tmp_path):
    x = np.logspace(-3, 3, 13)
    base = 3e-3 + 1e-4 * np.log10(x + 1)
    curves = {"nominal": base, "split": base * 1.005, "disc": base * (1 + x / 10)}
    assert coincident_with(curves) == {"split": "nominal"}
    out = plot_curves(tmp_path / "c.png", x, curves, xlabel="f", ylabel="dev", logy=True)
    assert _pixels(out).std() > 10


def test_snapshots_mark_a_held_endpoint_and_time_order(tmp_path):
    from ffct.simulation.scenarios import run_scenario

    run = run_scenario("endpoint", "planar-two-arm", "simplified", 2.0)
    log = run.log
    assert [plots.stays_put(log, j) for j in range(2)] == [True, False]
    out = plots.plot_snapshots(log, run.setup.plant.robot, tmp_path / "s.png")
    img = _pixels(out)
    h, w, _ = img.shape
    bar = img[h // 4: 3 * h // 4, int(0.85 * w): int(0.95 * w)]
    assert bar.std() > 20  # the time colour bar is there, not blank


def test_block_diagram(tmp_path):
    png = plot_block_diagram(tmp_path / "fig3.png")
    assert _pixels(png).std() > 10
    svg = plot_block_diagram(tmp_path / "fig3.svg", kp=50, kv=15).read_text()
    for text in ("model simplification", "PD feedback", "free-flying robot", "Kp = 50"):
        assert text in svg  # matplotlib keeps each text as a comment beside its glyphs
