"""Per-step time of the peers (SPART, Drake) beside ffct's controllers, interleaved.

Run with one BLAS/OpenMP thread (SPART's C kernels are built with OpenMP):

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_peers.py

Every repetition times a batch of each variant in turn, on the same robot and state
(:func:`ffct.peers.suite_state`); ratios to ffct's simplified step are formed per
repetition, then their median is taken. Writes ``benchmarks/results/peers.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.controllers import FullOrderController, SimplifiedController
from ffct.errors import RobotFileError
from ffct.peers import peer_steps, spart_urdf, suite_state


def cases(spart: str | None = None) -> list[tuple[str, str, str]]:
    """(label, robot, task kind) of each case; ``spart`` replaces SPART's bundled URDF."""
    return [("spacecraft-7dof", "spacecraft-7dof", "position"),
            ("spacecraft-dual-7dof", "spacecraft-dual-7dof", "position"),
            ("spart-7dof", spart or str(spart_urdf()), "position")]


def interleaved(fns: dict, repeats: int, target_s: float) -> dict[str, list[float]]:
    """Per-call times [us] of each variant, one batch of each per repetition."""
    numbers = {}
    for name, fn in fns.items():
        fn()
        t = time.perf_counter()
        fn()
        once = max(time.perf_counter() - t, 1e-7)
        numbers[name] = max(1, int(target_s / once))
    samples: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            n = numbers[name]
            t = time.perf_counter()
            for _ in range(n):
                fn()
            samples[name].append((time.perf_counter() - t) / n * 1e6)
    return samples


def _step(controller: object, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> object:
    return lambda: controller.compute(q, v, a)


def main(repeats: int = 15, target_s: float = 0.02, spart: str | None = None) -> dict:
    """Time every case and print a table; return the JSON payload."""
    rows = []
    for label, name, kind in cases(spart):
        try:
            robot, tasks, q, v, a = suite_state(name, kind)
        except RobotFileError as exc:
            print(f"{label}: skipped, ffct cannot load it ({exc.reason.splitlines()[0]})")
            continue
        steps = peer_steps(robot, tasks, q, v, a)
        simplified = SimplifiedController(robot, tasks)
        structured = FullOrderController(robot, tasks, method="structured")
        fns = {"simplified": _step(simplified, q, v, a), "full-augmented": steps.ffct,
               "full-structured": _step(structured, q, v, a), **steps.steps}
        samples = interleaved(fns, repeats, target_s)
        base = samples["simplified"]
        row = {"case": label, "nv": robot.nv, "task_rows": len(a), "missing": steps.missing,
               "tau_error": steps.tau_error, "median_us": {}, "best_us": {}, "iqr_rel": {},
               "ratio": {}}
        for var, s in samples.items():
            q1, med, q3 = statistics.quantiles(s, n=4)
            row["median_us"][var] = med
            row["best_us"][var] = min(s)
            row["iqr_rel"][var] = (q3 - q1) / med
            row["ratio"][var] = statistics.median(x / y for x, y in zip(s, base, strict=True))
        rows.append(row)
        print(f"{label} (nv {robot.nv}, {len(a)} task rows)")
        for var in samples:
            err = row["tau_error"].get(var)
            err_s = f"   |tau - ffct| {err:.1e} N m" if err is not None else ""
            print(f"  {var:16s} {row['median_us'][var]:9.1f} us  +-{row['iqr_rel'][var]:5.1%}"
                  f"  best {row['best_us'][var]:8.1f} us  x{row['ratio'][var]:6.2f} simplified"
                  f"{err_s}")
    versions = {"python": platform.python_version(), "pin": pin.__version__,
                "numpy": np.__version__}
    for dist in ("spartpy", "drake"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    payload = {"machine": {"platform": platform.platform(), "cores": os.cpu_count(),
                           "versions": versions,
                           "threads": {k: os.environ.get(k, "") for k in
                                       ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}},
               "repeats": repeats, "rows": rows}
    out = Path(__file__).parent / "results" / "peers.json"
    out.write_text(json.dumps(payload, indent=1))
    print(f"wrote {out}", file=sys.stderr)
    return payload


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--spart-urdf", help="SPART's robot as a URDF ffct can load")
    args = parser.parse_args()
    main(args.repeats, spart=args.spart_urdf)
