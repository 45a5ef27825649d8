"""Drake as a peer: equal torques and equal dynamics on a MultibodyPlant from the same URDF."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct.controllers import FullOrderController
from ffct.peers import DrakeFullOrderController, DrakeModel, PeerModelError
from ffct.tasks import EndpointTask, endpoint_tasks

pytest.importorskip("pydrake", reason="drake not installed (extra 'peers')")


@pytest.fixture(scope="module")
def spart_robot():
    pytest.importorskip("SPARTpy", reason="spartpy not installed (extra 'peers')")
    from ffct.peers import spart_urdf
    try:
        with warnings.catch_warnings():  # one warning per repair, tested by the robot tests
            warnings.simplefilter("ignore")
            return ffct.load_robot(spart_urdf())
    except ffct.RobotFileError:
        pytest.skip("ffct cannot load SPART's bundled URDF yet (revolute joints without "
                    "<limit>)")


def random_states(robot, task_dim, seed, count=6):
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


def load(which, request):
    return request.getfixturevalue("spart_robot") if which == "spart" else ffct.load(which)


@pytest.mark.parametrize("which,kind", [("spacecraft-7dof", "position"),
                                        ("spacecraft-7dof", "pose"),
                                        ("spacecraft-dual-7dof", "position"),
                                        ("spart", "position")])
def test_drake_torques_equal_full_order(which, kind, request):
    robot = load(which, request)
    tasks = endpoint_tasks(robot, kind)
    full = FullOrderController(robot, tasks)
    peer = DrakeFullOrderController(robot, tasks)
    for q, v, a in random_states(robot, full.task_dim, seed=11):
        ours = full.compute(q, v, a)
        theirs = peer.compute(q, v, a)
        assert within(theirs.tau, ours.tau, 1e-9)
        assert np.abs(theirs.body_force).max() < 1e-9 * max(1.0, np.abs(ours.tau).max())


@pytest.mark.parametrize("which", ["spacecraft-7dof", "spacecraft-dual-7dof", "spart"])
def test_drake_dynamics_equal_pinocchio(which, request):
    robot = load(which, request)
    model, data = robot.model, robot.model.createData()
    dm = DrakeModel(robot)
    plant, ctx = dm.plant, dm.context
    for q, v, a in random_states(robot, robot.nv, seed=12):
        dm.set_state(q, v)
        t = dm.velocity_map(q)
        mass = plant.CalcMassMatrix(ctx)
        assert within(t.T @ mass @ t, pin.crba(model, data, q), 1e-12)
        bias = t.T @ (plant.CalcBiasTerm(ctx) + mass @ dm.acceleration_offset(q, v))
        assert within(bias, pin.nonLinearEffects(model, data, q, v), 1e-12)
        vdot = t @ a + dm.acceleration_offset(q, v)
        force = plant.CalcInverseDynamics(ctx, vdot, dm.forces)
        assert within(t.T @ force, pin.rnea(model, data, q, v, a), 1e-12)


def test_drake_state_places_the_endpoint():
    robot = ffct.load("spacecraft-dual-7dof")
    dm = DrakeModel(robot)
    model, data = robot.model, robot.model.createData()
    for q, v, _ in random_states(robot, 0, seed=13, count=2):
        dm.set_state(q, v)
        pin.framesForwardKinematics(model, data, q)
        for arm in robot.arms:
            pose = dm.frame(arm.endpoint).CalcPoseInWorld(dm.context)
            place = data.oMf[robot.frame_id(arm.endpoint)]
            assert np.allclose(pose.translation(), place.translation, atol=1e-12)
            assert np.allclose(pose.rotation().matrix(), place.rotation, atol=1e-12)


def test_drake_task_on_a_joint_frame_is_its_child_link():
    dm = DrakeModel(ffct.load("spacecraft-7dof"))
    assert dm.frame("arm_joint4").body().name() == "arm_link4"


def test_drake_rejects_what_it_cannot_model(tmp_path):
    robot = ffct.load("spacecraft-7dof")
    with pytest.raises(PeerModelError, match="the Drake peer models free-flyers only"):
        DrakeModel(ffct.load("planar-two-arm"))
    heavy = robot.with_payload("arm_tool", mass=6.9)
    with pytest.raises(PeerModelError, match=r"the Drake model of 'spacecraft-7dof' weighs "
                       r"424 kg, ffct's robot 430\.9 kg"):
        DrakeModel(heavy)
    bad = tmp_path / "bad.urdf"
    bad.write_text(open(robot.source).read().replace("<robot", "<robt", 1))
    with pytest.raises(PeerModelError, match="Drake cannot read '.*bad.urdf': "):
        DrakeModel(robot, urdf=bad)
    with pytest.raises(PeerModelError, match="frame 'root_joint' is no link or joint of "
                       "'.*'; links are: arm_link1, "):
        DrakeFullOrderController(robot, [EndpointTask("root_joint", "position")])
    tasks = [EndpointTask("arm_tool", "pose"), EndpointTask("arm_link5", "pose")]
    with pytest.raises(PeerModelError, match="Drake full-order: 12 task rows for 7 joints"):
        DrakeFullOrderController(robot, tasks)


def test_drake_rejects_a_urdf_with_two_floating_bodies(tmp_path):
    robot = ffct.load("spacecraft-7dof")
    text = open(robot.source).read()
    cut = text.index('<joint name="arm_joint1"')  # the arm, without its mount joint
    end = text.index("</joint>", cut) + len("</joint>")
    two = tmp_path / "two.urdf"
    two.write_text(text[:cut] + text[end:])
    with pytest.raises(PeerModelError, match="Drake found 2 floating bodies in '.*two.urdf'; "
                       r"the peer needs exactly one \(the robot body\)"):
        DrakeModel(robot, urdf=two)
