"""``ffct animate``: play a simulation log as HTML (meshcat), GIF or MP4.

The log's robot is rebuilt from the recipe the run recorded
(:class:`~ffct.robot.recipe.RobotRecipe`): no ``--robot`` is needed, and a URDF file
that changed since the run (or is gone) is refused unless ``--robot`` names one.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from ffct.cli import command
from ffct.commands._args import add_robot_arguments, positive_float, positive_int, replay_robot
from ffct.commands._output import atomic_file
from ffct.errors import ConfigurationError

if TYPE_CHECKING:
    from ffct.robot import Robot
    from ffct.simulation.log import SimulationLog

SUFFIXES = (".html", ".gif", ".mp4")

#: Which log of a run folder is shown, first found first (``ffct simulate --animate``'s).
PREFERRED_LOGS = ("log_simplified.npz", "log_full.npz")


def _configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", help="a log_*.npz written by ffct simulate, or its output folder "
                               "(its simplified run, else its full-order run, else its first)")
    p.add_argument("--out", required=True, help="run.html (3D, offline), run.gif or run.mp4")
    add_robot_arguments(p, purpose="instead of the robot the run recorded (default: that "
                                   "one, rebuilt as it was)")
    p.add_argument("--speed", type=positive_float, default=1.0,
                   help="playback speed (1: real time)")
    p.add_argument("--fps", type=positive_float, default=None,
                   help="frames per second (default: 30 for HTML, 12 for GIF and MP4)")
    p.add_argument("--size", type=positive_int, default=480,
                   help="GIF/MP4 width and height [px]")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (bars are drawn on stderr when it is a terminal)")


def write_animation(log: object, out: Path, robot: object = None, speed: float = 1.0,
                    fps: float | None = None, size: int = 480, quiet: bool = False) -> Path:
    """Write ``log`` to ``out`` (the format from its suffix); warnings are printed.

    A bar counts the frames drawn (HTML: recorded) on a terminal, unless ``quiet``.
    """
    from ffct.progress import bar, counter
    from ffct.viz import animate, animation_html

    suffix = out.suffix.lower()
    if suffix not in SUFFIXES:
        raise ConfigurationError("--out", f"unknown format '{out.suffix or out.name}'; "
                                 f"formats are: {', '.join(SUFFIXES)}")
    with warnings.catch_warnings(record=True) as caught, atomic_file(out) as tmp, \
            bar(0, f"{out.name}: frames", unit="frame", quiet=quiet) as frames:
        warnings.simplefilter("always")  # a kill or an error leaves the previous file
        if suffix == ".html":
            animation_html(log, tmp, robot, speed=speed,  # type: ignore[arg-type]
                           fps=30.0 if fps is None else fps, progress=counter(frames))
        else:
            animate(log, tmp, robot, fps=12.0 if fps is None else fps,  # type: ignore[arg-type]
                    speed=speed, size_px=size, progress=counter(frames))
    for w in caught:
        print(f"warning: {w.message}")
    return out


def run_log(path: Path) -> Path:
    """The log file ``path`` names: itself, or the log of a run folder (:data:`PREFERRED_LOGS`).

    Raises:
        ConfigurationError: No such file or folder, or a folder without ``log_*.npz``.
    """
    if not path.is_dir():
        return path
    logs = sorted(path.glob("log_*.npz"))
    if not logs:
        raise ConfigurationError("log", f"no log_*.npz in the folder {path} (a folder "
                                 "written by ffct simulate has them)")
    for name in PREFERRED_LOGS:
        if path / name in logs:
            return path / name
    return logs[0]


def read_log(src: Path) -> SimulationLog:
    """The :class:`~ffct.simulation.simulator.SimulationLog` in ``src`` (a file or a run folder).

    Raises:
        ConfigurationError: No such file, or a folder without a log.
        LogFileError: A file that is not a log written by ``ffct simulate``.
    """
    from ffct.simulation.log import SimulationLog

    src = run_log(src)
    if not src.is_file():
        raise ConfigurationError("log", f"no such file: {src}")
    return SimulationLog.load_npz(src)  # LogFileError: anything but a log ffct wrote


def log_override(args: argparse.Namespace, log: SimulationLog) -> str | Robot | None:
    """The robot ``--robot`` (and ``--base``, ``--lock``, ``--endpoint``) names for a log.

    ``None``: the log's recorded robot. A cooperative run is rebuilt from its catalog
    name, so ``--robot`` is passed on as the name.
    """
    from ffct.viz.runs import log_meta

    if args.robot is not None and log_meta(log).get("scenario") == "cooperative":
        return str(args.robot)
    return replay_robot(args, log.robot_recipe)


@command("animate", "play a simulation log as an offline HTML page, a GIF or an MP4",
         _configure)
def _animate(args: argparse.Namespace) -> int:
    src = Path(args.log)
    log = read_log(src)
    out = write_animation(log, Path(args.out), log_override(args, log), args.speed, args.fps,
                          args.size, quiet=args.quiet)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)"
          + (f" from {run_log(src)}" if src.is_dir() else ""))
    return 0
