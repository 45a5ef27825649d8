"""Compiled step against today's numba controllers, side by side in one process.

Per control step, interleaved (every repetition times a batch of each variant in turn,
so a busy phase of the shared machine hits all alike; ratios are formed within a
repetition, then their median taken):

- ``numba:*``: today's ``SimplifiedController`` / ``FullOrderController`` (structured,
  augmented) ``compute``, called from Python;
- ``native:*``: the compiled step (``ffct._native.NativeStep.compute``) called from
  Python, and ``native+result:simplified`` with the ``ControlResult`` and condition
  check a controller adds;
- ``floor-py:*``: the Python-call floor, the Pinocchio calls the numba step makes,
  timed from Python (``ffct.bench.pinocchio_floor``);
- ``cxx:*``: timed inside C++ (no Python between calls): the compiled step, and the
  C++ floors, i.e. the numba step's Pinocchio calls (``floor-numba-*``) and the
  compiled step's own (``floor-step-*``).

Then the cold start: fresh processes with an empty numba cache, ``import ffct`` +
``ffct.load("spacecraft-dual-7dof")`` + both controllers built + the first compute of
each, against ``python -c "import pinocchio"`` in the same run.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_native.py [--quick]``;
writes ``benchmarks/results/native_vs_numba.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import ffct
from ffct import _native
from ffct.bench import pinocchio_floor, write_json
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.controllers.base import _result
from ffct.spacecraft import family_name
from ffct.tasks import endpoint_tasks

CASES = [("planar-two-arm", "xy"), ("spacecraft-7dof", "position"), ("spacecraft-7dof", "pose"),
         ("spacecraft-dual-7dof", "position"), ("spacecraft-dual-7dof", "pose"),
         *((family_name(k), "pose") for k in (3, 6, 10, 14))]
QUICK = [CASES[0], CASES[4], CASES[-1]]
METHODS = ("simplified", "structured", "augmented")


def _python_timed(fn: Callable[[], object]) -> Callable[[int], float]:
    def run(n: int) -> float:
        t0 = time.perf_counter_ns()
        for _ in range(n):
            fn()
        return (time.perf_counter_ns() - t0) / n / 1e3
    return run


def _native_with_result(step: _native.NativeStep, q: np.ndarray, v: np.ndarray,
                        a: np.ndarray, nb: int) -> Callable[[], object]:
    compute = step.compute

    def run() -> object:
        force, qdd, cond = compute(q, v, a)
        if not cond <= 1e8:
            raise RuntimeError(cond)
        return _result(force, qdd, nb)
    return run


def case_variants(robot_name: str, kind: str, seed: int = 0) -> tuple[dict, dict]:
    """Timed variants of one case (name -> run(n) returning us per call) and checks."""
    robot = ffct.load(robot_name)
    rng = np.random.default_rng(seed)
    q = ffct.ready_configuration(robot)
    v = 0.3 * rng.standard_normal(robot.nv)
    tasks = endpoint_tasks(robot, kind)
    ctl = {"simplified": SimplifiedController(robot, tasks),
           "structured": FullOrderController(robot, tasks, method="structured"),
           "augmented": FullOrderController(robot, tasks, method="augmented")}
    a = rng.standard_normal(ctl["simplified"].task_dim)
    nat = {m: _native.step_for(c) for m, c in ctl.items()}
    out: dict[str, Callable[[int], float]] = {}
    for m in METHODS:
        out[f"numba:{m}"] = _python_timed(lambda c=ctl[m]: c.compute(q, v, a))
        out[f"native:{m}"] = _python_timed(lambda s=nat[m]: s.compute(q, v, a))
    out["native+result:simplified"] = _python_timed(
        _native_with_result(nat["simplified"], q, v, a, robot.body_nv))
    out["floor-py:simplified"] = _python_timed(pinocchio_floor(ctl["simplified"], q, v))
    out["floor-py:full-order"] = _python_timed(pinocchio_floor(ctl["structured"], q, v))
    for m in METHODS:
        out[f"cxx:{m}"] = lambda n, s=nat[m]: s._step.time_compute(q, v, a, None, n) * 1e6
    for label, step, which in [("floor-numba-simplified", nat["simplified"], "numba-simplified"),
                               ("floor-numba-full-order", nat["structured"], "numba-full-order"),
                               ("floor-step-simplified", nat["simplified"], "step"),
                               ("floor-step-full-order", nat["structured"], "step")]:
        out[f"cxx:{label}"] = lambda n, s=step, w=which: s._step.time_floor(w, q, v, n) * 1e6
    errors = {}
    for m in METHODS:
        ref = ctl[m].compute(q, v, a).generalized_force
        err = np.abs(nat[m].compute(q, v, a)[0] - ref).max() / np.abs(ref).max()
        errors[m] = float(err)
    info = {"robot": robot_name, "kind": kind, "nv": robot.nv, "arms": len(robot.arms),
            "task_rows": int(a.size), "solvers": {m: nat[m].solver for m in METHODS},
            "torque_rel_error": errors}
    return out, info


def interleave(variants: dict[str, Callable[[int], float]], repeats: int,
               target_s: float) -> dict[str, list[float]]:
    """Per-call samples [us] per variant, one per repetition, variants interleaved."""
    numbers = {}
    for name, run in variants.items():
        run(3)  # warm up (numba loads or compiles its kernels here)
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
    "numba simplified / Python-call floor": ("numba:simplified", "floor-py:simplified"),
    "native simplified (Python call) / Python-call floor": ("native:simplified",
                                                            "floor-py:simplified"),
    "native+result simplified / Python-call floor": ("native+result:simplified",
                                                     "floor-py:simplified"),
    "C++ simplified / C++ floor (numba's calls)": ("cxx:simplified",
                                                   "cxx:floor-numba-simplified"),
    "C++ simplified / C++ floor (its own calls)": ("cxx:simplified", "cxx:floor-step-simplified"),
    "numba structured / numba simplified": ("numba:structured", "numba:simplified"),
    "native structured / native simplified": ("native:structured", "native:simplified"),
    "C++ structured / C++ simplified": ("cxx:structured", "cxx:simplified"),
    "numba structured / Python-call floor (full-order)": ("numba:structured",
                                                          "floor-py:full-order"),
    "C++ structured / C++ floor (its own calls)": ("cxx:structured", "cxx:floor-step-full-order"),
    "numba simplified / native simplified": ("numba:simplified", "native:simplified"),
    "numba structured / native structured": ("numba:structured", "native:structured"),
    "numba augmented / native augmented": ("numba:augmented", "native:augmented"),
    "Python-call floor / C++ floor (numba's calls)": ("floor-py:simplified",
                                                      "cxx:floor-numba-simplified"),
    "C++ floor: own calls / numba's calls (simplified)": ("cxx:floor-step-simplified",
                                                          "cxx:floor-numba-simplified"),
    "C++ floor: own calls / numba's calls (full-order)": ("cxx:floor-step-full-order",
                                                          "cxx:floor-numba-full-order"),
}

COLD_NUMBA = """
import ffct, numpy as np
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.tasks import endpoint_tasks
r = ffct.load("spacecraft-dual-7dof")
t = endpoint_tasks(r, "pose")
q, v, a = ffct.ready_configuration(r), np.zeros(r.nv), np.ones(12)
s, f = SimplifiedController(r, t), FullOrderController(r, t, method="structured")
s.compute(q, v, a); f.compute(q, v, a)
"""
COLD_NATIVE = """
import ffct, numpy as np
from ffct import _native
from ffct.tasks import bind_tasks, endpoint_tasks
r = ffct.load("spacecraft-dual-7dof")
t = bind_tasks(r, endpoint_tasks(r, "pose"))
q, v, a = ffct.ready_configuration(r), np.zeros(r.nv), np.ones(12)
s = _native.NativeStep(r, t)
f = _native.NativeStep(r, t, controller="full-order", method="structured")
s.compute(q, v, a); f.compute(q, v, a)
"""


def cold_start(repeats: int) -> dict[str, object]:
    """Wall time [s] of fresh processes, alternated; numba gets an empty cache each time."""
    programs = {"import pinocchio": "import pinocchio", "import ffct": "import ffct",
                "numba path": COLD_NUMBA, "compiled path": COLD_NATIVE}
    times: dict[str, list[float]] = {k: [] for k in programs}
    for _ in range(repeats):
        for name, code in programs.items():
            with tempfile.TemporaryDirectory() as cache:
                env = {**os.environ, "NUMBA_CACHE_DIR": cache}
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-c", code], env=env, check=True,
                               capture_output=True)
                times[name].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    base = times["import pinocchio"]
    ratios = {k: statistics.median(x / y for x, y in zip(v, base, strict=True))
              for k, v in times.items()}
    importtime = subprocess.run([sys.executable, "-X", "importtime", "-c", "import ffct"],
                                capture_output=True, text=True, check=True).stderr
    rows = []
    for line in importtime.splitlines()[1:]:
        parts = line.split("|")
        if len(parts) == 3:
            rows.append((int(parts[1]), parts[2].rstrip()))
    top = [{"cumulative_us": us, "module": m.strip(), "depth": (len(m) - len(m.lstrip())) // 2}
           for us, m in sorted(rows, reverse=True)[:15]]
    return {"seconds": times, "median_s": med, "ratio_to_import_pinocchio": ratios,
            "import_ffct_top_modules": top}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="three cases, fewer repeats")
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" /
                                              "native_vs_numba.json"))
    args = parser.parse_args()
    if not _native.available:
        sys.exit(f"the compiled step is not available: {_native.reason}")
    repeats = args.repeats or (7 if args.quick else 15)
    rows = []
    for robot, kind in (QUICK if args.quick else CASES):
        print(f"{robot} [{kind}]", file=sys.stderr, flush=True)
        variants, info = case_variants(robot, kind)
        samples = interleave(variants, repeats, target_s=0.02)
        info["timings_us"] = {k: _stats(s) for k, s in samples.items()}
        info["ratios"] = {k: _ratio(samples, a, b) for k, (a, b) in RATIOS.items()}
        rows.append(info)
        r = info["ratios"]
        print(f"  numba simp {info['timings_us']['numba:simplified']['median']:.2f} us, "
              f"native simp {info['timings_us']['native:simplified']['median']:.2f} us, "
              f"simp/floor {r['native simplified (Python call) / Python-call floor']:.2f}, "
              f"struct/simp C++ {r['C++ structured / C++ simplified']:.2f}", file=sys.stderr)
    cold = cold_start(3 if args.quick else 5)
    write_json(args.out, {
        "benchmark": "native_vs_numba", "unit": "us per control step (median over repetitions)",
        "repeats": repeats, "batch_s": 0.02, "notes": __doc__, "rows": rows,
        "cold_start": cold, "machine_load": os.getloadavg(),
        "native": {"pinocchio_built_against": _native._ext.PINOCCHIO_VERSION}})
    print(f"wrote {args.out}; cold start ratio (compiled path / import pinocchio): "
          f"{cold['ratio_to_import_pinocchio']['compiled path']:.2f}", file=sys.stderr)


if __name__ == "__main__":
    main()
