"""SPART (spartpy) as a peer: equal torques, dynamics, and forward dynamics driven by ffct."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.controllers import FullOrderController
from ffct.peers import (
    PeerModelError,
    SpartFullOrderController,
    SpartModel,
    spart_urdf,
)
from ffct.tasks import EndpointTask, endpoint_tasks

SPARTpy = pytest.importorskip("SPARTpy", reason="spartpy not installed (extra 'peers')")

N_STATES = 6


@pytest.fixture(scope="module")
def spart_robot():
    try:
        with warnings.catch_warnings():  # one warning per repair, tested by the robot tests
            warnings.simplefilter("ignore")
            return ffct.load_robot(spart_urdf())
    except ffct.RobotFileError:
        pytest.skip("ffct cannot load SPART's bundled URDF yet (revolute joints without "
                    "<limit>)")


def random_states(robot, task_dim, seed, count=N_STATES):
    """Random (q, v, a): any body pose, joint angles in [-pi, pi], rates ~ 0.5 rad/s."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = pin.neutral(robot.model)
        q[:3] = rng.standard_normal(3)
        quat = rng.standard_normal(4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.uniform(-np.pi, np.pi, robot.nq - 7)
        yield q, 0.5 * rng.standard_normal(robot.nv), rng.standard_normal(task_dim)


def within(a, b, tol):
    """|a - b| <= tol relative to the larger magnitude (at least 1)."""
    return np.abs(a - b).max() <= tol * max(1.0, np.abs(b).max())


@pytest.mark.parametrize("which", ["spacecraft-7dof", "spacecraft-dual-7dof", "spart"])
def test_spart_torques_equal_full_order(which, request):
    robot = (request.getfixturevalue("spart_robot") if which == "spart"
             else ffct.load(which))
    tasks = endpoint_tasks(robot, "position")
    full = FullOrderController(robot, tasks)
    peer = SpartFullOrderController(robot, tasks)
    for q, v, a in random_states(robot, full.task_dim, seed=1):
        ours = full.compute(q, v, a)
        theirs = peer.compute(q, v, a)
        assert within(theirs.tau, ours.tau, 1e-9)
        assert np.abs(theirs.body_force).max() < 1e-9 * max(1.0, np.abs(ours.tau).max())


def test_spart_pose_task_torques_equal_full_order(spart_robot):
    tasks = endpoint_tasks(spart_robot, "pose")
    full = FullOrderController(spart_robot, tasks)
    peer = SpartFullOrderController(spart_robot, tasks)
    for q, v, a in random_states(spart_robot, 6, seed=2):
        assert within(peer.compute(q, v, a).tau, full.compute(q, v, a).tau, 1e-9)


@pytest.mark.parametrize("which", ["spacecraft-7dof", "spacecraft-dual-7dof", "spart"])
def test_spart_mass_matrix_and_bias_equal_pinocchio(which, request):
    robot = (request.getfixturevalue("spart_robot") if which == "spart"
             else ffct.load(which))
    model, data = robot.model, robot.model.createData()
    sp = SpartModel(robot)
    for q, v, _ in random_states(robot, 0, seed=3):
        k = sp.kinematics(sp.state(q, v))
        h_spart = sp.mass_matrix(k)
        c0, cm = sp.inverse_dynamics(k, *sp.accelerations(k, np.zeros(6), np.zeros(sp.n_q)))
        t = sp.velocity_map(q)
        h = pin.crba(model, data, q)
        assert within(t.T @ h_spart @ t, h, 1e-12)
        bias = t.T @ (np.concatenate([c0, cm]) + h_spart @ sp.acceleration_offset(q, v))
        assert within(bias, pin.nonLinearEffects(model, data, q, v), 1e-12)


def test_spart_state_places_the_base_centre_of_mass_and_the_endpoint(spart_robot):
    sp = SpartModel(spart_robot)
    model, data = spart_robot.model, spart_robot.model.createData()
    frame = spart_robot.arms[0].endpoint
    lid, offset = sp.point(frame)
    for q, v, _ in random_states(spart_robot, 0, seed=4, count=2):
        s = sp.state(q, v)
        k = sp.kinematics(s)
        pin.forwardKinematics(model, data, q, v)
        body = data.oMi[1]
        assert np.allclose(s.r0, body.act(spart_robot.body_com), atol=1e-12)
        rp, _ = sp.point_motion(k, lid, offset, np.zeros(6), np.zeros((6, sp.n)))
        place = pin.updateFramePlacement(model, data, spart_robot.frame_id(frame))
        assert np.allclose(rp, place.translation, atol=1e-12)
        # SPART's base twist [omega (base frame); r0_dot (inertial)], from Pinocchio's
        com_velocity = body.rotation @ data.v[1].linear + body.rotation @ np.cross(
            data.v[1].angular, spart_robot.body_com)
        assert np.allclose(s.u0, np.concatenate([data.v[1].angular, com_velocity]))


def _momentum_rate(sp, k, t0dot, tldot):
    """Linear and angular (about the inertial origin) momentum rate, from SPART's twists."""
    r, rd = sp.sp_robot, k
    terms_lin = [r.base_link_mass * t0dot[3:]]
    w0 = rd.t0[:3]
    terms_ang = [rd.I0 @ t0dot[:3], np.cross(w0, rd.I0 @ w0),
                 r.base_link_mass * np.cross(k.state.r0, t0dot[3:])]
    for i, link in enumerate(r.links):
        w = rd.tL[:3, i]
        terms_lin.append(link.mass * tldot[3:, i])
        terms_ang += [rd.Im[i] @ tldot[:3, i], np.cross(w, rd.Im[i] @ w),
                      link.mass * np.cross(rd.rL[:, i], tldot[3:, i])]
    scale = sum(np.abs(t).max() for t in terms_lin + terms_ang)
    return np.concatenate([sum(terms_lin), sum(terms_ang)]), scale


@pytest.mark.parametrize("which,kind", [("spacecraft-7dof", "position"),
                                        ("spacecraft-7dof", "pose"), ("spart", "position"),
                                        ("spart", "pose")])
def test_ffct_torques_drive_spart_forward_dynamics_to_the_task(which, kind, request):
    robot = (request.getfixturevalue("spart_robot") if which == "spart"
             else ffct.load(which))
    tasks = endpoint_tasks(robot, kind)
    full = FullOrderController(robot, tasks)
    sp = SpartModel(robot)
    frame = tasks[0].frame
    lid, offset = sp.point(frame)
    rows = [(r + 3) % 6 for r in tasks[0].bind(robot).rows]
    for q, v, a in random_states(robot, full.task_dim, seed=5):
        tau = full.compute(q, v, a).tau
        k = sp.kinematics(sp.state(q, v))
        taum = tau[sp.tau_index]  # SPART's q_id order
        u0dot, umdot = sp.forward_dynamics(k, np.zeros(6), taum)
        t0dot, tldot = sp.accelerations(k, u0dot, umdot)
        _, accel = sp.point_motion(k, lid, offset, t0dot, tldot)
        assert np.abs(accel[rows] - a).max() < 1e-8
        rate, scale = _momentum_rate(sp, k, t0dot, tldot)
        assert np.abs(rate).max() < 1e-8 * scale


def test_spartpy_inverse_dynamics_drops_links_numbered_past_n_q(spart_robot):
    # SPARTpy 1.1.3's ID_C sums the wrenches of links 1..n_q only; SpartModel declares
    # n_q = n to include them all. If SPARTpy fixes this, the workaround can go.
    sp = SpartModel(spart_robot)
    assert sp.n == sp.n_q + 1  # Link_EE (2 kg), on a fixed joint, is link n
    raw = SPARTpy.SPART(sp.sp_robot)
    q, v, _ = next(random_states(spart_robot, 0, seed=6))
    k = sp.kinematics(sp.state(q, v))
    t0dot, tldot = sp.accelerations(k, np.zeros(6), np.zeros(sp.n_q))
    tau0, taum = sp.inverse_dynamics(k, t0dot, tldot)
    raw0, rawm = raw.inverse_dynamics(np.zeros(6), np.zeros((6, sp.n)), k.t0, k.tL, t0dot,
                                      tldot, k.P0, k.pm, k.I0, k.Im, k.Bij, k.Bi0)
    assert np.abs(raw0 - tau0).max() > 1e-3
    t = sp.velocity_map(q)
    ours = t.T @ (np.concatenate([tau0, taum])
                  + sp.mass_matrix(k) @ sp.acceleration_offset(q, v))
    pin_bias = pin.nonLinearEffects(spart_robot.model, spart_robot.model.createData(), q, v)
    assert within(ours, pin_bias, 1e-12)


# ------------------------------------------------------------------ what SPART cannot model


def test_spart_rejects_a_planar_robot():
    with pytest.raises(PeerModelError, match="the SPART peer models free-flyers only; robot "
                       "'planar-two-arm' has base 'planar'"):
        SpartModel(ffct.load("planar-two-arm"))


def test_spart_rejects_a_robot_without_its_urdf():
    robot = ffct.load("spacecraft-7dof")
    bare = ffct.Robot.from_model(robot.model, "free-flyer", name="bare")
    with pytest.raises(PeerModelError, match="loads the robot from its URDF file, but '.*' "
                       "is not a file; pass urdf="):
        SpartModel(bare)


def test_spart_rejects_a_robot_changed_after_loading():
    robot = ffct.load("spacecraft-7dof")
    heavy = robot.with_payload("arm_tool", mass=6.9)
    with pytest.raises(PeerModelError, match=r"weighs 424 kg, ffct's robot 430\.9 kg "
                       r"\(payloads or scaled masses"):
        SpartModel(heavy)
    locked = ffct.load_robot(robot.source, locked_joints=["arm_joint7"])
    with pytest.raises(PeerModelError, match=r"has moving joints \[.*'arm_joint7'\], ffct's "
                       r"robot has \[.*'arm_joint6'\] \(locked joints"):
        SpartModel(locked)


def test_spart_rejects_a_urdf_it_cannot_parse(tmp_path):
    robot = ffct.load("spacecraft-7dof")
    text = robot.source and open(robot.source).read()
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace('type="revolute"', 'type="planar"', 1))
    with pytest.raises(PeerModelError, match="SPART cannot read '.*bad.urdf': Joint type "
                       "'planar' not supported"):
        SpartModel(robot, urdf=bad)


