"""The cold-start benchmark: fresh processes, its JSON, its errors. No timings asserted."""

from __future__ import annotations

import ast
import json
import sys

import pytest

from ffct.bench import cold_start
from ffct.cli import main

STAGES = ["import ffct", "import controllers", "load", "build", "first compute simplified",
          "first compute full-order", "start-up", "exit"]


def test_quick_cold_start_writes_a_sane_json(tmp_path, capsys):
    assert main(["bench", "--quick", "--cold-start-only", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "ffct, first run (fresh process)" in out and "ffct --help" in out
    assert not (tmp_path / "bench-quick.json").exists()  # the suite did not run
    data = json.loads((tmp_path / "cold_start-quick.json").read_text())
    assert data["mode"] == "quick" and data["repeats"] == 1 and data["machine"]["cores"] >= 1
    programs = ["python", "import pinocchio", "ffct", "ffct, second run", "ffct --help"]
    assert list(data["wall_s"]) == programs and list(data["cpu_s"]) == programs
    assert all(len(s) == 1 and s[0] > 0 for s in data["wall_s"].values())
    assert data["ratio"] == data["ratios"]["ffct / import pinocchio"] > 0
    for name in ("ffct", "ffct, second run"):
        stages = data["stages_s"][name]
        assert list(stages) == STAGES and all(stages[k] > 0 for k in STAGES)
        assert sum(stages.values()) == pytest.approx(data["wall_s"][name][0])
    assert data["backend"] == data["backends"]["simplified"]
    assert data["backend"] in ("native", "python")
    assert set(data["backends"].values()) <= {"native", "python"}
    assert data["modules"]["example_robot_data"] is False  # this robot does not use it
    assert data["modules"]["numba"] is False  # nothing compiles at run time
    assert isinstance(data["help"]["imports"]["pinocchio"], bool)
    assert data["help"]["imports"]["numba"] is False
    assert data["program"].startswith("import time") and "spacecraft-dual-7dof" in data["program"]
    assert set(data["caches"]) == {"compiled step", "bytecode", "example-robot-data", "ffct",
                                   "os file cache"}
    assert set(data["install"]) == {"package", "editable", "compiled"}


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


def test_each_repetition_starts_from_empty_caches(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "user"))  # a user's setting: dropped
    runs = cold_start.repetition_runs(tmp_path, warm=True, no_bytecode=True)
    names = [r[0] for r in runs]
    assert names == ["python", "import pinocchio", "ffct", "ffct, second run",
                     "import pinocchio, no bytecode", "ffct, no bytecode", "ffct --help"]
    env = {name: e for name, _, e in runs}
    assert env["ffct, second run"] == env["ffct"]  # the same program again, nothing to warm
    for name, e in env.items():
        assert e["PYTHONDONTWRITEBYTECODE"] == "1"  # no run leaves bytecode for the next
        assert "NUMBA_CACHE_DIR" not in e  # no JIT cache: the step is compiled at install
        assert ("PYTHONPYCACHEPREFIX" in e) == name.endswith("no bytecode")
    prefix = env["ffct, no bytecode"]["PYTHONPYCACHEPREFIX"]
    other = env["import pinocchio, no bytecode"]["PYTHONPYCACHEPREFIX"]
    assert prefix != other  # each no-bytecode run has an empty prefix of its own
    assert not any((tmp_path / prefix).iterdir()) and not any((tmp_path / other).iterdir())
    # the interpreter honours the prefix: every module is compiled from source
    _, _, out = cold_start.timed_run(
        "prefix", [sys.executable, "-c", "import sys, json; print(json.dumps("
                   "[sys.pycache_prefix, sys.dont_write_bytecode]))"], env["ffct, no bytecode"],
        tmp_path)
    assert json.loads(out) == [prefix, True]


def test_text_shows_each_program_against_its_own_reference():
    wall = {"python": 0.05, "import pinocchio": 0.5, "ffct": 20.0,
            "ffct, second run": 2.0, "import pinocchio, no bytecode": 1.0,
            "ffct, no bytecode": 25.0, "ffct --help": 0.9}
    ratios = {"ffct / import pinocchio": 40.0, "ffct, second run / import pinocchio": 4.0,
              "ffct, no bytecode / import pinocchio, no bytecode": 25.0}
    stages = dict.fromkeys(STAGES, 0.5)
    payload = {"repeats": 5, "backend": "native", "load_average": {"before": [4.0, 4, 4]},
               "robot": "spacecraft-dual-7dof", "median_wall_s": wall, "ratios": ratios,
               "cpu_ratios": {k: v + 1 for k, v in ratios.items()}, "target_ratio": 3.0,
               "stages_s": {"ffct": stages},
               "help": {"median_wall_s": 0.9, "imports": {"pinocchio": True, "numba": False}}}
    lines = cold_start.format_cold_start(payload).splitlines()
    assert lines[0].startswith("Cold start, fresh processes (median of 5, interleaved; "
                               "backend native; load average 4.0)")
    assert lines[3].split() == ["ffct,", "first", "run", "(fresh", "process)", "20.00", "s",
                                "40.00x", "(CPU", "41.00x;", "target", "<=", "3)"]
    assert lines[4].strip().startswith("import ffct 0.50, import controllers 0.50")
    assert lines[5].split()[:7] == ["ffct,", "second", "run", "2.00", "s", "4.00x", "(CPU"]
    assert lines[7].split()[-6:-4] == ["25.00x", "(CPU"]  # against pinocchio without bytecode
    assert lines[-1].split() == ["ffct", "--help", "0.90", "s", "imports", "pinocchio:", "yes"]


#: What a fresh process's first control step (the cold-start program: a catalog robot,
#: both endpoint controllers, one step each) has no use for, and so must not import: the
#: readers of URDF checks, MJCF and SRDF (xml.etree), hashing and serialization, the
#: cooperative controllers and their objects, the QP, the batched results of
#: ``compute_many``, the scaling family's generator, SciPy, example-robot-data,
#: progress bars and plots.
UNUSED_BY_A_FIRST_STEP = (
    "xml.etree.ElementTree", "hashlib", "json", "difflib", "importlib.resources", "tempfile",
    "ffct.robot.urdf", "ffct.robot.mjcf", "ffct.robot.srdf", "ffct.controllers.cooperative",
    "ffct.objects", "ffct.solve.qp", "ffct.spacecraft", "ffct.tasks.fit", "scipy",
    "example_robot_data", "tqdm", "matplotlib", "ffct.controllers.batch")


def test_first_control_step_imports_only_what_it_uses(tmp_path):
    from ffct import _native

    code = cold_start.FFCT_PROGRAM + "\nprint(sorted(sys.modules))"
    _, _, out = cold_start.timed_run("first step", [sys.executable, "-c", code],
                                     cold_start._base_env(), tmp_path)
    modules = set(ast.literal_eval(out.strip().splitlines()[-1]))
    assert sorted(modules.intersection(UNUSED_BY_A_FIRST_STEP)) == []
    assert ("ffct._native_ext" in modules) == _native.available  # the compiled step ran


def test_ffct_is_compiled_before_the_runs_as_pip_compiles_a_wheel(tmp_path):
    """An editable install's sources get the bytecode a wheel's install has.

    After :func:`compile_ffct` every module of the package has up-to-date bytecode, so
    a second call compiles nothing; the install is reported editable or not.
    """
    import sysconfig
    from pathlib import Path

    import ffct

    env = cold_start._base_env()
    first = cold_start.compile_ffct(env, tmp_path)
    folder = Path(ffct.__file__).parent
    assert first["package"] == str(folder)
    sites = {Path(sysconfig.get_paths()[k]).resolve() for k in ("purelib", "platlib")}
    assert first["editable"] is (folder.resolve().parent not in sites)
    assert first["compiled"] >= 0
    again = cold_start.compile_ffct(env, tmp_path)
    assert again["compiled"] == 0  # nothing left without bytecode


def test_the_docs_show_the_committed_cold_start():
    """docs/benchmarks.md's '## Cold start' shows benchmarks/results/cold_start.json."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    data = json.loads((root / "benchmarks" / "results" / "cold_start.json").read_text())
    text = (root / "docs" / "benchmarks.md").read_text()
    section = text.split("## Cold start", 1)[1].split("\n## ", 1)[0]
    wall, ratios, stages = data["median_wall_s"], data["ratios"], data["stages_s"]["ffct"]
    nb = "ffct, no bytecode / import pinocchio, no bytecode"
    phrases = [f"{wall['ffct']:.3f} s", f"**{data['ratio']:.2f} times**",
               f"{wall['import pinocchio']:.3f} s", f"{wall['python']:.3f} s",
               f"CPU time {data['cpu_ratios']['ffct / import pinocchio']:.2f} times",
               f"{wall['ffct, second run']:.3f} s", f"{wall['ffct, no bytecode']:.2f} s",
               f"{ratios[nb]:.2f} times", f"{data['help']['median_wall_s']:.2f} s",
               f"load average {data['load_average']['before'][0]:.1f}",
               data["machine"]["date"][:10], f"median of {data['repeats']}",
               f"the first computes {stages['first compute simplified'] * 1e3:.1f} ms and "
               f"{stages['first compute full-order'] * 1e3:.2f} ms"]
    phrases += [f"{k} {stages[k]:.3f}" for k in ("import ffct", "import controllers", "load",
                                                 "build", "start-up", "exit")]
    flat = " ".join(section.split())
    assert [p for p in phrases if p not in flat] == []
    assert ("measured on an editable install" in flat) is data["install"]["editable"]
    assert ("does not import Pinocchio" in flat) is not data["help"]["imports"]["pinocchio"]
