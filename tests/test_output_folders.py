"""Output folders: one run committed in one step, a lock, and nothing outside ``--out`` touched.

A received folder (symbolic links, crafted manifests) cannot make ffct remove or write
anything outside ``--out``, nor remove a file inside it that the previous run did not
write. The kill tests (SIGKILL at every step of a commit) are in test_output_kills.py.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings

import pytest

from ffct.cli import main
from ffct.commands import _output
from ffct.errors import FfctWarning, OutputFolderBusyError, OutputFolderError

SIMULATE = ["simulate", "--controller", "simplified", "--no-plots", "--quiet", "--duration",
            "0.1"]
RUN_FILES = {"log_simplified.npz", "log_simplified.csv", "metrics.json"}


def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def tree(folder):
    """Every entry below ``folder``: files by content, links by target (never followed)."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            path = os.path.join(root, name)
            rel = os.path.relpath(path, folder)
            if os.path.islink(path):
                out[rel] = ("link", os.readlink(path))
            elif os.path.isfile(path):
                with open(path, "rb") as f:
                    out[rel] = ("file", f.read())
            else:
                out[rel] = ("dir",)
    return out


def one_line_error(capsys, argv, code=2):
    assert main(argv) == code
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


# ------------------------------------------------------------- untrusted folders
def test_a_symlinked_folder_in_a_received_output_folder_is_never_followed(tmp_path, capsys,
                                                                          monkeypatch):
    """The issue's reproduction, and the same with the victim's true hash in the manifest."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "victimdir").mkdir()
    victim = tmp_path / "victimdir" / "victim.txt"
    victim.write_text("precious\n")
    man = tmp_path / "man"
    man.mkdir()
    (man / "lnk").symlink_to(tmp_path / "victimdir")
    for hashes in ({}, {"lnk/victim.txt": sha(b"precious\n")}):
        (man / ".ffct-simulate.json").write_text(json.dumps(
            {"command": "simulate", "files": ["lnk/victim.txt"], "sha256": hashes}))
        assert main([*SIMULATE, "--out", "man"]) == 0
        assert victim.read_text() == "precious\n"
        assert os.readlink(man / "lnk") == str(tmp_path / "victimdir")  # the link is kept too
    assert RUN_FILES <= set(os.listdir(man))


@pytest.mark.parametrize("in_place", [False, True])
def test_only_files_the_previous_run_wrote_are_removed(tmp_path, monkeypatch, in_place):
    """Removed: a regular file inside --out, reached through no link, with its recorded hash."""
    if in_place:
        monkeypatch.setattr(_output, "_renameat2", lambda: None)
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    out = tmp_path / "out"
    (out / "sub").mkdir(parents=True)
    (out / "ours.csv").write_text("stale")                 # written by the last run: removed
    (out / "sub" / "ours.png").write_text("stale png")     # removed, then its empty folder
    (out / "edited.csv").write_text("you changed me")      # hash differs: kept
    (out / "mine.txt").write_text("not in the manifest")   # kept
    (out / "link.csv").symlink_to(outside)                 # a link, even with the hash: kept
    (out / "linkdir").symlink_to(tmp_path)                 # a linked folder: never entered
    (out / "adir").mkdir()                                 # a folder: not a file
    _output.manifest_path(out, "sweep").write_text(json.dumps({"command": "sweep", "sha256": {
        "ours.csv": sha(b"stale"), "sub/ours.png": sha(b"stale png"),
        "edited.csv": sha(b"as written"), "link.csv": sha(b"keep"),
        "linkdir/outside.txt": sha(b"keep"), "../outside.txt": sha(b"keep"),
        str(outside): sha(b"keep"), "": sha(b""), "adir": sha(b"")}}))
    with _output.RunOutput(out, "sweep", {}) as run:
        (run.dir / "new.csv").write_text("fresh")
    assert run.in_place is in_place
    assert outside.read_text() == "keep"
    assert sorted(os.listdir(out)) == [".ffct-sweep.json", ".ffct.lock", "adir", "edited.csv",
                                       "link.csv", "linkdir", "mine.txt", "new.csv"]
    manifest = json.loads(_output.manifest_path(out, "sweep").read_text())
    assert manifest["files"] == ["new.csv"] and manifest["sha256"] == {"new.csv": sha(b"fresh")}
    assert os.path.islink(out / "link.csv") and os.path.islink(out / "linkdir")


def test_a_manifest_without_hashes_owns_nothing(tmp_path):
    """Manifests of ffct 0.1 listed files without hashes: their files are kept."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.csv").write_text("stale")
    _output.manifest_path(out, "sweep").write_text(json.dumps({"files": ["old.csv"]}))
    with _output.RunOutput(out, "sweep", {}) as run:
        (run.dir / "new.csv").write_text("fresh")
    assert sorted(os.listdir(out)) == [".ffct-sweep.json", ".ffct.lock", "new.csv", "old.csv"]


