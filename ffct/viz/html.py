"""Self-contained HTML scenes on Pinocchio's ``MeshcatVisualizer``: no server, no network.

Pinocchio's visualizer talks to a ``meshcat.Visualizer``; here that visualizer's
window *records* the meshcat commands instead of sending them to a server. The
commands (robot meshes, paths, an animation clip per geometry) are written, with
meshcat's own viewer (``main.min.js``, shipped in the ``meshcat`` package), into one
HTML file that plays offline. meshcat's control panel gives play/pause/reset, a time
scrubber and the playback speed (``timeScale``); open, it stands in a column beside the
view, never over the robot.

The page also exposes a small API for scripts and tests, ``window.ffct``:
``seek(t)`` and ``time()`` (simulated seconds), ``play()``, ``pause()``, ``duration`` (simulated
seconds), ``speed``, ``viewer`` (the ``MeshCat.Viewer``: its three.js scene, camera and
renderer) and ``ready`` (true once the scene is loaded); and reads URL
parameters: ``?t=2.5`` pauses at simulated time 2.5 s, ``?hide=robot,paths`` hides
groups (``robot``, ``paths``, ``markers``, ``table``), ``?controls=0`` closes the
control panel.

The ``viz`` extra installs meshcat (``pip install 'ffct[viz]'``).
"""

from __future__ import annotations

import base64
import gzip
import html
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.errors import FfctError
from ffct.executor import Progress
from ffct.viz.geometry import RobotGeometry

__all__ = ["Marker", "Track", "scene_html"]

ROOT = "pinocchio"  # meshcat node of the robot (under /meshcat)


@dataclass(frozen=True)
class Track:
    """A path drawn in the scene.

    Attributes:
        name: Node name (unique) and legend text.
        points: Positions [m], world frame, (N, 3); NaN rows are dropped.
        rgba: Colour.
        dotted: Draw points (commanded paths) instead of a line (actual paths).
    """

    name: str
    points: np.ndarray
    rgba: tuple[float, float, float, float]
    dotted: bool = False


@dataclass(frozen=True)
class Marker:
    """A small sphere that moves with the animation (e.g. the commanded point).

    Attributes:
        name: Node name (unique).
        positions: One position per animation frame [m], world frame, (F, 3).
        rgba: Colour.
        radius: [m].
    """

    name: str
    positions: np.ndarray
    rgba: tuple[float, float, float, float]
    radius: float


def _meshcat():  # noqa: ANN202 - the meshcat module
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import umsgpack
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as exc:
        raise FfctError("HTML scenes need meshcat: pip install 'ffct[viz]' "
                        f"({exc.name} is missing)") from None
    return meshcat, umsgpack, MeshcatVisualizer


class _RecordingWindow:
    """A meshcat window that keeps the commands instead of sending them to a server."""

    def __init__(self) -> None:
        self.commands: list[dict] = []

    def send(self, command: object) -> None:
        self.commands.append(command.lower())  # type: ignore[attr-defined]


def _hex(rgba: Sequence[float]) -> int:
    r, g, b = (int(round(255 * float(c))) for c in rgba[:3])
    return (r << 16) + (g << 8) + b


def _camera(points: np.ndarray, planar: bool) -> tuple[np.ndarray, np.ndarray]:
    """Target and camera offset (world frame) that frame ``points``."""
    lo, hi = np.nanmin(points, axis=0), np.nanmax(points, axis=0)
    target = (lo + hi) / 2
    extent = max(float(np.max(hi - lo)), 0.4)
    direction = np.array([-0.35, -0.9, 1.6]) if planar else np.array([1.3, -1.5, 0.8])
    return target, 1.6 * extent * direction / np.linalg.norm(direction)


def _table(meshcat: object, vis: object, points: np.ndarray, z: float) -> None:
    """A grey table-top outline under a planar robot (with a 0.5 m grid)."""
    g = meshcat.geometry  # type: ignore[attr-defined]
    lo, hi = np.nanmin(points[:, :2], axis=0) - 0.4, np.nanmax(points[:, :2], axis=0) + 0.4
    corners = np.array([[lo[0], lo[1], z], [hi[0], lo[1], z], [hi[0], hi[1], z],
                        [lo[0], hi[1], z], [lo[0], lo[1], z]]).T
    vis["table/outline"].set_object(g.Line(g.PointsGeometry(corners.astype(np.float32)),
                                           g.LineBasicMaterial(color=0x555555)))
    segs = []
    for x in np.arange(np.ceil(lo[0] / 0.5) * 0.5, hi[0], 0.5):
        segs += [[x, lo[1], z], [x, hi[1], z]]
    for y in np.arange(np.ceil(lo[1] / 0.5) * 0.5, hi[1], 0.5):
        segs += [[lo[0], y, z], [hi[0], y, z]]
    if segs:
        vis["table/grid"].set_object(g.LineSegments(
            g.PointsGeometry(np.array(segs, dtype=np.float32).T),
            g.LineBasicMaterial(color=0xbbbbbb)))


