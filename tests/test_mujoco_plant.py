"""The MuJoCo plant: the robot compiled by MuJoCo is the robot, and it moves as Pinocchio's.

MuJoCo's free joint is qpos = [p, quat (w, x, y, z)], qvel = [v_world, omega_body];
Pinocchio's free-flyer q = [p, quat (x, y, z, w)], v = [v_local, omega_local]. The state
map is checked against hand-computed values, the compiled models against Pinocchio's
masses and mass matrix, and closed-loop runs on the two plants against each other.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.cli import main
from ffct.errors import ConfigurationError, MujocoModelError

mujoco = pytest.importorskip("mujoco", reason="the 'mujoco' extra is not installed "
                             "(pip install 'ffct[mujoco]')")

from ffct.simulation.mujoco_model import (  # noqa: E402 - after the skip
    compile_robot,
    random_state,
    robot_mjcf,
)
from ffct.simulation.mujoco_plant import MujocoPlant  # noqa: E402
from ffct.simulation.plant import FreeFloatingPlant  # noqa: E402
from ffct.simulation.scenarios import run_scenario  # noqa: E402
from ffct.simulation.simulator import SimulationSettings  # noqa: E402

#: The three robots of the agreement test: planar, two 7-DoF arms, an example-robot-data arm.
ROBOTS = ("planar-two-arm", "spacecraft-dual-7dof", "ur5")
#: Largest endpoint-path difference allowed between the two plants over 2 s [m] (the
#: docs: measured below 1e-13 m at 1 kHz).
PATH_TOL = 1e-6


@pytest.fixture(scope="module")
def ur5() -> ffct.Robot:
    return ffct.load("ur5")


# --------------------------------------------------------------------- the state map
def test_free_joint_state_maps_as_hand_computed(dual):
    """90 deg about z: MuJoCo's quaternion is (w, x, y, z), its linear velocity world axes."""
    state = compile_robot(dual).state
    q = ffct.ready_configuration(dual)
    s = math.sqrt(0.5)
    q[:7] = [1.0, 2.0, 3.0, 0.0, 0.0, s, s]  # Pinocchio: x, y, z, qx, qy, qz, qw
    v = np.zeros(dual.nv)
    v[:6] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.5]  # body frame: forward, turning about z
    v[6] = 0.25
    qpos, qvel = state.to_mujoco(q, v)
    np.testing.assert_allclose(qpos[:7], [1.0, 2.0, 3.0, s, 0.0, 0.0, s], atol=1e-15)
    np.testing.assert_allclose(qvel[:6], [0.0, 1.0, 0.0, 0.0, 0.0, 0.5], atol=1e-15)
    j = state.joints[0]
    assert qpos[j.qpos] == q[j.q] and qvel[j.dof] == 0.25
    back = state.to_pinocchio(qpos, qvel)
    np.testing.assert_allclose(back[0], q, atol=1e-15)
    np.testing.assert_allclose(back[1], v, atol=1e-15)


def test_planar_root_maps_to_slide_slide_hinge(planar):
    state = compile_robot(planar).state
    q = ffct.ready_configuration(planar)
    q[:4] = [0.3, -0.2, 0.0, 1.0]  # theta = 90 deg
    v = np.zeros(planar.nv)
    v[:3] = [1.0, 0.0, 0.2]  # body x axis = world y
    qpos, qvel = state.to_mujoco(q, v)
    np.testing.assert_allclose(qpos[:3], [0.3, -0.2, math.pi / 2], atol=1e-15)
    np.testing.assert_allclose(qvel[:3], [0.0, 1.0, 0.2], atol=1e-15)
    # body torque and force: the x force in the body frame pushes along world y
    qfrc = state.generalized_force(q, np.zeros(planar.n_joints), np.array([2.0, 0.0, 0.5]))
    np.testing.assert_allclose(qfrc[:3], [0.0, 2.0, 0.5], atol=1e-15)