def test_a_commit_swaps_the_folder_and_keeps_your_files_as_they_are(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main([*SIMULATE, "--out", str(out)]) == 0
    (out / "notes").mkdir()
    (out / "notes" / "a.txt").write_text("mine")
    (out / "notes" / "deeper").mkdir()
    (out / "notes" / "deeper" / "b.txt").write_text("also mine")
    (out / "mine.lnk").symlink_to("notes/a.txt")
    (out / "notes").chmod(0o750)
    inode_before = os.stat(out).st_ino
    kept = os.stat(out / "notes" / "a.txt").st_ino
    before = tree(out)
    assert main([*SIMULATE, "--seed", "3", "--out", str(out)]) == 0
    assert os.stat(out).st_ino != inode_before  # the new folder was swapped in
    after = tree(out)
    mine = {k: v for k, v in before.items() if k.startswith(("notes", "mine"))}
    assert {k: after[k] for k in mine} == mine
    assert os.stat(out / "notes" / "a.txt").st_ino == kept  # the same file, linked over
    assert os.stat(out / "notes").st_mode & 0o777 == 0o750
    assert json.loads((out / "metrics.json").read_text())["seed"] == 3
    assert sorted(os.listdir(tmp_path)) == ["sim"]  # no commit folder left beside it


@pytest.mark.parametrize("why", ["no renameat2", "EINVAL", "current folder inside --out"])
def test_where_no_swap_is_possible_the_commit_is_made_in_place(tmp_path, capsys, monkeypatch,
                                                               why):
    out = tmp_path / "sim"
    out.mkdir()
    (out / "mine.txt").write_text("mine")
    if why == "no renameat2":
        monkeypatch.setattr(_output, "_renameat2", lambda: None)
        target = str(out)
    elif why == "EINVAL":  # a file system that does not support RENAME_EXCHANGE
        import ctypes
        import errno

        def refuse(*args):
            ctypes.set_errno(errno.EINVAL)
            return -1

        monkeypatch.setattr(_output, "_renameat2", lambda: refuse)
        target = str(out)
    else:
        monkeypatch.chdir(out)
        target = "."
    inode = os.stat(out).st_ino
    assert main([*SIMULATE, "--out", target]) == 0
    assert main([*SIMULATE, "--seed", "2", "--out", target]) == 0
    assert os.stat(out).st_ino == inode  # a shell in --out keeps seeing it
    assert set(os.listdir(out)) == RUN_FILES | {"mine.txt", ".ffct.lock", ".ffct-simulate.json"}
    assert sorted(os.listdir(tmp_path)) == ["sim"]  # no commit folder left beside it
    assert json.loads((out / "metrics.json").read_text())["seed"] == 2


def test_a_folder_or_link_where_the_run_writes_is_refused_before_anything_changes(tmp_path,
                                                                                  capsys):
    out = tmp_path / "sim"
    assert main([*SIMULATE, "--out", str(out)]) == 0
    (out / "metrics.json").unlink()
    (out / "metrics.json").mkdir()
    (out / "metrics.json" / "mine.txt").write_text("mine")
    before = tree(out)
    err = one_line_error(capsys, [*SIMULATE, "--out", str(out)])
    assert err == (f"ffct simulate: error: output folder '{out}': 'metrics.json' in it is a "
                   "folder where the run writes a file: remove or rename it (nothing written)")
    assert tree(out) == before
    victim = tmp_path / "victim"
    victim.mkdir()
    (out / "figures").symlink_to(victim)
    with pytest.raises(OutputFolderError, match="'figures' in it is a symbolic link where the "
                                                "run writes a folder; ffct never writes through"):
        with _output.RunOutput(out, "report", {}) as run:
            (run.dir / "figures").mkdir()
            (run.dir / "figures" / "a.png").write_text("png")
    assert os.listdir(victim) == []


def test_commit_folders_and_staging_left_by_a_killed_run_are_cleaned_by_the_next(tmp_path):
    out = tmp_path / "out"
    with _output.RunOutput(out, "sweep", {}) as run:
        (run.dir / "a.csv").write_text("first")
    # what a run killed in the middle of a commit leaves
    staging = out / ".ffct-staging-sweep-99999-abc"
    staging.mkdir()
    (staging / "half.csv").write_text("half")
    side = tmp_path / ".out.ffct-commit-99999-xyz"
    side.mkdir()
    os.link(out / "a.csv", side / "a.csv")                    # carried over: also in --out
    (side / "old.csv").write_text("old run")                  # the old run's, with its hash
    (side / ".ffct-sweep.json").write_text(json.dumps({"sha256": {"old.csv": sha(b"old run")}}))
    (side / "stray.txt").write_text("nobody's")               # unknown: kept, with a warning
    with pytest.warns(FfctWarning, match=r"kept 1 file\(s\) of an earlier ffct commit folder "
                                         r".*stray.txt"):
        with _output.RunOutput(out, "sweep", {}) as run:
            (run.dir / "a.csv").write_text("second")
    assert not staging.exists()
    assert sorted(os.listdir(side)) == ["stray.txt"]
    (side / "stray.txt").unlink()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with _output.RunOutput(out, "sweep", {}) as run:
            (run.dir / "a.csv").write_text("third")
    assert sorted(os.listdir(tmp_path)) == ["out"]
    assert (out / "a.csv").read_text() == "third"


def test_a_failed_first_run_leaves_no_folder_and_no_lock(tmp_path, capsys):
    out = tmp_path / "a" / "b"
    assert main([*SIMULATE, "--robot", "warp-drive", "--out", str(out)]) == 2
    assert not (tmp_path / "a").exists()


# ------------------------------------------------------------------------ lock
HOLDER = textwrap.dedent("""
    import sys
    from ffct.commands._output import claim
    with claim(sys.argv[1], "simulate"):
        print("held", flush=True)
        sys.stdin.read()
""")


@pytest.fixture
def holder(tmp_path):
    """A process holding ``tmp_path/out`` (killed at the end)."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    yield out, proc
    proc.kill()
    proc.wait()


def test_a_second_run_into_a_held_folder_refuses_in_one_line(holder, capsys):
    out, proc = holder
    before = tree(out)
    err = one_line_error(capsys, [*SIMULATE, "--out", str(out)])
    assert err == (f"ffct simulate: error: output folder '{out}': in use by another ffct run "
                   f"(pid {proc.pid}, ffct simulate); wait until it finishes, or choose "
                   "another --out")
    assert tree(out) == before
    with pytest.raises(OutputFolderBusyError, match=f"pid {proc.pid}"):
        with _output.RunOutput(out, "sweep", {}):
            pass


def test_the_lock_of_a_killed_run_does_not_block_the_next(holder, capsys):
    out, proc = holder
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert main([*SIMULATE, "--out", str(out)]) == 0
    assert RUN_FILES <= set(os.listdir(out))


def test_two_simulate_commands_into_one_folder(tmp_path):
    """The second of two real ``ffct simulate`` processes refuses while the first runs."""
    out = tmp_path / "out"
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "ffct", *SIMULATE[:-1]]
    first = subprocess.Popen([*cmd, "3000", "--out", str(out)], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / ".ffct.lock").exists() or not (out / ".ffct.lock").read_text():
            assert time.monotonic() < deadline and first.poll() is None
            time.sleep(0.05)
        second = subprocess.run([*cmd, "0.1", "--out", str(out)], env=env, capture_output=True,
                                text=True, timeout=120)
        assert second.returncode == 2
        assert second.stderr == (f"ffct simulate: error: output folder '{out}': in use by "
                                 f"another ffct run (pid {first.pid}, ffct simulate); wait "
                                 "until it finishes, or choose another --out\n")
    finally:
        first.kill()
        first.wait()


# ------------------------------------------------------------------ one file
def test_a_single_file_is_replaced_whole_or_not_at_all(tmp_path):
    target = tmp_path / "sub" / "run.gif"
    with _output.atomic_file(target) as tmp:
        assert tmp.parent == target.parent and tmp.suffix == ".gif"
        tmp.write_bytes(b"old")
    with pytest.raises(RuntimeError), _output.atomic_file(target) as tmp:
        tmp.write_bytes(b"half")
        raise RuntimeError("killed")
    assert target.read_bytes() == b"old"
    stale = target.parent / ".run.ffct-999999999-abc.gif"  # of a process that is gone
    stale.write_bytes(b"half")
    with _output.atomic_file(target) as tmp:
        tmp.write_bytes(b"new")
    assert sorted(os.listdir(target.parent)) == ["run.gif"]
    assert target.read_bytes() == b"new"
    with pytest.raises(OutputFolderError, match="'sub' in it is a folder; name a file"):
        with _output.atomic_file(tmp_path / "sub"):
            pass
