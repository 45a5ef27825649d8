"""The ffct command line: exit codes and messages."""

from __future__ import annotations

from ffct.cli import main


def test_info_all(capsys):
    assert main(["info", "--all"]) == 0
    out = capsys.readouterr().out
    for name in ("planar-two-arm", "spacecraft-7dof", "spacecraft-dual-7dof"):
        assert f"robot      {name}" in out
    assert "total mass 54.5200 kg" in out
    assert "nq / nv    21 / 20" in out


def test_info_urdf_path(capsys):
    from ffct.catalog import urdf_dir

    path = str(urdf_dir() / "planar_two_arm.urdf")
    assert main(["info", path, "--base", "planar", "--endpoint", "left=left_tip",
                 "--endpoint", "right=right_tip"]) == 0
    assert "endpoint 'left_tip'" in capsys.readouterr().out


def test_unknown_robot_is_one_line_error(capsys):
    assert main(["info", "warp-drive"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ffct info: error: robot 'warp-drive'")
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