CONTINUOUS = """<robot name="wheel_arm">
  <link name="body"><inertial><mass value="5"/><inertia ixx="1" iyy="1" izz="1" ixy="0"
    ixz="0" iyz="0"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="body"/><child link="a"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 -1"/></joint>
  <link name="a"><inertial><origin xyz="0.15 0 0"/><mass value="1"/><inertia ixx="0.01"
    iyy="0.02" izz="0.03" ixy="0.001" ixz="0" iyz="0"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 0 0" rpy="0.3 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <link name="b"><inertial><origin xyz="0.1 0.02 0"/><mass value="0.5"/><inertia ixx="0.001"
    iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="tip_joint" type="fixed"><parent link="b"/><child link="tool"/>
    <origin xyz="0.1 0 0"/></joint>
  <link name="tool"/>
</robot>"""


def test_continuous_joint_angle_is_pinocchio_cos_sin(write):
    robot = ffct.load_robot(write(CONTINUOUS), endpoints=["tool"])
    compiled = compile_robot(robot)
    assert compiled.source.startswith("urdf") and compiled.comparison.agrees()
    q = robot.neutral()
    spin = robot.model.idx_qs[robot.joint_id("spin")]
    q[spin:spin + 2] = math.cos(2.5), math.sin(2.5)
    qpos, _ = compiled.state.to_mujoco(q, np.zeros(robot.nv))
    j = next(jt for jt in compiled.state.joints if jt.name == "spin")
    assert qpos[j.qpos] == pytest.approx(2.5, abs=1e-15)
    back, _ = compiled.state.to_pinocchio(qpos, np.zeros(robot.nv))
    np.testing.assert_allclose(back, q, atol=1e-15)


@pytest.mark.parametrize("name", ROBOTS)
def test_state_map_round_trip_at_random_states(name):
    robot = ffct.load(name)
    state = compile_robot(robot).state
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, v = random_state(robot, rng)
        back = state.to_pinocchio(*state.to_mujoco(q, v))
        np.testing.assert_allclose(pin.difference(robot.model, q, back[0]), 0.0, atol=1e-14)
        np.testing.assert_allclose(back[1], v, atol=1e-14)


# --------------------------------------------------------------------- the compiled model
@pytest.mark.parametrize("name", [*ROBOTS, "panda"])
def test_compiled_model_has_pinocchios_masses_and_mass_matrix(name):
    """From MuJoCo's own URDF import: total, per-body masses and M at a random state."""
    robot = ffct.load(name)
    compiled = compile_robot(robot, source="file", seed=3)
    assert compiled.source == f"urdf {robot.source}"
    c = compiled.comparison
    assert c.total_mass[0] == pytest.approx(robot.total_mass, rel=1e-12)
    assert c.body_mass_error <= 1e-12 * robot.total_mass
    assert c.mass_matrix_error < 1e-12 and c.placement_error < 1e-12
    m = compiled.model
    assert m.opt.gravity.tolist() == [0.0, 0.0, 0.0]
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert m.nv == robot.nv and m.nu == 0  # no actuators: torques go to qfrc_applied
    assert not np.any(m.dof_damping) and not np.any(m.jnt_limited)


def test_locked_gripper_is_baked_into_the_body(ur5):
    """Panda's fingers are locked by ffct: MuJoCo has no finger joint, the same masses."""
    panda = ffct.load("panda")
    assert panda.locked
    compiled = compile_robot(panda, source="file")
    names = {compiled.model.joint(i).name for i in range(compiled.model.njnt)}
    assert not names & set(panda.locked)
    assert compiled.comparison.agrees()


def test_ur5_base_link_is_not_fused_into_the_world(ur5):
    """MuJoCo's importer alone fuses the fixed root link: 16.99 kg left of 20.99 kg."""
    compiled = compile_robot(ur5, source="file")
    assert float(np.sum(compiled.model.body_mass)) == pytest.approx(20.9939, abs=1e-12)


