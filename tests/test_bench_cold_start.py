"""The cold-start benchmark: fresh processes, its JSON, its errors. No timings asserted."""

from __future__ import annotations

import json
import sys

import pytest

from ffct.bench import cold_start
from ffct.cli import main

STAGES = ["import ffct", "import controllers", "load", "build", "first compute simplified",
          "first compute full-order", "start-up and exit"]


def test_quick_cold_start_writes_a_sane_json(tmp_path, capsys):
    assert main(["bench", "--quick", "--cold-start-only", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "ffct, empty numba cache" in out and "ffct --help" in out
    assert not (tmp_path / "bench-quick.json").exists()  # the suite did not run
    data = json.loads((tmp_path / "cold_start-quick.json").read_text())
    assert data["mode"] == "quick" and data["repeats"] == 1 and data["machine"]["cores"] >= 1
    programs = ["python", "import pinocchio", "ffct", "ffct, warm numba cache", "ffct --help"]
    assert list(data["wall_s"]) == programs and list(data["cpu_s"]) == programs
    assert all(len(s) == 1 and s[0] > 0 for s in data["wall_s"].values())
    assert data["ratio"] == data["ratios"]["ffct / import pinocchio"] > 0
    for name in ("ffct", "ffct, warm numba cache"):
        stages = data["stages_s"][name]
        assert list(stages) == STAGES and all(stages[k] > 0 for k in STAGES[:-1])
        assert sum(stages.values()) == pytest.approx(data["wall_s"][name][0])
    assert data["backend"] == data["backends"]["simplified"]
    assert data["backend"] in ("native", "numba", "python") or isinstance(data["backend"], str)
    assert data["modules"]["example_robot_data"] is False  # this robot does not use it
    assert isinstance(data["help"]["imports"]["pinocchio"], bool)
    assert data["program"].startswith("import time") and "spacecraft-dual-7dof" in data["program"]
    assert set(data["caches"]) == {"numba", "bytecode", "example-robot-data", "ffct",
                                   "os file cache"}


def test_a_failing_program_is_reported(tmp_path):
    with pytest.raises(cold_start.ColdStartError,
                       match=r"^cold-start program 'x' failed \(exit 3\): boom$"):
        cold_start.timed_run("x", [sys.executable, "-c",
                                   "import sys; print('boom', file=sys.stderr); sys.exit(3)"],
                             {}, tmp_path)


def test_timed_run_counts_the_child_cpu_time(tmp_path):
    wall, cpu, out = cold_start.timed_run(
        "spin", [sys.executable, "-c", "import time\nt = time.process_time()\n"
                 "while time.process_time() - t < 0.2: pass\nprint('done')"], {}, tmp_path)
    assert out == "done\n" and cpu >= 0.2 and wall >= 0.2


def test_help_imports_lists_what_ffct_help_imports(tmp_path):
    names = cold_start.help_imports({}, tmp_path)
    assert {"ffct", "ffct.cli", "argparse"} <= names


def test_each_repetition_starts_from_empty_caches(tmp_path):
    runs = cold_start.repetition_runs(tmp_path, warm=True, no_bytecode=True)
    names = [r[0] for r in runs]
    assert names == ["python", "import pinocchio", "ffct", "ffct, warm numba cache",
                     "import pinocchio, no bytecode", "ffct, no bytecode", "ffct --help"]
    env = {name: e for name, _, e in runs}
    numba = {name: e["NUMBA_CACHE_DIR"] for name, e in env.items()}
    assert numba["ffct, warm numba cache"] == numba["ffct"]  # what the cold run filled
    assert numba["ffct, no bytecode"] != numba["ffct"]
    for name, e in env.items():
        assert e["PYTHONDONTWRITEBYTECODE"] == "1"  # no run leaves bytecode for the next
        assert not any((tmp_path / e["NUMBA_CACHE_DIR"]).iterdir())
        assert ("PYTHONPYCACHEPREFIX" in e) == name.endswith("no bytecode")
    prefix = env["ffct, no bytecode"]["PYTHONPYCACHEPREFIX"]
    assert not any((tmp_path / prefix).iterdir())
    assert prefix != env["import pinocchio, no bytecode"]["PYTHONPYCACHEPREFIX"]
    # the interpreter honours the prefix: every module is compiled from source
    _, _, out = cold_start.timed_run(
        "prefix", [sys.executable, "-c", "import sys, json; print(json.dumps("
                   "[sys.pycache_prefix, sys.dont_write_bytecode]))"], env["ffct, no bytecode"],
        tmp_path)
    assert json.loads(out) == [prefix, True]
