"""``ffct bench``: the benchmark suite (operation counts, timings against baselines)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict

from ffct.cli import UsageError, command
from ffct.commands._args import add_out_argument, arguments_record, positive_int
from ffct.commands._output import RunOutput, StepProgress, progress_bar
from ffct.progress import counter

#: Where ``ffct bench`` writes and ``ffct reproduce`` reads the results by default.
DEFAULT_RESULTS = "bench-results"


def _configure_bench(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true",
                   help="a few cases and repetitions (seconds; for tests and CI); the "
                   "default full mode times the named robots and k = 1..MAX_ARMS")
    p.add_argument("--max-arms", type=positive_int, default=14,
                   help="largest k of the scaling family in full mode (14: n = 104)")
    p.add_argument("--repeats", type=positive_int, default=None,
                   help="repetitions per case (default 31, quick 3)")
    p.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo baseline")
    p.add_argument("--no-plot", action="store_true", help="do not draw the scaling plot")
    p.add_argument("--no-peers", action="store_true",
                   help="skip the peer toolkits (SPART, Drake; extra 'peers')")
    cold = p.add_mutually_exclusive_group()
    cold.add_argument("--no-cold-start", action="store_true",
                      help="skip the cold-start benchmark (fresh processes, empty caches)")
    cold.add_argument("--cold-start-only", action="store_true",
                      help="run only the cold-start benchmark")
    add_out_argument(p, DEFAULT_RESULTS, "bench.json, bench_scaling.png and cold_start.json "
                     "(what ffct reproduce --bench-results reads)")


def _opcount_section() -> tuple[str, dict[str, object]]:
    from ffct.analysis import opcount

    rows = opcount.paper_comparison()
    kernel = []
    for n in (2, 7, 13, 14, 20):
        ops = opcount.gaussian_elimination_count(n, reciprocal_pivots=True)
        kernel.append({"n": n, "paper_convention": opcount.paper_convention(ops),
                       "ops": asdict(ops)})
    blocks = []
    for kind, m in (("position", 3), ("pose", 6)):
        ops = opcount.least_norm_count(m, 7)
        blocks.append({"task": kind, "shape": [m, 7], "paper_convention": opcount.paper_convention(
            ops), "ops": asdict(ops)})
    inertial = opcount.velocity_term_cost()
    body = opcount.velocity_term_cost(formulation="body")
    lines = [
        "Operation counts of the Jacobian solve (ours: instrumented elimination, exact; "
        "paper convention 2 x (mul + div)):",
        opcount.format_paper_comparison(rows),
        "",
        "LU with reciprocal pivots (as LAPACK's getrf: n divisions, then multiplies): "
        + ", ".join(f"n={k['n']}: {k['paper_convention']}" for k in kernel)
        + " in the paper's convention, plus an O(n^2) condition estimate per solve.",
        "The simplified controller's arm blocks on a 7-DoF arm are redundant: least norm via "
        "the Gram matrix and Cholesky, "
        + ", ".join(f"{b['task']} {b['shape'][0]} x 7: {b['paper_convention']}" for b in blocks)
        + " per arm in the same convention (the paper counts a square 7 x 7 solve, 322).",
        f"Body-angular-velocity terms of the planar kinematics + inverse dynamics (paper: 47 "
        f"of 265): {inertial.delta.total} of {inertial.with_velocity.ops.total} (inertial-"
        f"frame recursion), {body.delta.total} of {body.with_velocity.ops.total} (body-frame "
        "recursion), counted by evaluating it on counting scalars with the body angular "
        "velocity a variable, then a structural zero.",
    ]
    payload = {
        "paper_comparison": [asdict(r) for r in rows],
        "ffct_kernel_lu": kernel,
        "ffct_simplified_blocks": blocks,
        "velocity_terms": {
            "paper": {"extra": 47, "total": 265},
            "inertial": {"extra": inertial.delta.total,
                         "total": inertial.with_velocity.ops.total},
            "body": {"extra": body.delta.total, "total": body.with_velocity.ops.total},
        },
    }
    return "\n".join(lines), payload


@command("bench", "benchmark suite: operation counts, and controller step and solve times "
         "against baselines (table, JSON and plot)", _configure_bench)
def _bench(args: argparse.Namespace) -> int:
    from ffct import bench
    from ffct.spacecraft import MAX_ARMS

    if not 1 <= args.max_arms <= MAX_ARMS:
        raise UsageError(f"--max-arms must be in 1..{MAX_ARMS}, got {args.max_arms}")
    record = arguments_record(args)
    cold = None if args.no_cold_start else _cold_start(args.quick)
    payload = None
    if not args.cold_start_only:
        payload = _suite(args, record)
    with RunOutput(args.out, "bench", record) as run:
        if cold is not None:
            stem = "cold_start-quick" if args.quick else "cold_start"
            bench.write_json(run.dir / f"{stem}.json", {"arguments": record, **cold})
        if payload is not None:
            bench.write_json(run.dir / "bench.json", payload)
            if not args.no_plot:
                try:
                    bench.plot_scaling(payload["rows"], run.dir / "bench_scaling.png")
                except ImportError:
                    print("no plot: matplotlib is not installed (pip install 'ffct[plot]')",
                          file=sys.stderr)
    for name in run.files:
        print(f"wrote {args.out / name}")
    if payload is not None:
        print(f"ffct reproduce --bench-results {args.out} puts these results in the report")
    return 0


def _suite(args: argparse.Namespace, record: dict[str, object]) -> dict[str, object]:
    """Run the suite, print its tables; the ``bench.json`` payload."""
    from ffct import bench

    if args.quick:
        cases = (*bench.QUICK_CASES, *bench.family_cases((1, 2, 3)))
        repeats, target_s = args.repeats or 3, 0.002
    else:
        cases = (*bench.NAMED_CASES, *bench.family_cases(range(1, args.max_arms + 1)))
        repeats, target_s = args.repeats or 31, 0.005
    mujoco = bench.mujoco_available() and not args.no_mujoco
    baselines = [b.name for b in bench.BASELINES if not (args.no_peers and b.name in bench.PEERS)]
    cases, skipped = bench.available_cases(cases)
    text, counts = _opcount_section()
    print(text)
    print()
    progress = StepProgress("bench", args.quiet)
    try:
        with progress_bar(repeats, "repetitions", args.quiet, unit="rep") as reps:
            rows = bench.run_suite(cases, repeats, target_s, mujoco=mujoco,
                                   baselines=baselines, progress=progress,
                                   repetitions=counter(reps))
    finally:
        progress.close()
    named = [r for r in rows if not r.family] + [r for r in rows if r.family]
    print("Whole control step, median us per call, +-half the interquartile range, "
          "(ratio to the simplified step, same run):")
    print(bench.format_suite_table(named, "step"))
    print()
    print("Jacobian-solve stage alone, median us (ratio to the simplified stage):")
    print(bench.format_suite_table(named, "stage"))
    print()
    print("Each step over its own library-call floor (median per repetition):")
    print(bench.format_floor_table(named))
    notes = [bench.format_notes(named)] + [f"- {k}: skipped, {v}" for k, v in skipped.items()]
    print("\n".join(n for n in notes if n))
    fam_n = sorted(r.nv for r in rows if r.family)
    fits = {"all": bench.fit_exponents(rows),
            "large_n": bench.fit_exponents(rows, min_n=fam_n[len(fam_n) // 2]) if fam_n else []}
    takeover = {v: bench.solve_takeover(rows, v) for v in bench.SUITE_VARIANTS}
    print()
    print("Fitted exponents p of t ~ n^p over the family (all n / upper half of n):")
    for a, b in zip(fits["all"], fits["large_n"], strict=False):
        print(f"  {a.key:28s} {a.exponent:5.2f} / {b.exponent:5.2f}")
    print("Smallest n where the solve stage costs more than the step's floor: "
          + ", ".join(f"{v} {'-' if n is None else n}" for v, n in takeover.items()))
    return {"benchmark": "suite", "arguments": record, "mode": "quick" if args.quick else "full",
            "unit": "us per call", "repeats": repeats, "batch_s": target_s,
            "variants": {v: bench.VARIANT_NOTES[v] for v in bench.SUITE_VARIANTS
                         if any(f"step:{v}" in r.timings for r in rows)},
            "skipped": skipped,
            "stages": {"step": "the whole compute() call",
                       "stage": "the Jacobian-solve stage alone: from the library's rows "
                                "(Jacobians, drift, mass matrix) to accelerations",
                       "floor": "the summed library calls (Pinocchio or MuJoCo) of the step",
                       "floor-cpp": "the same library calls timed inside compiled code "
                                    "(when ffct's compiled backend provides it)"},
            "opcount": counts, "rows": rows, "fits": fits, "solve_takeover_n": takeover}


def _cold_start(quick: bool) -> dict[str, object]:
    """Run the cold-start benchmark (fresh processes, empty caches) and print it."""
    from ffct import bench

    payload = bench.run_cold_start(1 if quick else 5, warm=True, no_bytecode=not quick,
                                   progress=bench.timing.progress)
    print(bench.format_cold_start(payload))
    print()
    return {"mode": "quick" if quick else "full", **payload}
