"""URDF files: errors that name the element, repairs with one warning each, SPART's robot."""

from __future__ import annotations

import importlib.util
import sys
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.catalog import urdf_dir
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.robot import build_model, describe_urdf
from ffct.tasks import EndpointTask

LIMIT = '<limit lower="-3" upper="3" effort="50" velocity="2"/>'


def inertial(mass: str = "1.0", inertia: str = 'ixx="0.01" ixy="0" ixz="0" iyy="0.02" '
             'iyz="0" izz="0.02"', com: str = "0.1 0 0") -> str:
    return (f'<inertial><origin xyz="{com}" rpy="0 0 0"/><mass value="{mass}"/>'
            f'<inertia {inertia}/></inertial>')


def link(name: str, body: str | None = None) -> str:
    return f'<link name="{name}">{inertial() if body is None else body}</link>'


def joint(name: str, parent: str, child: str, kind: str = "revolute", axis: str = "0 0 1",
          xyz: str = "0.2 0 0", extra: str = LIMIT) -> str:
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>{extra}</joint>')


BODY = link("body", inertial("10.0", 'ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"', "0 0 0"))


def robot_xml(*elements: str, name: str = "test") -> str:
    head = f'<robot name="{name}">' if name else "<robot>"
    return head + BODY + "".join(elements) + "</robot>"


def two_link(l1: str | None = None, l2: str | None = None, j1: str = LIMIT, j2: str = LIMIT,
             more: str = "") -> str:
    """Body, two revolute joints j1 (body -> l1) and j2 (l1 -> l2), a fixed tip."""
    return robot_xml(joint("j1", "body", "l1", extra=j1), link("l1", l1),
                     joint("j2", "l1", "l2", axis="0 1 0", extra=j2), link("l2", l2),
                     joint("tip_joint", "l2", "tip", "fixed"), '<link name="tip"/>', more)


def _repairs(record) -> list[str]:
    return [str(w.message) for w in record if issubclass(w.category, ffct.UrdfRepairWarning)]


# ---------------------------------------------------------------- repairs
def test_spart_like_defects_are_repaired_with_one_warning_each(write):
    """The defects of SPART's URDF and others urdfdom rejects, on a 7-DoF arm."""
    parts = []
    parent = "body"
    for k in range(1, 8):  # SPART's joints: revolute, no <limit>
        extra = "" if k != 3 else '<limit lower="-1" upper="1"/>'  # no effort, no velocity
        if k == 5:
            extra = '<dynamics/>'  # neither damping nor friction
        parts += [joint(f"Joint_{k}", parent, f"Link_{k}", axis="0 0 1" if k % 2 else "0 1 0",
                        extra=extra), link(f"Link_{k}")]
        parent = f"Link_{k}"
    parts += [joint("Joint_EE", "Link_7", "Link_EE", "fixed"), '<link name="Link_EE"/>',
              joint("camera_joint", "Link_6", "camera", "fixed"),
              '<link name="camera"><inertial/>'  # an empty inertial: a sensor frame
              '<visual><geometry><mesh/></geometry><material name="nope"/></visual></link>',
              joint("imu_joint", "body", "imu", "fixed"),
              '<link name="imu"><inertial><mass value="0"/></inertial></link>',
              '<material name="Grey"><color rgba="0.2 0.2 0.2 1"/></material>',
              '<material name="Grey"><color rgba="0.2 0.2 0.2 1"/></material>',
              '<transmission name="t"><type>whatever</type></transmission>']
    text = robot_xml(*parts, name="")
    path = write(text, "chaser.urdf")
    with pytest.raises(ValueError, match="does not contain a valid URDF"):
        pin.buildModelFromUrdf(str(path))  # what urdfdom says about the file
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        robot = ffct.load_robot(path)
    assert _repairs(record) == [f"{path}: {r}" for r in [
        "the <robot> element has no name attribute: named 'chaser'",
        "link 'camera' has an empty <inertial>: treated as massless",
        "link 'imu' <inertial> has a zero mass and no <inertia>: treated as massless",
        *[f"joint 'Joint_{k}' (revolute) has no <limit>: treated as unlimited (no position, "
          "velocity or effort limit)" for k in (1, 2)],
        "joint 'Joint_3' <limit> has no effort and no velocity: treated as unlimited in "
        "effort and velocity",
        "joint 'Joint_4' (revolute) has no <limit>: treated as unlimited (no position, "
        "velocity or effort limit)",
        "joint 'Joint_5' (revolute) has no <limit>: treated as unlimited (no position, "
        "velocity or effort limit)",
        "joint 'Joint_5' <dynamics> has neither damping nor friction: ignored",
        *[f"joint 'Joint_{k}' (revolute) has no <limit>: treated as unlimited (no position, "
          "velocity or effort limit)" for k in (6, 7)],
    ]]
    assert record[0].filename == __file__  # the warning points at the caller
    assert path.read_text() == text  # the file is never modified
    assert robot.name == "chaser" and (robot.nv, robot.body_nv) == (13, 6)
    assert [a.dof for a in robot.arms] == [7] and robot.arms[0].endpoint == "Link_EE"
    assert robot.total_mass == pytest.approx(17.0)
    m = robot.model
    big = sys.float_info.max
    j1, j3 = (m.idx_vs[robot.joint_id(n)] for n in ("Joint_1", "Joint_3"))
    assert m.upperPositionLimit[j1 + 1] == big and m.lowerPositionLimit[j1 + 1] == -big
    assert m.effortLimit[j1] == big and m.velocityLimit[j1] == big
    assert (m.lowerPositionLimit[j3 + 1], m.upperPositionLimit[j3 + 1]) == (-1.0, 1.0)
    assert m.effortLimit[j3] == big
    assert robot.model.existFrame("camera") and robot.model.existFrame("imu")


