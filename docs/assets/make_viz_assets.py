"""Regenerate the pictures under docs/assets/ (README top, the simulation docs page).

Run from the checkout: ``.venv/bin/python docs/assets/make_viz_assets.py``.
"""

from __future__ import annotations

from pathlib import Path

from PIL import Image

from ffct.simulation.scenarios import run_scenario
from ffct.viz import animate, animation_html, render_frames

HERE = Path(__file__).resolve().parent


def main() -> None:
    """Write the planar endpoint run (GIF, one frame, HTML) and the 3D one (HTML)."""
    planar = run_scenario("endpoint", "planar-two-arm", "simplified", 10.0).log
    print(animate(planar, HERE / "endpoint_planar.gif", fps=10, size_px=420, colors=64))
    frames = list(render_frames(planar, fps=1.0, size_px=560))
    Image.fromarray(frames[3]).save(HERE / "endpoint_planar_frame.png", optimize=True)
    print(HERE / "endpoint_planar_frame.png")
    print(animation_html(planar, HERE / "endpoint_planar.html", fps=30))
    dual = run_scenario("endpoint", "spacecraft-dual-7dof", "simplified", 10.0).log
    print(animation_html(dual, HERE / "endpoint_spacecraft_dual.html", fps=25))


if __name__ == "__main__":
    main()
