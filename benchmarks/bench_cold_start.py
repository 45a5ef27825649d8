"""Cold start of ffct in fresh processes, against ``import pinocchio``.

    .venv/bin/python benchmarks/bench_cold_start.py [--quick] [--repeats N]

The same measurement as the cold-start part of ``ffct bench``
(:mod:`ffct.bench.cold_start`, whose docstring says what each cache is in the runs:
the compiled step, built at install with nothing compiled at run time, Python
bytecode and example-robot-data): ``import ffct`` +
``ffct.load("spacecraft-dual-7dof")`` + a simplified and a full-order controller on
position tasks of both arms + the first ``compute`` of each, in a new interpreter
per repetition, interleaved with ``python -c "import pinocchio"``, then the same
program a second time (nothing left to warm: no JIT); per-stage breakdown, the ratio
(target <= 1.25), ``ffct --help`` and whether it imports Pinocchio. Writes
``benchmarks/results/cold_start.json`` (``cold_start-quick.json`` with ``--quick``:
one repetition, no no-bytecode runs).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ffct.bench import format_cold_start, run_cold_start, write_json
from ffct.bench.timing import progress


def main() -> None:
    """Parse the arguments, run, print and write the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="one repetition, without the no-bytecode runs")
    parser.add_argument("--repeats", type=int, default=None, help="repetitions (default 5)")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results"),
                        help="results directory (default: benchmarks/results)")
    args = parser.parse_args()
    repeats = args.repeats or (1 if args.quick else 5)
    if repeats < 1:
        parser.error(f"--repeats must be at least 1, got {repeats}")
    payload = run_cold_start(repeats, warm=True, no_bytecode=not args.quick, progress=progress)
    print(format_cold_start(payload))
    stem = "cold_start-quick" if args.quick else "cold_start"
    mode = "quick" if args.quick else "full"
    print(f"wrote {write_json(Path(args.out) / f'{stem}.json', {'mode': mode, **payload})}")


if __name__ == "__main__":
    main()
