"""``ffct sweep``: the open-loop error T of any robot over a mass factor (CSV and plots)."""

from __future__ import annotations

import argparse

from ffct.cli import UsageError, command
from ffct.commands._args import (
    add_body_motion_argument,
    add_out_argument,
    add_robot_arguments,
    arguments_record,
    configuration_from_args,
    describe_configuration,
    jobs,
    parse_vector,
    positive_float,
    positive_int,
    robot_from_args,
)
from ffct.commands._output import RunOutput, progress_bar
from ffct.progress import counter


def _configure(p: argparse.ArgumentParser) -> None:
    from ffct.analysis.sweeps import PARAMETERS
    from ffct.controllers import CONTROLLERS
    from ffct.tasks import TASK_ROWS

    add_robot_arguments(p, nargs="?")
    p.add_argument("--parameter", default="body", choices=list(PARAMETERS),
                   help="mass group to scale: body = body mass and inertia")
    p.add_argument("--points", type=positive_int, default=61,
                   help="log-spaced factors (at least 2)")
    p.add_argument("--low", type=positive_float, default=1e-3, help="smallest factor")
    p.add_argument("--high", type=positive_float, default=1e3, help="largest factor")
    p.add_argument("--kind", default=None, choices=list(TASK_ROWS),
                   help="endpoint task kind (default: xy for planar robots, else position)")
    p.add_argument("--controller", default="simplified",
                   choices=list(CONTROLLERS), help="controller analysed")
    add_body_motion_argument(p)
    p.add_argument("--v", default=None, metavar="V1,V2,...",
                   help="generalized velocity (nv numbers; a body's twist first, in the body "
                        "frame: vx, vy, vz, wx, wy, wz, or vx, vy, w planar) (default: zero, "
                        "where f_NL = 0 and the body motions agree)")
    config = p.add_mutually_exclusive_group()
    config.add_argument("--q", default=None, metavar="Q1,Q2,...",
                        help="configuration vector (nq numbers; a free-flyer's body is x, "
                             "y, z, qx, qy, qz, qw) (default: the catalog's ready "
                             "configuration, else neutral)")
    config.add_argument("--angles", default=None, metavar="JOINT=DEG,...",
                        help="joint angles in degrees, the other joints at the ready "
                             "configuration (default: none changed)")
    p.add_argument("--payload", action="append", default=[], metavar="FRAME=KG",
                   help="attach a point-mass payload, repeatable (needed for --parameter "
                   "payload)")
    p.add_argument("--jobs", type=jobs, default=1, metavar="N", help="local worker processes")
    add_out_argument(p, "sweep", "the CSV and the plots")


def _payloads(robot: object, specs: list[str]) -> object:
    import math

    for i, spec in enumerate(specs):
        frame, _, mass = spec.partition("=")
        try:
            kg = float(mass)
        except ValueError:
            kg = math.nan
        if not frame or not (math.isfinite(kg) and kg > 0):
            raise UsageError(f"--payload expects FRAME=KG with a mass > 0, got {spec!r}")
        robot = robot.with_payload(frame, kg, name=f"payload{i}")  # type: ignore[attr-defined]
    return robot


def _check_sweep_memory(points: int, m: int) -> None:
    """Refuse ``--points`` whose results would not fit in memory, before allocating them.

    Per point: the factor, the configuration index, T (m x m) and f_NL (m), float64,
    about three copies alive at once (the workers' chunks, the result, its CSV rows).
    """
    from ffct.simulation.log import available_memory, format_bytes

    per_point = 3 * 8 * (2 + m * m + m)
    need, free = points * per_point, available_memory()
    if free is not None and need > free:
        raise UsageError(f"--points {points}: the sweep's results would need "
                         f"{format_bytes(need)} ({per_point} bytes per point, T is {m} x {m}), "
                         f"more than the {format_bytes(free)} of memory available; at most "
                         f"{free // per_point:.3g} points here")


@command("sweep", "T (Eq. 14) of a robot's endpoint tasks over a mass factor: CSV and plots",
         _configure)
