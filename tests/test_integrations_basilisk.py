"""ffct in Basilisk: the scene's MJCF, the state conventions, the closed loop, the example.

Basilisk (the ``bsk`` package, ffct's ``basilisk`` extra, in the ``test`` extra) is
needed by every test but the first; without it they skip, saying so.
"""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import ffct

HAVE_BSK = importlib.util.find_spec("Basilisk") is not None
needs_bsk = pytest.mark.skipif(not HAVE_BSK, reason="Basilisk is not installed (the bsk "
                               "package: pip install 'ffct[basilisk]')")
EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "basilisk_arm_on_spacecraft.py"
RATE = 100.0  # [Hz] control rate of the closed loops here


def test_without_basilisk_the_module_says_what_to_install():
    code = ("import sys; sys.modules['Basilisk'] = None\n"
            "from ffct.errors import MissingExtraError\n"
            "try:\n    import ffct.integrations.basilisk\n"
            "except MissingExtraError as exc:\n    print(exc)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.strip()
    assert out == ("ffct.integrations.basilisk needs the 'bsk' package: pip install "
                   "'ffct[basilisk]'")


# ------------------------------------------------------------------ the scene's MJCF
@needs_bsk
def test_scene_mjcf_is_mujocos_import_of_the_urdf_with_pinocchios_masses(sc7):
    import mujoco

    from ffct.integrations.basilisk import scene_mjcf
    from ffct.simulation.mujoco_model import StateMap

    text = scene_mjcf(sc7)
    assert text.startswith("<!-- ffct.integrations.basilisk.scene_mjcf of 'spacecraft-7dof': "
                           "MuJoCo's import of ")
    # the bus: a 1.2 x 1.2 x 1.0 m box of 400 kg, I = m (a^2 + b^2) / 12, at full precision
    assert "81.33333333333" in text and "81.3333 " not in text
    model = mujoco.MjModel.from_xml_string(text)
    assert (model.nq, model.nv, model.nu) == (14, 13, 7)
    bus = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "body")
    assert model.body_mass[bus] == 400.0  # the root link kept (fusestatic="false")
    assert sorted(model.body_inertia[bus]) == pytest.approx(
        [400 * (1.2**2 + 1.0**2) / 12] * 2 + [400 * 2 * 1.2**2 / 12], rel=1e-15)
    assert model.body_mass.sum() == pytest.approx(400 + 5 + 5 + 4 + 4 + 3 + 2 + 1, rel=1e-15)
    assert int(model.jnt_type[model.body_jntadr[bus]]) == mujoco.mjtJoint.mjJNT_FREE
    assert np.all(model.opt.gravity == 0.0)
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(model.nu)]
    assert names == [f"arm_joint{i}" for i in range(1, 8)]
    assert np.all(model.actuator_gear[:, 0] == 1.0) and not model.actuator_ctrllimited.any()
    # the URDF's joint and effort limits, as MuJoCo imports them (the motors are clamped)
    hinges = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"arm_joint{i}")
              for i in range(1, 8)]
    assert model.jnt_actfrcrange[hinges, 1].tolist() == [100, 100, 80, 80, 50, 30, 20]
    assert model.jnt_range[hinges, 1] == pytest.approx([np.radians(170), np.radians(120)] * 3
                                                       + [np.radians(170)], rel=1e-14)
    # the mass matrix, mapped by the state map, is Pinocchio's at a random state
    state = StateMap(sc7, model, 0)
    rng = np.random.default_rng(3)
    q = pin.randomConfiguration(sc7.model, -np.ones(sc7.nq), np.ones(sc7.nq))
    v = rng.normal(size=sc7.nv)
    data = mujoco.MjData(model)
    state.to_mujoco(q, v, (data.qpos, data.qvel))
    mujoco.mj_forward(model, data)
    mass = np.zeros((13, 13))
    mujoco.mj_fullM(model, data, mass)
    t = state.velocity_matrix(q)
    expected = pin.crba(sc7.model, sc7.model.createData(), q)
    expected = np.triu(expected) + np.triu(expected, 1).T
    assert np.abs(t.T @ mass @ t - expected).max() < 1e-12 * np.abs(expected).max()
    # the tool site is Pinocchio's tool frame
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "arm_tool")
    tool = sc7.frame_placement(q, "arm_tool")
    assert np.abs(data.site_xpos[site] - tool.translation).max() < 1e-14
    assert np.abs(data.site_xmat[site].reshape(3, 3) - tool.rotation).max() < 1e-14


