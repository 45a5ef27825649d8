"""The exported HTML animation, opened offline in headless Chromium (software WebGL).

Screenshots at two animation times (driven by the page's ``?t=`` parameter) must
show the robot (pixels differ from the same view with the robot hidden, in the
middle of the picture where the camera looks) and must differ from each other. At the
default window size of 1280 x 720, the robot's meshes projected through the page's own
camera must lie inside the view and outside meshcat's control panel. Skipped when no
Chromium is installed (``apt-get install -y chromium``).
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


#: Run after the page's own scripts, at each simulated time of ``TIMES``: the robot's
#: meshes projected through the page's camera (every vertex, world frame -> pixels of
#: the window), beside the rectangles of the control panel and of the view's canvas;
#: written into the DOM as JSON.
PROBE = """<script>
(function probe() {
  const api = window.ffct;
  if (!api || !api.ready) { setTimeout(probe, 50); return; }
  const v = api.viewer;
  const rect = e => { const r = e.getBoundingClientRect();
                      return {left: r.left, top: r.top, right: r.right, bottom: r.bottom}; };
  const seen = [];
  for (const t of TIMES) {
    api.seek(t);
    v.render();
    const canvas = v.renderer.domElement.getBoundingClientRect();
    let vertices = 0;
    const projected = node => {  // the pixel box of every vertex under a meshcat node
      const root = v.scene_tree.find(node).object;
      root.updateMatrixWorld(true);
      const p = root.position.clone();
      const box = {left: Infinity, top: Infinity, right: -Infinity, bottom: -Infinity};
      root.traverse(o => {
        const pos = o.geometry && o.geometry.attributes && o.geometry.attributes.position;
        if (!pos) return;
        for (let i = 0; i < pos.count; i++) {
          p.fromBufferAttribute(pos, i).applyMatrix4(o.matrixWorld).project(v.camera);
          const x = canvas.left + (p.x + 1) / 2 * canvas.width;
          const y = canvas.top + (1 - p.y) / 2 * canvas.height;
          box.left = Math.min(box.left, x); box.right = Math.max(box.right, x);
          box.top = Math.min(box.top, y); box.bottom = Math.max(box.bottom, y);
          if (node.length > 1) vertices++;
        }
      });
      return box;
    };
    seen.push({t, robot: projected(["meshcat", "pinocchio"]), scene: projected(["meshcat"]),
               vertices, canvas: rect(v.renderer.domElement), panel: rect(v.gui.domElement),
               window: [innerWidth, innerHeight]});
  }
  const out = document.createElement("pre");
  out.id = "probe";
  out.textContent = JSON.stringify(seen);
  document.body.appendChild(out);
})();
</script></body>"""

#: A page that reports the size of its window's viewport.
VIEWPORT = ('<html><body><script>document.body.innerHTML = "<pre id=probe>" + '
            'JSON.stringify([innerWidth, innerHeight]) + "</pre>";</script></body></html>')


def dump_probe(page: Path, tmp_path: Path, window: tuple[int, int]) -> object:
    """The JSON that ``page`` writes into ``<pre id="probe">`` in a ``window`` (pixels)."""
    import json
    import re

    flags = [f for f in FLAGS if not f.startswith("--window-size")]
    cmd = [BROWSER, *flags, f"--window-size={window[0]},{window[1]}",
           f"--user-data-dir={tmp_path / 'profile-probe'}", "--dump-dom", page.resolve().as_uri()]
    dom = subprocess.run(cmd, check=True, timeout=120, capture_output=True, text=True).stdout
    found = re.search(r'<pre id="probe">(.*?)</pre>', dom, re.S)
    assert found, dom[-2000:]
    return json.loads(found.group(1).replace("&quot;", '"'))


def probe(page: Path, times: list[float], tmp_path: Path, viewport: tuple[int, int]) -> list:
    """What :data:`PROBE` measures on ``page`` at ``times`` in a ``viewport`` (pixels).

    Headless Chromium's ``--dump-dom`` window has a frame of its own: the window is
    enlarged by the difference a first page measures, so that the viewport is
    ``viewport``.
    """
    calibration = tmp_path / "viewport.html"
    calibration.write_text(VIEWPORT, encoding="utf-8")
    inner = dump_probe(calibration, tmp_path, viewport)
    window = (2 * viewport[0] - inner[0], 2 * viewport[1] - inner[1])
    probed = tmp_path / f"probed-{page.name}"
    probed.write_text(page.read_text(encoding="utf-8").replace(
        "</body>", PROBE.replace("TIMES", str(list(times)))), encoding="utf-8")
    return dump_probe(probed, tmp_path, window)  # type: ignore[return-value]


def overlap(a: dict, b: dict) -> float:
    """Area [px^2] shared by two rectangles."""
    w = min(a["right"], b["right"]) - max(a["left"], b["left"])
    h = min(a["bottom"], b["bottom"]) - max(a["top"], b["top"])
    return max(w, 0.0) * max(h, 0.0)


def test_the_control_panel_never_covers_the_robot_at_1280x720(page, tmp_path):
    seen = probe(page, [0.0, 1.5, 3.0], tmp_path, (1280, 720))
    assert len(seen) == 3
    for at in seen:
        assert at["window"] == [1280, 720] and at["vertices"] > 100, at
        robot, panel, canvas = at["robot"], at["panel"], at["canvas"]
        assert panel["right"] - panel["left"] > 150 and panel["bottom"] - panel["top"] > 100
        assert overlap(robot, panel) == 0.0 and overlap(canvas, panel) == 0.0, at
        # the whole robot is in the view, which fills the window beside the panel
        assert canvas["left"] <= robot["left"] < robot["right"] <= canvas["right"], at
        assert canvas["top"] <= robot["top"] < robot["bottom"] <= canvas["bottom"], at
        assert canvas["right"] - canvas["left"] + panel["right"] - panel["left"] >= 1279
        assert robot["right"] - robot["left"] > 100  # drawn at a useful size
