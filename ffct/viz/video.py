"""GIF and MP4 of a run, for papers and slides, drawn with matplotlib.

- Planar robots: the top view of the paper's Fig. 5 and 8, on the air-bearing
  table (its outline drawn; the paper gives no size, :data:`TABLE_SIZE` is ours):
  the body as its equivalent box, the arms as links between the joints, the
  object as its box, and each monitored frame's commanded (dotted) and actual
  (solid, drawn as far as the current time) paths and the body's path.
- 3D robots: a stick figure in perspective with the body's box and its frame
  (x red, y green, z cyan, labelled), the same paths in 3D.

GIFs are written with Pillow (a matplotlib dependency); MP4 needs ``imageio-ffmpeg``
(the ``viz`` extra), which ships an ffmpeg binary.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError, FfctError
from ffct.executor import Progress
from ffct.robot import Robot
from ffct.simulation.plots import stays_put
from ffct.simulation.simulator import SimulationLog
from ffct.viz.geometry import OBJECT_RGBA, equivalent_box
from ffct.viz.runs import (
    BODY_PATH_RGBA,
    LogRobot,
    frame_indices,
    log_meta,
    log_robot,
    monitor_rgba,
)

__all__ = ["FORMATS", "TABLE_SIZE", "animate", "render_frames"]

#: Air-bearing table outline [m] (x, y), centred on the body's start. Assumed.
TABLE_SIZE = (1.6, 1.4)
#: Output formats by file suffix.
FORMATS = (".gif", ".mp4")

_BODY = (0.62, 0.16, 0.12)
_ARM = (0.16, 0.36, 0.78)
_EDGES = ((0, 1), (1, 3), (3, 2), (2, 0), (4, 5), (5, 7), (7, 6), (6, 4),
          (0, 4), (1, 5), (2, 6), (3, 7))


def _box_corners(pose: pin.SE3, edges: np.ndarray) -> np.ndarray:
    """The 8 corners of a box of ``edges`` at ``pose`` (world), (8, 3)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return (pose.rotation @ (0.5 * signs * edges).T).T + pose.translation


class _Kinematics:
    """World positions of what a frame draws, at one configuration."""

    def __init__(self, lr: LogRobot) -> None:
        self.lr = lr
        robot = lr.robot
        self.model = robot.model
        self.data = self.model.createData()
        inertia = self.model.inertias[robot.body_joint_id]
        edges, axes = equivalent_box(inertia.mass, inertia.inertia)
        self.body_edges = np.maximum(edges, 0.05)
        self.body_local = pin.SE3(axes, inertia.lever)
        self.object = None
        for g in lr.geometry.visual.geometryObjects:
            if g.name in lr.geometry.object_names:
                self.object = (g.parentJoint, g.placement, 2.0 * g.geometry.halfSide)

    def at(self, q: np.ndarray) -> dict[str, object]:
        robot, data = self.lr.robot, self.data
        pin.framesForwardKinematics(self.model, data, q)
        body = data.oMi[robot.body_joint_id]
        arms = []
        for arm in robot.arms:
            pts = [data.oMi[j].translation.copy() for j in arm.joint_ids]
            pts.append(data.oMf[arm.endpoint_id].translation.copy())
            arms.append(np.array(pts))
        out: dict[str, object] = {"body": body.copy(), "arms": arms,
                                  "body_box": _box_corners(body * self.body_local,
                                                           self.body_edges)}
        if self.object is not None:
            joint, placement, edges = self.object
            out["object"] = _box_corners(data.oMi[joint] * placement, edges)
        return out


