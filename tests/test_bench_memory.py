"""The memory benchmark (benchmarks/bench_memory.py) runs and writes its JSON."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_the_memory_benchmark_measures_a_short_run(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("bench_memory",
                                                  ROOT / "benchmarks" / "bench_memory.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = tmp_path / "memory.json"
    assert bench.main(["--durations", "0.5", "--cases", "simplified", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    (row,) = data["rows"]
    assert row["exit_code"] == 0 and row["simulated_s"] == 0.5
    assert 20 < row["peak_rss_mb"] < 2000  # a Python process with Pinocchio, in MB
    assert row["log_mb_per_run"] == (0.5 * 60 + 1) * 62 * 8 / 1e6
    assert data["machine"]["cores"] >= 1
