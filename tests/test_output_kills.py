"""A SIGKILL at any moment leaves the previous run or the new one in ``--out``, never a mix.

Every command that writes an output folder (simulate, sweep, reproduce, bench) and
``ffct animate --out FILE`` is killed at each step of its commit -- strace's fault
injection delivers SIGKILL when the process enters its n-th ``rename``, ``link``,
``unlink``, ``mkdir``... system call, for every n that touches the output -- and at
random moments. After each kill the folder holds exactly the previous run (byte for
byte) or exactly the new one (each file its manifest lists, with its SHA-256, and no
other file of the command's), your own files are as they were, and nothing outside
``--out`` changed but ffct's own commit folder beside it; the next run removes what
the killed one left. The exhaustive matrix is slow (``pytest -m slow``); the default
suite kills ``ffct simulate`` at the steps around the swap and at random moments.
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

STRACE = shutil.which("strace")
SYSCALLS = ("rename", "renameat", "renameat2", "link", "linkat", "symlink", "symlinkat",
            "unlink", "unlinkat", "rmdir", "mkdir", "mkdirat")
ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONDONTWRITEBYTECODE": "1"}

# command: (arguments of the previous run, arguments of the killed run); the two write
# different files, so a mix of them shows
WRITERS = {
    "simulate": (["simulate", "--controller", "full", "--no-plots", "--duration", "0.1"],
                 ["simulate", "--controller", "simplified", "--no-plots", "--duration", "0.1"]),
    "sweep": (["sweep", "planar-two-arm", "--parameter", "arms", "--points", "2"],
              ["sweep", "planar-two-arm", "--parameter", "body", "--points", "2"]),
    "reproduce": (["reproduce", "--fast", "--section", "cooperative"],
                  ["reproduce", "--fast", "--section", "nominal"]),
    "bench": (["bench", "--quick", "--cold-start-only"],
              ["bench", "--quick", "--no-cold-start", "--no-mujoco", "--no-peers", "--no-plot",
               "--repeats", "1"]),
}


def strace_works() -> bool:
    if STRACE is None:
        return False
    return subprocess.run([STRACE, "-f", "-qq", "-o", os.devnull, "true"],
                          capture_output=True).returncode == 0


needs_strace = pytest.mark.skipif(not strace_works(), reason="strace missing or ptrace denied "
                                  "(.ci/run installs strace)")


def ffct(argv, out, strace=None):
    cmd = [sys.executable, "-m", "ffct", *argv, "--quiet", "--out", str(out)]
    if strace is not None:
        cmd = [STRACE, "-f", "-qq", "-o", os.devnull, *strace, *cmd]
    return subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=600)


def snapshot(folder: Path) -> dict[str, tuple]:
    """Files (by content) and links (by target) below ``folder``.

    Without ffct's lock file and the staging folders of a killed run.
    """
    out = {}
    for root, dirs, files in os.walk(folder):
        rel_root = Path(root).relative_to(folder)
        dirs[:] = [d for d in dirs if not (rel_root == Path(".") and d.startswith(
            ".ffct-staging-"))]
        for name in files + [d for d in dirs if os.path.islink(os.path.join(root, d))]:
            path = Path(root) / name
            rel = (rel_root / name).as_posix()
            if rel == ".ffct.lock":
                continue
            out[rel] = (("link", os.readlink(path)) if path.is_symlink()
                        else ("file", path.read_bytes()))
    return out


def outside(parent: Path, out: Path) -> dict[str, tuple]:
    """Everything in ``parent`` but ``out`` and ffct's commit folders beside it."""
    keep = {k: v for k, v in snapshot(parent).items()
            if not (k == out.name or k.startswith((f"{out.name}/", f".{out.name}.ffct-")))}
    return keep


def prepare(tmp: Path, old_argv) -> tuple[Path, Path]:
    """A parent folder with a victim outside, and --out holding the old run and your files."""
    parent = tmp / "parent"
    out = parent / "out"
    (parent / "victim").mkdir(parents=True)
    (parent / "victim" / "precious.txt").write_text("precious")
    assert ffct(old_argv, out).returncode == 0
    (out / "mine.txt").write_text("mine")
    (out / "notes").mkdir()
    (out / "notes" / "more.txt").write_text("more")
    (out / "lnk").symlink_to("../victim")  # relative: the copies point at their own victim
    return parent, out


def copy_of(template: Path, tmp: Path) -> tuple[Path, Path]:
    parent = tmp / "parent"
    shutil.copytree(template, parent, symlinks=True)
    return parent, parent / "out"


def which_run(out: Path, old: dict, mine: dict, command: str) -> str:
    """``"old"`` or ``"new"``; fails on anything else (a mix, a partial file, a lost file)."""
    now = snapshot(out)
    if now == old:
        return "old"
    manifest = json.loads((out / f".ffct-{command}.json").read_text())
    files = manifest["files"]
    assert set(now) == set(files) | set(mine) | {f".ffct-{command}.json"}, \
        f"a mix: {sorted(set(now) ^ (set(files) | set(mine)))}"
    for rel in files:
        assert hashlib.sha256(now[rel][1]).hexdigest() == manifest["sha256"][rel], rel
    assert {k: now[k] for k in mine} == mine
    assert files != json.loads(old[f".ffct-{command}.json"][1])["files"]
    return "new"


