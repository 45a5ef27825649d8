"""The zoo: every example-robot-data robot through ``ffct simulate --duration 2``.

Writes ``benchmarks/results/zoo.json`` and the table of ``docs/own-robot.md``
(between its ``zoo table`` markers); each run is a fresh process, as a user meets it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tqdm import tqdm

from ffct.bench import replace_marked_block, write_json
from ffct.bench.zoo import (
    ISSUE_ROBOTS,
    WITH_ARMS,
    markdown_table,
    rows_from_json,
    rows_to_json,
    run_zoo,
    summary_sentence,
    zoo_names,
)

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- zoo table: benchmarks/bench_zoo.py -->", "<!-- end of zoo table -->"


def summary(rows: list) -> dict[str, object]:
    """How many run, among the issue's robots, the other robots with arms, and all."""
    def share(group: list) -> dict[str, object]:
        ran = [r.robot for r in group if r.runs]
        return {"robots": len(group), "run": len(ran), "fraction": len(ran) / max(len(group), 1),
                "refused": [r.robot for r in group if not r.runs]}
    named = [r for r in rows if r.robot in ISSUE_ROBOTS]
    others = [r for r in rows if r.robot not in ISSUE_ROBOTS and r.category in WITH_ARMS]
    return {"issue_robots": share(named), "other_robots_with_arms": share(others),
            "all": share(rows)}


def update_docs(rows: list, path: Path) -> None:
    """Replace the table between the markers of ``path``."""
    replace_marked_block(path, BEGIN, END, f"{summary_sentence(rows)}\n\n{markdown_table(rows)}")


def main(argv: list[str] | None = None) -> int:
    """Run the zoo; write the JSON results and the docs' table."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "zoo.json"))
    parser.add_argument("--docs", default=str(ROOT / "docs" / "own-robot.md"))
    parser.add_argument("--duration", type=float, default=2.0)
    parser.add_argument("--docs-only", action="store_true",
                        help="rewrite the docs' table from the results file, run nothing")
    parser.add_argument("robots", nargs="*", help="default: every example-robot-data robot")
    args = parser.parse_args(argv)
    if args.docs_only:
        rows = rows_from_json(json.loads(Path(args.out).read_text())["rows"])
        update_docs(rows, Path(args.docs))
        return 0
    names = args.robots or list(zoo_names())
    bar = tqdm(total=len(names), unit="robot", file=sys.stderr)

    def step(row: object) -> None:
        bar.set_postfix_str(f"{row.robot}: {'runs' if row.runs else 'exit ' + str(row.exit_code)}")
        bar.update(1)

    rows = run_zoo(names, args.duration, step)
    bar.close()
    stats = summary(rows)
    write_json(args.out, {"duration_s": args.duration, "summary": stats,
                          "rows": rows_to_json(rows)})
    print(markdown_table(rows))
    if not args.robots:
        update_docs(rows, Path(args.docs))
    print(stats)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
