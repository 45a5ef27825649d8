"""``ffct simulate``: run one of the paper's experiments in closed loop."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from typing import Any

from ffct.cli import UsageError, command
from ffct.commands._args import (
    add_body_motion_argument,
    add_out_argument,
    add_robot_arguments,
    arguments_record,
    configuration_from_args,
    describe_configuration,
    finite_float,
    non_negative_int,
    positive_float,
    positive_int,
    robot_from_args,
)
from ffct.commands._output import RunOutput, progress_bar


def _configure(p: argparse.ArgumentParser) -> None:
    from ffct.simulation.imperfections import PRESETS

    add_robot_arguments(p, default="planar-two-arm")
    p.add_argument("--scenario", default="endpoint", choices=_scenario_names(),
                   help="endpoint: one endpoint holds, the other circles (Figs. 5-7); "
                        "cooperative: both arms carry an object (Figs. 8-10)")
    p.add_argument("--controller", default="both",
                   help="full | simplified | both (full and simplified, plus the 1%% mass "
                   "error comparison) | any controller name")
    add_body_motion_argument(p)
    start = p.add_mutually_exclusive_group()
    start.add_argument("--q", default=None, metavar="Q1,Q2,...",
                       help="start configuration of the endpoint scenario, at rest (nq "
                            "numbers; a free-flyer's body is x, y, z, qx, qy, qz, qw; the "
                            "held points and the circle start there) (default: the "
                            "catalog's ready configuration, else neutral)")
    start.add_argument("--angles", default=None, metavar="JOINT=DEG,...",
                       help="start joint angles in degrees, the other joints at the ready "
                            "configuration (default: none changed)")
    from ffct.controllers.start import START_MODES
    from ffct.simulation.watch import ON_SINGULAR
    from ffct.tasks import TASK_ROWS

    p.add_argument("--start", default="auto", choices=list(START_MODES),
                   help="the endpoint scenario's start when --q/--angles do not give it: "
                        "auto = the catalog's ready configuration, else the SRDF posture if "
                        "well conditioned, else a search inside the joint limits; ready, "
                        "srdf, search or neutral force one")
    p.add_argument("--srdf", default=None, metavar="PATH",
                   help="the robot's SRDF (postures, end effectors) (default: found beside "
                        "the URDF, or example-robot-data's)")
    p.add_argument("--task", default=None, choices=list(TASK_ROWS),
                   help="endpoint task kind of every arm (default: the largest each arm can "
                        "track: pose, position, or the plane it moves in)")
    p.add_argument("--radius", type=positive_float, default=None, metavar="M",
                   help="circle radius [m] (default: the paper's 0.10 m for catalog robots, "
                        "else sized to the arm's reach and the body's share of the mass)")
    p.add_argument("--period", type=positive_float, default=None, metavar="S",
                   help="circle period [s] (default: 5 s for catalog robots, else sized "
                        "with the radius)")
    p.add_argument("--on-singular", default="stop", choices=list(ON_SINGULAR),
                   help="when a controller's equation becomes singular during the run: stop "
                        "with a named error, or switch to damped least squares (recorded)")
    p.add_argument("--duration", type=positive_float, default=10.0, help="simulated time [s]")
    p.add_argument("--imperfections", default="none",
                   help=f"comma-separated presets: {', '.join(PRESETS)}")
    p.add_argument("--mass-error", type=finite_float, default=None,
                   help="relative error of the controller's masses (e.g. 0.01)")
    p.add_argument("--physics-rate", type=positive_float, default=1000.0, help="[Hz]")
    p.add_argument("--control-rate", type=positive_float, default=60.0, help="[Hz]")
    p.add_argument("--integrator", default="rk4", choices=["rk4", "rkmk4", "euler"],
                   help="rk4: the commutator-free Lie-group Runge-Kutta method of order 4 "
                        "(CF4) on pin.integrate; rkmk4: Runge-Kutta-Munthe-Kaas of order 4 "
                        "(a cross-check); euler: semi-implicit Euler")
    p.add_argument("--log-every", type=positive_int, default=1, metavar="N",
                   help="log every N-th control sample (and the last): bounds the memory and "
                        "the files of long runs; the metrics are computed over the logged "
                        "samples")
    from ffct.simulation.plant import PLANTS

    p.add_argument("--plant", default="pinocchio", choices=list(PLANTS),
                   help="the truth model: pinocchio (ABA, ffct's Lie-group RK4) or mujoco "
                        "(the robot's URDF/MJCF compiled by MuJoCo, its RK4; extra 'mujoco')")
    p.add_argument("--live", action="store_true",
                   help="stream the runs to a meshcat window in the browser as they are "
                        "computed (extra 'viz'); without a display or a free port, write "
                        "live.html instead")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the sensor noise and the vision grid")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--animate", action="store_true", help="also write animation.html (offline "
                   "3D, meshcat) and animation.gif of the simplified run (else the first)")
    add_out_argument(p, "simulation", "the logs (.npz, .csv), metrics.json and figures")


def _scenario_names() -> list[str]:
    from ffct.simulation.scenarios import SCENARIOS

    return list(SCENARIOS)


def _metrics_table(results: dict) -> str:
    lines = [f"{'run':28s} {'frame':26s} {'axis':4s} {'rms [mm]':>9s} {'max [mm]':>9s} "
             f"{'p-p [mm]':>9s}"]
    for name, res in results.items():
        for label, axes in res.metrics.position.items():
            for axis, m in axes.items():
                lines.append(f"{name:28s} {label[:26]:26s} {axis:4s} {1e3 * m.rms:9.4f} "
                             f"{1e3 * m.max:9.4f} {1e3 * m.peak_to_peak:9.4f}")
    return "\n".join(lines)


def _bars(args: argparse.Namespace) -> Callable[[str], Any]:
    """A progress callback of the simulated time [s] for each run, with its own bar."""
    def start(label: str) -> Any:
        bar = progress_bar(args.duration, label, args.quiet, unit="s")

        def update(t: float) -> None:  # t: the simulated time reached [s]
            bar.update(max(0.0, min(t, args.duration) - bar.n))
            if t >= args.duration - 0.5 / args.control_rate:
                bar.close()
        return update
    return start


def _scenario_robot(args: argparse.Namespace, robot: object) -> object:
    """The catalog name as given when nothing about the robot changes, else the Robot."""
    from ffct import catalog

    plain = args.robot in catalog.CATALOG and not args.lock and not args.endpoint
    return args.robot if plain else robot


def _open_loop_deviation(robot: object, plan: object) -> float | None:
    """``max |T - I|`` of the simplified controller at the plan's start (None if singular)."""
    import numpy as np

    from ffct.analysis.sweeps import OpenLoopSetup
    from ffct.errors import FfctError

    try:
        err = OpenLoopSetup(robot, plan.tasks, plan.start.q).error()
    except FfctError:
        return None
    return float(np.abs(err.T - np.eye(*err.T.shape)).max())


