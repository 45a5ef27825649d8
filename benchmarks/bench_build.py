"""Build time and peak memory of the compiled step (src/native), from a clean build tree.

    .venv/bin/python benchmarks/bench_build.py [--jobs 2] [--repeats 1] [--wheel]

What a user waits for when installing from source, without the downloads: the CMake
build of ``ffct._native_ext`` exactly as ``pip install .`` configures it (Release,
the flags of CMakeLists.txt and cmake/native.cmake), in a build environment holding
the ``[build-system] requires`` of pyproject.toml (made once, under ``--env``).

Three measurements per repetition, each from an empty build tree:

- **per translation unit**: every compile command of ``compile_commands.json`` run
  alone, one after the other: its wall time and the peak resident memory of the
  compiler (``ru_maxrss`` of the process tree, as ``/usr/bin/time -v`` reports it),
  then the link;
- **the parallel build** (``--jobs``, 2 as scikit-build's ``build.tool-args``): its
  wall time and the peak of the *summed* resident memory of every process of the
  build (two compilers at once add up), sampled every 50 ms from ``/proc``;
- with ``--wheel``: ``pip wheel . --no-deps --no-build-isolation`` in the build
  environment (configure, build, install into a wheel): a user's source install
  less the downloads.

The machine is shared: the load average before and after each measurement is
recorded beside it. Writes ``benchmarks/results/build.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parents[1]


def _load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def build_env(where: Path) -> Path:
    """A virtual environment with the build requirements of pyproject.toml; its python."""
    python = where / "bin" / "python"
    requires = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]["requires"]
    stamp = where / ".requires.json"
    if python.exists() and stamp.exists() and json.loads(stamp.read_text()) == requires:
        return python
    subprocess.run([sys.executable, "-m", "venv", "--clear", str(where)], check=True)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", *requires], check=True)
    stamp.write_text(json.dumps(requires))
    return python


def _children(root: int) -> list[int]:
    """``root`` and every process below it (from /proc)."""
    parents: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        parents.setdefault(ppid, []).append(int(entry))
    out, todo = [], [root]
    while todo:
        pid = todo.pop()
        out.append(pid)
        todo += parents.get(pid, [])
    return out


def _rss_bytes(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, IndexError, ValueError):
        return 0


def run_measured(cmd: list[str], cwd: Path, sample: bool = False,
                 env: dict[str, str] | None = None) -> dict[str, float]:
    """Run ``cmd``: wall and CPU time [s], peak RSS of one process of its tree [MB].

    The peak is ``ru_maxrss`` of the tree (as ``/usr/bin/time -v`` reports it); with
    ``sample``, also the peak of the tree's summed RSS [MB], sampled every 50 ms.
    """
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)
    peak = [0]
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            peak[0] = max(peak[0], sum(_rss_bytes(p) for p in _children(proc.pid)))
            done.wait(0.05)

    watcher = threading.Thread(target=watch, daemon=True) if sample else None
    if watcher is not None:
        watcher.start()
    output = proc.stdout.read() if proc.stdout else b""  # type: ignore[union-attr]
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t0
    done.set()
    if watcher is not None:
        watcher.join()
    if proc.returncode != 0:
        sys.stderr.write(output.decode(errors="replace")[-4000:])
        raise SystemExit(f"failed ({proc.returncode}): {' '.join(cmd)}")
    out = {"wall_s": round(wall, 2), "max_process_rss_mb": round(usage.ru_maxrss / 1024, 1),
           "cpu_s": round(usage.ru_utime + usage.ru_stime, 2)}
    if sample:
        out["peak_total_rss_mb"] = round(peak[0] / 2**20, 1)
    return out


def configure(python: Path, build: Path) -> list[dict[str, str]]:
    """Configure an empty build tree as scikit-build does; the compile commands."""
    if build.exists():
        shutil.rmtree(build)
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build), *gen,
                    "-DCMAKE_BUILD_TYPE=Release", f"-DPython_EXECUTABLE={python}",
                    "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON"], check=True, capture_output=True)
    cache = (build / "CMakeCache.txt").read_text()
    if "FFCT_NATIVE_REASON" in cache and "without the compiled step" in cache:
        raise SystemExit("the configure step found no compiler or no Pinocchio")
    return json.loads((build / "compile_commands.json").read_text())


def _tool(build: Path) -> list[str]:
    return ["ninja", "-C", str(build)] if (build / "build.ninja").exists() else \
        ["make", "-C", str(build)]


def per_unit(python: Path, build: Path) -> dict[str, object]:
    """Each translation unit compiled alone, then the link."""
    commands = configure(python, build)
    units = {}
    for c in commands:
        name = Path(c["file"]).name
        cmd = c["command"] if "command" in c else " ".join(c["arguments"])  # type: ignore[arg-type]
        print(f"  compiling {name} ...", file=sys.stderr, flush=True)
        load = _load()
        words = cmd.split()
        output = c.get("output") or words[words.index("-o") + 1]
        target = os.path.relpath(Path(c["directory"]) / output, build)
        units[name] = {**run_measured([*_tool(build), "-j1", target], build),
                       "load_before": load,
                       "flags": [t for t in cmd.split() if t.startswith(("-O", "-g"))]}
    link = run_measured([*_tool(build), "-j1"], build)
    return {"units": units, "link": link,
            "sum_wall_s": round(sum(u["wall_s"] for u in units.values()) + link["wall_s"], 2),
            "max_unit_rss_mb": max(u["max_process_rss_mb"] for u in units.values())}


def parallel(python: Path, build: Path, jobs: int) -> dict[str, object]:
    """The whole build with ``jobs`` parallel compiles, from an empty tree."""
    configure(python, build)
    load = _load()
    res = run_measured([*_tool(build), f"-j{jobs}"], build, sample=True)
    return {"jobs": jobs, **res, "load_before": load, "load_after": _load()}


def wheel(python: Path, out: Path) -> dict[str, object]:
    """``pip wheel . --no-deps --no-build-isolation`` (scikit-build's own build tree)."""
    load = _load()
    env = {**os.environ, "PIP_NO_INPUT": "1"}
    res = run_measured([str(python), "-m", "pip", "wheel", str(ROOT), "--no-deps",
                        "--no-build-isolation", "--wheel-dir", str(out)], ROOT, sample=True,
                       env=env)
    return {**res, "load_before": load, "load_after": _load()}


def _versions(python: Path) -> dict[str, str]:
    script = ("import importlib.metadata as m, json, platform; print(json.dumps("
              "{'python': platform.python_version(), **{d: m.version(d) for d in "
              "('libpinocchio', 'nanobind', 'scikit-build-core', 'numpy')}}))")
    out = json.loads(subprocess.run([str(python), "-c", script], check=True,
                                    capture_output=True, text=True).stdout)
    cxx = subprocess.run(["c++", "--version"], capture_output=True, text=True).stdout
    cmake = subprocess.run(["cmake", "--version"], capture_output=True, text=True).stdout
    return {**out, "c++": cxx.splitlines()[0] if cxx else "?",
            "cmake": cmake.splitlines()[0] if cmake else "?"}


def _machine() -> dict[str, object]:
    cpu = "?"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")),
                       "?")
    except OSError:
        pass
    import platform

    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    return {"cpu": cpu, "cores": os.cpu_count(), "memory_gib": round(mem, 1),
            "platform": platform.platform(), "date": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


def main() -> None:
    """Parse the arguments, run, print and write the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="parallel compiles (default 2)")
    parser.add_argument("--repeats", type=int, default=1, help="repetitions (default 1)")
    parser.add_argument("--wheel", action="store_true", help="also time pip wheel")
    parser.add_argument("--no-units", action="store_true", help="skip the per-unit builds")
    parser.add_argument("--env", type=Path, default=Path(tempfile.gettempdir()) /
                        "ffct-build-env", help="build environment (made once)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" /
                        "build.json", help="results file")
    args = parser.parse_args()
    python = build_env(args.env)
    runs = []
    with tempfile.TemporaryDirectory(prefix="ffct-build-") as tmp:
        for r in range(args.repeats):
            run: dict[str, object] = {}
            if not args.no_units:
                print(f"[{r + 1}/{args.repeats}] translation units one at a time",
                      file=sys.stderr, flush=True)
                run["per_unit"] = per_unit(python, Path(tmp) / "units")
            print(f"[{r + 1}/{args.repeats}] the build with -j{args.jobs}", file=sys.stderr,
                  flush=True)
            run["parallel"] = parallel(python, Path(tmp) / "parallel", args.jobs)
            if args.wheel:
                print(f"[{r + 1}/{args.repeats}] pip wheel", file=sys.stderr, flush=True)
                run["wheel"] = wheel(python, Path(tmp) / "wheel")
            runs.append(run)
            _print(run)
    payload = {"machine": _machine(), "versions": _versions(python),
               "benchmark": "build", "unit": "s, MB (resident)",
               "targets": {"wall_s": 180, "peak_total_rss_mb": 1536, "cores": 2},
               "runs": runs}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(payload, indent=2) + "\n")
    print(f"wrote {args.out}")


def _print(run: dict[str, object]) -> None:
    if "per_unit" in run:
        pu = run["per_unit"]
        for name, u in pu["units"].items():  # type: ignore[index]
            print(f"  {name:14s} {u['wall_s']:6.1f} s  {u['max_process_rss_mb']:7.0f} MB  "
                  f"(load {u['load_before'][0]})")
        print(f"  {'link':14s} {pu['link']['wall_s']:6.1f} s  "  # type: ignore[index]
              f"{pu['link']['max_process_rss_mb']:7.0f} MB")  # type: ignore[index]
    p = run["parallel"]
    print(f"  -j{p['jobs']} build: {p['wall_s']:.1f} s wall, peak {p['peak_total_rss_mb']:.0f} MB "  # type: ignore[index]
          f"summed over processes, {p['max_process_rss_mb']:.0f} MB one process, load "  # type: ignore[index]
          f"{p['load_before'][0]} -> {p['load_after'][0]}")  # type: ignore[index]
    if "wheel" in run:
        w = run["wheel"]
        print(f"  pip wheel: {w['wall_s']:.1f} s wall, peak {w['peak_total_rss_mb']:.0f} MB "  # type: ignore[index]
              f"summed, load {w['load_before'][0]} -> {w['load_after'][0]}")  # type: ignore[index]


if __name__ == "__main__":
    main()