BRANCHING = """<robot name="branching">
  <link name="body"><inertial><mass value="10"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  {links}
</robot>"""
LINK = """<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l{i}"><inertial><mass value="1"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"""


def test_spart_rejects_a_branching_arm(tmp_path):
    # l1 carries both l2 and l3: l3's parent is neither the base nor link 2
    links = [LINK.format(i=1, parent="body"), LINK.format(i=2, parent="l1"),
             LINK.format(i=3, parent="l1")]
    path = tmp_path / "branching.urdf"
    path.write_text(BRANCHING.format(links="\n  ".join(links)))
    robot = ffct.load_robot(path, endpoints=["l2", "l3"])
    with pytest.raises(PeerModelError, match="link 3 of '.*' hangs from link 1 "
                       r"\(a branching arm\)"):
        SpartModel(robot)


def test_spart_rejects_unknown_frames_and_too_many_rows():
    robot = ffct.load("spacecraft-7dof")
    with pytest.raises(PeerModelError, match="frame 'root_joint' is no link or joint of "
                       "'.*'; links are: arm_link1, "):
        SpartFullOrderController(robot, [EndpointTask("root_joint", "position")])
    tasks = [EndpointTask("arm_tool", "pose"), EndpointTask("arm_link5", "pose")]
    with pytest.raises(PeerModelError, match="SPART full-order: 12 task rows for 7 joints"):
        SpartFullOrderController(robot, tasks)


def test_spart_task_on_a_joint_frame_is_its_child_link():
    robot = ffct.load("spacecraft-7dof")
    sp = SpartModel(robot)
    (lid_joint, off_joint), (lid_link, off_link) = sp.point("arm_joint4"), sp.point("arm_link4")
    assert lid_joint == lid_link == sp.link_id["arm_link4"]
    assert np.allclose(off_joint, off_link)