def _sweep(args: argparse.Namespace) -> int:
    import numpy as np

    from ffct.analysis.plots import plot_sweep
    from ffct.analysis.sweeps import OpenLoopSetup, default_factors, mass_sweep
    from ffct.errors import SingularConfigurationError
    from ffct.tasks import endpoint_tasks

    if args.points < 2:
        raise UsageError(f"--points must be >= 2, got {args.points}")
    if not args.low < args.high:
        raise UsageError(f"--low must be below --high, got {args.low:g} and {args.high:g}")
    from ffct.controllers import CONTROLLERS, takes_body_motion

    options = {}
    if args.body_motion is not None:
        if not takes_body_motion(args.controller):
            takes = [n for n in CONTROLLERS if takes_body_motion(n)]
            raise UsageError(f"--body-motion applies to the simplified controllers "
                             f"({', '.join(takes)}), not to --controller {args.controller}")
        options["body_motion"] = args.body_motion
    robot = _payloads(robot_from_args(args.robot, args), args.payload)
    q = configuration_from_args(robot, args.q, args.angles)
    v = None if args.v is None else robot.check_v(parse_vector(args.v, "--v"), "--v")
    setup = OpenLoopSetup(robot, tuple(endpoint_tasks(robot, args.kind)), q, v,
                          controller=args.controller, options=options)
    where = describe_configuration(robot, q)
    try:
        setup.error()  # the nominal masses: a singular configuration fails here, at once
    except SingularConfigurationError as exc:
        raise UsageError(f"the configuration {where} is singular for the {args.controller} "
                         f"controller (condition number {exc.condition_number:.3g} > "
                         f"{exc.limit:.3g}); choose another with --q or --angles (nothing "
                         "written)") from None
    _check_sweep_memory(args.points, len(setup.labels))
    factors = default_factors(args.points, args.low, args.high)
    with progress_bar(len(factors), f"{args.parameter} sweep", args.quiet, unit="point") as bar:
        res = mass_sweep(setup, args.parameter, factors, executor=args.jobs,
                         progress=counter(bar), description=args.explicit_command)
    bad = ~np.all(np.isfinite(res.T.reshape(len(res), -1)), axis=1)
    if bad.any():
        at = ", ".join(f"{f:.3g}" for f in res.factors[bad][:5])
        raise UsageError(f"T is not finite at {int(bad.sum())} of {len(res)} points ("
                         f"{args.parameter} factor {at}{', ...' if bad.sum() > 5 else ''}): "
                         f"the configuration {where} is singular there; choose another "
                         "with --q or --angles (nothing written)")
    record = {**arguments_record(args),
              "robot_recipe": robot.recipe.to_dict() if robot.recipe is not None else None}
    frames = list(dict.fromkeys(lbl.split(".")[0] for lbl in res.labels))
    with RunOutput(args.out, "sweep", record) as run, \
            progress_bar(1 + len(frames), "writing", args.quiet, unit="file") as written:
        csv = res.to_csv(run.dir / f"{robot.name}_{args.parameter}.csv")
        written.update()
        lines = [f"{robot.name}: {args.controller} controller at {where}, {args.parameter} "
                 f"factor {factors[0]:g}..{factors[-1]:g} ({len(res)} points) -> "
                 f"{run.final(csv)}"]
        for frame in frames:
            block = res.select(frame)
            png = plot_sweep(block, run.dir / f"{robot.name}_{args.parameter}_{frame}.png",
                             title=f"{robot.name}: T of {frame} vs {args.parameter} factor")
            written.update()
            dev = block.max_deviation
            k = block.nominal_point()
            within = block.within(0.03)
            span = "nowhere" if within is None else f"{within[0]:.3g}..{within[1]:.3g}"
            lines.append(f"  {frame}: max|T-I| nominal {dev[k]:.3e}, at {factors[0]:g} "
                         f"{dev[0]:.3e}, at {factors[-1]:g} {dev[-1]:.3e}; <= 3% for factors "
                         f"{span}; nominal T = "
                         + np.array2string(block.T[k], precision=4).replace("\n", "")
                         + f" -> {run.final(png)}")
    print("\n".join(lines))
    return 0
