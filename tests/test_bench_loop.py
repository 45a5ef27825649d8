"""The closed-loop benchmark (``ffct.bench.loop``, ``benchmarks/bench_loop.py``).

Timings are not asserted: what is tested is that each measure times what it says (the
ratios are the ratios of its own rows) and that the docs' tables are the results file's.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from ffct.bench.loop import batch_speed, loop_speed, markdown_report

ROOT = Path(__file__).resolve().parent.parent


def _bench_script():
    spec = importlib.util.spec_from_file_location("bench_loop", ROOT / "benchmarks" /
                                                  "bench_loop.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_one_round_of_the_loop_measure_gives_its_ratios_from_its_rows():
    res = loop_speed("planar-two-arm", "simplified", rounds=1, short=0.5, long=2.5,
                     mujoco=False)
    ms, ratios = res["ms_per_simulated_s"], res["ratios"]
    assert {"compiled", "python", "bare_aba", "bare_rk4"} <= set(ms)
    assert all(x > 0 for x in ms.values())
    # one round: the median ratio is that round's ratio of the medians
    assert ratios["compiled/bare_aba"] == pytest.approx(ms["compiled"] / ms["bare_aba"])
    assert ratios["python/compiled"] == pytest.approx(ms["python"] / ms["compiled"])
    assert res["physics_rate_hz"] == 1000.0 and res["control_rate_hz"] == 60.0
    assert "compiled/mujoco_rollout" not in ratios  # MuJoCo not timed


def test_the_batch_measure_times_compute_many_against_compute():
    res = batch_speed("planar-two-arm", "simplified", n=40, rounds=1)
    us = res["us_per_state"]
    assert us["compute"] > 0 and us["compute_many"] > 0
    assert res["ratios"]["compute/compute_many"] == pytest.approx(
        us["compute"] / us["compute_many"])


def _results() -> dict:
    """A results file by hand: two decimals, rounding away from the ties."""
    loop = {"robot": "r1", "controller": "simplified", "load_average": [0.26, 0.44],
            "ms_per_simulated_s": {"compiled": 12.344, "python": 33.0, "bare_aba": 18.0,
                                   "mujoco_rollout": 14.6},
            "ratios": {"compiled/bare_aba": 0.7004, "compiled/mujoco_rollout": 0.8456}}
    no_mujoco = {"robot": "r2", "controller": "full", "load_average": [1.0, 1.0],
                 "ms_per_simulated_s": {"compiled": 4.0, "python": 20.0, "bare_aba": 8.0},
                 "ratios": {"compiled/bare_aba": 0.5}}
    mc = {"robot": "planar-two-arm", "runs_per_sample": 3, "duration_s": 5.0, "samples": 40,
          "load_average": [0.3, 0.4],
          "per_jobs": {"1": {"samples_per_s": 13.04, "projected_1000_s": 76.7,
                             "cpu_per_sample_s": 0.0771},
                       "2": {"samples_per_s": 22.31, "projected_1000_s": 44.8,
                             "cpu_per_sample_s": 0.0846}}}
    batch = {"robot": "r1", "controller": "simplified", "states": 2000,
             "us_per_state": {"compute": 7.906, "compute_many": 5.756,
                              "compute_many_2_threads": 3.141, "cpp_step": 5.494},
             "ratios": {"compute_many/cpp_step": 1.0477}}
    return {"machine": {"date": "2026-12-24T10:56:00+0000"}, "mode": "full",
            "loops": [loop, no_mujoco], "monte_carlo": mc, "batch": batch}


def test_the_docs_tables_of_a_results_file_by_hand():
    text = markdown_report(_results())
    assert text.startswith("Measured 2026-12-24 (full run")
    rows = text.splitlines()
    header = next(r for r in rows if r.startswith("| robot |"))
    # only the columns some loop has, in the benchmark's order
    assert header == ("| robot | controller | load | ffct, compiled loop | ffct, Python loop | "
                      "bare Python, 4 `pin.aba` | MuJoCo `rollout` | compiled / bare `pin.aba` "
                      "| compiled / MuJoCo `rollout` |")
    assert "| r1 | simplified | 0.3-0.4 | 12.34 | 33.00 | 18.00 | 14.60 | 0.70 | 0.85 |" in rows
    assert "| r2 | full | 1.0-1.0 | 4.00 | 20.00 | 8.00 | - | 0.50 | - |" in rows
    assert "| 1 | 13.0 | 77 s | 77 ms |" in rows and "| 2 | 22.3 | 45 s | 85 ms |" in rows
    assert "| 7.91 | 5.76 | 3.14 | 5.49 | 1.05 |" in rows


def test_the_docs_show_the_committed_results_file():
    results = json.loads((ROOT / "benchmarks" / "results" / "loop.json").read_text())
    docs = (ROOT / "docs" / "benchmarks.md").read_text()
    bench = _bench_script()
    assert f"{bench.BEGIN}\n\n{markdown_report(results)}\n\n{bench.END}" in docs


def test_docs_only_rewrites_the_tables_between_the_markers(tmp_path):
    bench = _bench_script()
    results = tmp_path / "loop.json"
    results.write_text(json.dumps(_results()))
    page = tmp_path / "page.md"
    page.write_text(f"# Page\n\n{bench.BEGIN}\nold\n{bench.END}\n\nafter\n")
    assert bench.main(["--out", str(results), "--docs", str(page), "--docs-only"]) == 0
    text = page.read_text()
    assert "old" not in text and text.endswith("\n\nafter\n")
    assert markdown_report(_results()) in text
    page.write_text("# no markers\n")
    with pytest.raises(SystemExit, match="markers"):
        bench.main(["--out", str(results), "--docs", str(page), "--docs-only"])



def test_the_simulation_speed_table_is_the_results_file():
    """docs/benchmarks.md's 'Simulation speed' table: simulation.json's factors, row by row."""
    rows = json.loads((ROOT / "benchmarks" / "results" / "simulation.json").read_text())["rows"]
    docs = (ROOT / "docs" / "benchmarks.md").read_text()
    section = docs[docs.index("## Simulation speed"):docs.index("## Closed loop")]
    for scenario in ("endpoint", "cooperative"):
        for robot in ("spacecraft-dual-7dof", "planar-two-arm"):
            rate = {r["controller"]: r for r in rows
                    if r["scenario"] == scenario and r["robot"] == robot}
            line = next(x for x in section.splitlines()
                        if x.startswith(f"| {scenario} | {robot} |"))
            cells = [c.strip() for c in line.strip("|").split("|")]
            assert cells[2].startswith(f"{rate['simplified']['real_time_factor']:.1f}x")
            assert cells[3] == f"{rate['full']['real_time_factor']:.1f}x"
            if robot == "spacecraft-dual-7dof":  # the wall time of the 10 s run
                assert f"({rate['simplified']['median_wall_s']:.3f} s)" in cells[2]
