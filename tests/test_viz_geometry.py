"""Visual geometry of the pictures.

URDF visuals leave the dynamics alone, land on the right links of reduced and
assembled models, and fall back to a stick figure with a warning.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct import catalog
from ffct.objects import RigidObject
from ffct.viz import VizWarning, equivalent_box, robot_geometry
from ffct.viz.geometry import package_dirs, stick_figure

URDF_ROBOTS = ("planar-two-arm", "spacecraft-7dof", "spacecraft-dual-7dof")


def _placements(model: pin.Model, geom: pin.GeometryModel, q: np.ndarray) -> dict:
    data, gdata = model.createData(), pin.GeometryData(geom)
    pin.updateGeometryPlacements(model, data, geom, gdata, q)
    return {g.name: gdata.oMg[k].copy() for k, g in enumerate(geom.geometryObjects)}


@pytest.mark.parametrize("name", URDF_ROBOTS)
def test_visual_elements_leave_the_mass_matrix_unchanged(name):
    robot = catalog.load(name)
    text = Path(robot.source).read_text()
    assert "<visual>" in text
    stripped = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    root = pin.JointModelPlanar() if robot.base == "planar" else pin.JointModelFreeFlyer()
    bare = pin.buildModelFromXML(stripped, root)
    for _ in range(3):
        q = pin.randomConfiguration(robot.model, -np.ones(robot.nq), np.ones(robot.nq))
        q[robot.body_q] = pin.neutral(robot.model)[robot.body_q]
        m_vis = pin.crba(robot.model, robot.model.createData(), q)
        m_bare = pin.crba(bare, bare.createData(), q)
        np.testing.assert_allclose(np.triu(m_vis), np.triu(m_bare), atol=1e-12)


def test_planar_body_is_its_equivalent_box(planar):
    geometry = robot_geometry(planar)
    assert not geometry.stick and geometry.visual.ngeoms == 5
    body = next(g for g in geometry.visual.geometryObjects if g.name.startswith("body"))
    inertia = planar.model.inertias[planar.body_joint_id]
    side = np.sqrt(6.0 * inertia.inertia[2, 2] / inertia.mass)  # uniform square plate
    np.testing.assert_allclose(2 * body.geometry.halfSide[:2], [side, side], atol=1e-3)


def test_equivalent_box_recovers_a_box():
    obj = RigidObject.box(6.9, (0.10, 0.31, 0.05))
    edges, axes = equivalent_box(obj.mass, obj.inertia)
    np.testing.assert_allclose(sorted(edges), [0.05, 0.10, 0.31], atol=1e-12)
    np.testing.assert_allclose(np.abs(np.linalg.det(axes)), 1.0)
    np.testing.assert_allclose(equivalent_box(1.0, np.zeros((3, 3)))[0], 0.0)


def test_reduced_model_gets_the_meshes_on_the_right_links():
    pytest.importorskip("example_robot_data")
    robot = catalog.load("panda-spacecraft")  # fingers locked: a reduced model
    geometry = robot_geometry(robot)
    assert not geometry.stick and geometry.visual.ngeoms > 5
    assert "example-robot-data" in geometry.source or "panda" in geometry.source
    full = pin.buildModelFromUrdf(geometry.source, pin.JointModelFreeFlyer())
    reference = pin.buildGeomFromUrdf(full, geometry.source, pin.GeometryType.VISUAL,
                                      package_dirs=package_dirs())
    q = catalog.ready_configuration(robot)
    q_full = pin.neutral(full)
    for j in range(1, robot.model.njoints):  # the same joint values, fingers at zero
        k = full.getJointId(robot.model.names[j])
        q_full[full.idx_qs[k]:full.idx_qs[k] + full.nqs[k]] = \
            q[robot.model.idx_qs[j]:robot.model.idx_qs[j] + robot.model.nqs[j]]
    ours = _placements(robot.model, geometry.visual, q)
    theirs = _placements(full, reference, q_full)
    for name, placement in theirs.items():
        assert ours[name].isApprox(placement, 1e-9), name
    assert "body_box" in ours  # the 400 kg bus under the arm, drawn as its box


def test_cooperative_object_box_sits_at_the_object_frame():
    from ffct.simulation.scenarios.cooperative import cooperative_system
    from ffct.viz import ObjectShape

    system = cooperative_system("planar-two-arm")
    obj = ObjectShape(system.object_frame, system.object.mass, system.object.com,
                      system.object.inertia)
    geometry = robot_geometry(system.assembly, obj)
    assert geometry.object_names == ("object_object",)
    q = system.q_grasp
    placed = _placements(system.model, geometry.visual, q)["object_object"]
    np.testing.assert_allclose(placed.translation, system.object_pose(q).translation,
                               atol=1e-12)
    box = geometry.visual.geometryObjects[geometry.visual.getGeometryId("object_object")]
    np.testing.assert_allclose(sorted(2 * box.geometry.halfSide), [0.05, 0.10, 0.310],
                               atol=2e-3)


def test_missing_mesh_gives_a_stick_figure_and_a_warning(tmp_path):
    urdf = tmp_path / "meshy.urdf"
    urdf.write_text("""<robot name="meshy">
  <link name="body"><inertial><mass value="10"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial>
    <visual><geometry><mesh filename="package://nowhere/body.stl"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="body"/><child link="l1"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="tip_joint" type="fixed"><parent link="l1"/><child link="tip"/>
    <origin xyz="0.4 0 0"/></joint>
  <link name="tip"/>