def test_massless_fixed_leaf_links_are_frames_without_warning(write):
    path = write(two_link())  # the tip link has no <inertial>, as in ffct's own URDFs
    with warnings.catch_warnings():
        warnings.simplefilter("error", ffct.FfctWarning)
        robot = ffct.load_robot(path)
    assert robot.arms[0].endpoint == "tip" and robot.total_mass == pytest.approx(12.0)


def test_catalog_robots_load_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error", ffct.FfctWarning)
        for name in ffct.names():
            ffct.load(name)


def test_repaired_robot_runs_through_both_controllers(write):
    """Unlimited joints from the repair: the full-order torques give the desired motion."""
    parts, parent = [], "body"
    for k in range(1, 4):
        parts += [joint(f"j{k}", parent, f"l{k}", axis="0 0 1" if k == 1 else "0 1 0",
                        extra=""), link(f"l{k}")]
        parent = f"l{k}"
    parts += [joint("tip_joint", "l3", "tip", "fixed"), '<link name="tip"/>']
    with pytest.warns(ffct.UrdfRepairWarning):
        robot = ffct.load_robot(write(robot_xml(*parts)))
    rng = np.random.default_rng(3)
    q = pin.integrate(robot.model, robot.neutral(), rng.uniform(-1, 1, robot.nv))
    v = rng.uniform(-0.5, 0.5, robot.nv)
    a_des = np.array([0.3, -0.2, 0.1])
    task = [EndpointTask("tip", "position")]
    for controller in (FullOrderController(robot, task), SimplifiedController(robot, task)):
        res = controller.compute(q, v, a_des)
        assert np.all(np.isfinite(res.tau)) and res.tau.shape == (3,)
    res = FullOrderController(robot, task).compute(q, v, a_des)
    data = robot.model.createData()
    qdd = pin.aba(robot.model, data, q, v, np.r_[np.zeros(6), res.tau])
    pin.forwardKinematics(robot.model, data, q, v, qdd)
    acc = pin.getFrameClassicalAcceleration(robot.model, data, robot.frame_id("tip"),
                                            pin.LOCAL_WORLD_ALIGNED).linear
    np.testing.assert_allclose(acc, a_des, atol=1e-9)


SPART = importlib.util.find_spec("SPARTpy")


