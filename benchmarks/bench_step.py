"""Time one control step per robot: simplified vs full-order, and their Pinocchio floor."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ffct.bench import format_step_table, step_benchmark, write_json

CASES = [("planar-two-arm", "xy"), ("spacecraft-7dof", "position"), ("spacecraft-7dof", "pose"),
         ("spacecraft-dual-7dof", "position"), ("spacecraft-dual-7dof", "pose")]


def main(argv: list[str] | None = None) -> int:
    """Run the step benchmark, print a table and write JSON."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "step.json"))
    parser.add_argument("--repeats", type=int, default=21)
    args = parser.parse_args(argv)
    rows = []
    for i, (robot, kind) in enumerate(CASES, 1):
        print(f"[{i}/{len(CASES)}] {robot} ({kind})", file=sys.stderr, flush=True)
        rows.append(step_benchmark(robot, kind, repeats=args.repeats))
    print(format_step_table(rows))
    path = write_json(args.out, {"benchmark": "step", "unit": "us per call",
                                 "rows": rows})
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