@needs_bsk
def test_scene_mjcf_takes_the_pinocchio_model_when_the_urdf_is_not_the_robot(sc7):
    from ffct.integrations.basilisk import scene_mjcf

    loaded = sc7.with_payload("arm_tool", mass=5.0)
    assert "ffct's Pinocchio model; total mass 429 kg vs 429 kg" in \
        scene_mjcf(loaded).splitlines()[0]
    with pytest.raises(ffct.ConfigurationError, match="has no URDF to import .*with payloads"):
        scene_mjcf(loaded, source="urdf")
    with pytest.raises(ffct.ConfigurationError, match="unknown 'file'; choose one of: auto, "
                       "urdf, pinocchio"):
        scene_mjcf(sc7, source="file")
    fixed = ffct.load_robot(sc7.source, base="fixed", endpoints={"arm": "arm_tool"})
    with pytest.raises(ffct.ConfigurationError, match="base 'fixed'; a Basilisk scene floats"):
        scene_mjcf(fixed)


@needs_bsk
def test_mrp_from_quaternion_hand_computed():
    from Basilisk.utilities import RigidBodyKinematics

    from ffct.integrations.basilisk import mrp_from_quaternion

    s45 = math.sin(math.pi / 4)
    # 90 deg about z: sigma = tan(90 deg / 4) z
    assert mrp_from_quaternion([0, 0, s45, s45]) == pytest.approx([0, 0, math.tan(math.pi / 8)])
    # 270 deg about z is -90 deg: the short rotation (w >= 0), |sigma| <= 1
    assert mrp_from_quaternion([0, 0, s45, -s45]) == pytest.approx([0, 0, -math.tan(math.pi / 8)])
    # Basilisk's own conversion back gives the (w, x, y, z) quaternion
    quat = np.array([0.1, -0.5, 0.3, 0.8])
    quat /= np.linalg.norm(quat)
    back = RigidBodyKinematics.MRP2EP(mrp_from_quaternion(quat))
    assert np.asarray(back) == pytest.approx(quat[[3, 0, 1, 2]], abs=1e-15)


# ------------------------------------------------------------------ a Basilisk scene
def _simulation(robot, tracker, rate=RATE):
    """A Basilisk simulation of the robot's scene with FfctControl; the tool site recorded."""
    from Basilisk.simulation import mujoco, svIntegrators
    from Basilisk.utilities import SimulationBaseClass, macros

    from ffct.integrations.basilisk import FfctControl, scene_mjcf

    sim = SimulationBaseClass.SimBaseClass()
    sim.CreateNewProcess("p").addTask(sim.CreateNewTask("control", macros.sec2nano(1 / rate)))
    mjcf = scene_mjcf(robot)
    scene = mujoco.MJScene(mjcf)
    scene.setIntegrator(svIntegrators.svIntegratorRKF45(scene))
    sim.AddModelToTask("control", scene)
    control = FfctControl(scene, tracker, mjcf)
    sim.AddModelToTask("control", control)
    records = {"state": scene.stateOutMsg.recorder(),
               "tool": scene.getSite("arm_tool").stateOutMsg.recorder()}
    for r in records.values():
        sim.AddModelToTask("control", r)
    return sim, scene, control, records


def _tracker(robot, name="full", q0=None):
    controller = ffct.make_controller(name, robot, [ffct.EndpointTask("arm_tool", "pose")])
    q0 = ffct.ready_configuration(robot) if q0 is None else q0
    start = controller.task_state(q0, np.zeros(robot.nv))[0]
    circle = ffct.Circle(start.position - [0.0, 0.0, 0.1], 0.1, 5.0, normal=(1, 0, 0),
                         phase=np.pi / 2, ramp=1.0, rotation=start.rotation)
    return ffct.Tracker(controller, [circle]), q0