@pytest.mark.skipif(SPART is None, reason="spartpy not installed (the peers extra)")
def test_spart_bundled_robot_loads_as_a_free_flyer():
    path = Path(SPART.submodule_search_locations[0]) / "urdf" / "floating_7dof_manipulator.urdf"
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        robot = ffct.load_robot(path)
    assert len(_repairs(record)) == 7 and all("treated as unlimited" in m
                                               for m in _repairs(record))
    assert robot.base == "free-flyer" and (robot.nv, [a.dof for a in robot.arms]) == (13, [7])
    assert robot.arms[0].endpoint == "Link_EE" and robot.body_mass == pytest.approx(1579.2)
    assert robot.total_mass == pytest.approx(1579.2 + 10 + 17 + 10 + 16 + 10 + 10 + 7 + 2)
    q = robot.q_from_angles({f"Joint_{k}": 20.0 * k for k in range(1, 8)}, degrees=True)
    res = FullOrderController(robot, [EndpointTask("Link_EE", "pose")]).compute(
        q, np.zeros(robot.nv), np.r_[0.1, 0.0, -0.1, 0.0, 0.05, 0.0])
    assert np.all(np.isfinite(res.tau))


# ---------------------------------------------------------------- mass properties
@pytest.mark.parametrize("l1, message", [
    (inertial("nan"), r"link 'l1' \(moved by joint 'j1'\): <mass value='nan'> is not finite "
                      r"\(urdfdom would read 0 kg\)"),
    (inertial("abc"), r"link 'l1' \(moved by joint 'j1'\): <mass value='abc'> is not a number"),
    (inertial("-2"), r"link 'l1' \(moved by joint 'j1'\): negative mass -2 kg"),
    ('<inertial><mass/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>',
     "<mass> has no value attribute"),
    ('<inertial><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>',
     r"<inertial> has an <inertia> but no <mass>"),
    ('<inertial><mass value="2"/></inertial>', r"mass of 2 kg but no <inertia>"),
    (inertial(inertia='ixx="0.01" ixz="0" iyy="0.02" iyz="0" izz="0.02"'),
     "<inertia> has no ixy attribute"),
    (inertial(inertia='ixx="inf" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"'),
     r"<inertia ixx='inf'> is not finite"),
    (inertial(inertia='ixx="abc" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"'),
     r"<inertia ixx='abc'> is not a number"),
    (inertial(inertia='ixx="1e-2" ixy="0" ixz="0" iyy="-0.02" iyz="0" izz="0.02"'),
     r"inertia must be positive semi-definite; its principal moments are -0.02, 0.01, 0.02"),
    (inertial(com="0.1 0"), r"<inertial> <origin>: xyz='0.1 0' is not 3 finite numbers "
                            r"\(urdfdom would drop the link's mass\)"),
    (inertial(com="1_0 0 0"), r"<inertial> <origin>: xyz='1_0 0 0' is not 3 finite numbers"),
    (inertial("1_0"), r"<mass value='1_0'> is not a number"),
])
def test_bad_mass_properties_name_the_link_and_joint(write, l1, message):
    path = write(two_link(l1=l1))
    with pytest.raises(ffct.LinkInertialError, match=message) as err:
        ffct.load_robot(path)
    assert (err.value.link, err.value.joint) == ("l1", "j1")


def test_rounding_in_inertias_is_accepted(write):
    """CAD exports leave moments like -2e-35 kg m^2 (icub's head) or -1e-12 of the largest."""
    tiny = inertial(inertia='ixx="0" ixy="2.4e-35" ixz="0" iyy="0" iyz="0" izz="0"')
    rounded = inertial(inertia='ixx="0.01" ixy="0.01" ixz="0" iyy="0.01" iyz="0" '
                               'izz="0.01"')  # moments 0, 0.01, 0.02 up to rounding
    robot = ffct.load_robot(write(two_link(l1=tiny, l2=rounded)))
    assert robot.link_masses()["j1"] == 1.0


def test_bad_body_mass_and_fixed_base_link(write):
    text = two_link().replace('<mass value="10.0"/>', '<mass value="ten"/>')
    with pytest.raises(ffct.LinkInertialError, match=r"link 'body' \(moved by joint "
                                                     r"'root_joint'\): <mass value='ten'>"):
        ffct.load_robot(write(text))
    with pytest.raises(ffct.LinkInertialError, match=r"link 'body' \(fixed to the world\)"):
        ffct.load_robot(write(text), base="fixed")
    # a link moved through fixed joints is named with the moving joint that carries it
    more = joint("bracket_joint", "l2", "bracket", "fixed") + link("bracket", inertial("nan"))
    with pytest.raises(ffct.LinkInertialError, match=r"'bracket' \(moved by joint 'j2'\)"):
        ffct.load_robot(write(two_link(more=more)))


