"""``ffct sweep``: the open-loop error T of any robot over a mass factor (CSV and plots)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ffct.cli import add_robot_arguments, command, robot_from_args
from ffct.errors import AnalysisError


def _configure(p: argparse.ArgumentParser) -> None:
    from ffct.analysis.sweeps import PARAMETERS
    from ffct.controllers import CONTROLLERS

    add_robot_arguments(p)
    p.add_argument("--parameter", default="body", choices=list(PARAMETERS),
                   help="mass group to scale (default: body mass and inertia)")
    p.add_argument("--points", type=int, default=61, help="log-spaced factors (default 61)")
    p.add_argument("--low", type=float, default=1e-3, help="smallest factor (default 1e-3)")
    p.add_argument("--high", type=float, default=1e3, help="largest factor (default 1e3)")
    p.add_argument("--kind", default=None,
                   help="endpoint task kind: xy, xytheta, position, orientation, pose "
                        "(default: xy for planar robots, else position)")
    p.add_argument("--controller", default="simplified",
                   choices=[*CONTROLLERS, "full-structured"], help="default: simplified")
    p.add_argument("--payload", action="append", default=[], metavar="FRAME=KG",
                   help="attach a point-mass payload, repeatable (needed for --parameter "
                        "payload)")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="local worker processes (default 1; 0 for every core)")
    p.add_argument("--out", default="sweep", metavar="DIR",
                   help="output directory for the CSV and the plots (default: sweep)")


@command("sweep", "T (Eq. 14) of a robot's endpoint tasks over a mass factor: CSV and plots",
         _configure)
def _sweep(args: argparse.Namespace) -> int:
    from ffct.analysis.plots import plot_sweep
    from ffct.analysis.sweeps import OpenLoopSetup, default_factors, mass_sweep
    from ffct.tasks import endpoint_tasks

    robot = robot_from_args(args.robot, args)
    for i, spec in enumerate(args.payload):
        frame, _, mass = spec.partition("=")
        try:
            robot = robot.with_payload(frame, float(mass), name=f"payload{i}")
        except ValueError:
            raise AnalysisError(f"--payload expects FRAME=KG, got {spec!r}") from None
    setup = OpenLoopSetup(robot, tuple(endpoint_tasks(robot, args.kind)),
                          controller=args.controller)
    factors = default_factors(args.points, args.low, args.high)

    def progress(done: int, total: int) -> None:
        print(f"\r{args.parameter} sweep: {done}/{total} chunks", end="", file=sys.stderr,
              flush=True)

    res = mass_sweep(setup, args.parameter, factors, executor=args.jobs, progress=progress,
                     description=f"ffct sweep {args.robot} --parameter {args.parameter}")
    print(file=sys.stderr)
    out = Path(args.out)
    csv = res.to_csv(out / f"{robot.name}_{args.parameter}.csv")
    print(f"{robot.name}: {args.controller} controller, {args.parameter} factor "
          f"{factors[0]:g}..{factors[-1]:g} ({len(res)} points) -> {csv}")
    for frame in dict.fromkeys(lbl.split(".")[0] for lbl in res.labels):
        block = res.select(frame)
        png = plot_sweep(block, out / f"{robot.name}_{args.parameter}_{frame}.png",
                         title=f"{robot.name}: T of {frame} vs {args.parameter} factor")
        dev = block.max_deviation
        k = block.nominal_point()
        within = block.within(0.03)
        span = "nowhere" if within is None else f"{within[0]:.3g}..{within[1]:.3g}"
        print(f"  {frame}: max|T-I| nominal {dev[k]:.3e}, at {factors[0]:g} {dev[0]:.3e}, "
              f"at {factors[-1]:g} {dev[-1]:.3e}; <= 3% for factors {span}; "
              f"nominal T = {np.array2string(block.T[k], precision=4)}".replace("\n", "")
              + f" -> {png}")
    return 0
