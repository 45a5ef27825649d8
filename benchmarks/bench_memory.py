"""Peak memory of ``ffct simulate`` against simulated time (target: 1 h simulated <= 300 MB).

    .venv/bin/python benchmarks/bench_memory.py [--quick] [--durations 10 120 600 3600]

Each point is a fresh ``python -m ffct simulate`` process; its peak resident set size
is the kernel's (``ru_maxrss`` from ``os.wait4``), which counts every page the process
held, file-backed ones included. Cases, on planar-two-arm:

- ``simplified``: ``--controller simplified --no-plots``: one run, its ``.npz`` and
  ``.csv`` logs and ``metrics.json``;
- ``default``: the default ``--controller both`` (full-order, simplified, and
  full-order with +1% masses for the paper's claim), figures included.

Both use ``--radius 0.03``: with the default 0.10 m circle the body turns a little
with every circle (a net rotation from a cyclic joint motion, as a falling cat
turns), and after about 1065 s the arms reach a singularity that ends the run; on
the smaller circle a run lasts the hour. A log holds 62 numbers per control
sample here (496 bytes, 60 samples per second: 107 MB per run-hour); logs over
``ffct.simulation.log.SPOOL_BYTES`` are spooled to disk and memory-mapped, so the
peak stays near the import baseline. Writes ``benchmarks/results/memory.json``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ffct.bench import write_json

CASES = {
    "simplified": ["--controller", "simplified", "--no-plots"],
    "default": [],
}
COMMON = ["--robot", "planar-two-arm", "--radius", "0.03", "--quiet"]
#: Numbers logged per control sample on planar-two-arm (t, q 8, v 7, tau 4 and the
#: commanded 4, two monitors' position, rotation and references 24, body pose 6,
#: momentum 6, energy, work).
NUMBERS_PER_SAMPLE = 62
TARGET_MB = 300.0


def peak_rss(argv: list[str], env: dict[str, str]) -> tuple[float, float, int, str]:
    """Run ``argv``; its peak RSS [MB], wall time [s], exit code and last stderr line."""
    t0 = time.perf_counter()
    with tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        last = (err.read().decode(errors="replace").strip().splitlines() or [""])[-1]
    return usage.ru_maxrss / 1024.0, time.perf_counter() - t0, proc.returncode, last


def main(argv: list[str] | None = None) -> int:
    """Measure every case at every duration; print and save the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--durations", type=float, nargs="+", default=[10, 120, 600, 3600],
                        help="simulated seconds")
    parser.add_argument("--quick", action="store_true", help="durations 10 and 60 s only")
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "memory.json"))
    args = parser.parse_args(argv)
    durations = [10.0, 60.0] if args.quick else args.durations
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    rows = []
    print(f"{'case':11s} {'simulated [s]':>13s} {'peak RSS [MB]':>13s} {'log/run [MB]':>12s} "
          f"{'wall [s]':>9s}")
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.cases:
            for duration in durations:
                cmd = [sys.executable, "-m", "ffct", "simulate", *COMMON, *CASES[case],
                       "--duration", f"{duration:g}", "--out", str(Path(tmp) / case)]
                mb, wall, code, last = peak_rss(cmd, env)
                log_mb = (duration * 60 + 1) * NUMBERS_PER_SAMPLE * 8 / 1e6
                rows.append({"case": case, "command": " ".join(["ffct", *cmd[3:-2]]),
                             "simulated_s": duration, "peak_rss_mb": mb, "wall_s": wall,
                             "log_mb_per_run": log_mb, "exit_code": code,
                             **({"error": last} if code else {})})
                print(f"{case:11s} {duration:13g} {mb:13.1f} {log_mb:12.1f} {wall:9.1f}"
                      + (f"  exit {code}: {last}" if code else ""), flush=True)
    for case in args.cases:
        ok = [r for r in rows if r["case"] == case and r["exit_code"] == 0]
        if len(ok) >= 2:
            a, b = ok[0], ok[-1]
            slope = (b["peak_rss_mb"] - a["peak_rss_mb"]) / (b["simulated_s"] - a["simulated_s"])
            print(f"{case}: {60 * slope:+.3f} MB per simulated minute"
                  + (f"; 1 h simulated: {b['peak_rss_mb']:.0f} MB (target <= {TARGET_MB:g} MB)"
                     if b["simulated_s"] >= 3600 else ""))
    path = write_json(args.out, {"benchmark": "memory", "target_mb_per_hour": TARGET_MB,
                                 "numbers_per_sample": NUMBERS_PER_SAMPLE, "rows": rows})
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
