"""Simulation speed: 10 simulated seconds at 1 kHz physics, as a real-time factor."""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

from ffct.bench import write_json
from ffct.simulation.scenarios import run_scenario
from ffct.simulation.simulator import SimulationSettings

CASES = [("endpoint", "spacecraft-dual-7dof", "simplified"),
         ("endpoint", "spacecraft-dual-7dof", "full"),
         ("endpoint", "planar-two-arm", "simplified"),
         ("endpoint", "planar-two-arm", "full"),
         ("cooperative", "spacecraft-dual-7dof", "simplified"),
         ("cooperative", "spacecraft-dual-7dof", "full"),
         ("cooperative", "planar-two-arm", "simplified"),
         ("cooperative", "planar-two-arm", "full")]


def main(argv: list[str] | None = None) -> int:
    """Run each case a few times; print and save the median real-time factor."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" /
                                             "simulation.json"))
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args(argv)
    settings = SimulationSettings(args.duration, 1000.0, 60.0, "rk4")
    rows = []
    print(f"{'scenario':10s} {'robot':22s} {'controller':11s} {'wall [s]':>9s} "
          f"{'real-time x':>11s} {'spread':>7s}")
    for scenario, robot, controller in CASES:
        run_scenario(scenario, robot, controller, 0.2, settings=settings)  # warm up kernels
        walls = []
        for i in range(args.repeats):
            print(f"  {robot} {controller} run {i + 1}/{args.repeats}", file=sys.stderr,
                  end="\r", flush=True)
            res = run_scenario(scenario, robot, controller, args.duration, settings=settings)
            walls.append(res.metrics.wall_time)
        med = statistics.median(walls)
        spread = (max(walls) - min(walls)) / med
        rows.append({"scenario": scenario, "robot": robot, "controller": controller,
                     "duration_s": args.duration, "physics_rate_hz": settings.physics_rate,
                     "physics_step_s": settings.physics_dt, "control_rate_hz": 60.0,
                     "integrator": "rk4", "wall_s": walls, "median_wall_s": med,
                     "real_time_factor": args.duration / med})
        print(f"{scenario:10s} {robot:22s} {controller:11s} {med:9.3f} "
              f"{args.duration / med:11.1f} {spread:7.1%}")
    path = write_json(args.out, {"benchmark": "simulation", "rows": rows})
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