def _figure(planar: bool, size_px: int) -> tuple[object, object]:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise FfctError("GIF and MP4 need matplotlib: pip install 'ffct[plot]'") from None
    dpi = 100
    fig = Figure(figsize=(size_px / dpi, size_px / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    if planar:
        ax = fig.add_axes((0.11, 0.09, 0.86, 0.80))
    else:
        ax = fig.add_axes((0.0, 0.0, 1.0, 0.90), projection="3d")
    return fig, ax


def _limits(log: SimulationLog, frames: list[dict[str, object]], planar: bool,
            ) -> tuple[np.ndarray, np.ndarray]:
    pts = [np.concatenate([*f["arms"], f["body_box"]]) for f in frames]  # type: ignore[misc]
    pts.append(log.position.reshape(-1, 3))
    allp = np.concatenate(pts)
    allp = allp[np.all(np.isfinite(allp), axis=1)]
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    if planar:
        start = log.body_position[0]
        half = np.array(TABLE_SIZE) / 2
        lo[:2] = np.minimum(lo[:2], start[:2] - half)
        hi[:2] = np.maximum(hi[:2], start[:2] + half)
    centre, span = (lo + hi) / 2, float(np.max(hi - lo))
    margin = 0.04 * span if planar else 0.0
    return centre - span / 2 - margin, centre + span / 2 + margin


def render_frames(log: SimulationLog, robot: str | Robot | None = None, fps: float = 12.0,
                  speed: float = 1.0, size_px: int = 480, title: str = "",
                  ) -> Iterator[np.ndarray]:
    """The frames of a run's animation as RGB images, (size_px, size_px, 3) uint8.

    Args:
        log: The run.
        robot: The robot, if the log's metadata does not name it.
        fps: Frames per second of the video (at ``speed``, a frame every
            ``speed / fps`` simulated seconds).
        speed: Playback speed (1: real time).
        size_px: Width and height [px].
        title: Title (default: scenario / robot / controller).

    Raises:
        ConfigurationError: Bad ``fps``, ``speed`` or ``size_px``, or a robot that
            does not match the log.
    """
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise ConfigurationError("speed", f"must be finite and positive, got {speed!r}")
    if not (isinstance(size_px, int) and 64 <= size_px <= 4096):
        raise ConfigurationError("size_px", f"must be an integer in 64..4096, got {size_px!r}")
    lr = log_robot(log, robot)
    idx, times = frame_indices(log.t, fps / speed)
    kin = _Kinematics(lr)
    frames = [kin.at(log.q[i]) for i in idx]
    planar = lr.robot.base == "planar"
    fig, ax = _figure(planar, size_px)
    lo, hi = _limits(log, frames, planar)
    meta = log_meta(log)
    head = title or " / ".join(meta[k] for k in ("scenario", "robot", "controller") if k in meta)
    speed_note = f", {speed:g}x speed" if speed != 1.0 else ""
    scene = _Scene(ax, log, frames[0], lo, hi, planar)
    heading = fig.suptitle("", fontsize=9)  # type: ignore[attr-defined]
    for f, i, t in zip(frames, idx, times, strict=True):
        scene.update(f, int(i))
        heading.set_text(f"{head}\nt = {t:5.2f} s{speed_note}")
        fig.canvas.draw()  # type: ignore[attr-defined]
        rgba = np.asarray(fig.canvas.buffer_rgba())  # type: ignore[attr-defined]
        yield rgba[:, :, :3].copy()


def _dark(rgba: tuple[float, ...]) -> tuple[float, float, float]:
    return tuple(0.55 * c for c in rgba[:3])  # type: ignore[return-value]


def _footprint(corners: np.ndarray) -> np.ndarray:
    """The convex hull of a box's corners seen from above, (n, 2)."""
    from scipy.spatial import ConvexHull

    xy = corners[:, :2]
    return xy[ConvexHull(xy).vertices]


class _Scene:
    """The artists of one animation: static ones drawn once, moving ones updated."""

    def __init__(self, ax: object, log: SimulationLog, first: dict[str, object],
                 lo: np.ndarray, hi: np.ndarray, planar: bool) -> None:
        from matplotlib.patches import Polygon, Rectangle

        self.ax, self.log, self.planar = ax, log, planar
        dims = 2 if planar else 3
        a = ax  # type: ignore[assignment]
        if planar:
            start = log.body_position[0]
            w, h = TABLE_SIZE
            a.add_patch(Rectangle((start[0] - w / 2, start[1] - h / 2), w, h, facecolor="0.96",
                                  edgecolor="0.35", lw=1.2, ls="--",
                                  label="air-bearing table (size assumed)"))
            self.body = a.add_patch(Polygon(_footprint(first["body_box"]), closed=True,
                                            color=_BODY, alpha=0.85, label="body"))
            self.object = (a.add_patch(Polygon(_footprint(first["object"]), closed=True,
                                               color=OBJECT_RGBA[:3], alpha=0.9,
                                               label="object", zorder=5))
                           if "object" in first else None)
        else:
            self.body = [a.plot([], [], [], "-", color=_BODY, lw=1.4,
                                label="body" if n == 0 else None)[0] for n in range(12)]
            self.frame = [a.plot([], [], [], "-", color=c, lw=1.8,
                                 label="body frame x, y, z" if c == "r" else None)[0]
                          for c in ("#d62728", "#2ca02c", "#17becf")]
            self.frame_labels = [a.text(0, 0, 0, n, fontsize=7, color=c) for n, c in
                                 zip("xyz", ("#d62728", "#2ca02c", "#17becf"), strict=True)]
            self.object = ([a.plot([], [], [], "-", color=OBJECT_RGBA[:3], lw=1.6,
                                   label="object" if n == 0 else None)[0] for n in range(12)]
                           if "object" in first else None)
            self.axis_length = 0.3 * float(np.max(hi - lo))
        empty = [[]] * dims
        self.arms = [a.plot(*empty, "-o", color=_ARM, lw=3.0 if planar else 2.5,
                            ms=3.5 if planar else 2.5, label="arms" if n == 0 else None,
                            zorder=4)[0] for n in range(len(first["arms"]))]  # type: ignore[arg-type]
        self.paths = []
        for j, label in enumerate(log.labels):
            rgba = monitor_rgba(j)
            ref = log.reference_position[:, j]
            if stays_put(log, j):  # a held frame: a star, its path would be invisible
                a.plot(*log.position[0, j, :dims], "*", color=rgba, ms=12, mec="k", mew=0.5,
                       zorder=8, ls="none", label=f"{label}: stays within 2 mm")
                self.paths.append(None)
                continue
            if np.any(np.isfinite(ref)):
                a.plot(*ref[:, :dims].T, ":", color=_dark(rgba), lw=1.4, zorder=6)
            self.paths.append(a.plot(*empty, "-", color=rgba, lw=1.6, zorder=7,
                                     label=f"{label}: actual (commanded dotted)")[0])
        moved = float(np.abs(log.body_position - log.body_position[0]).max())
        body_label = (f"body origin path ({1e3 * moved:.2g} mm at most)" if moved < 0.02
                      else "body origin path")
        self.body_path = a.plot(*empty, "-", color=BODY_PATH_RGBA, lw=1.2, zorder=7,
                                marker="." if moved < 0.02 else None, ms=3,
                                label=body_label)[0]
        a.set_xlim(lo[0], hi[0])
        a.set_ylim(lo[1], hi[1])
        a.tick_params(labelsize=7 if planar else 6)
        a.set_xlabel("x [m]", fontsize=8)
        a.set_ylabel("y [m]", fontsize=8)
        if planar:
            a.set_aspect("equal")
            a.legend(fontsize=6.5, loc="lower left", framealpha=0.85)
        else:
            a.set_zlim(lo[2], hi[2])
            a.set_zlabel("z [m]", fontsize=8)
            a.set_box_aspect((1, 1, 1))
            a.view_init(elev=22, azim=-55)
            a.legend(fontsize=6, loc="upper left", framealpha=0.85)

    def update(self, f: dict[str, object], i: int) -> None:
        log = self.log
        for line, pts in zip(self.arms, f["arms"], strict=True):  # type: ignore[call-overload]
            if self.planar:
                line.set_data(pts[:, 0], pts[:, 1])
            else:
                line.set_data_3d(*pts.T)
        for j, line in enumerate(self.paths):
            if line is None:
                continue
            p = log.position[: i + 1, j]
            line.set_data(p[:, 0], p[:, 1]) if self.planar else line.set_data_3d(*p.T)
        b = log.body_position[: i + 1]
        self.body_path.set_data(b[:, 0], b[:, 1]) if self.planar else \
            self.body_path.set_data_3d(*b.T)
        if self.planar:
            self.body.set_xy(_footprint(f["body_box"]))  # type: ignore[attr-defined, arg-type]
            if self.object is not None:
                self.object.set_xy(_footprint(f["object"]))  # type: ignore[attr-defined, arg-type]
            return
        for line, (a, c) in zip(self.body, _EDGES, strict=True):  # type: ignore[arg-type]
            line.set_data_3d(*f["body_box"][[a, c]].T)  # type: ignore[index]
        body: pin.SE3 = f["body"]  # type: ignore[assignment]
        for k, (line, text) in enumerate(zip(self.frame, self.frame_labels, strict=True)):
            tip = body.translation + self.axis_length * body.rotation[:, k]
            line.set_data_3d(*np.array([body.translation, tip]).T)
            text.set_position_3d(tip)
        if self.object is not None:
            for line, (a, c) in zip(self.object, _EDGES, strict=True):  # type: ignore[arg-type]
                line.set_data_3d(*f["object"][[a, c]].T)  # type: ignore[index]


def animate(log: SimulationLog, path: str | Path, robot: str | Robot | None = None,
            fps: float = 12.0, speed: float = 1.0, size_px: int = 480, title: str = "",
            colors: int = 96, progress: Progress | None = None) -> Path:
    """Write a GIF (Pillow) or MP4 (imageio-ffmpeg) of a run; see :func:`render_frames`.

    Args:
        log: The run.
        path: Output file, ``.gif`` or ``.mp4``.
        robot: The robot, if the log's metadata does not name it.
        fps: Frames per second.
        speed: Playback speed (1: real time).
        size_px: Width and height [px] (even, for MP4).
        title: Title.
        colors: Palette size of a GIF (smaller files with fewer colours).
        progress: ``progress(done_frames, frames)``, as each frame is drawn and
            encoded (an MP4's frames go to ffmpeg one by one; a GIF's are quantized
            one by one, then written in one pass).

    Raises:
        ConfigurationError: An unknown suffix (the message lists the formats).
        FfctError: MP4 without imageio-ffmpeg.
    """
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise ConfigurationError("out", f"unknown video format '{out.suffix}'; formats are: "
                                 f"{', '.join(FORMATS)} (and .html, see ffct.viz)")
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg
        except ImportError:
            raise FfctError("MP4 needs imageio-ffmpeg: pip install 'ffct[viz]' (or write a "
                            ".gif)") from None
        size_px += size_px % 2
        writer = imageio_ffmpeg.write_frames(str(out), (size_px, size_px), fps=fps,
                                             macro_block_size=2, quality=7)
        writer.send(None)
        try:
            for frame in _counted(render_frames(log, robot, fps, speed, size_px, title),
                                  frame_count(log, fps, speed), progress):
                writer.send(np.ascontiguousarray(frame))
        finally:
            writer.close()
        return out
    from PIL import Image

    images = [Image.fromarray(frame).quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
              for frame in _counted(render_frames(log, robot, fps, speed, size_px, title),
                                    frame_count(log, fps, speed), progress)]
    images[0].save(out, save_all=True, append_images=images[1:], loop=0, optimize=True,
                   duration=int(round(1000.0 / fps)))
    return out


def _counted(frames: Iterator[np.ndarray], total: int, progress: Progress | None,
             ) -> Iterator[np.ndarray]:
    """``frames``, reporting ``progress(done, total)`` once each has been consumed."""
    if progress is not None:
        progress(0, total)
    for done, frame in enumerate(frames, 1):
        yield frame
        if progress is not None:
            progress(done, total)


def frame_count(log: SimulationLog, fps: float, speed: float = 1.0) -> int:
    """Number of frames :func:`animate` writes for ``log``."""
    return int(frame_indices(log.t, fps / speed)[0].size) if math.isfinite(fps) else 0
