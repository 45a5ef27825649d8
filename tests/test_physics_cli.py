"""``body_motion`` through the analyses, the scenarios and the CLI (``--body-motion``)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import ffct
from ffct.analysis.open_loop import closed_form_error, open_loop_error
from ffct.analysis.sweep_result import SweepResult
from ffct.analysis.sweeps import OpenLoopSetup, mass_sweep
from ffct.cli import main
from ffct.controllers import BODY_MOTIONS, SimplifiedController, takes_body_motion
from ffct.simulation.scenarios import run_scenario, scenario
from ffct.tasks import endpoint_tasks


def moving_state(robot):
    q = ffct.ready_configuration(robot)
    v = np.zeros(robot.nv)
    v[:3] = 0.5, 0.0, 1.0  # the case: spinning at 1 rad/s, drifting at 0.5 m/s
    return q, v


def test_open_loop_methods_agree_for_every_body_motion():
    robot = ffct.load("planar-two-arm").with_scaled_masses(body=1e3)
    q, v = moving_state(robot)
    for motion in BODY_MOTIONS:
        ctrl = SimplifiedController(robot, endpoint_tasks(robot), body_motion=motion)
        fd, cf = open_loop_error(ctrl, None, q, v), closed_form_error(ctrl, robot, q, v)
        np.testing.assert_allclose(fd.f_nl, cf.f_nl, atol=1e-10)
        np.testing.assert_allclose(fd.T, cf.T, atol=1e-10)


def test_a_sweep_takes_the_body_motion_as_a_controller_option():
    robot = ffct.load("planar-two-arm")
    q, v = moving_state(robot)
    factors = np.array([1.0, 1e3])
    f_nl = {}
    for motion in ("zero", "constant-twist"):
        setup = OpenLoopSetup(robot, q=q, v=v, options={"body_motion": motion})
        res = mass_sweep(setup, "body", factors)
        f_nl[motion] = np.abs(res.f_nl).max(axis=1)
        direct = open_loop_error(SimplifiedController(robot.with_scaled_masses(body=1e3),
                                                      setup.tasks, body_motion=motion),
                                 None, q, v)
        np.testing.assert_allclose(res.f_nl[1], direct.f_nl, atol=1e-12)
    assert f_nl["zero"][1] < 1e-3 < f_nl["constant-twist"][1]  # heavy: Eq. (9) converges


def test_scenarios_pass_the_body_motion_to_the_simplified_controllers():
    assert scenario("endpoint").body_motion_controllers == ("simplified", "no-body-velocity")
    assert scenario("cooperative").body_motion_controllers == ("simplified",)
    run = run_scenario("endpoint", "planar-two-arm", "simplified", 0.5,
                       body_motion="free-drift")
    assert run.log.meta["body_motion"] == "free-drift"
    assert run.setup.controller.body_motion == "free-drift"
    assert run_scenario("cooperative", "planar-two-arm", "simplified", 0.2).log.meta[
        "body_motion"] == "zero"  # the default, recorded
    with pytest.raises(ffct.ConfigurationError, match=re.escape(
            "body_motion: the 'full' controller assumes no body motion (it solves for the "
            "body's acceleration or is given it); body_motion applies to the endpoint "
            "scenario's simplified, no-body-velocity controller(s)")):
        run_scenario("endpoint", "planar-two-arm", "full", 0.2, body_motion="zero")
    with pytest.raises(ffct.ConfigurationError, match="body_motion: unknown body motion "
                                                      "'still'; choose one of: zero, "
                                                      "free-drift, constant-twist"):
        run_scenario("endpoint", "planar-two-arm", "simplified", 0.2, body_motion="still")


def test_takes_body_motion():
    assert [n for n in ("full", "simplified", "known-body-accel", "no-body-velocity",
                        "fixed-base", "full-structured") if takes_body_motion(n)] == [
        "simplified", "no-body-velocity"]
    with pytest.raises(ffct.TaskError, match="unknown controller 'fast'; controllers are: "
                                             "full, simplified"):
        takes_body_motion("fast")


def test_sweep_command_body_motion_and_velocity(tmp_path, capsys):
    out = {}
    for motion in ("zero", "constant-twist"):
        path = tmp_path / motion
        assert main(["sweep", "planar-two-arm", "--points", "2", "--low", "1", "--high",
                     "1000", "--body-motion", motion, "--v", "0.5,0,1,0,0,0,0", "--out",
                     str(path), "--quiet"]) == 0
        out[motion] = SweepResult.from_csv(path / "planar-two-arm_body.csv")
    heavy = {m: np.abs(r.f_nl[-1]).max() for m, r in out.items()}
    assert heavy["zero"] < 1e-3 < heavy["constant-twist"]
    capsys.readouterr()
    help_text = _help(capsys, ["sweep", "--help"])
    assert "--body-motion {zero,free-drift,constant-twist}" in help_text
    assert "(default: zero)" in help_text


def _help(capsys, argv):
    assert main(argv) == 0
    return " ".join(capsys.readouterr().out.split())


def test_body_motion_for_a_controller_that_assumes_none_is_a_usage_error(tmp_path, capsys):
    for argv in (["sweep", "planar-two-arm", "--controller", "full", "--body-motion", "zero"],
                 ["simulate", "--controller", "full", "--body-motion", "free-drift",
                  "--duration", "0.1"]):
        assert main([*argv, "--out", str(tmp_path / argv[0])]) == 2
        err = capsys.readouterr().err.strip()
        assert err.endswith("--body-motion applies to the simplified controllers "
                            "(simplified, no-body-velocity), not to --controller full"), err
        assert not (tmp_path / argv[0]).exists()
    assert main(["sweep", "planar-two-arm", "--v", "1,2", "--out", str(tmp_path / "v")]) == 2
    assert "--v: expected shape (7,), got (2,)" in capsys.readouterr().err


def test_simulate_command_records_the_body_motion(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "--duration", "0.3", "--controller", "both", "--body-motion",
                 "constant-twist", "--no-plots", "--quiet", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["arguments"]["body_motion"] == "constant-twist"
    help_text = _help(capsys, ["simulate", "--help"])
    assert "free-drift = the body's own torque-free motion" in help_text
