"""``ffct simulate``: run one of the paper's experiments in closed loop."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict, replace
from pathlib import Path

from ffct.cli import command


def _configure(p: argparse.ArgumentParser) -> None:
    from ffct.simulation.imperfections import PRESETS
    from ffct.simulation.scenarios import SCENARIOS, _load_optional

    _load_optional()
    p.add_argument("--robot", default="planar-two-arm", help="catalog robot "
                   "(planar-two-arm or spacecraft-dual-7dof)")
    p.add_argument("--scenario", default="endpoint", help=f"one of: {', '.join(SCENARIOS)}")
    p.add_argument("--controller", default="both",
                   help="full | simplified | both (full and simplified, plus the 1%% mass "
                   "error comparison) | any controller name")
    p.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    p.add_argument("--out", default="simulation", help="output directory")
    p.add_argument("--imperfections", default="none",
                   help=f"comma-separated presets: {', '.join(PRESETS)}")
    p.add_argument("--mass-error", type=float, default=None,
                   help="relative error of the controller's masses (e.g. 0.01)")
    p.add_argument("--physics-rate", type=float, default=1000.0, help="[Hz]")
    p.add_argument("--control-rate", type=float, default=60.0, help="[Hz]")
    p.add_argument("--integrator", default="rk4", choices=["rk4", "euler"])
    p.add_argument("--seed", type=int, default=0, help="sensor noise and grid seed")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--animate", action="store_true", help="also write animation.html (offline "
                   "3D, meshcat) and animation.gif of the simplified run (else the first)")


def _metrics_table(results: dict) -> str:
    lines = [f"{'run':28s} {'frame':26s} {'axis':4s} {'rms [mm]':>9s} {'max [mm]':>9s} "
             f"{'p-p [mm]':>9s}"]
    for name, res in results.items():
        for label, axes in res.metrics.position.items():
            for axis, m in axes.items():
                lines.append(f"{name:28s} {label[:26]:26s} {axis:4s} {1e3 * m.rms:9.4f} "
                             f"{1e3 * m.max:9.4f} {1e3 * m.peak_to_peak:9.4f}")
    return "\n".join(lines)


@command("simulate", "simulate the paper's experiments (endpoint, cooperative) in closed loop",
         _configure)
def _simulate(args: argparse.Namespace) -> int:
    from ffct.simulation import plots
    from ffct.simulation.imperfections import combine
    from ffct.simulation.scenarios import compare_model_errors, run_scenario
    from ffct.simulation.simulator import SimulationSettings

    imp = combine(args.imperfections)
    if args.mass_error is not None:
        imp = replace(imp, mass_error=args.mass_error)
    imp = replace(imp, seed=args.seed)
    settings = SimulationSettings(args.duration, args.physics_rate, args.control_rate,
                                  args.integrator)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    progress = not args.quiet
    results = {}
    comparison = None
    if args.controller == "both":
        for name in ("full", "simplified"):
            results[name] = run_scenario(args.scenario, args.robot, name, args.duration, imp,
                                         settings, progress=progress)
        if not imp.any:  # the paper's claim needs the exact models as the reference
            comparison = compare_model_errors(args.scenario, args.robot, args.duration,
                                              settings=settings, progress=progress,
                                              runs=dict(results))
            results["full, +1% mass error"] = comparison.runs["full-mass-error"]
    else:
        results[args.controller] = run_scenario(args.scenario, args.robot, args.controller,
                                                args.duration, imp, settings, progress=progress)
    summary = {}
    for name, res in results.items():
        stem = name.replace(", ", "_").replace(" ", "_").replace("%", "pct").replace("+", "")
        res.log.save_npz(out / f"log_{stem}.npz")
        res.log.save_csv(out / f"log_{stem}.csv")
        summary[name] = {"metrics": asdict(res.metrics), "imperfections": imp.describe()}
        if not args.no_plots:
            plots.plot_tracking(res.log, out / f"tracking_{stem}.png")
            robot = res.setup.plant.robot
            plots.plot_snapshots(res.log, robot, out / f"snapshots_{stem}.png")
    if not args.no_plots and {"full", "simplified"} <= set(results):
        plots.plot_error_comparison({"full-order": results["full"].log,
                                     "simplified": results["simplified"].log},
                                    out / "errors_full_vs_simplified.png")
    if args.animate:
        from ffct.commands.animate import write_animation

        shown = results.get("simplified") or next(iter(results.values()))
        for name in ("animation.html", "animation.gif"):
            write_animation(shown.log, out / name)
    print(_metrics_table(results))
    first = next(iter(results.values()))
    print(f"real-time factor {first.metrics.real_time_factor:.1f}x "
          f"({first.metrics.wall_time:.2f} s for {args.duration:g} s simulated); momentum "
          f"drift {first.metrics.momentum_drift[0]:.2e} kg m/s, "
          f"{first.metrics.momentum_drift[1]:.2e} kg m^2/s")
    if comparison is not None:
        c = comparison
        verdict = "holds" if c.holds else "does NOT hold"
        print(f"\nthe paper's claim (max deviations after {first.metrics.settle:g} s):\n"
              f"  full-order tracking error           {1e3 * c.full_error:.4f} mm\n"
              f"  simplified tracking error           {1e3 * c.simplified_error:.4f} mm\n"
              f"  simplified vs full-order            {1e3 * c.simplification_effect:.4f} mm\n"
              f"  full-order with +1% masses vs exact {1e3 * c.mass_error_effect:.4f} mm\n"
              f"  => simplification < 1% mass error: {verdict}")
        summary["claim"] = {k: getattr(c, k) for k in ("full_error", "simplified_error",
                                                      "simplification_effect",
                                                      "mass_error_effect", "mass_error",
                                                      "holds")}
    (out / "metrics.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    print(f"wrote {out}/ (logs .npz and .csv, metrics.json"
          f"{', figures .png' if not args.no_plots else ''}"
          f"{', animation.html and .gif' if args.animate else ''})")
    return 0
