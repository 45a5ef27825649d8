"""Cold start: ffct in a fresh process, against ``import pinocchio``.

The measured program (:data:`FFCT_PROGRAM`) is what a new user's first script does:
``import ffct``, ``ffct.load("spacecraft-dual-7dof")``, a
:class:`~ffct.controllers.SimplifiedController` and a
:class:`~ffct.controllers.FullOrderController` on position tasks of both arms, and
the first ``compute`` of each. It runs in a new interpreter per repetition, with its
stages timed inside, and the whole process timed from outside: "start-up" runs from
the launch to the program's first line (the interpreter, ``site`` and its ``.pth``
files), "exit" from the last timed line to the process's end (the record printed,
then the interpreter's teardown of every module and object), both on the clock the
program reads (``time.perf_counter``, ``CLOCK_MONOTONIC``: one clock for every
process on Linux); the reference is
``python -c "import pinocchio"``, run in the same repetition (interleaved, the ratio
formed per repetition, then the median taken). Whatever backend ffct uses is what
is measured: the program only calls the public API, and reports which backend ran
and which modules it imported (numba among them: nothing in ffct imports it any
more, and the record shows it).

What each cache is in the runs, cache by cache (written into the results,
:data:`CACHES`):

- The compiled step (``ffct._native_ext``, a C++ extension) is compiled into the
  package at install; nothing is compiled or cached at run time (no JIT). The
  *second* run, the same program again right after the first in its repetition (the
  operating system's file cache warm), shows it: there is nothing left to warm, so it
  costs what the first run does.
- Python bytecode: pip compiles every installed module at install, so a fresh
  install has bytecode, and the cold run reads what is installed but writes none
  (``PYTHONDONTWRITEBYTECODE=1``: every repetition sees the same files). An
  editable install (``pip install -e``, ``make venv``) is not compiled at install:
  its modules are the checkout's sources, whose bytecode the first import writes.
  Before the runs, ffct's own package is compiled as pip compiles a wheel's
  (``python -m compileall``, :func:`compile_ffct`; nothing to do for a wheel's
  install), so that an editable install is measured as the installed wheel is and
  not with ffct's modules compiled from source in every run. The
  *no-bytecode* runs also set ``PYTHONPYCACHEPREFIX`` to a new empty directory, so
  every module (ffct's, numpy's, Pinocchio's) is compiled from source, for ffct and
  for the ``import pinocchio`` reference alike.
- example-robot-data: not used by this robot (the catalog imports it only for the
  robots built on its URDFs); the program records whether it was imported. It keeps
  no cache of its own on disk; neither does ffct (robots are cached per process).
- The operating system's file cache cannot be emptied without root; after the first
  repetition it is warm for both programs alike.
"""

from __future__ import annotations

import ast
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from ffct.errors import FfctError

__all__ = ["CACHES", "FFCT_PROGRAM", "TARGET_RATIO", "ColdStartError", "compile_ffct",
           "format_cold_start", "help_imports", "repetition_runs", "run_cold_start",
           "timed_run"]

#: The target (issue 21): the ffct program within this many times ``import pinocchio``.
TARGET_RATIO = 1.25

#: What each cache is set to in the runs (recorded with the results).
CACHES = {
    "compiled step": "compiled into the package at install (ffct._native_ext); nothing is "
                     "compiled or cached at run time",
    "bytecode": "as installed (pip compiles .pyc at install; ffct's package compiled "
                "before the runs as pip compiles a wheel's, which an editable install lacks), "
                "none written (PYTHONDONTWRITEBYTECODE=1); no-bytecode runs: "
                "PYTHONPYCACHEPREFIX = a new empty directory, every module compiled from "
                "source, for both programs",
    "example-robot-data": "not used by spacecraft-dual-7dof; no on-disk cache",
    "ffct": "no on-disk cache",
    "os file cache": "warm after the first repetition, for both programs alike",
}

