"""Pictures of robots and of simulated runs: the robot of a log, its paths, its frames.

- :func:`log_robot`: the robot (and grasped object) a :class:`SimulationLog` was
  recorded on, from its metadata (``robot``, ``scenario``), also for logs read back
  from ``log_*.npz``.
- :func:`frame_indices`: the log samples shown at a given frame rate.
- :func:`view_html` / :func:`animation_html`: self-contained HTML files (meshcat).

Colours are the same in every picture: body red, arms blue, object green; each
monitored frame has its own colour, solid for the actual path and dotted for the
commanded one; the body's path is dark red.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffct.errors import ConfigurationError
from ffct.executor import Progress
from ffct.robot import Robot
from ffct.simulation.simulator import SimulationLog
from ffct.viz.geometry import (
    OBJECT_RGBA,
    ObjectShape,
    RobotGeometry,
    robot_geometry,
)

__all__ = ["LogRobot", "animation_html", "frame_indices", "log_meta", "log_robot",
           "monitor_rgba", "part_colors", "run_geometry", "view_html"]

#: Colours of the monitored frames' paths, in monitor order.
MONITOR_RGBA = ((0.90, 0.45, 0.05, 1.0), (0.10, 0.60, 0.20, 1.0), (0.55, 0.20, 0.70, 1.0),
                (0.05, 0.60, 0.70, 1.0))
BODY_PATH_RGBA = (0.45, 0.05, 0.05, 1.0)


def monitor_rgba(j: int) -> tuple[float, float, float, float]:
    """Colour of the ``j``-th monitored frame."""
    return MONITOR_RGBA[j % len(MONITOR_RGBA)]


def log_meta(log: SimulationLog) -> dict[str, str]:
    """``robot``, ``scenario`` and ``controller`` of a log.

    They come from its metadata dict, or from the text that a log read back from
    ``.npz`` carries.
    """
    meta = log.meta
    out = {k: str(meta[k]) for k in ("robot", "scenario", "controller") if k in meta}
    text = str(meta.get("text", ""))
    for key in ("robot", "scenario", "controller"):
        if key not in out:
            found = re.search(rf"'{key}': '([^']*)'", text)
            if found:
                out[key] = found.group(1)
    return out


@dataclass(frozen=True)
class LogRobot:
    """The robot of a log, ready to draw.

    Attributes:
        geometry: The robot (``geometry.robot``, the model ``log.q`` lives on) and its
            visual geometry (with the object's box in a cooperative run).
        scenario: Scenario name, or "" if unknown.
    """

    geometry: RobotGeometry
    scenario: str = ""

    @property
    def robot(self) -> Robot:
        """The robot whose configurations the log holds."""
        return self.geometry.robot


def log_robot(log: SimulationLog, robot: str | Robot | None = None,
              stick: bool = False) -> LogRobot:
    """The robot a log was recorded on.

    Args:
        log: A log (in memory or read with :meth:`SimulationLog.load_npz`).
        robot: Override: a catalog name or URDF path, or a robot (default: the log's
            robot recipe, rebuilt exactly; a log without one names its robot in its
            metadata). A cooperative run's robot is its assembly (robot + object),
            rebuilt from the scenario.
        stick: Draw a stick figure.

    Raises:
        ConfigurationError: The log names no robot and none was given, or the
            robot's configuration size differs from the log's.
        RobotFileChangedError: The recorded URDF file changed since the run or is gone.
        RecipeError: A recorded recipe that is malformed or does not replay.
    """
    from ffct import catalog
    from ffct.robot import RobotRecipe

    meta = log_meta(log)
    scenario = meta.get("scenario", "")
    obj = None
    recipe = None
    if robot is None and log.robot_recipe is not None:
        recipe = RobotRecipe.from_dict(log.robot_recipe)
    if isinstance(robot, Robot):
        rob = robot
    elif recipe is not None and scenario != "cooperative":
        rob = recipe.load()
    else:
        name = robot or (recipe.name if recipe is not None else meta.get("robot"))
        if not name:
            raise ConfigurationError("robot", "the log does not say which robot it was "
                                     "recorded on; name one (a catalog robot or a URDF path)")
        if scenario == "cooperative":
            from ffct.simulation.scenarios.cooperative import cooperative_system

            system = cooperative_system(str(name))
            rob = system.assembly
            obj = ObjectShape(system.object_frame, system.object.mass, system.object.com,
                              system.object.inertia)
        else:
            rob = catalog.load(str(name))
    nq = log.q.shape[1]
    if rob.nq != nq:
        raise ConfigurationError("robot", f"the log's configurations have {nq} entries but "
                                 f"'{rob.name}' has nq = {rob.nq}; name the robot the log "
                                 "was recorded on")
    return LogRobot(robot_geometry(rob, obj, stick=stick), scenario)


def run_geometry(robot: str | Robot, scenario: str = "", stick: bool = False) -> RobotGeometry:
    """What a run of ``scenario`` on ``robot`` draws: the robot, or its assembly.

    Args:
        robot: A catalog name or URDF path, or a robot (drawn as it is).
        scenario: The scenario; a cooperative run's robot (by name) is its assembly
            (robot + object, the object drawn as its box), rebuilt from the scenario.
        stick: Draw a stick figure.
    """
    from ffct import catalog

    obj = None
    if isinstance(robot, Robot):
        rob = robot
    elif scenario == "cooperative":
        from ffct.simulation.scenarios.cooperative import cooperative_system

        system = cooperative_system(str(robot))
        rob = system.assembly
        obj = ObjectShape(system.object_frame, system.object.mass, system.object.com,
                          system.object.inertia)
    else:
        rob = catalog.load(str(robot))
    return robot_geometry(rob, obj, stick=stick)


def frame_indices(t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Log samples to show at ``fps`` frames per simulated second.

    Returns:
        ``(indices, times)``: the sample nearest to each uniformly spaced frame time,
        and those frame times [s] (the first sample to the last).
    """
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise ConfigurationError("fps", f"must be finite and positive, got {fps!r}")
    t = np.asarray(t, dtype=float)
    count = max(2, int(round((t[-1] - t[0]) * fps)) + 1)
    times = np.linspace(t[0], t[-1], count)
    idx = np.clip(np.searchsorted(t, times), 0, t.size - 1)
    left = np.clip(idx - 1, 0, t.size - 1)
    idx = np.where(np.abs(t[left] - times) <= np.abs(t[idx] - times), left, idx)
    return idx, times


def part_colors(geometry: RobotGeometry) -> dict[str, tuple[float, ...]]:
    """The colours the body and the arms are drawn in, for a legend.

    Returns:
        ``{"body": rgba, "arms": rgba}`` for the parts drawn with primitive shapes
        (boxes, cylinders: their URDF material's colour); parts drawn with mesh files
        (whose colours come from the files) are left out.
    """
    robot, out, meshed = geometry.robot, {}, set()
    for g in geometry.visual.geometryObjects:
        if g.name in geometry.object_names:
            continue
        part = "body" if g.parentJoint == robot.body_joint_id else "arms"
        if Path(g.meshPath).suffix:  # a mesh file
            meshed.add(part)
        elif part not in out:
            out[part] = tuple(float(c) for c in g.meshColor)
    return {part: out[part] for part in ("body", "arms") if part in out}


def _legend(log: SimulationLog, lr: LogRobot) -> list[tuple[str, tuple[float, ...]]]:
    items: list[tuple[str, tuple[float, ...]]] = list(part_colors(lr.geometry).items())
    if lr.geometry.object_names:
        items.append(("object", OBJECT_RGBA))
    for j, label in enumerate(log.labels):
        items.append((f"{label} (line: actual, dots: commanded)", monitor_rgba(j)))
    items.append(("body path", BODY_PATH_RGBA))
    return items


def view_html(robot: Robot | RobotGeometry, path: str | Path, q: np.ndarray | None = None,
              title: str = "") -> Path:
    """Write an HTML page showing ``robot`` at ``q`` (default: its ready configuration).

    Raises:
        FfctError: meshcat is missing.
    """
    from ffct import catalog
    from ffct.viz.html import scene_html

    geometry = robot if isinstance(robot, RobotGeometry) else robot_geometry(robot)
    rob = geometry.robot
    q = catalog.ready_configuration(rob) if q is None else rob.check_q(q)
    legend = list(part_colors(geometry).items())
    page = scene_html(geometry, q, title=title or rob.name, legend=legend)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    return out


def animation_html(log: SimulationLog, path: str | Path, robot: str | Robot | None = None,
                   speed: float = 1.0, fps: float = 30.0, title: str = "",
                   stick: bool = False, progress: Progress | None = None) -> Path:
    """Write an HTML page that plays ``log`` offline (play/pause, scrubbing, speed).

    The robot moves through the logged configurations; every monitored frame's
    actual path is a line and its commanded path dots, with a sphere at the
    current commanded point; the body's path is a dark red line; a cooperative
    run's object is drawn as its box.

    Args:
        log: The run.
        path: Output ``.html``.
        robot: The robot, if the log's metadata does not name it.
        speed: Playback speed (1: real time).
        fps: Frames per simulated second.
        title: Caption (default: scenario / robot / controller).
        stick: Draw a stick figure.
        progress: ``progress(done_frames, frames)`` as frames are recorded.

    Raises:
        ConfigurationError: Bad ``fps`` or ``speed``, or a robot that does not match.
        FfctError: meshcat is missing.
    """
    from ffct.viz.html import Marker, Track, scene_html

    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise ConfigurationError("speed", f"must be finite and positive, got {speed!r}")
    lr = log_robot(log, robot, stick=stick)
    idx, times = frame_indices(log.t, fps)
    tracks, markers = [], []
    size = 0.015 if lr.robot.base == "planar" else 0.03
    for j, label in enumerate(log.labels):
        rgba = monitor_rgba(j)
        ref = log.reference_position[:, j]
        tracks.append(Track(f"{label} (actual)", log.position[:, j], rgba))
        if np.any(np.all(np.isfinite(ref), axis=1)):
            tracks.append(Track(f"{label} (commanded)", ref, rgba, dotted=True))
            markers.append(Marker(f"target{j}", np.nan_to_num(ref[idx]), rgba, size))
    tracks.append(Track("body path", log.body_position, BODY_PATH_RGBA))
    meta = log_meta(log)
    caption = title or " / ".join(meta[k] for k in ("scenario", "robot", "controller")
                                  if k in meta)
    if speed != 1.0:
        caption += f" ({speed:g}x speed)"
    page = scene_html(lr.geometry, log.q[idx], times, speed=speed, tracks=tracks,
                      markers=markers, title=caption, legend=_legend(log, lr),
                      progress=progress)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    return out
