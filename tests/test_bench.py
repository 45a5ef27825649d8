"""The benchmark suite: baselines, the scaling family, the bench command. No timings asserted."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct import bench, spacecraft
from ffct.analysis import opcount
from ffct.bench.baselines import GeneralizedJacobianBaseline, mujoco_state
from ffct.catalog import urdf_dir
from ffct.cli import main
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.errors import RobotFileError
from ffct.solve import least_norm, lu_solve
from ffct.tasks import endpoint_tasks

CASES = [("planar-two-arm", "xy"), ("spacecraft-7dof", "position"), ("spacecraft-7dof", "pose"),
         ("spacecraft-dual-7dof", "position"), ("spacecraft-dual-7dof", "pose"),
         ("spacecraft-3x7dof", "pose")]


def _state(robot, seed):
    rng = np.random.default_rng(seed)
    q = ffct.ready_configuration(robot)
    q = pin.integrate(robot.model, q, 0.2 * rng.standard_normal(robot.nv))
    return q, 0.5 * rng.standard_normal(robot.nv), rng


@pytest.mark.parametrize(("name", "kind"), CASES)
def test_generalized_jacobian_baseline_gives_full_order_torques(name, kind):
    robot = ffct.load(name)
    q, v, rng = _state(robot, 3)
    tasks = endpoint_tasks(robot, kind)
    full = FullOrderController(robot, tasks)
    a = rng.standard_normal(full.task_dim)
    ours = full.compute(q, v, a)
    theirs = GeneralizedJacobianBaseline(robot, tasks).compute(q, v, a)
    scale = max(1.0, np.abs(ours.tau).max())
    assert np.allclose(theirs.tau, ours.tau, atol=1e-9 * scale, rtol=0)
    assert np.allclose(theirs.qdd, ours.qdd, atol=1e-9 * max(1.0, np.abs(ours.qdd).max()))


@pytest.mark.parametrize(("name", "kind"), CASES)
def test_mujoco_baseline_gives_full_order_torques(name, kind):
    pytest.importorskip("mujoco")
    from ffct.bench.baselines import MujocoFullOrderBaseline

    robot = ffct.load(name)
    q, v, rng = _state(robot, 5)
    tasks = endpoint_tasks(robot, kind)
    full = FullOrderController(robot, tasks)
    a = rng.standard_normal(full.task_dim)
    ours = full.compute(q, v, a)
    theirs = MujocoFullOrderBaseline(robot, tasks).compute(q, v, a)
    assert np.allclose(theirs.tau, ours.tau, atol=1e-9 * max(1.0, np.abs(ours.tau).max()))


def test_mujoco_model_matches_pinocchio_dynamics():
    mujoco = pytest.importorskip("mujoco")
    from ffct.bench.baselines import mujoco_model

    robot = ffct.load("spacecraft-dual-7dof")
    q, v, _ = _state(robot, 7)
    m, _ = mujoco_model(robot)
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = mujoco_state(robot, q, v)
    mujoco.mj_forward(m, d)
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mass)
    h = pin.crba(robot.model, robot.model.createData(), q)
    # same joint-space inertia of the arms, same kinetic energy
    assert np.allclose(mass[6:, 6:], h[6:, 6:], atol=1e-10)
    qvel = d.qvel.copy()
    assert 0.5 * qvel @ mass @ qvel == pytest.approx(0.5 * v @ h @ v, rel=1e-12)
    assert m.opt.gravity.tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("k", [1, 2, 3, 7, 14])
def test_scaling_family_sizes(k):
    robot = ffct.load(spacecraft.family_name(k))
    assert robot.nv == 6 + 7 * k and robot.model.nq == 7 + 7 * k
    assert len(robot.arms) == k and all(arm.dof == 7 for arm in robot.arms)
    mass = sum(robot.model.inertias[i].mass for i in range(1, robot.model.njoints))
    assert mass == pytest.approx(spacecraft.BODY_MASS + k * sum(spacecraft.ARM_MASSES))
    for i in range(1, robot.model.njoints):
        inertia = robot.model.inertias[i]
        eig = np.linalg.eigvalsh(inertia.inertia)
        assert inertia.mass > 0 and eig[0] > 0 and eig[0] + eig[1] >= eig[2] - 1e-12
    q = ffct.ready_configuration(robot)
    robot.check_q(q)
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    for arm in robot.arms:  # every arm as well conditioned as the catalog arm
        jac = pin.getFrameJacobian(robot.model, data, arm.endpoint_id, pin.LOCAL_WORLD_ALIGNED)
        sv = np.linalg.svd(jac[:, list(arm.v_indices)], compute_uv=False)
        assert sv[0] / sv[-1] < 20


def test_scaling_family_bad_size_is_reported():
    with pytest.raises(RobotFileError, match="1 to 30 arms"):
        spacecraft.multi_arm_spacecraft(0)
    with pytest.raises(ffct.UnknownRobotError):
        ffct.load("spacecraft-x7dof")


def test_generator_reproduces_the_shipped_urdfs():
    for name, arms in spacecraft.ROBOTS.items():
        assert spacecraft.robot_xml(name, arms) == (urdf_dir() / f"{name}.urdf").read_text()


@pytest.mark.parametrize("k", [2, 3])
def test_full_order_is_exact_on_the_family(k):
    robot = ffct.load(spacecraft.family_name(k))
    q, v, rng = _state(robot, 11 + k)
    tasks = endpoint_tasks(robot, "pose")
    for method in ("augmented", "structured"):
        ctrl = FullOrderController(robot, tasks, method=method)
        a = rng.standard_normal(ctrl.task_dim)
        res = ctrl.compute(q, v, a)
        model, data = robot.model, robot.model.createData()
        qdd = pin.aba(model, data, q, v, res.applied_force())
        assert np.allclose(qdd, res.qdd, atol=1e-8)
        pin.forwardKinematics(model, data, q, v, qdd)
        got = np.concatenate([
            pin.getFrameClassicalAcceleration(model, data, t.frame_id,
                                              pin.LOCAL_WORLD_ALIGNED).vector
            for t in ctrl.tasks])
        assert np.allclose(got, a, atol=1e-8)
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, qdd)
        assert np.allclose(data.dhg.vector, 0.0, atol=1e-8)


@pytest.mark.parametrize(("name", "kind"), [("planar-two-arm", "xy"),
                                            ("spacecraft-dual-7dof", "pose"),
                                            ("spacecraft-3x7dof", "position")])
def test_timed_stages_compute_what_the_step_computes(name, kind):
    fns, errors, (nv, arms, rows) = bench.suite_callables(name, kind, seed=2, mujoco=False)
    robot = ffct.load(name)
    assert (nv, arms) == (robot.nv, len(robot.arms))
    rng = np.random.default_rng(2)
    q = ffct.ready_configuration(robot)
    v = 0.3 * rng.standard_normal(robot.nv)
    a = rng.standard_normal(rows)
    tasks = endpoint_tasks(robot, kind)
    expected = {
        "simplified": SimplifiedController(robot, tasks).compute(q, v, a).qdd,
        "full-augmented": FullOrderController(robot, tasks).compute(q, v, a).qdd,
        "full-structured": FullOrderController(robot, tasks,
                                               method="structured").compute(q, v, a).qdd,
    }
    expected["generalized-jacobian"] = expected["full-augmented"]
    for variant, qdd in expected.items():
        assert np.allclose(fns[f"stage:{variant}"](), qdd, atol=1e-9), variant
        fns[f"floor:{variant}"]()  # runs
    assert all(e < 1e-9 * max(1.0, float(np.abs(a).max())) * 1e3 for e in errors.values())


def test_lu_solve_is_the_counted_elimination():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((7, 7)) + 8 * np.eye(7)
    b = rng.standard_normal(7)
    x, _ = lu_solve(a, b)
    counted = opcount.gaussian_elimination_solve(a, b, pivoting=True, reciprocal_pivots=True)
    assert np.allclose(x, counted.x, atol=1e-13)
    assert counted.ops == opcount.gaussian_elimination_count(7, reciprocal_pivots=True)
    assert opcount.paper_convention(counted.ops) == 336


def test_opcount_section_has_the_paper_numbers():
    from ffct.commands.bench import _opcount_section

    text, payload = _opcount_section()
    for number in ("1794", "322", "644", "6132", "6120"):
        assert number in text
    rows = {r["case"]: r for r in payload["paper_comparison"]}
    assert rows["3D, one 7-DoF arm, full order"]["paper_convention"] == 1794
    assert rows["3D, two 7-DoF arms, full order"]["paper_convention"] == 6120
    assert rows["3D, two 7-DoF arms, full order"]["paper"] == 6132
    assert payload["velocity_terms"]["paper"] == {"extra": 47, "total": 265}


def test_fits_and_takeover_on_synthetic_rows():
    def row(n, t_step):
        t = bench.Timing(t_step, t_step, t_step, t_step, 1, 1)
        timings = {"step:simplified": t, "stage:simplified": t,
                   "floor:simplified": bench.Timing(50.0, 50, 50, 50, 1, 1)}
        return bench.SuiteRow("x", n, 1, "pose", 6, True, timings, {}, {}, {})

    rows = [row(n, 2.0 * n**3) for n in (10, 20, 40)]
    (fit,) = [f for f in bench.fit_exponents(rows) if f.key == "step:simplified"]
    assert fit.exponent == pytest.approx(3.0) and fit.n_range == (10, 40)
    assert bench.solve_takeover(rows, "simplified") == 10


def test_bench_command_quick_writes_json_and_png(tmp_path, capsys):
    assert main(["bench", "--quick", "--repeats", "2", "--no-cold-start", "--out",
                 str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Whole control step" in out and "spacecraft-dual-7dof" in out and "6132" in out
    payload = json.loads((tmp_path / "bench.json").read_text())
    assert payload["machine"]["versions"]["pin"] == pin.__version__
    assert {"python", "numpy"} <= set(payload["machine"]["versions"])
    assert payload["mode"] == "quick"
    names = [r["robot"] for r in payload["rows"]]
    assert "spacecraft-dual-7dof" in names and "spacecraft-3x7dof" in names
    for r in payload["rows"]:
        assert r["ratios"]["step:simplified"] == 1.0
        assert r["timings"]["step:full-augmented"]["median"] > 0
        assert all(e < 1e-6 for e in r["torque_error"].values())
    if importlib.util.find_spec("SPARTpy") and importlib.util.find_spec("pydrake"):
        spart = next(r for r in payload["rows"] if r["robot"] == "spart-7dof")
        assert {"step:spartpy", "step:drake"} <= set(spart["timings"])
        assert max(spart["torque_error"].values()) <= 1e-9
        assert "URDF repairs" in spart["notes"]["robot"] and "spartpy" in payload["variants"]
    png = (tmp_path / "bench_scaling.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_bench_command_rejects_bad_arm_count(capsys):
    assert main(["bench", "--quick", "--max-arms", "0"]) == 2
    assert "--max-arms" in capsys.readouterr().err


@pytest.mark.parametrize("m", [1, 3, 6, 8, 9, 12])
def test_least_norm_condition_number(m):
    rng = np.random.default_rng(m)
    a = rng.standard_normal((m, m + 2))
    r = rng.standard_normal(m)
    x, cond = least_norm(a, r, 0.0)
    exact = np.sqrt(np.linalg.cond(a @ a.T, 1))
    assert np.allclose(a @ x, r, atol=1e-10) and np.allclose(x, np.linalg.pinv(a) @ r)
    assert exact / 3 <= cond <= exact * (1 + 1e-9)  # LAPACK's estimate: a lower bound


@pytest.mark.parametrize(("m", "n"), [(1, 1), (3, 7), (6, 7), (5, 9), (7, 7)])
def test_least_norm_count_is_what_the_solve_does(m, n):
    rng = np.random.default_rng(m * n)
    a = rng.standard_normal((m, n))
    b = rng.standard_normal(m)
    counted = opcount.least_norm_solve(a, b)
    assert counted.ops == opcount.least_norm_count(m, n) and counted.sqrt == m
    x, _ = least_norm(a, b, 0.0)
    assert np.allclose(counted.x, x, atol=1e-12)
    assert opcount.paper_convention(opcount.least_norm_count(6, 7)) == 574


def test_report_section_renders_the_last_suite_run(tmp_path):
    from ffct import report

    results = tmp_path / "results"
    assert main(["bench", "--quick", "--repeats", "2", "--no-mujoco", "--no-peers",
                 "--no-cold-start", "--quiet", "--out", str(results)]) == 0
    suite = json.loads((results / "bench.json").read_text())
    assert set(suite["variants"]) == {"simplified", "full-augmented", "full-structured",
                                      "generalized-jacobian"}
    res = report.generate_report(tmp_path / "report", fast=True, only=["benchmarks"],
                                 log=lambda m: None, bench_results=results)
    text = res.path.read_text()
    assert f"From `{results}/bench.json` (`quick` run" in text
    assert "| spacecraft-dual-7dof | 20 |" in text
    claims = [r for r in report.claims(res) if r["section"] == "benchmarks"]
    assert claims and all("6120 vs 644 operations" in r["ours_text"] for r in claims)
    res = report.generate_report(tmp_path / "report2", fast=True, only=["benchmarks"],
                                 log=lambda m: None, bench_results=tmp_path / "nowhere")
    nowhere = tmp_path / "nowhere"
    assert f"No benchmark results at `{nowhere}/bench.json`: run `ffct bench --out {nowhere}` " \
           f"(add `--quick` for a run of seconds), then `ffct reproduce --bench-results " \
           f"{nowhere}`." in res.path.read_text()