#: The cold-start program; prints one line, a Python literal (stage times [s], backend,
#: modules imported: numba is recorded to show it is not), without importing json: the
#: measured process imports what a user's first control step does, not the report's
#: serializer.
FFCT_PROGRAM = '''
import time
t0 = time.perf_counter()
import ffct
t1 = time.perf_counter()
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.tasks import endpoint_tasks
import numpy as np
t2 = time.perf_counter()
robot = ffct.load("spacecraft-dual-7dof")
t3 = time.perf_counter()
tasks = endpoint_tasks(robot, "position")
simplified = SimplifiedController(robot, tasks)
full = FullOrderController(robot, tasks)
t4 = time.perf_counter()
q = ffct.ready_configuration(robot)
v = np.full(robot.nv, 0.1)
a = np.ones(simplified.task_dim)
simplified.compute(q, v, a)
t5 = time.perf_counter()
full.compute(q, v, a)
t6 = time.perf_counter()
import sys


def backend(obj):
    name = getattr(obj, "backend", None)
    name = name() if callable(name) else name
    return name if isinstance(name, str) else None


native = sys.modules.get("ffct._native")
fallback = "native" if native is not None and getattr(native, "available", False) else "python"
print(repr({
    "stages": {"import ffct": t1 - t0, "import controllers": t2 - t1, "load": t3 - t2,
               "build": t4 - t3, "first compute simplified": t5 - t4,
               "first compute full-order": t6 - t5},
    "clock_start": t0,
    "backend": backend(ffct) or backend(simplified) or fallback,
    "backends": {"simplified": backend(simplified) or fallback,
                 "full-order": backend(full) or fallback},
    "modules": {m: m in sys.modules for m in ("numba", "ffct._native", "scipy",
                                              "example_robot_data", "proxsuite")},
}))
'''

_PINOCCHIO = "import pinocchio"


class ColdStartError(FfctError, RuntimeError):
    """A program of the cold-start benchmark failed."""