def _live_viewer(args: argparse.Namespace, robot: object) -> Any:
    """The live meshcat viewer of ``--live`` (or its HTML fallback, said in one line)."""
    from ffct.viz.live import LiveViewer
    from ffct.viz.runs import run_geometry

    shown = args.robot if args.scenario == "cooperative" else robot
    viewer = LiveViewer.for_robot(run_geometry(shown, args.scenario), quiet=args.quiet,
                                  title=f"{args.scenario} / {args.robot}")
    print(viewer.status)
    return viewer


def _failure(exc: Exception) -> dict[str, object]:
    """A failed run as metrics.json records it."""
    return {"error": type(exc).__name__, "time": getattr(exc, "time", None),
            "message": str(exc)}


@command("simulate", "simulate the paper's experiments (endpoint, cooperative) in closed loop",
         _configure)
def _simulate(args: argparse.Namespace) -> int:
    from dataclasses import asdict, replace

    from ffct.controllers import CONTROLLERS
    from ffct.errors import (
        ControllerStopError,
        SingularConfigurationError,
        suggestion,
    )
    from ffct.simulation import plots
    from ffct.simulation.imperfections import combine
    from ffct.simulation.scenarios import compare_model_errors, run_scenario
    from ffct.simulation.simulator import SimulationSettings

    # every argument checked before the first step is simulated
    controllers = [*CONTROLLERS, "both"]
    if args.controller not in controllers:
        raise UsageError(f"--controller: unknown controller '{args.controller}'; "
                         f"{suggestion(args.controller, controllers)}choose from "
                         f"{', '.join(controllers)}")
    from ffct.simulation.scenarios import scenario

    scen = scenario(args.scenario)
    if args.body_motion is not None:  # the simplified run of "both", or a simplified one
        chosen = "simplified" if args.controller == "both" else args.controller
        takes = scen.body_motion_controllers
        if chosen not in takes:
            raise UsageError(f"--body-motion applies to the simplified controllers "
                             f"({', '.join(takes)}), not to --controller {args.controller}")
    for flag, given in (("--q", args.q), ("--angles", args.angles)):
        scen.check_start(given, flag)
    endpoint = scen.fixed_start is None
    if not endpoint:
        for flag, given in (("--task", args.task), ("--radius", args.radius),
                            ("--period", args.period),
                            ("--start", None if args.start == "auto" else args.start)):
            if given is not None:
                raise UsageError(f"{flag} applies to the endpoint scenario; the "
                                 f"{args.scenario} scenario starts at its "
                                 f"{scen.fixed_start}")
    loaded = robot_from_args(args.robot, args)
    q0 = None  # the scenario's own start
    if args.q is not None or args.angles is not None:
        q0 = configuration_from_args(loaded, args.q, args.angles)
    plan = None
    if endpoint:
        from ffct.simulation.scenarios.sizing import plan_endpoint

        plan = plan_endpoint(loaded, task=args.task, start=args.start, q0=q0,
                             radius=args.radius, period=args.period)
    deviation = _open_loop_deviation(loaded, plan) if plan is not None else None
    for line in [*loaded.notes, *(plan.notes if plan is not None else ())]:
        print(f"note: {line}")
    if deviation is not None:
        import numpy as np

        from ffct.analysis.paper import PAPER_T_ENDPOINT

        paper = float(np.abs(PAPER_T_ENDPOINT - np.eye(2)).max())
        print(f"note: the simplified controller at the start, open loop (Eq. 15): max |T - I| "
              f"= {100 * deviation:.3g}% (the paper's robot: {100 * paper:.2g}%)")
    imp = combine(args.imperfections)
    if args.mass_error is not None:
        imp = replace(imp, mass_error=args.mass_error)
    imp = replace(imp, seed=args.seed)
    settings = SimulationSettings(args.duration, args.physics_rate, args.control_rate,
                                  args.integrator, args.log_every)
    robot = _scenario_robot(args, loaded)
    bars = _bars(args)
    running = {"label": "", "stepped": False}  # the current run, and whether it stepped

    def bar(label: str) -> Callable[[float], None]:
        update = bars(label)
        running.update(label=label, stepped=False)

        def progress(t: float) -> None:
            running["stepped"] = True
            update(t)
        return progress

    live = _live_viewer(args, loaded) if args.live else None

    def run(name: str, **kw: object) -> object:
        return run_scenario(args.scenario, robot, name, args.duration, kw.pop("imp", imp),
                            settings, progress=bar(kw.pop("label", name)), q0=q0, plan=plan,
                            on_singular=args.on_singular, plant=args.plant,
                            observer=live.observer(name) if live else None, **kw)

    results = {}
    failed: dict[str, dict[str, object]] = {}
    comparison = None
    try:
        if args.controller == "both":
            results["full"] = run("full")
            try:
                results["simplified"] = run("simplified", body_motion=args.body_motion)
            except ControllerStopError as exc:
                failed["simplified"] = _failure(exc)  # a result: the simplification fails
            if not imp.any and not failed:  # the claim needs the exact models as reference
                comparison = compare_model_errors(args.scenario, robot, args.duration,
                                                  settings=settings,
                                                  progress=bar("full, +1% mass error"),
                                                  runs=dict(results), q0=q0, plan=plan,
                                                  plant=args.plant)
                results["full, +1% mass error"] = comparison.runs["full-mass-error"]
        else:
            results[args.controller] = run(args.controller, body_motion=args.body_motion)
    except SingularConfigurationError as exc:
        if running["stepped"]:  # not at the start: as it is
            raise
        start = (describe_configuration(loaded, q0) if q0 is not None else
                 plan.start.describe() if plan is not None else "its grasp configuration")
        raise UsageError(f"the start configuration ({start}) is singular for the "
                         f"{running['label']} run (condition number {exc.condition_number:.3g} "
                         f"> {exc.limit:.3g}); choose another with --q, --angles or --start "
                         "(nothing written)") from None
    first = next(iter(results.values()))
    for line in getattr(first.setup.plant, "notes", ()):
        print(f"note: {line}")
    start_q = [float(x) for x in first.setup.q0]
    record = {**arguments_record(args), "q0": start_q}
    recipe = loaded.recipe.to_dict() if loaded.recipe is not None else None
    summary: dict[str, object] = {"arguments": record, "robot": recipe, "seed": args.seed,
                                  "q0": start_q,
                                  "robot_loading": {"notes": list(loaded.notes),
                                                    "locked": loaded.locked,
                                                    "endpoints": loaded.endpoints,
                                                    "srdf": loaded.srdf,
                                                    "dof": loaded.n_joints,
                                                    "body_mass": loaded.body_mass,
                                                    "arm_mass": loaded.total_mass
                                                    - loaded.body_mass}}
    if plan is not None:
        summary["plan"] = {**plan.record(), "open_loop_max_T_minus_I": deviation}
    compared = not args.no_plots and {"full", "simplified"} <= set(results)
    n_files = (len(results) * (2 if args.no_plots else 4) + compared
               + (2 if args.animate else 0) + 1)
    with RunOutput(args.out, "simulate", record) as run, \
            progress_bar(n_files, "writing", args.quiet, unit="file") as written:
        for name, res in results.items():
            stem = name.replace(", ", "_").replace(" ", "_").replace("%", "pct").replace("+", "")
            res.log.save_npz(run.dir / f"log_{stem}.npz")
            res.log.save_csv(run.dir / f"log_{stem}.csv")
            written.update(2)
            summary[name] = {"metrics": asdict(res.metrics), "imperfections": imp.describe()}
            if not args.no_plots:
                plots.plot_tracking(res.log, run.dir / f"tracking_{stem}.png")
                written.update()
                plots.plot_snapshots(res.log, res.setup.plant.robot,
                                     run.dir / f"snapshots_{stem}.png")
                written.update()
        if compared:
            plots.plot_error_comparison({"full-order": results["full"].log,
                                         "simplified": results["simplified"].log},
                                        run.dir / "errors_full_vs_simplified.png")
            written.update()
        for name, failure in failed.items():
            summary[name] = {"failed": failure}
        if comparison is not None:
            summary["claim"] = {k: getattr(comparison, k) for k in (
                "full_error", "simplified_error", "simplification_effect",
                "mass_error_effect", "mass_error", "holds")}
        if args.animate:
            from ffct.commands.animate import write_animation

            shown = results.get("simplified") or next(iter(results.values()))
            for name in ("animation.html", "animation.gif"):
                write_animation(shown.log, run.dir / name, quiet=args.quiet)
                written.update()
        if live is not None:
            live.finish(run.dir)
        (run.dir / "metrics.json").write_text(json.dumps(summary, indent=2, default=str)
                                              + "\n", encoding="utf-8")
        written.update()
    print(_metrics_table(results))
    loop = first.log.meta.get("loop", "python")
    print(f"real-time factor {first.metrics.real_time_factor:.1f}x "
          f"({first.metrics.wall_time:.2f} s for {args.duration:g} s simulated, {loop} loop); "
          f"momentum drift {first.metrics.momentum_drift[0]:.2e} kg m/s, "
          f"{first.metrics.momentum_drift[1]:.2e} kg m^2/s")
    notes = {str(r.log.meta.get("loop_note", "")) for r in results.values()} - {""}
    for note in sorted(notes):  # why a run was not (or not only) on the compiled loop
        print(f"simulation loop: Python for part or all of a run: {note}")
    for name, failure in failed.items():
        print(f"\n{name}: {failure['message']}\n  => the simplified controller does not work "
              "on this robot as it is: the paper's claim does NOT hold here")
    if comparison is not None:
        c = comparison
        verdict = "holds" if c.holds else "does NOT hold"
        print(f"\nthe paper's claim (max deviations after {first.metrics.settle:g} s):\n"
              f"  full-order tracking error           {1e3 * c.full_error:.4f} mm\n"
              f"  simplified tracking error           {1e3 * c.simplified_error:.4f} mm\n"
              f"  simplified vs full-order            {1e3 * c.simplification_effect:.4f} mm\n"
              f"  full-order with +1% masses vs exact {1e3 * c.mass_error_effect:.4f} mm\n"
              f"  => simplification < 1% mass error: {verdict}")
    print(f"wrote {args.out}/ (logs .npz and .csv, metrics.json"
          f"{', figures .png' if not args.no_plots else ''}"
          f"{', animation.html and .gif' if args.animate else ''})")
    return 0
