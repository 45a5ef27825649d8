"""GIF and MP4 of runs, the robot of a log, and the view / animate commands."""

from __future__ import annotations

import numpy as np
import pytest

from ffct.cli import main
from ffct.errors import ConfigurationError
from ffct.simulation.simulator import SimulationLog
from ffct.viz import animate, frame_indices, log_meta, log_robot
from ffct.viz.video import frame_count


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict:
    from ffct.simulation.scenarios import run_scenario

    out = tmp_path_factory.mktemp("logs")
    runs = {"endpoint": run_scenario("endpoint", "planar-two-arm", "simplified", 2.0).log,
            "cooperative": run_scenario("cooperative", "planar-two-arm", "simplified",
                                        1.0).log}
    for name, log in runs.items():
        log.save_npz(out / f"log_{name}.npz")
    return {"dir": out, **runs}


def _gif_frames(path) -> list[np.ndarray]:
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        return [np.asarray(f.convert("RGB"), dtype=np.int16) for f in ImageSequence.Iterator(im)]


def test_frame_indices_are_uniform_in_time():
    t = np.arange(0, 601) / 60.0
    idx, times = frame_indices(t, 12.0)
    assert idx.size == 121 and times[-1] == pytest.approx(10.0)
    np.testing.assert_allclose(t[idx], times, atol=1 / 120)
    with pytest.raises(ConfigurationError, match="fps: must be finite and positive, got 0"):
        frame_indices(t, 0)


def test_gif_of_a_planar_run_has_every_frame_and_they_change(logs, tmp_path):
    log = logs["endpoint"]
    gif = animate(log, tmp_path / "run.gif", fps=10, size_px=200)
    frames = _gif_frames(gif)
    assert len(frames) == frame_count(log, 10) == 21
    assert frames[0].shape == (200, 200, 3)
    changed = [np.abs(a - b).sum(axis=2).astype(bool).sum()
               for a, b in zip(frames, frames[1:], strict=False)]
    assert min(changed) > 20  # the clock and the circling arm move in every frame
    assert np.abs(frames[0] - frames[-1]).sum(axis=2).astype(bool).sum() > 500


def test_half_speed_doubles_the_frames_and_3d_gif(logs, tmp_path):
    from ffct.simulation.scenarios import run_scenario

    log = logs["endpoint"]
    assert frame_count(log, 10, speed=0.5) == 41
    dual = run_scenario("endpoint", "spacecraft-dual-7dof", "simplified", 0.5).log
    frames = _gif_frames(animate(dual, tmp_path / "dual.gif", fps=10, size_px=160))
    assert len(frames) == 6
    assert np.abs(frames[0] - frames[-1]).sum() > 0


def test_mp4(logs, tmp_path):
    ffmpeg = pytest.importorskip("imageio_ffmpeg")
    path = animate(logs["endpoint"], tmp_path / "run.mp4", fps=10, size_px=161)
    reader = ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert meta["size"] == (162, 162) and meta["fps"] == 10
    assert sum(1 for _ in reader) == 21


def test_unknown_video_format(logs, tmp_path):
    with pytest.raises(ConfigurationError, match=r"unknown video format '.avi'; formats are: "
                       r"\.gif, \.mp4 \(and \.html, see ffct.viz\)"):
        animate(logs["endpoint"], tmp_path / "run.avi")


def test_log_read_back_names_its_robot_and_object(logs):
    log = SimulationLog.load_npz(logs["dir"] / "log_cooperative.npz")
    assert log_meta(log) == {"robot": "planar-two-arm", "scenario": "cooperative",
                             "controller": "simplified"}
    lr = log_robot(log)
    assert lr.robot.nq == log.q.shape[1] and lr.geometry.object_names


def test_log_robot_that_does_not_match(logs):
    with pytest.raises(ConfigurationError, match=r"the log's configurations have 8 entries but "
                       r"'spacecraft-7dof' has nq = 14; name the robot the log was recorded on"):
        log_robot(logs["endpoint"], "spacecraft-7dof")
    bare = SimulationLog(**{k: getattr(logs["endpoint"], k) for k in
                            logs["endpoint"].__dataclass_fields__
                            if k not in ("meta", "robot_recipe")})
    with pytest.raises(ConfigurationError, match="the log does not say which robot"):
        log_robot(bare)


def test_cli_animate_gif_and_errors(logs, tmp_path, capsys):
    src = str(logs["dir"] / "log_endpoint.npz")
    assert main(["animate", src, "--out", str(tmp_path / "a.gif"), "--fps", "5",
                 "--size", "120"]) == 0
    assert len(_gif_frames(tmp_path / "a.gif")) == 11
    assert main(["animate", src, "--out", str(tmp_path / "a.webm")]) == 2
    assert "ffct animate: error: --out: unknown format '.webm'; formats are: .html, .gif, " \
        ".mp4" in capsys.readouterr().err
    assert main(["animate", str(tmp_path / "none.npz"), "--out", "x.gif"]) == 2
    assert "log: no such file" in capsys.readouterr().err


