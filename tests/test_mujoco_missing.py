"""Without the ``mujoco`` extra, what needs it says which extra to install, in one line."""

from __future__ import annotations

import sys

import pytest

import ffct
from ffct.cli import main
from ffct.errors import MissingExtraError


@pytest.fixture
def no_mujoco(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco -> ImportError


def test_mujoco_plant_names_the_extra(no_mujoco):
    from ffct.simulation.mujoco_plant import MujocoPlant

    with pytest.raises(MissingExtraError, match=r"^the MuJoCo plant needs the 'mujoco' "
                       r"package: pip install 'ffct\[mujoco\]'$"):
        MujocoPlant(ffct.load("planar-two-arm"))


def test_cli_plant_mujoco_is_one_line_exit_2(no_mujoco, tmp_path, capsys):
    assert main(["simulate", "--plant", "mujoco", "--duration", "0.1", "--controller",
                 "full", "--no-plots", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("the MuJoCo plant needs the 'mujoco' package: pip install "
                        "'ffct[mujoco]'"), err
    assert len(err.splitlines()) == 1 and not (tmp_path / "x").exists()


def test_mujoco_adapter_names_the_extra(no_mujoco, dual):
    import ffct.mujoco

    with pytest.raises(MissingExtraError, match=r"^ffct.mujoco.Controller needs the 'mujoco' "
                       r"package: pip install 'ffct\[mujoco\]'$"):
        ffct.mujoco.Controller(object(), object(), [], robot=dual)