def test_urdfdom_would_load_a_bad_mass_as_zero(write):
    """Why ffct reads the masses itself: urdfdom silently drops the link's inertia."""
    path = write(two_link(l1=inertial("abc")))
    assert pin.buildModelFromUrdf(str(path)).inertias[1].mass == 0.0


# ---------------------------------------------------------------- structure
@pytest.mark.parametrize("text, error, message", [
    (robot_xml(joint("j1", "body", "l1", kind="hinge"), link("l1")), ffct.UrdfError,
     r"joint 'j1': type 'hinge' is not a URDF joint type; types are: revolute, continuous"),
    (robot_xml(joint("j1", "body", "arm"), link("l1")), ffct.UrdfError,
     r"joint 'j1' <child>: link 'arm' is not defined"),
    (robot_xml('<joint name="j1" type="fixed"><parent link="body"/></joint>', link("l1")),
     ffct.UrdfError, r"joint 'j1': has no <child link=...>"),
    (robot_xml(joint("j1", "body", "l1"), link("l1"), link("l1")), ffct.UrdfError,
     r"link 'l1': is defined twice"),
    (robot_xml(joint("j1", "body", "l1"), joint("j1", "l1", "l2"), link("l1"), link("l2")),
     ffct.UrdfError, r"joint 'j1': is defined twice"),
    (robot_xml(joint("j1", "body", "l1"), joint("j2", "body", "l1"), link("l1")),
     ffct.UrdfError, r"joint 'j2': link 'l1' is already the child of joint 'j1'"),
    (robot_xml(joint("j1", "body", "l1", axis="0 0 0"), link("l1")), ffct.UrdfError,
     r"joint 'j1' <axis>: the axis is the zero vector"),
    (robot_xml(joint("j1", "body", "l1", axis="0 z 1"), link("l1")), ffct.UrdfError,
     r"joint 'j1' <axis>: xyz='0 z 1' is not 3 finite numbers"),
    (robot_xml(joint("j1", "body", "l1", xyz="nan 0 0"), link("l1")), ffct.UrdfError,
     r"joint 'j1' <origin>: xyz='nan 0 0' is not 3 finite numbers"),
    (robot_xml(joint("j1", "body", "l1", extra='<limit lower="x" upper="1" effort="1" '
                     'velocity="1"/>'), link("l1")), ffct.UrdfError,
     r"joint 'j1' <limit>: lower='x' is not a finite number"),
    (robot_xml(joint("j1", "body", "l1"), link("l1"), link("loose")), ffct.RobotFileError,
     r"2 root links \(body, loose\); every link but one must be the child of a joint"),
    (robot_xml(joint("j1", "body", "l1"), link("l1"), joint("j2", "l2", "l3"), link("l2"),
               joint("j3", "l3", "l2"), link("l3")), ffct.RobotFileError,
     r"links l2, l3 are not connected to the root link 'body' \(their joints form a loop\)"),
    ("<robot name='x'></robot>", ffct.RobotFileError, "the URDF has no <link>"),
    (robot_xml(joint("root_joint", "body", "l1"), link("l1")), ffct.UrdfError,
     r"joint 'root_joint': the name is Pinocchio's for its root joint \(the body joint ffct "
     r"adds for a floating base\); rename the joint"),
    (robot_xml(joint("universe", "body", "l1"), link("l1")), ffct.UrdfError,
     r"joint 'universe': the name is Pinocchio's for its universe; rename the joint"),
    (robot_xml(joint("j1", "body", "l1", kind="planar", axis="1 0 0"), link("l1")),
     ffct.UrdfError, r"joint 'j1' <axis>: xyz='1.0 0.0 0.0': Pinocchio's planar joint moves in "
                     r"the x-y plane of its frame, so its normal must be 0 0 1"),
])
def test_structural_errors_name_the_element(write, text, error, message):
    with pytest.raises(error, match=message):
        ffct.load_robot(write(text))