@needs_bsk
def test_basilisk_state_is_mujocos_convention_and_maps_to_pinocchios(sc7):
    """Set a tumbling, drifting state through Basilisk's setters; read it back three ways."""
    from Basilisk.utilities import RigidBodyKinematics, macros

    rng = np.random.default_rng(7)
    q = ffct.ready_configuration(sc7, body=pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.4, 2.5),
                                                   np.array([1.0, -2.0, 0.5])))
    q[7:] += rng.uniform(-0.3, 0.3, 7)
    v = rng.normal(size=sc7.nv) * 0.1
    tracker, _ = _tracker(sc7, q0=q)
    sim, _, control, records = _simulation(sc7, tracker)
    sim.InitializeSimulation()
    control.set_state(q, v)
    sim.ConfigureStopTime(0)
    sim.ExecuteSimulation()  # t = 0: the scene writes its messages, the module reads them
    qpos = np.asarray(records["state"].qpos)[0].ravel()
    qvel = np.asarray(records["state"].qvel)[0].ravel()
    # MuJoCo's convention: [p, quat (w, x, y, z)], [v_world, omega_body]
    quat_xyzw = q[3:7] if q[6] >= 0 else -q[3:7]
    rotation = pin.Quaternion(q[3:7]).toRotationMatrix()
    assert np.abs(qpos[:3] - q[:3]).max() < 1e-15
    assert np.abs(qpos[3:7] - quat_xyzw[[3, 0, 1, 2]]).max() < 1e-14
    assert np.abs(qpos[7:] - q[7:]).max() < 1e-15
    assert np.abs(qvel[:3] - rotation @ v[:3]).max() < 1e-15
    assert np.abs(qvel[3:] - v[3:]).max() < 1e-15
    # the module mapped it back to Pinocchio's (q, v)
    log = control.log()
    assert log.t[0] == 0.0
    assert np.abs(log.q[0][:3] - q[:3]).max() < 1e-15
    assert abs(abs(log.q[0][3:7] @ q[3:7]) - 1.0) < 1e-14  # the same rotation (q or -q)
    assert np.abs(log.q[0][7:] - q[7:]).max() < 1e-15
    assert np.abs(log.v[0] - v).max() < 1e-14
    # Basilisk's own kinematics of the tool site are Pinocchio's of the tool frame
    model, data = sc7.model, sc7.model.createData()
    pin.forwardKinematics(model, data, q, v)
    frame = model.getFrameId("arm_tool")
    placement = pin.updateFramePlacement(model, data, frame)
    world = pin.getFrameVelocity(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
    local = pin.getFrameVelocity(model, data, frame, pin.LOCAL)
    tool = records["tool"]
    assert np.abs(np.asarray(tool.r_BN_N)[0] - placement.translation).max() < 1e-14
    assert np.abs(np.asarray(tool.v_BN_N)[0] - world.linear).max() < 1e-14
    assert np.abs(np.asarray(tool.omega_BN_B)[0] - local.angular).max() < 1e-14
    dcm_bn = RigidBodyKinematics.MRP2C(np.asarray(tool.sigma_BN)[0])  # [BN]: N -> B axes
    assert np.abs(np.asarray(dcm_bn).T - placement.rotation).max() < 1e-14
    assert tool.times()[0] == macros.sec2nano(0.0)


@needs_bsk
@pytest.mark.parametrize("name", ["full", "simplified"])
def test_closed_loop_in_basilisk_is_the_pinocchio_plants(sc7, name):
    """The same torques held over the same 10 ms: Basilisk's RKF45 and ffct's CF4 agree."""
    from Basilisk.utilities import macros

    duration = 2.0
    tracker, q0 = _tracker(sc7, name)
    sim, _, control, records = _simulation(sc7, tracker)
    sim.InitializeSimulation()
    control.set_state(q0, np.zeros(sc7.nv))
    sim.ConfigureStopTime(macros.sec2nano(duration))
    sim.ExecuteSimulation()
    log = control.log()
    assert len(log.t) == 201 and log.t[-1] == pytest.approx(duration, abs=1e-12)

    twin, _ = _tracker(sc7, name)
    reference = ffct.Simulator(ffct.FreeFloatingPlant(sc7), twin.step).run(
        q0, np.zeros(sc7.nv), ffct.SimulationSettings(duration=duration, physics_rate=1000.0,
                                                      control_rate=RATE))
    assert np.abs(reference.t - log.t).max() < 1e-12
    tool_pin = np.array([sc7.frame_placement(q, "arm_tool").translation for q in reference.q])
    tool_bsk = np.asarray(records["tool"].r_BN_N)
    assert np.linalg.norm(tool_bsk - tool_pin, axis=1).max() < 1e-8  # [m]; measured 2e-10
    assert np.abs(log.q - reference.q).max() < 1e-7
    # the module's Pinocchio kinematics at the mapped state are Basilisk's site
    assert np.abs(log.position[:, 0] - tool_bsk).max() < 1e-12
    assert log.error.max() < 1e-3
    # the bus floats: nothing holds it, the arm's reaction moves it
    assert np.abs(log.q[-1, :3] - q0[:3]).max() > 1e-4


@needs_bsk
def test_the_example_prints_what_the_docs_show(monkeypatch, tmp_path, capsys):
    """docs/mujoco-basilisk.md's table is the example's output, up to its run times."""
    spec = importlib.util.spec_from_file_location("basilisk_example", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, example)  # its dataclass looks itself up
    spec.loader.exec_module(example)
    example.main(["--out", str(tmp_path)])
    printed = capsys.readouterr().out.splitlines()
    page = (EXAMPLE.parent.parent / "docs" / "mujoco-basilisk.md").read_text()
    shown = page.split("```text\nBasilisk ", 1)[1].split("```", 1)[0].strip().splitlines()
    shown[0] = "Basilisk " + shown[0]
    assert printed[:2] == shown[:2]
    rows = {}
    for doc, out in zip(shown[2:], printed[2:4], strict=True):
        assert out.split()[:-1] == doc.split()[:-1], (doc, out)  # all but the run time
        rows[out.split()[0]] = [float(x) for x in out.split()[1:]]
    assert (tmp_path / "tracking_error.png").stat().st_size > 10_000
    full, simplified = rows["full-order"], rows["simplified"]
    assert full[0] < 1.0  # [mm]: the bound for the full-order controller
    # what the page says of them: the simplified controller errs 2.4 times more in
    # position and 22 times more in orientation; the bus moves ~5.5 mm, turns ~2.3 deg
    assert round(simplified[0] / full[0], 1) == 2.4
    assert round(simplified[2] / full[2]) == 22
    assert all(round(r[3], 1) in (5.5, 5.6) and round(r[4], 1) == 2.3 for r in rows.values())


def test_the_versions_the_docs_name():
    import tomllib

    root = EXAMPLE.parent.parent
    extras = tomllib.loads((root / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    assert extras["basilisk"] == ["bsk>=2.12.1,<2.13", "mujoco>=3.2"]
    assert any("basilisk" in x for x in extras["test"])
    page = (root / "docs" / "mujoco-basilisk.md").read_text()
    assert "`bsk>=2.12.1,<2.13` and `mujoco>=3.2`" in page
    if not HAVE_BSK:
        pytest.skip("Basilisk is not installed (pip install 'ffct[basilisk]')")
    from importlib.metadata import requires, version

    if version("bsk") != "2.12.1":
        pytest.skip(f"bsk {version('bsk')} installed; the page describes 2.12.1")
    import Basilisk

    libs = Path(Basilisk.__file__).parent.parent / "bsk.libs"
    assert [p.name.rsplit(".so.", 1)[1] for p in libs.glob("libmujoco*.so.*")] == ["3.11.0"]
    pins = set(requires("bsk"))
    for pin_ in ("numpy<=2.4.6,>=1.24.4", "matplotlib<=3.10.9,>=3.7.5", "tqdm==4.67.3",
                 "pillow<=12.2.0,>=10.4.0"):
        assert any(p.startswith(pin_) for p in pins), (pin_, pins)


# ------------------------------------------------------------------ clear errors
@needs_bsk
def test_control_module_refuses_what_does_not_fit(sc7, dual):
    from Basilisk.simulation import mujoco

    from ffct.integrations.basilisk import FfctControl, scene_mjcf

    tracker, _ = _tracker(sc7)
    mjcf = scene_mjcf(sc7)
    scene = mujoco.MJScene(mjcf)
    with pytest.raises(ffct.ConfigurationError, match="actuator 'nope': not in the MJCF "
                       r"\(joint 'arm_joint1'\); actuators are: arm_joint1, arm_joint2"):
        FfctControl(scene, tracker, mjcf, actuators={"arm_joint1": "nope"})
    geared = mjcf.replace('<general name="arm_joint3" joint="arm_joint3"',
                          '<general name="arm_joint3" joint="arm_joint3" gear="2"')
    assert geared != mjcf
    with pytest.raises(ffct.ConfigurationError, match="actuator 'arm_joint3': must be a motor "
                       "on joint 'arm_joint3' with gear 1"):
        FfctControl(mujoco.MJScene(geared), tracker, geared)
    with pytest.raises(ffct.MujocoModelError, match="spacecraft-7dof"):
        FfctControl(scene, tracker, scene_mjcf(dual))  # another robot's joints
    with pytest.raises(ffct.ConfigurationError,
                       match=r"MJScene body 'arm_link1': not found \(Unknown body"):
        FfctControl(mujoco.MJScene(scene_mjcf(dual)), tracker, mjcf)  # another robot's scene
    with pytest.raises(ffct.ConfigurationError, match="mjcf: MuJoCo cannot compile it"):
        FfctControl(scene, tracker, "<mujoco><worldbody><body></mujoco>")


@needs_bsk
def test_a_scene_left_out_of_the_simulation_stops_it_with_the_reason(sc7):
    from Basilisk.simulation import mujoco
    from Basilisk.utilities import SimulationBaseClass, macros

    from ffct.integrations.basilisk import FfctControl, scene_mjcf

    tracker, _ = _tracker(sc7)
    mjcf = scene_mjcf(sc7)
    sim = SimulationBaseClass.SimBaseClass()
    sim.CreateNewProcess("p").addTask(sim.CreateNewTask("control", macros.sec2nano(0.01)))
    control = FfctControl(mujoco.MJScene(mjcf), tracker, mjcf)
    sim.AddModelToTask("control", control)  # the scene is in no task
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(0.01))
    with pytest.raises(RuntimeError, match="director"):
        sim.ExecuteSimulation()
    assert isinstance(control.failure, ffct.ConfigurationError)
    assert "the scene's stateOutMsg was never written: add the MJScene to a task" in \
        str(control.failure)
    with pytest.raises(ffct.ConfigurationError, match="no control step has run yet"):
        control.log()


@needs_bsk
def test_a_module_added_before_the_scene_is_refused_not_run_a_step_late(sc7):
    """Before the scene it would read the state of the previous step (or before set_state)."""
    from Basilisk.simulation import mujoco, svIntegrators
    from Basilisk.utilities import SimulationBaseClass, macros

    from ffct.integrations.basilisk import FfctControl, scene_mjcf

    # a body turned by 200 deg: Pinocchio's quaternion has w < 0, Basilisk's MRPs w > 0
    q0 = ffct.ready_configuration(sc7, body=pin.SE3(pin.rpy.rpyToMatrix(0, 0, 3.5), np.zeros(3)))
    tracker, _ = _tracker(sc7, q0=q0)
    mjcf = scene_mjcf(sc7)
    for order in ("scene first", "module first"):
        sim = SimulationBaseClass.SimBaseClass()
        sim.CreateNewProcess("p").addTask(sim.CreateNewTask("control", macros.sec2nano(0.01)))
        scene = mujoco.MJScene(mjcf)
        scene.setIntegrator(svIntegrators.svIntegratorRKF45(scene))
        control = FfctControl(scene, tracker, mjcf)
        models = [scene, control] if order == "scene first" else [control, scene]
        for m in models:
            sim.AddModelToTask("control", m)
        sim.InitializeSimulation()
        control.set_state(q0, np.zeros(sc7.nv))
        assert control.state.to_mujoco(q0, np.zeros(sc7.nv))[0][3] < 0  # w < 0 in q0
        sim.ConfigureStopTime(macros.sec2nano(0.05))
        if order == "scene first":
            sim.ExecuteSimulation()
            assert control.failure is None and len(control.log().t) == 6
        else:
            with pytest.raises(RuntimeError, match="director"):
                sim.ExecuteSimulation()
            assert "the scene's state message is older than t = 0 s: add this module after " \
                "the MJScene" in str(control.failure)


@needs_bsk
def test_a_scene_not_built_from_the_mjcf_is_refused_when_the_simulation_starts(sc7):
    from Basilisk.simulation import mujoco
    from Basilisk.utilities import SimulationBaseClass, macros

    from ffct.integrations.basilisk import FfctControl, scene_mjcf

    tracker, _ = _tracker(sc7)
    mjcf = scene_mjcf(sc7)
    other = mjcf.replace("<worldbody>", '<worldbody><body name="debris"><freejoint/>'
                         '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>', 1)
    sim = SimulationBaseClass.SimBaseClass()
    sim.CreateNewProcess("p").addTask(sim.CreateNewTask("control", macros.sec2nano(0.01)))
    scene = mujoco.MJScene(other)  # the same robot, after another free body
    sim.AddModelToTask("control", scene)
    control = FfctControl(scene, tracker, mjcf)  # names match: only addresses can tell
    sim.AddModelToTask("control", control)
    with pytest.raises(RuntimeError, match="director"):
        sim.InitializeSimulation()
    assert str(control.failure).startswith("mjcf: the scene was not built from it: (nq, nv), "
                                           "the free joint's and each joint's addresses are "
                                           "[(21, 19), (7, 6),")
