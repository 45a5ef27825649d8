"""The exported HTML animation, opened offline in headless Chromium (software WebGL).

Screenshots at two animation times (driven by the page's ``?t=`` parameter) must
show the robot (pixels differ from the same view with the robot hidden, in the
middle of the picture where the camera looks) and must differ from each other.
Skipped when no Chromium is installed (``apt-get install -y chromium``).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("meshcat", reason="the viz extra (meshcat) is not installed")

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "chrome")
BROWSER = next((shutil.which(b) for b in BROWSERS if shutil.which(b)), None)
pytestmark = pytest.mark.skipif(BROWSER is None, reason="no Chromium found "
                                "(apt-get install -y chromium)")

#: Flags that give software WebGL (SwiftShader through ANGLE) with the network closed.
FLAGS = ("--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run", "--no-default-browser-check", "--hide-scrollbars",
         "--window-size=640,480", "--virtual-time-budget=4000")


def screenshot(page: Path, query: str, out: Path) -> np.ndarray:
    from PIL import Image

    profile = out.parent / f"profile-{out.stem}"
    cmd = [BROWSER, *FLAGS, f"--user-data-dir={profile}", f"--screenshot={out}",
           f"{page.resolve().as_uri()}?{query}"]
    subprocess.run(cmd, check=True, timeout=120, capture_output=True)
    return np.asarray(Image.open(out).convert("RGB"), dtype=np.int16)


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> Path:
    from ffct.simulation.scenarios import run_scenario
    from ffct.viz import animation_html

    log = run_scenario("endpoint", "planar-two-arm", "simplified", 3.0).log
    return animation_html(log, tmp_path_factory.mktemp("html") / "run.html", fps=20)


def test_page_is_self_contained(page):
    text = page.read_text(encoding="utf-8")
    assert "<script src=" not in text and "<link" not in text  # nothing to fetch
    assert "MeshCat.Viewer" in text and "window.ffct = api" in text
    assert page.stat().st_size < 2_000_000


def test_robot_drawn_and_moving_in_chromium(page, tmp_path):
    early = screenshot(page, "t=0.5&controls=0", tmp_path / "early.png")
    late = screenshot(page, "t=2.5&controls=0", tmp_path / "late.png")
    empty = screenshot(page, "t=2.5&controls=0&hide=robot,paths,markers", tmp_path / "bg.png")
    h, w, _ = late.shape
    centre = (slice(h // 5, 4 * h // 5), slice(w // 5, 4 * w // 5))
    robot = np.abs(late - empty).sum(axis=2) > 60
    assert robot[centre].mean() > 0.05  # the robot covers part of the middle
    assert robot[centre].sum() > 0.6 * robot.sum()  # ... and mostly there
    moved = np.abs(late - early).sum(axis=2) > 60
    assert moved.sum() > 300  # the arm moved between 0.5 s and 2.5 s
    assert not np.array_equal(early, late)