def commit_steps(parent: Path, out: Path, argv) -> list[tuple[str, int]]:
    """``(syscall, n)``: the n-th call of a syscall that touches ``out``, in a traced run."""
    trace = parent / "trace.txt"
    assert ffct(argv, out, ["-o", str(trace), "-e", f"trace={','.join(SYSCALLS)}"]).returncode \
        == 0
    counts: dict[str, int] = {}
    steps = []
    for line in trace.read_text().splitlines():
        match = re.match(r"\d+\s+(\w+)\(", line)
        if not match or match.group(1) not in SYSCALLS:
            continue
        call = match.group(1)
        counts[call] = counts.get(call, 0) + 1
        if "resumed" not in line and (str(parent) in line or "unlinkat(" in line):
            steps.append((call, counts[call]))
    trace.unlink()
    return steps


def kill_and_check(template: Path, tmp: Path, name: str, new_argv, kill) -> str:
    """Run ``new_argv`` on a copy of ``template``, killed by ``kill``; check; rerun; check."""
    parent, out = copy_of(template, tmp)
    old, before = snapshot(out), outside(parent, out)
    mine = {k: v for k, v in old.items() if k.startswith(("mine", "notes", "lnk"))}
    killed = kill(parent, out)
    state = which_run(out, old, mine, name)
    assert outside(parent, out) == before
    assert (parent / "victim" / "precious.txt").read_text() == "precious"
    rerun = ffct(new_argv, out)
    assert rerun.returncode == 0, rerun.stderr
    assert which_run(out, old, mine, name) == "new"
    assert not [p for p in os.listdir(out) if p.startswith(".ffct-staging-")]
    left = {p: sorted(snapshot(parent / p)) for p in os.listdir(parent)
            if p not in ("out", "victim")}
    assert not left, f"a commit folder left beside --out: {left}; {rerun.stderr}"
    shutil.rmtree(parent)
    return f"{state}{'' if killed else ' (not killed)'}"


def strace_kill(argv, call: str, n: int):
    """Run ``argv`` into ``out``, killed as it enters its n-th ``call``."""
    def kill(parent, out):
        done = ffct(argv, out, ["-e", f"trace={call}", "-e",
                                f"inject={call}:signal=SIGKILL:when={n}"])
        return done.returncode == -signal.SIGKILL
    return kill


def random_kill(argv, rng: random.Random, longest: float):
    """Run ``argv`` into ``out``, killed after a random time up to ``longest`` seconds."""
    def kill(parent, out):
        proc = subprocess.Popen([sys.executable, "-m", "ffct", *argv, "--quiet", "--out",
                                 str(out)], env=ENV, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.0, longest))
        proc.send_signal(signal.SIGKILL)
        return proc.wait() == -signal.SIGKILL
    return kill


def run_matrix(tmp_path, name, select=None, randoms=3, seed=0):
    old_argv, new_argv = WRITERS[name]
    template, _ = prepare(tmp_path / "template", old_argv)
    parent, out = copy_of(template, tmp_path / "probe")
    t0 = time.perf_counter()
    steps = commit_steps(parent, out, new_argv)
    wall = time.perf_counter() - t0
    assert steps, "no commit step traced"
    chosen = steps if select is None else select(steps)
    outcomes = {}
    for call, n in chosen:
        outcomes[f"{call}#{n}"] = kill_and_check(template, tmp_path / f"{call}{n}", name,
                                                 new_argv, strace_kill(new_argv, call, n))
    rng = random.Random(seed)
    for i in range(randoms):
        outcomes[f"random{i}"] = kill_and_check(template, tmp_path / f"r{i}", name, new_argv,
                                                random_kill(new_argv, rng, wall))
    states = {v.split()[0] for k, v in outcomes.items() if not k.startswith("random")}
    assert states == {"old", "new"}, outcomes  # both sides of the swap were reached
    return outcomes


def around_the_swap(steps):
    """The swap, the last step before it and the first after it."""
    i = next(k for k, (call, _) in enumerate(steps) if call == "renameat2")
    return steps[max(i - 1, 0): i + 2]


@needs_strace
def test_simulate_killed_around_the_swap(tmp_path):
    run_matrix(tmp_path, "simulate", select=around_the_swap, randoms=1)


@needs_strace
@pytest.mark.slow
@pytest.mark.parametrize("name", list(WRITERS))
def test_every_writer_killed_at_every_commit_step(tmp_path, name):
    run_matrix(tmp_path, name, randoms=4, seed=sorted(WRITERS).index(name))


ANIMATE_SCRIPT = """
import sys
from pathlib import Path
from ffct.commands.animate import write_animation
from ffct.simulation.scenarios import run_scenario
res = run_scenario("endpoint", "planar-two-arm", "simplified", float(sys.argv[2]))
write_animation(res.log, Path(sys.argv[1]), fps=5.0)
"""


@needs_strace
@pytest.mark.slow
def test_animate_killed_while_replacing_its_file(tmp_path):
    """One file: the old one or the new one, whole; no temporary file left after a rerun."""
    target = tmp_path / "run.html"
    cmd = [sys.executable, "-c", ANIMATE_SCRIPT, str(target)]
    assert subprocess.run([*cmd, "0.2"], env=ENV, capture_output=True).returncode == 0
    old = target.read_bytes()
    for call, n in (("rename", 1), ("unlink", 1), ("mkdir", 1)):
        subprocess.run([STRACE, "-f", "-qq", "-o", os.devnull, "-e", f"trace={call}", "-e",
                        f"inject={call}:signal=SIGKILL:when={n}", *cmd, "0.4"], env=ENV,
                       capture_output=True, timeout=600)
        data = target.read_bytes()
        assert data == old or data.rstrip().endswith(b"</html>")
    assert subprocess.run([*cmd, "0.4"], env=ENV, capture_output=True).returncode == 0
    assert sorted(os.listdir(tmp_path)) == ["run.html"]
