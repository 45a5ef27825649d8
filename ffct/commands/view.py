"""``ffct view``: a robot at a configuration, as a self-contained HTML page (meshcat).

``ffct view ROBOT`` (or ``--robot ROBOT``) shows a robot where a run would start;
``ffct view DIR`` (a folder written by ``ffct simulate``, or one of its logs) shows
the run's robot, rebuilt from the recipe the run recorded, at the run's start.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

from ffct.cli import UsageError, command
from ffct.commands._args import add_robot_arguments, robot_from_args
from ffct.errors import ConfigurationError


def _configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", nargs="?", default=None, metavar="ROBOT|RUN",
                   help="a robot (as --robot), or a run: a folder written by ffct simulate "
                        "or one of its log_*.npz (its robot at its start, no --robot needed)")
    add_robot_arguments(p, purpose="or the robot to show a run on instead of the one it "
                                   "recorded")
    p.add_argument("--q", nargs="+", default=None, metavar="VALUE",
                   help="configuration: nq numbers, or JOINT=DEG pairs (the rest at the "
                   "ready configuration, or at a run's start)")
    p.add_argument("--out", default="view.html", help="output HTML file (default view.html)")
    p.add_argument("--stick", action="store_true", help="draw a stick figure")
    p.add_argument("--live", action="store_true",
                   help="show it in a live meshcat window in the browser (a server on "
                        "localhost, until Ctrl-C; extra 'viz'); without a display or a free "
                        "port, write --out instead")


def parse_q(robot: object, values: list[str] | None, start: object = None) -> object:
    """The configuration named on the command line (see ``--q``).

    Args:
        robot: The robot.
        values: ``--q``'s values.
        start: The configuration unnamed joints keep (default: the one a run would
            start from, :func:`~ffct.commands._args.default_configuration`).
    """
    from ffct.commands._args import default_configuration

    ready = default_configuration(robot) if start is None else start  # type: ignore[arg-type]
    if not values:
        return ready
    if all("=" in v for v in values):
        angles = {}
        for v in values:
            name, _, deg = v.partition("=")
            try:
                angles[name] = float(deg)
            except ValueError:
                raise ConfigurationError("--q", f"'{v}': the angle is not a number") from None
        return robot.q_from_angles(angles, degrees=True, q0=ready)  # type: ignore[attr-defined]
    if any("=" in v for v in values):
        raise ConfigurationError("--q", "give either nq numbers or JOINT=DEG pairs, not both")
    try:
        q = [float(v) for v in values]
    except ValueError:
        raise ConfigurationError("--q", f"not numbers: {' '.join(values)}") from None
    if not all(math.isfinite(x) for x in q):
        raise ConfigurationError("--q", "entries must be finite")
    return robot.check_q(q, "--q")  # type: ignore[attr-defined]


def _is_run(source: str | None) -> bool:
    return source is not None and (Path(source).is_dir() or source.endswith(".npz"))


@command("view", "show a robot, or a run's robot at its start, in a self-contained HTML page "
         "(meshcat)", _configure)
def _view(args: argparse.Namespace) -> int:
    from ffct.viz import robot_geometry, view_html

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if _is_run(args.source):
            from ffct.commands.animate import log_override, read_log, run_log
            from ffct.viz.runs import log_robot

            log = read_log(Path(args.source))
            shown = (f": the robot of {run_log(Path(args.source))}"
                     + ("" if args.q else " at its start"))
            geometry = log_robot(log, log_override(args, log), stick=args.stick).geometry
            q = parse_q(geometry.robot, args.q, start=log.q[0])
        else:
            if args.source is not None and args.robot is not None \
                    and args.source != args.robot:
                raise UsageError(f"two robots given, '{args.source}' and '{args.robot}'; name "
                                 "one (ROBOT or --robot ROBOT)")
            robot = robot_from_args(args.source or args.robot, args)
            shown = ""
            q = parse_q(robot, args.q)
            geometry = robot_geometry(robot, stick=args.stick)
    for w in caught:
        print(f"warning: {w.message}")
    if args.live:
        from ffct.viz.live import LiveViewer

        viewer = LiveViewer(geometry, title=robot.name)
        print(viewer.status.split(";")[0] + ("" if viewer.mode == "server" else
                                             f"; writing {args.out} instead"))
        if viewer.mode == "server":
            viewer.show(q)
            print("press Ctrl-C to close the viewer")
            try:
                while viewer.server_process.poll() is None:  # type: ignore[union-attr]
                    time.sleep(0.2)
            except KeyboardInterrupt:
                pass
            finally:
                viewer.close()
            return 0
    out = view_html(geometry, args.out, q)
    print(f"wrote {out}{shown} ({out.stat().st_size / 1e6:.2f} MB; open it in a browser, no "
          "server needed)")
    return 0