def timed_run(name: str, argv: Sequence[str], env: Mapping[str, str],
              cwd: str | os.PathLike[str]) -> tuple[float, float, str]:
    """Run one fresh process; its wall time [s], CPU time (user + system) [s], stdout.

    Raises:
        ColdStartError: The process exited with a non-zero status (the message has
            its last line of stderr).
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(list(argv), env=dict(env), cwd=cwd, capture_output=True, text=True,
                          check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise ColdStartError(f"cold-start program {name!r} failed (exit {proc.returncode}): "
                             f"{last}")
    return wall, cpu, proc.stdout


def _help_argv() -> list[str]:
    script = Path(sys.executable).with_name("ffct")
    if script.is_file():
        return [sys.executable, str(script), "--help"]
    code = "import sys; from ffct.cli import main; sys.exit(main(['--help']))"
    return [sys.executable, "-c", code]


def help_imports(env: Mapping[str, str], cwd: str | os.PathLike[str]) -> set[str]:
    """The modules ``ffct --help`` imports (from ``python -X importtime``)."""
    argv = _help_argv()
    proc = subprocess.run([argv[0], "-X", "importtime", *argv[1:]], env=dict(env), cwd=cwd,
                          capture_output=True, text=True, check=False)
    names = set()
    for line in proc.stderr.splitlines():
        parts = line.split("|")
        if line.startswith("import time:") and len(parts) == 3:
            names.add(parts[2].strip())
    return names


def compile_ffct(env: Mapping[str, str], cwd: str | os.PathLike[str]) -> dict[str, object]:
    """Compile ffct's package to bytecode as pip compiles a wheel's at install.

    ``python -m compileall`` with the runs' interpreter and environment (and so
    their bytecode location), on the folder ffct is imported from: the checkout's
    ``ffct/`` for an editable install (whose sources pip does not compile), the
    installed package otherwise (already compiled: nothing is rewritten).

    Returns:
        ``package`` (the folder), ``editable`` (it is not in a site-packages folder)
        and ``compiled`` (how many of its modules had no up-to-date bytecode).

    Raises:
        ColdStartError: ffct is not importable, or compileall failed.
    """
    import importlib.util
    import sysconfig

    spec = importlib.util.find_spec("ffct")
    if spec is None or not spec.origin:
        raise ColdStartError("cold-start program 'compileall' failed: ffct is not importable")
    folder = Path(spec.origin).parent
    sites = {Path(sysconfig.get_paths()[k]).resolve() for k in ("purelib", "platlib")}
    compile_env = {k: v for k, v in env.items() if k != "PYTHONDONTWRITEBYTECODE"}
    _, _, out = timed_run("compileall", [sys.executable, "-m", "compileall", str(folder)],
                          compile_env, cwd)
    return {"package": str(folder), "editable": folder.resolve().parent not in sites,
            "compiled": sum(line.startswith("Compiling ") for line in out.splitlines())}


def _median_ratio(a: Sequence[float], b: Sequence[float]) -> float:
    return statistics.median(x / y for x, y in zip(a, b, strict=True))


def _base_env() -> dict[str, str]:
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    # a user's NUMBA_* settings are dropped too: harmless, nothing imports numba
    for key in ("NUMBA_CACHE_DIR", "PYTHONPYCACHEPREFIX", "NUMBA_DISABLE_JIT"):
        env.pop(key, None)
    return env


def repetition_runs(root: str | os.PathLike[str], warm: bool = True, no_bytecode: bool = True
                    ) -> list[tuple[str, list[str], dict[str, str]]]:
    """The processes of one repetition, in order: (name, argv, environment).

    Every run writes no bytecode; each no-bytecode run gets an empty bytecode prefix
    of its own, made fresh under ``root`` (see the module docstring). There is no
    other cache to set: the compiled step is built at install, not at run time.
    """
    python, env = sys.executable, _base_env()
    runs = [("python", [python, "-c", "pass"], env),
            ("import pinocchio", [python, "-c", _PINOCCHIO], env),
            ("ffct", [python, "-c", FFCT_PROGRAM], env)]
    if warm:
        runs.append(("ffct, second run", [python, "-c", FFCT_PROGRAM], env))
    if no_bytecode:
        for name, code in (("import pinocchio, no bytecode", _PINOCCHIO),
                           ("ffct, no bytecode", FFCT_PROGRAM)):
            fresh = {**env, "PYTHONPYCACHEPREFIX": tempfile.mkdtemp(dir=root)}
            runs.append((name, [python, "-c", code], fresh))
    runs.append(("ffct --help", _help_argv(), env))
    return runs


def run_cold_start(repeats: int = 5, warm: bool = True, no_bytecode: bool = True,
                   progress: Callable[[str], None] | None = None) -> dict[str, object]:
    """Time the cold-start program and its references in fresh processes, interleaved.

    ffct's package is compiled to bytecode first (:func:`compile_ffct`). Each
    repetition runs, in turn: ``python -c pass`` (interpreter start-up),
    ``python -c "import pinocchio"``, the ffct program, optionally the same program
    again right after (``warm``: nothing is compiled at run time, so this second run
    shows there is nothing left to warm but the OS file cache), optionally both
    programs without bytecode (``no_bytecode``), and ``ffct --help``.

    Args:
        repeats: Repetitions (medians are over these).
        warm: Also time the program a second time, right after the first.
        no_bytecode: Also time both programs with no Python bytecode at all.
        progress: Called with one line per repetition.

    Returns:
        The JSON payload: wall and CPU samples [s] per program, their medians, the
        per-repetition ratios to ``import pinocchio`` (median), the stage breakdown,
        the backend that ran, the install measured (``install``: editable or not, and
        how many of ffct's modules were compiled before the runs), and what
        ``ffct --help`` imports.

    Raises:
        ColdStartError: A program failed.
    """
    wall: dict[str, list[float]] = {}
    cpu: dict[str, list[float]] = {}
    stages: dict[str, list[dict[str, float]]] = {}
    reports: list[dict[str, object]] = []
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="ffct-cold-") as root:
        work = Path(root) / "cwd"  # not the checkout: ``import ffct`` finds the install
        work.mkdir()
        bytecode = compile_ffct(_base_env(), work)
        for i in range(repeats):
            if progress is not None:
                progress(f"cold start [{i + 1}/{repeats}]")
            for name, argv, run_env in repetition_runs(root, warm, no_bytecode):
                launched = time.perf_counter()  # the clock the program reads (monotonic)
                w, c, out = timed_run(name, argv, run_env, work)
                wall.setdefault(name, []).append(w)
                cpu.setdefault(name, []).append(c)
                if argv[-1] == FFCT_PROGRAM:
                    report = ast.literal_eval(out.strip().splitlines()[-1])
                    reports.append(report)
                    st = dict(report["stages"])
                    st["start-up"] = report["clock_start"] - launched
                    st["exit"] = w - sum(st.values())
                    stages.setdefault(name, []).append(st)
        modules = help_imports(repetition_runs(root, False, False)[-1][2], work)
    load_after = os.getloadavg()
    programs = list(wall)
    # each ffct program against the reference run with the same bytecode policy
    same = [p for p in programs if p.startswith("ffct") and p != "ffct, no bytecode"]
    ratios = {f"{p} / import pinocchio": _median_ratio(wall[p], wall["import pinocchio"])
              for p in same}
    cpu_ratios = {f"{p} / import pinocchio": _median_ratio(cpu[p], cpu["import pinocchio"])
                  for p in same}
    if no_bytecode:
        ref = wall["import pinocchio, no bytecode"]
        ratios["ffct, no bytecode / import pinocchio, no bytecode"] = _median_ratio(
            wall["ffct, no bytecode"], ref)
        cpu_ratios["ffct, no bytecode / import pinocchio, no bytecode"] = _median_ratio(
            cpu["ffct, no bytecode"], cpu["import pinocchio, no bytecode"])
    stage_medians = {p: {k: statistics.median(s[k] for s in runs) for k in runs[0]}
                     for p, runs in stages.items()}
    first = reports[0]
    return {
        "benchmark": "cold_start", "unit": "s", "repeats": repeats,
        "program": FFCT_PROGRAM.strip(), "reference": f'python -c "{_PINOCCHIO}"',
        "robot": "spacecraft-dual-7dof", "tasks": "position x2", "caches": CACHES,
        "install": bytecode,
        "backend": first["backend"], "backends": first["backends"],
        "modules": first["modules"],
        "target_ratio": TARGET_RATIO,
        "ratio": ratios["ffct / import pinocchio"],
        "ratios": ratios, "cpu_ratios": cpu_ratios,
        "median_wall_s": {p: statistics.median(s) for p, s in wall.items()},
        "median_cpu_s": {p: statistics.median(s) for p, s in cpu.items()},
        "stages_s": stage_medians,
        "wall_s": wall, "cpu_s": cpu,
        "help": {"command": "ffct --help", "median_wall_s": statistics.median(wall["ffct --help"]),
                 "imports": {m: m in modules for m in ("pinocchio", "numba", "numpy", "scipy",
                                                       "matplotlib")}},
        "load_average": {"before": load_before, "after": load_after},
    }


def format_cold_start(payload: Mapping[str, object]) -> str:
    """The cold-start results as text: medians, ratios, stages, ``ffct --help``."""
    wall = payload["median_wall_s"]
    ratios = payload["ratios"]
    cpu = payload["cpu_ratios"]
    stages = payload["stages_s"]
    help_ = payload["help"]
    lines = [f"Cold start, fresh processes (median of {payload['repeats']}, interleaved; "
             f"backend {payload['backend']}; load average "
             f"{payload['load_average']['before'][0]:.1f}): {payload['robot']}, both "
             "controllers, first compute of each, against python -c \"import pinocchio\""
             + (" (an editable install)" if payload.get("install", {}).get("editable")
                else ""),
             f"  {'python -c pass':44s} {wall['python']:7.2f} s",
             f"  {'python -c ' + repr(_PINOCCHIO):44s} {wall['import pinocchio']:7.2f} s"]
    for name in ("ffct", "ffct, second run", "import pinocchio, no bytecode",
                 "ffct, no bytecode"):
        if name not in wall:
            continue
        label = {"ffct": "ffct, first run (fresh process)"}.get(name, name)
        key = (f"{name} / import pinocchio, no bytecode" if name == "ffct, no bytecode"
               else f"{name} / import pinocchio")
        extra = (f"  {ratios[key]:5.2f}x (CPU {cpu[key]:.2f}x; target <= "
                 f"{payload['target_ratio']:g})" if key in ratios else "")
        lines.append(f"  {label:44s} {wall[name]:7.2f} s{extra}")
        if name in stages:
            lines.append("      " + ", ".join(f"{k} {v:.2f}" for k, v in stages[name].items()))
    imports = help_["imports"]
    lines.append(f"  {'ffct --help':44s} {help_['median_wall_s']:7.2f} s  imports pinocchio: "
                 f"{'yes' if imports['pinocchio'] else 'no'}")
    return "\n".join(lines)
