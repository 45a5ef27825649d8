"""What ``ffct`` leaves in its output folders: whole runs, atomically, with their arguments."""

from __future__ import annotations

import io
import json
import os

import pytest

from ffct.cli import main
from ffct.commands import _output

SIMULATE = ["simulate", "--duration", "0.2", "--controller", "simplified", "--quiet"]


def snapshot(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "run"
    assert main([*SIMULATE, "--seed", "7", "--out", str(out)]) == 0
    return out


def test_seed_and_every_argument_are_recorded(first_run):
    metrics = json.loads((first_run / "metrics.json").read_text())
    assert metrics["seed"] == 7
    args = metrics["arguments"]
    assert args["command_line"] == f"ffct simulate --duration 0.2 --controller simplified " \
                                   f"--quiet --seed 7 --out {first_run}"
    assert {"robot": "planar-two-arm", "scenario": "endpoint", "duration": 0.2, "seed": 7,
            "physics_rate": 1000.0, "control_rate": 60.0, "integrator": "rk4"}.items() \
        <= args.items()
    assert "--imperfections none" in args["explicit_command"]
    manifest = json.loads((first_run / ".ffct-simulate.json").read_text())
    assert manifest["seed"] == 7 and "metrics.json" in manifest["files"]
    assert sorted(manifest["files"]) == sorted(p for p in snapshot(first_run)
                                               if not p.startswith(".ffct"))


def test_rerun_replaces_every_file_of_the_previous_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*SIMULATE, "--out", str(out)]) == 0
    assert (out / "tracking_simplified.png").is_file()
    (out / "notes.txt").write_text("mine")  # not written by ffct: kept
    assert main([*SIMULATE, "--no-plots", "--out", str(out)]) == 0
    left = set(snapshot(out))
    assert not any(name.endswith(".png") for name in left), left
    assert left == {"notes.txt", ".ffct-simulate.json", ".ffct.lock", "metrics.json",
                    "log_simplified.npz", "log_simplified.csv"}
    assert not list(out.glob(".ffct-staging-*"))


def test_interrupted_write_leaves_the_previous_run_whole(first_run, tmp_path, monkeypatch,
                                                         capsys):
    from ffct.simulation.simulator import SimulationLog

    out = tmp_path / "run"
    out.mkdir()
    for name, data in snapshot(first_run).items():
        (out / name).write_bytes(data)
    before = snapshot(out)
    real = SimulationLog.save_npz

    def interrupted(self, path):
        real(self, path)
        with open(path, "r+b") as f:  # half written when Ctrl-C arrives
            f.truncate(os.path.getsize(path) // 2)
        raise KeyboardInterrupt

    monkeypatch.setattr(SimulationLog, "save_npz", interrupted)
    assert main([*SIMULATE, "--seed", "3", "--out", str(out)]) == 130
    assert "interrupted; the output folder keeps the previous run" in capsys.readouterr().err
    assert snapshot(out) == before
    assert not list(out.glob(".ffct-staging-*"))


def test_a_failed_write_is_one_line_and_exit_code_1(first_run, tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    assert main([*SIMULATE, "--no-plots", "--out", str(out)]) == 0
    before = snapshot(out)

    def full(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_output.os, "replace", full)
    assert main([*SIMULATE, "--no-plots", "--seed", "5", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err == "ffct simulate: error: [Errno 28] No space left on device"
    assert snapshot(out) == before


def test_atomic_write_never_leaves_a_partial_file(tmp_path, monkeypatch):
    target = tmp_path / "a.json"
    _output.write_atomic(target, "old\n")

    def broken(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(_output.os, "replace", broken)
    with pytest.raises(KeyboardInterrupt):
        _output.write_atomic(target, "new\n")
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_manifest_never_removes_files_outside_the_folder(tmp_path):
    import hashlib

    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.csv").write_text("stale")
    digest = {name: hashlib.sha256(data).hexdigest()
              for name, data in (("keep", b"keep"), ("stale", b"stale"))}
    _output.manifest_path(out, "sweep").write_text(json.dumps(
        {"files": ["../outside.txt", str(outside), "old.csv"],
         "sha256": {"../outside.txt": digest["keep"], str(outside): digest["keep"],
                    "old.csv": digest["stale"]}}))
    with _output.RunOutput(out, "sweep", {}) as run:
        (run.dir / "new.csv").write_text("fresh")
    assert outside.read_text() == "keep"
    assert sorted(p.name for p in out.iterdir()) == [".ffct-sweep.json", ".ffct.lock",
                                                     "new.csv"]


def test_lock_on_a_catalog_robot_has_effect(capsys):
    assert main(["info", "spacecraft-7dof"]) == 0
    plain = capsys.readouterr().out
    assert main(["info", "spacecraft-7dof", "--lock", "arm_joint7"]) == 0
    locked = capsys.readouterr().out
    assert "nq / nv    14 / 13" in plain and "arm_joint7" in plain
    assert "nq / nv    13 / 12  (body 7 / 6, joints 6)" in locked
    assert "joints: arm_joint1, arm_joint2, arm_joint3, arm_joint4, arm_joint5, " \
           "arm_joint6\n" in locked
    assert "locked: arm_joint7" in locked


def test_lock_changes_what_a_sweep_computes(tmp_path, capsys):
    out = tmp_path / "sweep"
    argv = ["sweep", "spacecraft-7dof", "--points", "3", "--quiet"]
    assert main([*argv, "--out", str(out / "a")]) == 0
    assert main([*argv, "--lock", "arm_joint1", "--out", str(out / "b")]) == 0
    a = (out / "a" / "spacecraft-7dof_body.csv").read_text()
    b = (out / "b" / "spacecraft-7dof_body.csv").read_text()
    assert "--lock arm_joint1" in b and a != b


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bars_only_on_a_terminal_and_not_when_quiet(tmp_path, monkeypatch, capsys):
    argv = ["simulate", "--duration", "0.2", "--controller", "simplified", "--no-plots"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    assert capsys.readouterr().err == ""  # stderr is not a terminal here
    terminal = FakeTerminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main([*argv, "--out", str(tmp_path / "b")]) == 0
    assert "simplified" in terminal.getvalue() and "s/s" in terminal.getvalue()
    terminal = FakeTerminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main([*argv, "--quiet", "--out", str(tmp_path / "c")]) == 0
    assert terminal.getvalue() == ""


def test_step_progress_follows_the_numbered_messages(monkeypatch):
    terminal = FakeTerminal()
    monkeypatch.setattr("sys.stderr", terminal)
    progress = _output.StepProgress("reproduce", quiet=False)
    progress("[1/4] Summary")
    progress("[3/4] Nominal T")
    assert progress.bar.total == 4 and progress.bar.n == 2
    progress.close()
    assert "Nominal T" in terminal.getvalue()


def test_a_failed_first_run_leaves_no_folder(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["reproduce", "--fast", "--section", "no-such-section", "--quiet", "--out",
                 str(out)]) == 2
    assert "unknown report sections ['no-such-section']" in capsys.readouterr().err
    assert not out.exists()


def test_endpoint_replaces_a_catalog_robots_endpoints(capsys):
    assert main(["info", "spacecraft-7dof", "--endpoint", "wrist=arm_link6"]) == 0
    out = capsys.readouterr().out
    assert "  wrist: 6 DoF, 23.0000 kg, endpoint 'arm_link6', v[6:12]" in out
    assert "  ready endpoint wrist: (+1.5571, -0.0000, +0.0000) m" in out  # ready angles kept
