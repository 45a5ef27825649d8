"""The suite's tables with peer and floor-ratio columns, self-timed variants, the C++ floor hook."""

from __future__ import annotations

import sys
import types

import pytest

from ffct import bench
from ffct.bench import SelfTimed, SuiteRow, Timing


def _t(median: float, spread: float = 0.1) -> Timing:
    return Timing(median, median * (1 - spread), median * (1 + spread), median * 0.9, 5, 10)


def _row(robot="spacecraft-dual-7dof", drake=True, cpp=None):
    timings = {"step:simplified": _t(10.0), "step:full-augmented": _t(25.0),
               "step:full-structured": _t(17.0), "step:spartpy": _t(1500.0, 0.02),
               "floor:simplified": _t(5.5)}
    ratios = {"step:simplified": 1.0, "step:full-augmented": 2.5, "step:full-structured": 1.7,
              "step:spartpy": 150.0, "floor:simplified": 1.0}
    if drake:
        timings["step:drake"] = _t(200.0, 0.3)
        ratios["step:drake"] = 20.0
    return SuiteRow(robot, 20, 2, "position", 6, False, timings, ratios,
                    {"simplified": 1.82}, {"spartpy": 1e-13}, {},
                    {} if cpp is None else {"simplified": cpp})


def test_step_table_has_peer_columns_and_the_structured_over_simplified_ratio():
    text = bench.format_suite_table([_row(), _row("spart-7dof", drake=False)], markdown=True)
    lines = text.splitlines()
    assert lines[0] == ("| robot | n | tasks | simplified | full-aug | full-str | spartpy | drake "
                        "| full-str/simp | floor simp | simp/floor |")
    assert lines[1] == "|" + "---|" * 11
    assert lines[2] == ("| spacecraft-dual-7dof | 20 | position x2 | 10.0 \u00b110% (1.00x) | "
                        "25.0 \u00b110% (2.50x) | 17.0 \u00b110% (1.70x) | "
                        "1500.0 \u00b12% (150.00x) | 200.0 \u00b130% (20.00x) | 1.70 | 5.5 | "
                        "1.82 |")
    assert lines[3].split(" | ")[7] == "-"  # no Drake on that row
    assert "simp/floor-cpp" not in text and "gen-jac" not in text and "mujoco" not in text


def test_cpp_floor_column_appears_when_a_row_has_it():
    text = bench.format_suite_table([_row(cpp=0.83), _row("x")])
    head, _, first, second = text.splitlines()
    assert head.split()[-1] == "simp/floor-cpp"
    assert first.split()[-1] == "0.83" and second.split()[-1] == "-"
    floors = bench.format_floor_table([_row(cpp=0.83)]).splitlines()
    assert floors[0].split()[-2:] == ["simplified", "simplified/cpp"]
    assert floors[2].split()[-2:] == ["1.82", "0.83"]


def test_notes_are_listed_once_with_their_rows():
    a, b = _row("a"), _row("b")
    a.notes["drake"] = b.notes["drake"] = "drake is not installed"
    b.notes["robot"] = "SPART's robot"
    assert bench.format_notes([a, b]).splitlines() == [
        "- drake: drake is not installed [every row]", "- robot: SPART's robot [b]"]


def test_self_timed_variants_report_their_own_time():
    calls = []

    def run(n):
        calls.append(n)
        return 2e-6

    samples, numbers = bench.interleaved_samples({"cpp": SelfTimed(run), "py": lambda: None},
                                                 repeats=3, target_s=1e-3)
    assert samples["cpp"] == [pytest.approx(2.0)] * 3
    assert numbers["cpp"] == calls[-1] and calls[-1] >= 400  # ~1 ms batches of 2 us calls
    assert all(s > 0 for s in samples["py"])


def _fake_native(monkeypatch, available=True):
    import ffct._native  # noqa: F401 - the controllers keep the real module; the bench's lookup gets the fake
    from ffct.controllers import SimplifiedController

    seen = []

    def floor_timer(controller, q, v):
        if not isinstance(controller, SimplifiedController):
            raise ValueError("no compiled step for it")
        seen.append((q.shape, v.shape))
        return lambda n: 1e-6

    module = types.ModuleType("ffct._native")
    module.available = available
    module.floor_timer = floor_timer
    monkeypatch.setitem(sys.modules, "ffct._native", module)
    return seen


def test_cpp_floor_from_the_native_backend_hook(monkeypatch):
    seen = _fake_native(monkeypatch)
    c = bench.case_callables("spacecraft-7dof", "position", mujoco=False, baselines=())
    assert [k for k in c.fns if k.startswith("floor-cpp:")] == ["floor-cpp:simplified"]
    assert seen == [((14,), (13,))]
    row = bench.suite_row(bench.SuiteCase("spacecraft-7dof", "position"), repeats=2,
                          target_s=1e-4, mujoco=False, baselines=())
    assert row.timings["floor-cpp:simplified"].median == pytest.approx(1.0)
    assert set(row.cpp_floor_ratios) == {"simplified"} and row.cpp_floor_ratios["simplified"] > 0
    assert "simp/floor-cpp" in bench.format_suite_table([row])


def test_no_cpp_floor_without_an_available_native_backend(monkeypatch):
    _fake_native(monkeypatch, available=False)
    c = bench.case_callables("spacecraft-7dof", "position", mujoco=False, baselines=())
    assert not any(k.startswith("floor-cpp:") for k in c.fns)
    monkeypatch.setitem(sys.modules, "ffct._native", None)  # not importable
    c = bench.case_callables("spacecraft-7dof", "position", mujoco=False, baselines=())
    assert not any(k.startswith("floor-cpp:") for k in c.fns)


def _committed_rows():
    """``benchmarks/results/bench.json``'s rows as the suite's row objects."""
    import json
    from pathlib import Path
    from types import SimpleNamespace

    from ffct.bench.timing import Timing

    data = json.loads((Path(__file__).resolve().parent.parent / "benchmarks" / "results" /
                       "bench.json").read_text())
    return data["rows"], [SimpleNamespace(
        robot=r["robot"], nv=r["nv"], kind=r["kind"], arms=r["arms"],
        timings={k: Timing(**v) for k, v in r["timings"].items()}, ratios=r["ratios"],
        floor_ratios=r["floor_ratios"], cpp_floor_ratios=r.get("cpp_floor_ratios", {}))
        for r in data["rows"]]


def test_the_docs_step_table_and_its_ranges_are_the_committed_run():
    import re
    from pathlib import Path

    from ffct.bench.tables import format_suite_table

    raw, rows = _committed_rows()
    docs = (Path(__file__).resolve().parent.parent / "docs" / "benchmarks.md").read_text()
    assert format_suite_table(rows, markdown=True) in docs
    flat = re.sub(r"\s+", " ", docs)

    def span(values):
        return f"{min(values):.2f}-{max(values):.2f}"

    floor = span([r["floor_ratios"]["simplified"] for r in raw])
    assert f"within {floor} times its Python-call floor at every n" in flat
    small = span([r["ratios"]["step:full-structured"] for r in raw if r["nv"] <= 20])
    many = span([r["ratios"]["step:full-structured"] for r in raw
                 if r["family"] and r["arms"] >= 3])
    assert f"{small} times the simplified one up to n = 20 and {many} times for 3 to 14 arms" \
        in flat
    worst = max(v for r in raw for v in r["torque_error"].values() if v is not None)
    assert f"to {worst:.0e} N m in this run" in flat