def _tracks(meshcat: object, vis: object, tracks: Sequence[Track], size: float) -> None:
    g = meshcat.geometry  # type: ignore[attr-defined]
    for i, tr in enumerate(tracks):
        pts = np.asarray(tr.points, dtype=float)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if len(pts) < 2:
            continue
        node = vis[f"paths/{i}"]
        if tr.dotted:  # meshcat's points take per-vertex colours; every other one drawn
            pts = pts[::3]
            dark = 0.55 * np.asarray(tr.rgba[:3], np.float32)
            colors = np.tile(dark[:, None], (1, len(pts)))
            node.set_object(g.Points(g.PointsGeometry(pts.T.astype(np.float32), colors),
                                     g.PointsMaterial(size=size)))
        else:
            node.set_object(g.Line(g.PointsGeometry(pts.T.astype(np.float32)),
                                   g.LineBasicMaterial(color=_hex(tr.rgba))))


def scene_html(geometry: RobotGeometry, qs: np.ndarray, frame_times: np.ndarray | None = None,
               *, speed: float = 1.0, tracks: Sequence[Track] = (),
               markers: Sequence[Marker] = (), title: str = "",
               legend: Sequence[tuple[str, tuple[float, ...]]] = (),
               progress: Progress | None = None) -> str:
    """An HTML page showing the robot at ``qs[0]``, or playing ``qs`` as an animation.

    Args:
        geometry: The robot and its visual geometry.
        qs: Configurations, (F, nq) for F animation frames, or (nq,) for a still.
        frame_times: Simulated time of each frame [s], (F,), uniformly spaced
            (required when F > 1).
        speed: Playback speed (1: real time; 0.5: half speed).
        tracks: Paths to draw (static). A planar robot's paths and markers are drawn
            4 cm above the arms' plane, so that the object does not hide them.
        markers: Spheres that move with the frames.
        title: Caption above the scene.
        legend: ``(text, rgba)`` entries of the caption's colour legend.
        progress: ``progress(done_frames, frames)``, as the animation's frames are
            recorded.

    Raises:
        FfctError: meshcat is missing, or inconsistent frames.
    """
    meshcat, umsgpack, MeshcatVisualizer = _meshcat()
    robot = geometry.robot
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    if qs.shape[1] != robot.nq:
        raise FfctError(f"configurations have {qs.shape[1]} entries; '{robot.name}' has "
                        f"nq = {robot.nq}")
    frames = len(qs)
    if frames > 1:
        if frame_times is None or len(frame_times) != frames:
            raise FfctError("an animation needs one time per frame")
        dt = float(np.mean(np.diff(frame_times)))
        if not dt > 0 or not speed > 0:
            raise FfctError(f"frame times must increase and the speed be positive (dt = "
                            f"{dt:g} s, speed = {speed:g})")
    window = _RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    viz = MeshcatVisualizer(robot.model, geometry.visual, geometry.visual)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROOT)
    viz.display(qs[0])

    data = robot.model.createData()
    gdata = pin.GeometryData(geometry.visual)
    samples = qs[np.linspace(0, frames - 1, min(frames, 40)).round().astype(int)]
    pts = []
    for q in samples:
        pin.updateGeometryPlacements(robot.model, data, geometry.visual, gdata, q)
        pts += [m.translation.copy() for m in gdata.oMg]
    pts += [p for tr in tracks for p in np.asarray(tr.points)[::10]]
    points = np.array(pts, dtype=float)
    points = points[np.all(np.isfinite(points), axis=1)]
    planar = robot.base == "planar"
    if planar:
        lift = np.array([0.0, 0.0, 0.04])
        tracks = [Track(t.name, np.asarray(t.points) + lift, t.rgba, t.dotted) for t in tracks]
        markers = [Marker(m.name, np.asarray(m.positions) + lift, m.rgba, m.radius)
                   for m in markers]
    target, offset = _camera(points, planar)
    if planar:
        _table(meshcat, vis, points, z=float(np.nanmin(points[:, 2])) - 0.1)
    _tracks(meshcat, vis, tracks, size=0.012 if planar else 0.02)
    g = meshcat.geometry
    for mk in markers:
        vis[f"markers/{mk.name}"].set_object(g.Sphere(mk.radius),
                                             g.MeshLambertMaterial(color=_hex(mk.rgba)))
        vis[f"markers/{mk.name}"].set_transform(pin.SE3(np.eye(3), mk.positions[0]).homogeneous)
    vis.set_transform(pin.SE3(np.eye(3), -target).homogeneous)  # the camera orbits `target`
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])])
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])  # RGB in [0, 1]
    vis["/Background"].set_property("bottom_color", [0.86, 0.88, 0.91])

    duration = 0.0
    if frames > 1:
        rate = 1.0 / dt  # frames per simulated second
        anim = meshcat.animation.Animation(default_framerate=rate * speed)
        if progress is not None:
            progress(0, frames)
        for i, q in enumerate(qs):
            with anim.at_frame(vis, i) as frame:
                viz.viewer = frame  # record the placements instead of sending them
                viz.display(q)
                for mk in markers:
                    frame[f"markers/{mk.name}"].set_transform(
                        pin.SE3(np.eye(3), mk.positions[i]).homogeneous)
            if progress is not None:
                progress(i + 1, frames)
        viz.viewer = vis
        vis.set_animation(anim, play=True, repetitions=0)  # 0: loop forever
        duration = float(frame_times[-1] - frame_times[0])  # type: ignore[index]
    # each command msgpack-encoded behind its 4-byte length, all gzip-compressed
    blobs = [umsgpack.packb(c) for c in window.commands]
    stream = b"".join(len(b).to_bytes(4, "little") + b for b in blobs)
    packed = gzip.compress(stream, compresslevel=9, mtime=0)
    payload = base64.b64encode(packed).decode("ascii")
    return _page(payload, title, legend, duration, speed,
                 float(frame_times[0]) if frame_times is not None and frames > 1 else 0.0,
                 meshcat)