def test_numbers_are_rewritten_for_urdfdom(write):
    """Tab-separated vectors (valid XML, rejected by urdfdom) load, with the same model."""
    tabbed = two_link().replace('<axis xyz="0 1 0"/>', '<axis xyz="0&#9;1&#9;0"/>')
    with pytest.raises(ValueError):
        pin.buildModelFromUrdf(str(write(tabbed, "tabbed.urdf")))
    a = ffct.load_robot(write(tabbed, "tabbed.urdf")).model
    b = ffct.load_robot(write(two_link(), "plain.urdf")).model
    assert a.joints[a.getJointId("j2")].shortname() == "JointModelRY"
    for j in range(1, a.njoints):
        assert a.jointPlacements[j].isApprox(b.jointPlacements[j], 1e-15)
        assert a.inertias[j].isApprox(b.inertias[j], 1e-15)


def test_elements_that_are_not_dynamics_are_not_read(write):
    """A broken visual or duplicate material (urdfdom rejects both) does not stop a load."""
    bad_visual = inertial() + "<visual><geometry><box/></geometry></visual>"
    text = two_link(l1=bad_visual, more='<material name="m"/><material name="m"/>'
                    '<gazebo reference="l1"><mu1>0.2</mu1></gazebo>')
    path = write(text)
    with pytest.raises(ValueError):
        pin.buildModelFromUrdf(str(path))
    with warnings.catch_warnings():
        warnings.simplefilter("error", ffct.FfctWarning)
        assert ffct.load_robot(path).nv == 8
    assert "visual" not in describe_urdf(path).xml


# ---------------------------------------------------------------- massless links
def test_massless_link_carrying_a_link_with_mass_is_kept(write):
    """A massless intermediate link (a 2-DoF wrist) is exact: aba stays finite."""
    path = write(two_link(l1=""))  # l1 has no inertial: only j2 and l2 hang from it
    robot = ffct.load_robot(path)
    assert robot.link_masses()["j1"] == 0.0 and robot.nv == 8
    rng = np.random.default_rng(0)
    data = robot.model.createData()
    for _ in range(5):
        q = pin.integrate(robot.model, robot.neutral(), rng.uniform(-1, 1, robot.nv))
        v, tau = rng.uniform(-1, 1, robot.nv), rng.uniform(-1, 1, robot.nv)
        qdd = pin.aba(robot.model, data, q, v, tau)
        assert np.all(np.isfinite(qdd))
        np.testing.assert_allclose(pin.rnea(robot.model, data, q, v, qdd), tau, atol=1e-9)


def test_joint_that_moves_no_mass_is_refused_with_the_remedy(write):
    path = write(two_link(l2="", more=joint("j3", "l2", "l3", axis="1 0 0")
                          + '<link name="l3"/>'))
    model = build_model(path)  # j2 and j3 carry only massless links: aba divides by zero
    qdd = pin.aba(model, model.createData(), pin.neutral(model), np.zeros(model.nv),
                  np.ones(model.nv))
    assert not np.all(np.isfinite(qdd))
    message = (r"joint\(s\) 'j2', 'j3' move no mass .* lock them "
               r"\(locked_joints=\['j2', 'j3'\]\) or give their links mass")
    with pytest.raises(ffct.MasslessJointError, match=message) as err:
        ffct.load_robot(path)
    assert err.value.joints == ("j2", "j3")
    robot = ffct.load_robot(path, locked_joints=["j2", "j3"])
    assert robot.nv == 7
    with pytest.raises(ffct.MasslessJointError, match="'j2', 'j3'"):
        ffct.Robot(model, "free-flyer")  # the same check for a model built elsewhere


def test_coaxial_joints_across_a_massless_link_are_refused(write):
    """Two joints about one axis through a massless link: M is singular, no diagonal is 0."""
    text = robot_xml(joint("j1", "body", "l1"), link("l1", ""),
                     joint("j2", "l1", "l2", xyz="0 0 0"), link("l2"))
    with pytest.raises(ffct.MasslessJointError, match="'j1', 'j2'"):
        ffct.load_robot(write(text))
    model = build_model(write(text))  # judged on M scaled to a unit diagonal: any body mass
    model.inertias[1] = pin.Inertia(1e13, np.zeros(3), 1e12 * np.eye(3))
    with pytest.raises(ffct.MasslessJointError, match=r"joint\(s\) 'j1', 'j2' move no mass"):
        ffct.Robot(model, "free-flyer")