def test_cli_view_and_animate_html(logs, tmp_path, capsys):
    pytest.importorskip("meshcat")
    out = tmp_path / "view.html"
    assert main(["view", "planar-two-arm", "--q", "left_elbow=-60", "--out", str(out)]) == 0
    assert "MeshCat.Viewer" in out.read_text(encoding="utf-8")
    assert main(["view", "planar-two-arm", "--q", "1", "2", "--out", str(out)]) == 2
    assert "--q: expected shape (8,), got (2,)" in capsys.readouterr().err
    assert main(["view", "planar-two-arm", "--q", "left_elbow=x", "--out", str(out)]) == 2
    assert "'left_elbow=x': the angle is not a number" in capsys.readouterr().err
    assert main(["view", "planar-two-arm", "--q", "1", "a=2", "--out", str(out)]) == 2
    assert "give either nq numbers or JOINT=DEG pairs, not both" in capsys.readouterr().err
    html = tmp_path / "coop.html"
    assert main(["animate", str(logs["dir"] / "log_cooperative.npz"), "--out", str(html)]) == 0
    assert "object (circle)" in html.read_text(encoding="utf-8")


def test_simulate_animate_writes_html_and_gif(tmp_path):
    pytest.importorskip("meshcat")
    out = tmp_path / "sim"
    assert main(["simulate", "--controller", "simplified", "--duration", "1", "--no-plots",
                 "--quiet", "--animate", "--out", str(out)]) == 0
    assert (out / "animation.html").stat().st_size > 100_000
    assert len(_gif_frames(out / "animation.gif")) == 13


def test_bad_arguments_and_missing_packages(logs, tmp_path, monkeypatch, capsys):
    import sys

    from ffct.errors import FfctError
    from ffct.viz import animation_html, plot_block_diagram, render_frames, robot_geometry
    from ffct.viz.html import scene_html

    log = logs["endpoint"]
    with pytest.raises(ConfigurationError, match="speed: must be finite and positive, got 0"):
        next(render_frames(log, speed=0))
    with pytest.raises(ConfigurationError, match=r"size_px: must be an integer in 64..4096, "
                       "got 10"):
        next(render_frames(log, size_px=10))
    with pytest.raises(ConfigurationError, match="speed: must be finite and positive, got -1"):
        animation_html(log, tmp_path / "x.html", speed=-1)
    geometry = log_robot(log).geometry
    with pytest.raises(FfctError, match=r"configurations have 3 entries; 'planar-two-arm' has "
                       r"nq = 8"):
        scene_html(geometry, np.zeros(3))
    with pytest.raises(FfctError, match="an animation needs one time per frame"):
        scene_html(geometry, log.q[:3])
    with pytest.raises(FfctError, match=r"frame times must increase and the speed be positive "
                       r"\(dt = 0 s, speed = 1\)"):
        scene_html(geometry, log.q[:3], np.zeros(3))
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    with pytest.raises(FfctError, match=r"MP4 needs imageio-ffmpeg: pip install 'ffct\[viz\]' "
                       r"\(or write a .gif\)"):
        animate(log, tmp_path / "x.mp4")
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(FfctError, match=r"HTML scenes need meshcat: pip install 'ffct\[viz\]' "
                       r"\(meshcat is missing\)"):
        scene_html(robot_geometry(geometry.robot), log.q[0])
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(FfctError, match=r"GIF and MP4 need matplotlib: pip install "
                       r"'ffct\[plot\]'"):
        next(render_frames(log))
    with pytest.raises(FfctError, match=r"the diagram needs matplotlib: pip install "
                       r"'ffct\[plot\]'"):
        plot_block_diagram(tmp_path / "d.png")


def test_cli_rejects_a_non_finite_q_and_a_non_log(tmp_path, capsys):
    assert main(["view", "planar-two-arm", "--q", *["nan"] * 8, "--out",
                 str(tmp_path / "v.html")]) == 2
    assert "--q: entries must be finite" in capsys.readouterr().err
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    assert main(["animate", str(junk), "--out", str(tmp_path / "a.gif")]) == 2
    assert capsys.readouterr().err == (f"ffct animate: error: '{junk}' is not a simulation log "
                                       "written by ffct simulate: not an .npz archive (a log "
                                       "is the zip of arrays that ffct simulate writes as "
                                       "log_*.npz; CSV logs cannot be read back)\n")