def test_a_robot_whose_file_is_not_its_model_is_compiled_from_pinocchio(dual):
    heavier = dual.with_scaled_masses(body=1.5)
    with pytest.raises(MujocoModelError, match=r"MuJoCo model of 'spacecraft-dual-7dof': "
                       r"total mass 448 kg vs 648 kg"):
        compile_robot(heavier, source="file")
    auto = compile_robot(heavier)
    assert auto.source == "pinocchio model" and auto.comparison.agrees()
    assert any("the URDF file does not give the robot's" in n for n in auto.notes)
    with pytest.raises(ConfigurationError, match="unknown 'mjcf'; choose one of: auto, file, "
                       "pinocchio"):
        compile_robot(dual, source="mjcf")


def test_exported_mjcf_is_accepted_by_mujoco_and_reads_back(dual, tmp_path):
    text = robot_mjcf(dual)
    mujoco.MjModel.from_xml_string(text)  # MuJoCo's own check
    path = tmp_path / "dual.xml"
    path.write_text(text)
    back = ffct.load_robot(path)
    assert back.endpoints == dual.endpoints
    compiled = compile_robot(back)
    assert compiled.source == f"mjcf {path}" and compiled.comparison.agrees()


# --------------------------------------------------------------------- dynamics
@pytest.mark.parametrize("name", ROBOTS)
def test_forward_dynamics_equal_pinocchio_aba(name):
    robot = ffct.load(name)
    ours, theirs = MujocoPlant(robot), FreeFloatingPlant(robot)
    rng = np.random.default_rng(11)
    for _ in range(3):
        q, v = random_state(robot, rng)
        tau = rng.normal(size=robot.n_joints)
        wrench = rng.normal(size=robot.body_nv)
        expected = theirs.forward_dynamics(q, v, tau, wrench)
        got = ours.forward_dynamics(q, v, tau, wrench)
        scale = np.abs(expected).max()
        np.testing.assert_allclose(got, expected, atol=1e-11 * scale)


def test_mujoco_rk4_is_fourth_order_like_ffcts(ur5):
    """Free motion for 1 s: the two fourth-order methods differ by ~h^4 (ratio ~1e4 / 10x)."""
    from ffct.simulation.integrators import CommutatorFree4

    plant, truth = MujocoPlant(ur5), FreeFloatingPlant(ur5)
    rng = np.random.default_rng(1)
    q0, v0 = ffct.ready_configuration(ur5), rng.normal(size=ur5.nv)
    tau = rng.normal(size=ur5.n_joints)
    gaps = []
    for rate in (100, 1000):
        integrator = CommutatorFree4(ur5.model, ur5.body_nv)
        q, v = q0, v0
        for _ in range(rate):
            q, v = integrator.step(lambda qs, vs: truth.forward_dynamics(qs, vs, tau), q, v,
                                   1.0 / rate)
        qm, _ = plant.advance(q0, v0, tau, None, 1.0 / rate, rate)
        gaps.append(float(np.abs(pin.difference(ur5.model, q, qm)).max()))
    assert 1e3 < gaps[0] / gaps[1] < 1e5, gaps


@pytest.mark.parametrize("name", ROBOTS)
def test_endpoint_paths_agree_with_the_pinocchio_plant(name):
    """The paper's endpoint scenario, full-order control, 2 s at 1 kHz: the same paths."""
    settings = SimulationSettings(2.0, 1000.0, 60.0)
    runs = {p: run_scenario("endpoint", name, "full", 2.0, settings=settings, plant=p)
            for p in ("pinocchio", "mujoco")}
    a, b = runs["pinocchio"].log, runs["mujoco"].log
    assert b.meta["plant"] == "mujoco" and a.meta["plant"] == "pinocchio"
    gap = float(np.max(np.linalg.norm(a.position - b.position, axis=-1)))
    assert gap < PATH_TOL, gap
    moved = float(np.max(np.linalg.norm(a.position - a.position[0], axis=-1)))
    assert moved > 1e-2  # the circle was run (so the agreement means something)