POINT = 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'


@pytest.mark.parametrize(("label", "finger"), [
    ("a point mass on its axis", inertial("0.05", POINT, "0 0 0.03")),
    ("a point mass at its origin", inertial("0.05", POINT, "0 0 0")),
    ("a thin rod along its axis", inertial("0.05", 'ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" '
                                          'iyz="0" izz="0"', "0 0 0.03")),
    ("a point mass 1e-9 m off its axis", inertial("0.05", POINT, "1e-9 0 0.03"))])
def test_a_finger_that_moves_no_mass_about_its_axis_is_refused(write, label, finger):
    """Judged by what the finger carries, whatever the body's mass (1 or 1e12 x)."""
    path = write(two_link(more=joint("finger", "l2", "fl", axis="0 0 1", xyz="0.1 0 0")
                          + link("fl", finger)))
    with pytest.raises(ffct.MasslessJointError, match=r"joint\(s\) 'finger' move no mass"):
        ffct.load_robot(path)
    model = build_model(path)
    model.inertias[1] = pin.Inertia(model.inertias[1].mass * 1e12, model.inertias[1].lever,
                                    model.inertias[1].inertia * 1e12)
    with pytest.raises(ffct.MasslessJointError, match=r"joint\(s\) 'finger' move no mass"):
        ffct.Robot(model, "free-flyer")
    robot = ffct.load_robot(path, locked_joints=["finger"])
    robot.with_scaled_masses(body=1e12)  # the remedy holds in the heavy-body limit


def test_a_finger_with_mass_off_its_axis_is_kept_beside_a_heavy_body(write):
    """5 g at 1 cm from the axis (5e-7 kg m^2) beside a body of 1e13 kg: it moves mass."""
    path = write(two_link(more=joint("finger", "l2", "fl", axis="0 0 1", xyz="0.1 0 0")
                          + link("fl", inertial("0.005", POINT, "0.01 0 0"))))
    robot = ffct.load_robot(path).with_scaled_masses(body=1e12)
    assert robot.model.inertias[1].mass == pytest.approx(1e13)
    data = robot.model.createData()
    q, v = robot.neutral(), np.zeros(robot.nv)
    tau = np.zeros(robot.nv)
    tau[-1] = 1e-7  # [N m] about the finger's axis
    qdd = pin.aba(robot.model, data, q, v, tau)
    np.testing.assert_allclose(pin.rnea(robot.model, data, q, v, qdd), tau, atol=1e-20)
    assert 0.2 <= qdd[-1] < 0.21  # 1e-7 / 5e-7, a little more as the arm gives way
    mass = pin.crba(robot.model, data, q)
    assert mass[-1, -1] == pytest.approx(0.005 * 0.01**2, rel=1e-12)
    # the check it replaces judged that diagonal against the largest one (the body's)
    assert mass[-1, -1] < 1e-12 * np.diag(mass).max()
    with pytest.raises(ffct.MasslessJointError, match="'finger'"):  # without its 5 g
        ffct.Robot(_without_finger_mass(robot.model), "free-flyer")


def _without_finger_mass(model: pin.Model) -> pin.Model:
    """The model with its last link massless (a finger that carries nothing)."""
    model = model.copy()
    model.inertias[model.njoints - 1] = pin.Inertia.Zero()
    return model


def test_romeo_fingers_mimic_the_hands():
    """example-robot-data's romeo: 22 massless fingers mimic the two massless hands."""
    from ffct.catalog import example_robot_urdf

    with pytest.raises(ffct.MimicJointError,
                       match=r"LFinger12 = 1 \* LHand \+ 0.*locked_joints=\['LHand', 'RHand'\] "
                             r"\(the 22 mimic joint\(s\)"):
        ffct.load_robot(example_robot_urdf("romeo"), keep_joints=["LHand", "RHand"])
    auto = ffct.load_robot(example_robot_urdf("romeo"))  # the hands locked as grippers
    assert {"LHand", "RHand", "LFinger12", "RFinger12"} <= set(auto.locked)
    robot = ffct.load_robot(example_robot_urdf("romeo"), locked_joints=["LHand", "RHand"],
                            endpoints={"left": "LHand", "right": "RHand"})
    assert robot.nv == 37 and [a.dof for a in robot.arms] == [8, 8]
    data = robot.model.createData()
    qdd = pin.aba(robot.model, data, robot.neutral(), np.zeros(robot.nv), np.ones(robot.nv))
    assert np.all(np.isfinite(qdd))


