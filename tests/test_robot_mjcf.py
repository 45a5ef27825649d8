"""MJCF robots (MuJoCo's format) read through Pinocchio into the same pipeline as URDF."""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.cli import main
from ffct.errors import BaseKindError, RobotFileError

#: A free-flying body with a 3-link arm and a two-finger gripper whose fingers are
#: coupled by a joint equality; inertias given, or from geoms (a box link); a joint off
#: its body's origin; armature; actuators with gears; a floor geom beside the robot.
ARM_MJCF = """<mujoco model="mjcf_arm">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <light pos="0 0 3"/>
    <body name="bus" pos="0 0 1">
      <freejoint name="float"/>
      <inertial pos="0.01 0 0" mass="80" diaginertia="6 7 8"/>
      <body name="link1" pos="0.5 0 0">
        <joint name="shoulder" type="hinge" axis="0 0 1" armature="0.2"/>
        <inertial pos="0.15 0 0" mass="4" diaginertia="0.01 0.04 0.04"/>
        <body name="link2" pos="0.3 0 0" euler="0.3 0 0">
          <joint name="elbow" type="hinge" axis="0 1 0" pos="0.02 0 0"/>
          <geom type="box" size="0.15 0.03 0.03" pos="0.15 0 0" mass="2"/>
          <body name="link3" pos="0.3 0 0">
            <joint name="wrist" type="hinge" axis="1 0 0"/>
            <inertial pos="0.05 0 0" mass="1" diaginertia="0.002 0.003 0.003"/>
            <site name="tool_site" pos="0.1 0 0"/>
            <body name="finger_left" pos="0.12 0.02 0">
              <joint name="finger_left_joint" type="slide" axis="0 1 0"/>
              <inertial pos="0.02 0 0" mass="0.02" diaginertia="1e-6 1e-6 1e-6"/>
            </body>
            <body name="finger_right" pos="0.12 -0.02 0">
              <joint name="finger_right_joint" type="slide" axis="0 -1 0"/>
              <inertial pos="0.02 0 0" mass="0.02" diaginertia="1e-6 1e-6 1e-6"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="finger_right_joint" joint2="finger_left_joint" polycoef="0 1 0 0 0"/>
  </equality>
  <actuator>
    <motor joint="shoulder" gear="100"/>
    <motor joint="elbow" gear="50"/>
    <position joint="wrist" kp="10"/>
    <position joint="finger_left_joint" kp="100"/>
  </actuator>
</mujoco>
"""

#: Hand-computed: 80 + 4 + 2 (the box geom) + 1 + 2 x 0.02 kg.
ARM_MASS = 87.04


@pytest.fixture
def arm_xml(write):
    return write(ARM_MJCF, "mjcf_arm.xml")


def test_mjcf_written_here_loads_with_its_free_joint_as_the_body(arm_xml):
    robot = ffct.load_robot(arm_xml)
    assert robot.base == "free-flyer" and robot.model.names[1] == "float"
    assert robot.total_mass == pytest.approx(ARM_MASS, abs=1e-12)
    assert robot.body_mass == pytest.approx(80.0, abs=1e-12)
    # the coupled fingers are a gripper: locked (the right one with its leader)
    assert set(robot.locked) == {"finger_left_joint", "finger_right_joint"}
    assert robot.joint_names == ("shoulder", "elbow", "wrist")
    assert list(robot.endpoints.values()) == ["tool_site"]
    assert any("4 actuator(s) are not used" in n and "shoulder 100, elbow 50" in n
               for n in robot.notes)
    # the box geom's inertia about its centre: m (b^2 + c^2) / 12 with half sizes x2
    box = robot.model.inertias[robot.joint_id("elbow")]
    assert box.mass == pytest.approx(2.0)
    assert box.inertia[0, 0] == pytest.approx(2.0 * (0.06 ** 2 + 0.06 ** 2) / 12, rel=1e-12)
    # armature is the joint's rotor inertia on the mass matrix's diagonal
    assert robot.model.armature[robot.model.idx_vs[robot.joint_id("shoulder")]] == 0.2