def test_joint_springs_act_on_the_mujoco_plant(planar):
    """Springs held over each physics step on MuJoCo: within 1e-5 m of Pinocchio's stages."""
    from ffct.simulation.imperfections import combine

    settings = SimulationSettings(2.0, 1000.0, 60.0)
    runs = {p: run_scenario("endpoint", "planar-two-arm", "full", 2.0, combine("springs"),
                            settings=settings, plant=p) for p in ("pinocchio", "mujoco")}
    exact = run_scenario("endpoint", "planar-two-arm", "full", 2.0, settings=settings,
                         plant="mujoco")
    a, b = runs["pinocchio"].log, runs["mujoco"].log
    effect = float(np.max(np.linalg.norm(b.position - exact.log.position, axis=-1)))
    gap = float(np.max(np.linalg.norm(a.position - b.position, axis=-1)))
    assert effect > 1e-4 and gap < 1e-5, (effect, gap)


@pytest.mark.parametrize(("name", "tol"), [("planar-two-arm", 1e-9),
                                           ("spacecraft-dual-7dof", 1e-6)])
def test_cooperative_object_path_agrees(name, tol):
    """The grasp closed by a MuJoCo weld (3D) or connect (planar point grasps) equality."""
    settings = SimulationSettings(2.0, 1000.0, 60.0)
    runs = {p: run_scenario("cooperative", name, "full", 2.0, settings=settings, plant=p)
            for p in ("pinocchio", "mujoco")}
    a, b = runs["pinocchio"].log, runs["mujoco"].log
    plant = runs["mujoco"].setup.plant
    assert "equality" in plant.notes[-1]
    gap = float(np.max(np.linalg.norm(a.position - b.position, axis=-1)))
    closure = max(float(np.abs(plant.closure_error(q)).max()) for q in b.q)
    assert gap < tol and closure < 1e-5, (gap, closure)


def test_unknown_plant_is_refused_with_the_choices():
    with pytest.raises(ConfigurationError, match="unknown plant 'bullet'; plants are: "
                       "pinocchio, mujoco"):
        run_scenario("endpoint", "planar-two-arm", "full", 0.1, plant="bullet")


# --------------------------------------------------------------------- the command line
def test_cli_simulate_on_mujoco_agrees_with_pinocchio(tmp_path, capsys):
    """The issue's acceptance test: exit 0, endpoint error equal to 1e-6 m."""
    out = {}
    for plant in ("mujoco", "pinocchio"):
        folder = tmp_path / plant
        assert main(["simulate", "--plant", plant, "--robot", "spacecraft-dual-7dof",
                     "--duration", "2", "--no-plots", "--quiet", "--out", str(folder)]) == 0
        out[plant] = folder
    printed = capsys.readouterr().out
    assert "note: MuJoCo plant compiled from the urdf" in printed
    for run in ("full", "simplified", "full_1pct_mass_error"):
        a = np.load(out["mujoco"] / f"log_{run}.npz")["position"]
        b = np.load(out["pinocchio"] / f"log_{run}.npz")["position"]
        assert float(np.max(np.abs(a - b))) < PATH_TOL
    m, p = (json.loads((out[k] / "metrics.json").read_text()) for k in ("mujoco", "pinocchio"))
    assert m["arguments"]["plant"] == "mujoco"
    for frame, axes in p["full"]["metrics"]["position"].items():
        for axis, values in axes.items():
            assert m["full"]["metrics"]["position"][frame][axis]["max"] == pytest.approx(
                values["max"], abs=PATH_TOL)


@pytest.mark.slow
def test_example_robot_data_urdfs_compile_to_their_masses():
    """The docs: 68 of the 69 URDF robots ffct loads compile from their URDF; bolt does not."""
    import warnings

    from ffct import catalog
    from ffct.errors import FfctError

    loaded, from_file, refused = 0, [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in catalog.example_robot_names():
            try:
                robot = ffct.load(name)
            except FfctError:
                continue
            loaded += 1
            try:
                compile_robot(robot, source="file")
                from_file.append(name)
            except MujocoModelError:
                refused.append(name)
                assert compile_robot(robot).source == "pinocchio model"
    assert (loaded, len(from_file), refused) == (69, 68, ["bolt"])