# ---------------------------------------------------------------- mimic joints
def _gripper(write, mimic: str = '<mimic joint="finger_a" multiplier="-2" offset="0.01"/>'):
    fingers = (joint("finger_a", "l2", "fa", "prismatic", "0 1 0", "0.1 0 0",
                     LIMIT) + link("fa")
               + joint("finger_b", "l2", "fb", "prismatic", "0 1 0", "0.1 0 0", LIMIT + mimic)
               + link("fb"))
    return write(two_link(more=fingers))


def test_mimic_joint_is_locked_with_its_leader(write):
    path = _gripper(write)
    with pytest.raises(ffct.MimicJointError,
                       match=r"joint 'finger_b' mimics joint 'finger_a': finger_b = -2 \* "
                             r"finger_a \+ 0.01; .*does not support mimic joints.* "
                             r"locked_joints=\['finger_a'\]"):
        ffct.load_robot(path, endpoints={"arm": "tip"}, keep_joints="finger_b")
    auto = ffct.load_robot(path, endpoints={"arm": "tip"})  # locked as a gripper
    assert auto.joint_names == ("j1", "j2")
    assert auto.locked == {"finger_a": 0.0, "finger_b": pytest.approx(0.01)}
    assert auto.notes == ("locked 2 gripper joint(s): finger_a=0 m, finger_b=0.01 m; "
                          "--keep-joint NAME keeps one free",)
    robot = ffct.load_robot(path, endpoints={"arm": "tip"}, locked_joints={"finger_a": 0.02})
    assert robot.joint_names == ("j1", "j2")
    q = robot.neutral()
    fa, fb = (robot.frame_placement(q, f).translation for f in ("fa", "fb"))
    l2 = robot.frame_placement(q, "l2")
    np.testing.assert_allclose(l2.actInv(fa), [0.1, 0.02, 0.0], atol=1e-12)
    np.testing.assert_allclose(l2.actInv(fb), [0.1, -2 * 0.02 + 0.01, 0.0], atol=1e-12)


def test_mimic_joint_cannot_be_locked_alone_or_against_its_leader(write):
    path = _gripper(write)
    with pytest.raises(ffct.MimicJointError, match="cannot be locked while 'finger_a' moves"):
        ffct.load_robot(path, endpoints={"arm": "tip"}, locked_joints=["finger_b"])
    with pytest.raises(ffct.MimicJointError,
                       match=r"locked at 0.5 but its leader's value 0 implies -2 \* 0 \+ 0.01 = "
                             r"0.01; lock only 'finger_a'"):
        ffct.load_robot(path, endpoints={"arm": "tip"},
                        locked_joints={"finger_a": 0.0, "finger_b": 0.5})
    robot = ffct.load_robot(path, endpoints={"arm": "tip"},
                            locked_joints={"finger_a": 0.0, "finger_b": 0.01})
    assert robot.nv == 8


def test_mimic_joints_built_by_pinocchio_are_refused(write):
    model = pin.buildModelFromUrdf(str(_gripper(write)), pin.JointModelFreeFlyer(), True)
    with pytest.raises(ffct.MimicJointError,
                       match="'finger_b' mimics joint 'finger_a'.*does not support mimic"):
        ffct.Robot(model, "free-flyer", endpoints={"arm": "tip"})


def test_mimic_on_a_fixed_joint_has_no_effect(write):
    more = (joint("fixed_finger", "l2", "ff", "fixed", extra='<mimic joint="j1"/>')
            + link("ff"))
    assert ffct.load_robot(write(two_link(more=more)), endpoints=["tip"]).nv == 8