def _page(commands: str, title: str, legend: Sequence[tuple[str, tuple[float, ...]]],
          duration: float, speed: float, t0: float, meshcat: object) -> str:
    js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text(  # type: ignore[attr-defined]
        encoding="utf-8")
    items = "".join(
        f'<span><i style="background:rgb({",".join(str(int(255 * c)) for c in rgba[:3])})">'
        f"</i>{html.escape(text)}</span>" for text, rgba in legend)
    config = json.dumps({"duration": duration, "speed": speed, "t0": t0})
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title or 'ffct')}</title>
<style>
body {{ margin: 0; font: 13px sans-serif; display: flex; height: 100vh; overflow: hidden; }}
#scene {{ flex: 1 1 auto; min-width: 0; height: 100vh; position: relative; }}
#panel {{ flex: 0 0 auto; height: 100vh; overflow-y: auto; background: #1a1a1a; }}
#panel .dg.main {{ position: static !important; }}
#panel.closed {{ position: absolute; right: 0; top: 0; height: auto; background: none; }}
#caption {{ position: absolute; left: 8px; top: 6px; max-width: 60%; color: #222;
  background: rgba(255,255,255,0.8); padding: 4px 8px; border-radius: 4px; }}
#caption span {{ margin-right: 10px; white-space: nowrap; }}
#caption i {{ display: inline-block; width: 10px; height: 10px; margin-right: 4px; }}
#clock {{ font-family: monospace; }}
</style></head>
<body><div id="scene"><div id="caption"><b>{html.escape(title)}</b> <span id="clock">\
</span><br>{items}</div></div><div id="panel"></div>
<script>{js}</script>
<script>
(function () {{
  const config = {config};
  const scene = document.getElementById("scene"), panel = document.getElementById("panel");
  const viewer = new MeshCat.Viewer(scene);
  // meshcat's control panel open: a column of its own beside the view (never over the
  // robot), the view's canvas the window's width less the panel's; closed: its one-line
  // "Open Controls" bar over the view's top right corner, the view the window's width
  panel.appendChild(viewer.gui.domElement);
  function layout() {{
    const open = !viewer.gui.closed;
    panel.classList.toggle("closed", !open);
    panel.style.width = open ? viewer.gui.domElement.offsetWidth + "px" : "";
    viewer.set_3d_pane_size();
  }}
  panel.addEventListener("click", () => setTimeout(layout, 0));
  layout();
  const clock = document.getElementById("clock");
  const api = {{duration: config.duration, speed: config.speed, ready: false, viewer}};
  window.ffct = api;
  function start() {{
    const anim = viewer.animator;
    api.seek = t => {{ anim.pause(); anim.seek((t - config.t0) / config.speed); show(t); }};
    api.play = () => anim.play();
    api.pause = () => anim.pause();
    api.time = () => anim.actions.length ? config.t0 + anim.actions[0].time * config.speed
                                         : config.t0;
    function show(t) {{
      if (config.duration > 0) clock.textContent = "t = " + t.toFixed(2) + " s";
    }}
    (function tick() {{ show(api.time()); requestAnimationFrame(tick); }})();
    const params = new URLSearchParams(location.search);
    for (const group of (params.get("hide") || "").split(",").filter(x => x)) {{
      const path = group === "robot" ? "/meshcat/{ROOT}" : "/meshcat/" + group;
      viewer.handle_command({{type: "set_property", path: path, property: "visible",
                             value: false}});
    }}
    if (params.get("controls") !== "0") viewer.gui.open();
    layout();
    if (params.has("t")) api.seek(parseFloat(params.get("t")));
    api.ready = true;
  }}
  // the meshcat commands, each msgpack-encoded behind its 4-byte length, gzip, base64
  const packed = Uint8Array.from(atob("{commands}"), ch => ch.charCodeAt(0));
  const stream = new Blob([packed]).stream().pipeThrough(new DecompressionStream("gzip"));
  new Response(stream).arrayBuffer().then(buffer => {{
    const bytes = new Uint8Array(buffer), view = new DataView(buffer);
    for (let at = 0; at < bytes.length;) {{
      const size = view.getUint32(at, true);
      viewer.handle_command_bytearray(bytes.subarray(at + 4, at + 4 + size));
      at += 4 + size;
    }}
    start();
  }});
}})();
</script></body></html>
"""
