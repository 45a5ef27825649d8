"""The closed loop compiled: wall per simulated second, studies, batches (loop.json).

Part of ``make bench``. Measures (:mod:`ffct.bench.loop`), interleaved round by round:

- the endpoint scenario on the compiled loop and on the Python reference loop, against
  a bare Python loop of the plant (4 ``pin.aba`` calls per RK4 step; and a plain
  Python RK4 with its stage arithmetic), MuJoCo's ``mj_step`` loop and
  ``mujoco.rollout`` (RK4, same step, the robot compiled from its URDF), and the
  forward dynamics alone in C++ (``pinocchio::aba``, the loop's kernel);
- the closed-loop Monte Carlo's samples per second on 1 and 2 processes;
- ``compute_many`` per state against ``compute`` and the compiled step's C++ time.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ffct.bench import replace_marked_block, write_json
from ffct.bench.loop import batch_speed, loop_speed, markdown_report, monte_carlo_speed

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- loop tables: benchmarks/bench_loop.py -->", "<!-- end of loop tables -->"

ROBOTS = (("spacecraft-dual-7dof", "simplified"), ("planar-two-arm", "simplified"))


def update_docs(results: dict, path: Path) -> None:
    """Replace the tables between the markers of ``path`` by those of ``results``."""
    replace_marked_block(path, BEGIN, END, markdown_report(results))


def main(argv: list[str] | None = None) -> int:
    """Run the three measures; print them, write the JSON and the docs' tables."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "loop.json"))
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--samples", type=int, default=40,
                        help="closed-loop Monte Carlo samples per timing")
    parser.add_argument("--quick", action="store_true", help="one round, few samples")
    parser.add_argument("--docs", default=str(ROOT / "docs" / "benchmarks.md"),
                        help="the page whose loop tables a full run rewrites")
    parser.add_argument("--docs-only", action="store_true",
                        help="rewrite the docs' tables from the results file, run nothing")
    args = parser.parse_args(argv)
    if args.docs_only:
        update_docs(json.loads(Path(args.out).read_text()), Path(args.docs))
        return 0
    rounds = 1 if args.quick else args.rounds
    samples = 4 if args.quick else args.samples
    loops = []
    for robot, controller in ROBOTS:
        print(f"closed loop: {robot} {controller} ({rounds} rounds)", file=sys.stderr)
        res = loop_speed(robot, controller, rounds=rounds)
        loops.append(res)
        ms, r = res["ms_per_simulated_s"], res["ratios"]
        print(f"{robot} {controller}, ms per simulated second (median of {rounds}; load "
              f"{res['load_average'][0]:.1f}-{res['load_average'][1]:.1f}):")
        for name, value in ms.items():
            print(f"  {name:16s} {value:8.2f}")
        for name, value in r.items():
            print(f"  {name:24s} {value:6.2f}")
    print(f"closed-loop Monte Carlo: {samples} samples on 1 and 2 processes", file=sys.stderr)
    mc = monte_carlo_speed(samples, rounds=1)
    for jobs, row in mc["per_jobs"].items():
        print(f"Monte Carlo on {jobs} process(es): {row['samples_per_s']:.1f} samples/s, "
              f"1000 samples in {row['projected_1000_s']:.0f} s")
    print("compute_many", file=sys.stderr)
    batch = batch_speed(rounds=rounds)
    for name, value in batch["us_per_state"].items():
        print(f"  {name:24s} {value:7.2f} us per state")
    for name, value in batch["ratios"].items():
        print(f"  {name:24s} {value:6.2f}")
    results = {"benchmark": "loop", "mode": "quick" if args.quick else "full",
               "loops": loops, "monte_carlo": mc, "batch": batch}
    path = write_json(args.out, results)
    print(f"wrote {path}")
    if not args.quick:
        update_docs(json.loads(Path(path).read_text()), Path(args.docs))
        print(f"wrote the tables of {args.docs}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
