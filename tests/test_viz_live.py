"""The live viewer, headless: the meshcat server starts, receives the frames, is closed."""

from __future__ import annotations

import asyncio
import urllib.error
import urllib.request

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.cli import main
from ffct.errors import ConfigurationError

pytest.importorskip("meshcat", reason="the 'viz' extra is not installed (pip install "
                    "'ffct[viz]')")

from ffct.simulation.scenarios import run_scenario  # noqa: E402
from ffct.viz.live import LiveViewer, has_display  # noqa: E402


def _scene(url: str) -> list[dict]:
    """What a browser gets from the server: the scene, as decoded meshcat commands."""
    import tornado.websocket
    import umsgpack

    async def grab() -> list[dict]:
        ws = await tornado.websocket.websocket_connect(url.replace("http://", "ws://")
                                                       .replace("/static/", "/"))
        out = []
        while True:
            try:
                message = await asyncio.wait_for(ws.read_message(), 1.0)
            except asyncio.TimeoutError:
                break
            if message is None:
                break
            out.append(umsgpack.unpackb(message))
        ws.close()
        return out

    return asyncio.run(grab())


@pytest.fixture
def headless(monkeypatch):
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "FFCT_LIVE"):
        monkeypatch.delenv(name, raising=False)


def test_server_streams_a_run_and_closes(planar, headless):
    viewer = LiveViewer(planar, mode="server", open_browser=False, realtime=False)
    try:
        assert viewer.mode == "server" and viewer.status.startswith("live view at http://")
        assert viewer.server_process.poll() is None  # running
        run_scenario("endpoint", "planar-two-arm", "full", 1.0,
                     observer=viewer.observer("full"))
        assert viewer.sent >= 1 and viewer.frames == 31  # 30 frames per simulated second
        viewer.flush()  # the last frame (the run is faster than the 30 frames/s sent)
        with urllib.request.urlopen(viewer.url, timeout=5) as page:  # the web page
            assert page.status == 200
        commands = _scene(viewer.url)
        # the body's box where Pinocchio puts it at the configuration last sent
        body = next(c for c in commands if c["type"] == "set_transform"
                    and c["path"].endswith("/visuals/body_0"))
        geometry, q = viewer.geometry, viewer.last_sent
        data, gdata = planar.model.createData(), pin.GeometryData(geometry.visual)
        pin.updateGeometryPlacements(planar.model, data, geometry.visual, gdata, q)
        g = geometry.visual.getGeometryId("body_0")
        sent = np.array(body["matrix"]).reshape(4, 4).T
        np.testing.assert_allclose(sent[:3, 3], gdata.oMg[g].translation, atol=1e-6)
        np.testing.assert_allclose(sent[:3, :3], gdata.oMg[g].rotation, atol=1e-6)
        assert not np.allclose(q, ffct.ready_configuration(planar))  # it moved
    finally:
        viewer.close()
    assert viewer.server_process.poll() is not None  # stopped
    with pytest.raises((urllib.error.URLError, ConnectionError, OSError)):
        urllib.request.urlopen(viewer.url, timeout=2)


def test_realtime_paces_a_run_to_the_wall_clock(planar, headless):
    import time

    with LiveViewer(planar, mode="server", open_browser=False) as viewer:
        start = time.perf_counter()
        run_scenario("endpoint", "planar-two-arm", "full", 0.5,
                     observer=viewer.observer("full"))
        assert time.perf_counter() - start >= 0.5
        assert viewer.sent >= 5


def test_without_a_display_the_frames_become_html(planar, headless, tmp_path):
    assert not has_display()
    viewer = LiveViewer(planar)
    assert viewer.mode == "html" and viewer.server_process is None
    assert viewer.status == ("live view: no display (DISPLAY is not set); the frames are "
                             "written as an HTML animation at the end")
    for label in ("full", "simplified"):
        run_scenario("endpoint", "planar-two-arm", label, 0.5, observer=viewer.observer(label))
    assert viewer.frames == 2 * 16
    out = viewer.finish(tmp_path)
    text = out.read_text()
    assert out.name == "live.html" and "MeshCat.Viewer" in text
    assert "planar-two-arm (full, then simplified)" in text


def test_display_shows_one_configuration(planar, headless, capsys):
    q = ffct.ready_configuration(planar)
    viewer = planar.display(q)
    line = capsys.readouterr().out.strip()
    assert line.startswith("live view: no display (DISPLAY is not set): wrote ")
    path = line.split("wrote ")[1].split(" instead")[0]
    assert "MeshCat.Viewer" in open(path).read()
    assert viewer.frames == 1
    with LiveViewer(planar, mode="server", open_browser=False) as live:
        planar.display(q, live)
        np.testing.assert_array_equal(live.last_sent, q)
    with pytest.raises(ConfigurationError, match="unknown live mode 'tv'"):
        LiveViewer(planar, mode="tv")


def test_cli_live_headless_writes_the_html(headless, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--live", "--duration", "0.5", "--controller", "full",
                 "--no-plots", "--quiet", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert ("live view: no display (DISPLAY is not set); the frames are written as an HTML "
            "animation at the end") in printed
    assert (out / "live.html").stat().st_size > 0


def test_cli_live_server_streams(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("FFCT_LIVE", "server")
    monkeypatch.delenv("DISPLAY", raising=False)
    import ffct.viz.live as live

    started = []
    original = live.LiveViewer._start

    def start(self, open_browser):  # noqa: ANN001 - records the viewer, opens no browser
        original(self, False)
        started.append(self)
    monkeypatch.setattr(live.LiveViewer, "_start", start)
    out = tmp_path / "run"
    assert main(["simulate", "--live", "--duration", "0.3", "--controller", "full",
                 "--no-plots", "--quiet", "--out", str(out)]) == 0
    assert "live view at http://127.0.0.1:" in capsys.readouterr().out
    (viewer,) = started
    assert viewer.sent >= 3 and viewer.server_process.poll() is not None  # closed at the end
    assert not (out / "live.html").exists()


def test_cli_view_live_headless_writes_the_page(headless, tmp_path, capsys):
    out = tmp_path / "view.html"
    assert main(["view", "planar-two-arm", "--live", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"live view: no display (DISPLAY is not set); writing {out} instead" in printed
    assert out.stat().st_size > 0