# ---------------------------------------------------------------- locked joints
def test_locked_joints_string_and_values():
    path = urdf_dir() / "planar_two_arm.urdf"
    one = ffct.load_robot(path, base="planar", locked_joints="right_elbow")
    assert one.nv == 6 and "right_elbow" not in one.joint_names
    with pytest.raises(ffct.ConfigurationError, match="right_elbow: locked value must be "
                                                      "finite, got nan"):
        ffct.load_robot(path, base="planar", locked_joints={"right_elbow": float("nan")})
    with pytest.raises(ffct.ConfigurationError, match="right_elbow: locked value must be a "
                                                      "number, got 'abc'"):
        ffct.load_robot(path, base="planar", locked_joints={"right_elbow": "abc"})
    with pytest.raises(ffct.ConfigurationError, match="joint names must be strings, got 3"):
        ffct.load_robot(path, base="planar", locked_joints=[3])
    deg = ffct.robot.lock_joints(one.model, {"left_elbow": 90.0}, degrees=True)
    rad = ffct.robot.lock_joints(one.model, {"left_elbow": np.pi / 2})
    data_deg, data_rad = deg.createData(), rad.createData()
    pin.framesForwardKinematics(deg, data_deg, pin.neutral(deg))
    pin.framesForwardKinematics(rad, data_rad, pin.neutral(rad))
    tip = deg.getFrameId("left_tip")
    assert data_deg.oMf[tip].isApprox(data_rad.oMf[tip], 1e-12)


# ---------------------------------------------------------------- vendor round-off
def _antenna(inertia: str) -> str:
    """A 1 mg antenna, as tiago's URDF has, on a 10 kg body with a two-link arm."""
    return two_link(more=joint("antenna_joint", "body", "antenna", "fixed")
                    + link("antenna", inertial("0.000001", inertia)))


TIAGO_ANTENNA = ('ixx="0.00000002371" ixy="0.00000006119" ixz="0.00000001179" '
                 'iyy="0.00000002833" iyz="0.00000000774" izz="0.00000003849"')


def test_a_negligible_negative_moment_is_repaired_with_one_warning(write):
    """Tiago's antennas: a moment of -3.5e-8 kg m^2, 1e-8 of the body's 1 kg m^2."""
    with pytest.warns(ffct.UrdfRepairWarning) as record:
        robot = ffct.load_robot(write(_antenna(TIAGO_ANTENNA)))
    repairs = _repairs(record)
    assert len(repairs) == 1
    assert ("link 'antenna' has a negative principal moment -3.53e-08 kg m^2 (its moments: "
            "-3.53e-08, 3.5e-08, 9.09e-08), negligible for this robot (within 1e-06): set to "
            "9.09e-14 kg m^2") in repairs[0]
    body = robot.model.inertias[1]  # the antenna's 1 mg merged into the body
    assert np.linalg.eigvalsh(body.inertia).min() > 0
    assert robot.total_mass == pytest.approx(10.0 + 2.0 + 1e-6)


def test_a_large_negative_moment_is_still_refused(write):
    """-0.1 kg m^2 against the body's 1 kg m^2: not round-off."""
    bad = 'ixx="0.01" ixy="0.11" ixz="0" iyy="0.01" iyz="0" izz="0.02"'
    with pytest.raises(ffct.LinkInertialError, match="link 'antenna'.*principal moments are "
                                                     "-0.1, 0.02, 0.12"):
        ffct.load_robot(write(_antenna(bad)))


def test_exporters_ways_of_writing_no_limit_are_repaired(write):
    """Lower == upper, or neither (both 0 by the URDF default): a joint that cannot move."""
    text = two_link(j1='<limit lower="0" upper="0" effort="1" velocity="1"/>',
                    j2='<limit effort="1" velocity="1"/>')
    with pytest.warns(ffct.UrdfRepairWarning) as record:
        robot = ffct.load_robot(write(text), endpoints=["tip"])
    repairs = _repairs(record)
    assert any("joint 'j1' <limit> has lower == upper (0), a range in which it cannot move"
               in r for r in repairs)
    assert any("joint 'j2' <limit> has no lower and no upper (the URDF default: both 0)" in r
               for r in repairs)
    assert np.all(robot.model.upperPositionLimit[7:] > 1e300)


def test_a_mimic_of_an_undefined_joint_is_ignored(write):
    text = two_link(j2=LIMIT + '<mimic joint="index_q1"/>')
    with pytest.warns(ffct.UrdfRepairWarning, match="joint 'j2' <mimic> follows joint "
                                                     "'index_q1', which is not defined"):
        robot = ffct.load_robot(write(text), endpoints=["tip"])
    assert robot.joint_names == ("j1", "j2")
