"""See a run: an offline HTML animation, a GIF and one frame of a short simulation.

The paper's endpoint experiment on its Table 1 robot (left endpoint held, right one
on a circle), 4 s under the simplified controller, drawn three ways with
``ffct.viz``:

- ``run.html``: a self-contained page on Pinocchio's ``MeshcatVisualizer`` that
  plays the run in any browser, offline (no server, no network): play/pause, a time
  scrubber and the playback speed in its control panel; the endpoints' actual
  paths are lines, the commanded ones dots, the body's path a dark red line. URL
  parameters: ``run.html?t=2.5`` opens paused at t = 2.5 s, ``?controls=0`` closes
  the panel, ``?hide=paths`` hides groups (``robot``, ``paths``, ``markers``,
  ``table``).
- ``run.gif``: the paper's top view (Fig. 5) with the table outline, for slides
  (``.mp4`` works the same with imageio-ffmpeg).
- ``frame.png``: one frame of it, for a paper.

The same from the shell: ``ffct simulate --animate`` writes ``animation.html`` and
``animation.gif`` beside its logs, ``ffct animate LOG.npz --out run.gif`` draws any
saved log. The HTML needs the ``viz`` extra (``pip install 'ffct[viz]'``); without
it this script says so and exits.

Run: ``python animate_a_run.py [--out DIR]`` (default: a new temporary folder).
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> None:
    """Simulate 4 s and write the run as HTML, GIF and PNG into ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: a new temporary folder)")
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time [s]")
    args = parser.parse_args(argv)
    if importlib.util.find_spec("meshcat") is None:
        print("skipped: the viz extra is not installed (pip install 'ffct[viz]')")
        return

    from PIL import Image

    import ffct
    from ffct.viz import animate, animation_html, render_frames

    out = args.out or Path(tempfile.mkdtemp(prefix="ffct-animation-"))
    out.mkdir(parents=True, exist_ok=True)
    run = ffct.run_scenario("endpoint", robot="planar-two-arm", controller="simplified",
                            duration=args.duration)
    log = run.log  # what ffct simulate saves as log_simplified.npz
    print(f"simulated {log.t[-1]:.1f} s, {len(log.t)} control samples")

    html = animation_html(log, out / "run.html", fps=30)
    text = html.read_text(encoding="utf-8")
    assert "<script src=" not in text  # nothing to fetch: it plays offline
    print(f"wrote {html} ({html.stat().st_size / 1e6:.2f} MB): open it in a browser")

    gif = animate(log, out / "run.gif", fps=8, size_px=360, colors=64)
    with Image.open(gif) as im:
        frames = [np.asarray(im.seek(i) or im.convert("RGB")) for i in range(im.n_frames)]
    moving = np.abs(frames[0].astype(int) - frames[-1].astype(int)).max()
    print(f"wrote {gif} ({gif.stat().st_size / 1e6:.2f} MB, {len(frames)} frames)")
    assert len(frames) >= 8 * args.duration - 1 and moving > 0  # the robot moves

    frame = list(render_frames(log, fps=1.0, size_px=480))[2]   # the picture at t = 2 s
    Image.fromarray(frame).save(out / "frame.png")
    print(f"wrote {out / 'frame.png'}")


if __name__ == "__main__":
    main()