</robot>""")
    robot = ffct.load_robot(urdf, endpoints={"arm": "tip"})
    with pytest.warns(VizWarning, match=r"drawing 'meshy' as a stick figure: cannot read the "
                      r"visuals of .*meshy.urdf \(Mesh package://nowhere/body.stl could not be "
                      r"found"):
        geometry = robot_geometry(robot)
    assert geometry.stick and geometry.source == "stick figure"
    names = {g.name for g in geometry.visual.geometryObjects}
    assert {"body_box", "stick_j1_tip", "stick_tip_tip", "stick_joint_j1"} <= names
    placed = _placements(robot.model, geometry.visual, robot.neutral())
    np.testing.assert_allclose(placed["stick_tip_tip"].translation, [0.9, 0.0, 0.0])
    np.testing.assert_allclose(placed["stick_j1_tip"].translation, [0.7, 0.0, 0.0])


def test_robot_without_urdf_is_a_stick_figure(planar):
    robot = ffct.Robot.from_model(planar.model, "planar", name="in-memory")
    with pytest.warns(VizWarning, match="drawing 'in-memory' as a stick figure: 'in-memory' "
                      "has no URDF file"):
        geometry = robot_geometry(robot)
    assert geometry.stick
    assert len(stick_figure(planar).geometryObjects) == geometry.visual.ngeoms


def test_urdf_without_visuals_or_with_an_unloadable_mesh(tmp_path, planar):
    bare = tmp_path / "bare.urdf"
    text = Path(planar.source).read_text()
    bare.write_text(re.sub(r"<visual>.*?</visual>", "", text, flags=re.S))
    robot = ffct.load_robot(bare, base="planar", endpoints={"left": "left_tip",
                                                            "right": "right_tip"})
    with pytest.warns(VizWarning, match=r"as a stick figure: .*bare.urdf has no <visual> "
                      "elements"):
        assert robot_geometry(robot).stick
    broken = tmp_path / "broken.urdf"
    broken.write_text(text.replace('<geometry><box size="0.620 0.620 0.12"/></geometry>',
                                   '<geometry><mesh filename="/nonexistent/body.dae"/>'
                                   '</geometry>'))
    robot = ffct.load_robot(broken, base="planar", endpoints={"left": "left_tip",
                                                              "right": "right_tip"})
    with pytest.warns(VizWarning, match=r"cannot read the visuals of .*broken.urdf \(Could not "
                      r"load resource /nonexistent/body.dae\)"):
        assert robot_geometry(robot).stick
