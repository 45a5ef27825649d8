"""``ffct bench``: the benchmark suite (operation counts, timings against baselines)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict
from pathlib import Path

from ffct.cli import command


def _configure_bench(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true",
                   help="a few cases and repetitions (seconds; for tests and CI); the "
                   "default full mode times the named robots and k = 1..MAX_ARMS")
    p.add_argument("--out", default="benchmarks/results",
                   help="directory for the JSON and the plot (default: benchmarks/results)")
    p.add_argument("--max-arms", type=int, default=14,
                   help="largest k of the scaling family in full mode (default 14: n = 104)")
    p.add_argument("--repeats", type=int, default=None,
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
        "ffct's kernels factor with reciprocal pivots (n divisions, then multiplies): "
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
        print(f"ffct bench: error: --max-arms must be in 1..{MAX_ARMS}", file=sys.stderr)
        return 2
    if not args.no_cold_start:
        _cold_start(args.quick, Path(args.out))
        if args.cold_start_only:
            return 0
    if args.quick:
        cases = (*bench.QUICK_CASES, *bench.family_cases((1, 2, 3)))
        repeats, target_s, stem = args.repeats or 3, 0.002, "bench-quick"
    else:
        cases = (*bench.NAMED_CASES, *bench.family_cases(range(1, args.max_arms + 1)))
        repeats, target_s, stem = args.repeats or 31, 0.005, "bench"
    mujoco = bench.mujoco_available() and not args.no_mujoco
    baselines = [b.name for b in bench.BASELINES if not (args.no_peers and b.name in bench.PEERS)]
    cases, skipped = bench.available_cases(cases)
    text, counts = _opcount_section()
    print(text)
    print()
    rows = bench.run_suite(cases, repeats, target_s, mujoco=mujoco, baselines=baselines)
    named = [r for r in rows if not r.family] + [r for r in rows if r.family]
    print("Whole control step, median us per call, +-half the interquartile range, "
          "(ratio to the simplified step, same run):")
    print(bench.format_suite_table(named, "step"))
    notes = [bench.format_notes(named)] + [f"- {k}: skipped, {v}" for k, v in skipped.items()]
    print("\n".join(n for n in notes if n))
    print()
    print("Jacobian-solve stage alone, median us (ratio to the simplified stage):")
    print(bench.format_suite_table(named, "stage"))
    print()
    print("Each step over its own library-call floor (median per repetition):")
    print(bench.format_floor_table(named))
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
    out = Path(args.out)
    payload = {"benchmark": "suite", "mode": "quick" if args.quick else "full",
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
    path = bench.write_json(out / f"{stem}.json", payload)
    print(f"wrote {path}")
    if not args.no_plot:
        try:
            print(f"wrote {bench.plot_scaling(rows, out / f'{stem}_scaling.png')}")
        except ImportError:
            print("no plot: matplotlib is not installed (pip install 'ffct[plot]')",
                  file=sys.stderr)
    return 0


def _cold_start(quick: bool, out: Path) -> None:
    """Run the cold-start benchmark, print it and write ``cold_start[-quick].json``."""
    from ffct import bench

    mode = "quick" if quick else "full"
    payload = bench.run_cold_start(1 if quick else 5, warm=True, no_bytecode=not quick,
                                   progress=bench.timing.progress)
    print(bench.format_cold_start(payload))
    stem = "cold_start-quick" if quick else "cold_start"
    print(f"wrote {bench.write_json(out / f'{stem}.json', {'mode': mode, **payload})}")
    print()