def test_mjcf_robot_moves_as_mujoco_says(arm_xml):
    """MuJoCo's own parse of the file: its check passes, and its masses are Pinocchio's."""
    mujoco = pytest.importorskip("mujoco", reason="the 'mujoco' extra is not installed")
    from ffct.simulation.mujoco_model import compile_robot

    mujoco.MjModel.from_xml_string(ARM_MJCF)  # MuJoCo's format check
    robot = ffct.load_robot(arm_xml)
    compiled = compile_robot(robot, source="file", seed=5)
    assert compiled.source == f"mjcf {arm_xml}"
    assert compiled.comparison.agrees(1e-12)
    assert compiled.comparison.total_mass[0] == pytest.approx(ARM_MASS, abs=1e-12)
    assert any("4 actuators" in n and "1 equality constraints" in n for n in compiled.notes)
    # fixed to the world: Pinocchio puts the top body at the origin, so does the plant
    fixed = ARM_MJCF.replace('<freejoint name="float"/>', "").replace(
        'pos="0 0 1">', 'pos="0.3 0.2 1" euler="0.1 0.2 0.3">')
    path = arm_xml.with_name("fixed.xml")
    path.write_text(fixed)
    compiled = compile_robot(ffct.load_robot(path, base="fixed"), source="file")
    assert compiled.comparison.agrees(1e-12)
    assert compiled.comparison.total_mass[1] == pytest.approx(ARM_MASS - 80.0, abs=1e-12)


def test_mjcf_exported_from_a_catalog_urdf_has_the_urdf_mass_matrix(dual, tmp_path):
    """Ffct's export (17 digits): the same model, frames and mass matrix as the URDF's."""
    from ffct.simulation.mujoco_model import random_state, robot_mjcf

    path = tmp_path / "dual.xml"
    path.write_text(robot_mjcf(dual))
    back = ffct.load_robot(path)
    assert list(back.model.names) == list(dual.model.names)
    assert back.endpoints == dual.endpoints
    rng = np.random.default_rng(2)
    for _ in range(3):
        q, _ = random_state(dual, rng)
        a = pin.crba(dual.model, dual.model.createData(), q)
        b = pin.crba(back.model, back.model.createData(), q)
        np.testing.assert_allclose(np.triu(b), np.triu(a), atol=1e-13 * np.abs(a).max())
        tips = dual.endpoint_positions(q)
        for arm, p in back.endpoint_positions(q).items():
            np.testing.assert_allclose(p, tips[arm], atol=1e-14)


def test_mjcf_saved_by_mujoco_from_a_catalog_urdf(ur5, tmp_path):
    """MuJoCo's own URDF import, saved (6 significant digits): the mass matrix to 1e-5."""
    mujoco = pytest.importorskip("mujoco", reason="the 'mujoco' extra is not installed")
    import xml.etree.ElementTree as ET

    from ffct.robot.urdf import describe_urdf
    from ffct.simulation.mujoco_model import random_state

    root = ET.fromstring(describe_urdf(ur5.source).xml)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", fusestatic="false")
    spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    spec.worldbody.first_body().add_freejoint(name="root_joint")
    spec.compile()
    path = tmp_path / "ur5_mujoco.xml"
    path.write_text(spec.to_xml())
    back = ffct.load_robot(path)
    assert back.joint_names == ur5.joint_names
    q, _ = random_state(ur5, np.random.default_rng(4))
    a = pin.crba(ur5.model, ur5.model.createData(), q)
    b = pin.crba(back.model, back.model.createData(), q)
    assert float(np.abs(np.triu(b) - np.triu(a)).max()) < 1e-5 * float(np.abs(a).max())


@pytest.fixture(scope="module")
def ur5() -> ffct.Robot:
    return ffct.load("ur5")


def test_mjcf_fixed_base_and_errors(write):
    fixed = write(ARM_MJCF.replace('<freejoint name="float"/>', ""), "fixed.xml")
    assert ffct.load_robot(fixed, base="fixed").base == "fixed"
    assert ffct.load_robot(fixed).model.names[1] == "root_joint"  # a free-flyer added
    with pytest.raises(BaseKindError, match="the top body 'bus' has a free joint: load it "
                       "with base='free-flyer'"):
        ffct.load_robot(write(ARM_MJCF, "a.xml"), base="fixed")
    with pytest.raises(BaseKindError, match="an MJCF robot loads free-flying or fixed, not "
                       "'planar'"):
        ffct.load_robot(write(ARM_MJCF, "b.xml"), base="planar")
    two = ARM_MJCF.replace('<light pos="0 0 3"/>', '<body name="box"><geom size="0.1"/>'
                           "</body>")
    with pytest.raises(RobotFileError, match=r"the world holds 2 top-level bodies \(box, "
                       r"bus\); ffct reads one robot"):
        ffct.load_robot(write(two, "two.xml"))


def test_cli_simulates_an_mjcf_robot(arm_xml, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--robot", str(arm_xml), "--duration", "1", "--controller",
                 "full", "--no-plots", "--quiet", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["robot_loading"]["dof"] == 3
    worst = max(a["max"] for axes in metrics["full"]["metrics"]["position"].values()
                for a in axes.values())
    assert math.isfinite(worst) and worst < 1e-3
    assert "actuator(s) are not used" in capsys.readouterr().out
