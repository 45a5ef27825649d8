"""The compiled step against the Python reference and the library floors, in one process.

Per control step, interleaved (every repetition times a batch of each variant in turn,
so a busy phase of the shared machine hits all alike; ratios are formed within a
repetition, then their median taken):

- ``native:*``: a controller's ``compute`` on the compiled step (the default backend),
  called from Python: ``simplified``, ``structured`` and ``augmented`` full order;
- ``python:*``: the same controllers with ``backend="python"`` (the reference);
- ``floor-py:*``: the Python-call floor, the Pinocchio calls of the reference step timed
  from Python (``ffct.bench.pinocchio_floor``);
- ``cxx:*``: timed inside C++ (no Python between calls): the compiled step, and the
  C++ floor, the same Pinocchio calls as ``floor-py`` (``ffct._native.floor_timer``).

For each case the compiled steps' stages (kinematics pass with the momentum rows, rows,
solve, RNEA) are timed too, which says what bounds the structured/simplified ratio.
The numba controllers' figures of the same machine, measured before they were removed,
are kept in ``benchmarks/results/native_vs_numba.json``.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_native.py [--quick]``;
writes ``benchmarks/results/native_step.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import ffct
from ffct import _native
from ffct.bench import pinocchio_floor, write_json
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.spacecraft import family_name
from ffct.tasks import endpoint_tasks

CASES = [("planar-two-arm", "xy"), ("spacecraft-7dof", "position"), ("spacecraft-7dof", "pose"),
         ("spacecraft-dual-7dof", "position"), ("spacecraft-dual-7dof", "pose"),
         *((family_name(k), "pose") for k in (3, 4, 6, 10, 14))]
QUICK = [CASES[0], CASES[4], CASES[-3]]
METHODS = ("simplified", "structured", "augmented")


def _python_timed(fn: Callable[[], object]) -> Callable[[int], float]:
    def run(n: int) -> float:
        t0 = time.perf_counter_ns()
        for _ in range(n):
            fn()
        return (time.perf_counter_ns() - t0) / n / 1e3
    return run


def _controllers(robot: ffct.Robot, kind: str, backend: str) -> dict[str, object]:
    tasks = endpoint_tasks(robot, kind)
    return {"simplified": SimplifiedController(robot, tasks, backend=backend),
            "structured": FullOrderController(robot, tasks, method="structured", backend=backend),
            "augmented": FullOrderController(robot, tasks, backend=backend)}


def case_variants(robot_name: str, kind: str, seed: int = 0) -> tuple[dict, dict]:
    """Timed variants of one case (name -> run(n) returning us per call) and checks."""
    robot = ffct.load(robot_name)
    rng = np.random.default_rng(seed)
    q = ffct.ready_configuration(robot)
    v = 0.3 * rng.standard_normal(robot.nv)
    nat, ref = _controllers(robot, kind, "auto"), _controllers(robot, kind, "python")
    a = rng.standard_normal(nat["simplified"].task_dim)
    steps = {m: _native.step_for(c) for m, c in nat.items()}
    out: dict[str, Callable[[int], float]] = {}
    for m in METHODS:
        out[f"native:{m}"] = _python_timed(lambda c=nat[m]: c.compute(q, v, a))
        out[f"python:{m}"] = _python_timed(lambda c=ref[m]: c.compute(q, v, a))
    out["floor-py:simplified"] = _python_timed(pinocchio_floor(ref["simplified"], q, v))
    out["floor-py:full-order"] = _python_timed(pinocchio_floor(ref["structured"], q, v))
    for m in METHODS:
        out[f"cxx:{m}"] = lambda n, s=steps[m]: s.time_compute(q, v, a, None, n) * 1e6
    for label, c in (("simplified", nat["simplified"]), ("full-order", nat["structured"])):
        timer = _native.floor_timer(c, q, v)
        out[f"cxx:floor-{label}"] = lambda n, t=timer: t(n) * 1e6
    errors = {}
    for m in METHODS:
        r = ref[m].compute(q, v, a).generalized_force
        errors[m] = float(np.abs(nat[m].compute(q, v, a).generalized_force - r).max() /
                          np.abs(r).max())
    stages = {m: {k: x * 1e6 for k, x in s.time_stages(q, v, a, None, 2000).items()}
              for m, s in steps.items()}
    info = {"robot": robot_name, "kind": kind, "nv": robot.nv, "arms": len(robot.arms),
            "task_rows": int(a.size), "solvers": {m: s.solver for m, s in steps.items()},
            "torque_rel_error": errors, "stages_us": stages}
    return out, info


def interleave(variants: dict[str, Callable[[int], float]], repeats: int,
               target_s: float) -> dict[str, list[float]]:
    """Per-call samples [us] per variant, one per repetition, variants interleaved."""
    numbers = {}
    for name, run in variants.items():
        run(3)
        per_call = max(run(20), 1e-3)
        numbers[name] = max(20, int(target_s * 1e6 / per_call))
    samples: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(repeats):
        for name, run in variants.items():
            samples[name].append(run(numbers[name]))
    return samples


def _stats(s: list[float]) -> dict[str, float]:
    q = statistics.quantiles(s, n=4) if len(s) >= 4 else [min(s), statistics.median(s), max(s)]
    return {"median": q[1], "q1": q[0], "q3": q[2], "best": min(s)}


def _ratio(samples: dict[str, list[float]], a: str, b: str) -> float:
    return statistics.median(x / y for x, y in zip(samples[a], samples[b], strict=True))


RATIOS = {
    # the targets: simplified step / its floor (<= 1.5), structured / simplified (<= 1.3)
    "native simplified / Python-call floor": ("native:simplified", "floor-py:simplified"),
    "native structured / native simplified": ("native:structured", "native:simplified"),
    "C++ structured / C++ simplified": ("cxx:structured", "cxx:simplified"),
    "C++ simplified / C++ floor": ("cxx:simplified", "cxx:floor-simplified"),
    "C++ structured / C++ floor (full-order)": ("cxx:structured", "cxx:floor-full-order"),
    "C++ floor: full-order / simplified": ("cxx:floor-full-order", "cxx:floor-simplified"),
    "Python-call floor / C++ floor (simplified)": ("floor-py:simplified",
                                                   "cxx:floor-simplified"),
    "native augmented / native simplified": ("native:augmented", "native:simplified"),
    "python simplified / native simplified": ("python:simplified", "native:simplified"),
    "python structured / native structured": ("python:structured", "native:structured"),
    "python augmented / native augmented": ("python:augmented", "native:augmented"),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="three cases, fewer repeats")
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" /
                                              "native_step.json"))
    args = parser.parse_args()
    if not _native.available:
        sys.exit(f"the compiled step is not available: {_native.reason}")
    repeats = args.repeats or (7 if args.quick else 15)
    rows = []
    load = [os.getloadavg()]
    for robot, kind in (QUICK if args.quick else CASES):
        print(f"{robot} [{kind}]", file=sys.stderr, flush=True)
        variants, info = case_variants(robot, kind)
        samples = interleave(variants, repeats, target_s=0.02)
        info["timings_us"] = {k: _stats(s) for k, s in samples.items()}
        info["ratios"] = {k: _ratio(samples, a, b) for k, (a, b) in RATIOS.items()}
        rows.append(info)
        r, t = info["ratios"], info["timings_us"]
        print(f"  native simplified {t['native:simplified']['median']:.2f} us, structured "
              f"{t['native:structured']['median']:.2f} us; simplified/floor "
              f"{r['native simplified / Python-call floor']:.2f}, structured/simplified "
              f"{r['native structured / native simplified']:.2f} (C++ "
              f"{r['C++ structured / C++ simplified']:.2f})", file=sys.stderr)
        load.append(os.getloadavg())
    write_json(args.out, {
        "benchmark": "native_step", "unit": "us per control step (median over repetitions)",
        "repeats": repeats, "batch_s": 0.02, "notes": __doc__, "rows": rows,
        "machine_load": load,
        "native": {"pinocchio_built_against": _native._ext.PINOCCHIO_VERSION}})
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
