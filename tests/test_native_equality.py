"""The compiled step computes the Python reference's torques, to round-off x conditioning.

Every controller on both backends (``backend="python"`` and ``"native"``), on random
states of every catalog robot (and two fixed-base ones), every task kind and row
source, with the options that change the rows, the columns or the rule: the torques
and accelerations differ by at most ``PATH_C * eps * kappa`` of the inertia forces
(:mod:`roundoff`: ``kappa`` the solve's condition estimate, squared for a least-norm
solve), on states near the ready pose and on states anywhere (angles uniform in
[-pi, pi]); singular and near-singular states give the same verdicts, except where
the estimate is within round-off of the limit.
"""

from __future__ import annotations

import zlib

import numpy as np
import pinocchio as pin
import pytest
from roundoff import (
    EPS,
    ESTIMATE_FACTOR,
    assert_paths_agree,
    inertial_scale,
    kappa,
    least_norm_solve,
)
from test_cooperative import systems  # noqa: F401  (the cooperative systems fixture)

import ffct
from ffct import _native
from ffct.catalog import urdf_dir
from ffct.controllers import (
    FixedBaseController,
    FullOrderController,
    KnownBodyAccelerationController,
    Posture,
    SimplifiedController,
    VelocityNeglectingController,
)
from ffct.controllers.cooperative import (
    CooperativeFullOrderController,
    CooperativeSimplifiedController,
)
from ffct.spacecraft import family_name
from ffct.tasks import BodyTask, CenterOfMassTask, EndpointTask, RelativePoseTask, endpoint_tasks

pytestmark = pytest.mark.skipif(not _native.available, reason=_native.reason)

ROBOTS = {name: ffct.load(name) for name in ffct.names()}
ROBOTS.update({f"{name} (fixed)": ffct.load_robot(urdf_dir() / f"{name}.urdf", base="fixed")
               for name in ("planar_two_arm", "spacecraft_dual_7dof")})

FREE = {
    "simplified": SimplifiedController,
    "simplified-joint": lambda r, t, **o: SimplifiedController(r, t, split_arms=False, **o),
    "known-body-accel": lambda r, t, **o: KnownBodyAccelerationController(
        r, t, body_accel=0.3 * np.cos(np.arange(r.body_nv)), **o),
    "no-body-velocity": VelocityNeglectingController,
    "full-augmented": FullOrderController,
    "full-structured": lambda r, t, **o: FullOrderController(r, t, method="structured", **o),
    "full-thrusters": lambda r, t, **o: FullOrderController(r, t, thrusters=True, **o),
}
FIXED = {"fixed-base": FixedBaseController, "simplified": SimplifiedController}


def planar(robot: ffct.Robot) -> bool:
    return robot.base == "planar" or robot.name.startswith("planar")


def kinds(robot: ffct.Robot) -> tuple[str, ...]:
    return ("xy",) if planar(robot) else ("position", "pose")


CASES = [(name, kind, ctl) for name, robot in ROBOTS.items() for kind in kinds(robot)
         for ctl in (FIXED if robot.base == "fixed" else FREE)]


def states(robot: ffct.Robot, seed: int, count: int = 3):
    rng = np.random.default_rng(seed)
    if robot.base == "fixed":
        q0 = robot.q_from_angles({j: 40.0 * (-1) ** i for i, j in enumerate(robot.joint_names)},
                                 degrees=True)
    else:
        q0 = ffct.ready_configuration(robot)
    for _ in range(count):
        q = pin.integrate(robot.model, q0, 0.3 * rng.standard_normal(robot.nv))
        yield q, 0.5 * rng.standard_normal(robot.nv), rng


def both(make, robot, tasks, **options):
    """The controller on the Python reference and on the compiled step."""
    ref, nat = make(robot, tasks, backend="python", **options), make(robot, tasks, **options)
    assert (ref.backend, nat.backend) == ("python", "native")
    return ref, nat


def assert_same(ref, nat, q, v, a, **inputs):
    """Round-off x conditioning: ``PATH_C eps kappa`` of the inertia forces (:mod:`roundoff`).

    Returns the two results and the torque difference in units of ``eps kappa scale``.
    """
    r, n = ref.compute(q, v, a, **inputs), nat.compute(q, v, a, **inputs)
    assert type(r) is type(n)
    k = kappa(ref, ref.solve(ref.equation(q, v, a, **inputs)).cond)
    scale = inertial_scale(ref.model, q, v, r.qdd, r.generalized_force)
    diff = assert_paths_agree(n.generalized_force, r.generalized_force, k, scale, "torque")
    assert_paths_agree(n.qdd, r.qdd, k, max(1.0, np.abs(r.qdd).max()), "qdd")
    return r, n, diff / (EPS * k)


def outcome(controller, *args, **inputs):
    try:
        controller.compute(*args, **inputs)
    except ffct.FfctError as exc:
        return type(exc).__name__, str(exc).split("(condition number")[0]
    return "solved", ""


def same_verdict(ref, nat, q, v, a, **inputs) -> str:
    """Both backends' verdict ("solved" or the error's class), asserted equal.

    The error class and the message up to its number; where the reference's condition
    estimate is within ESTIMATE_FACTOR of the limit the two estimators may disagree
    (:data:`roundoff.ESTIMATE_FACTOR`), and either verdict is right.
    """
    verdict, other = outcome(ref, q, v, a, **inputs), outcome(nat, q, v, a, **inputs)
    if other != verdict:
        cond = ref.solve(ref.equation(q, v, a, **inputs)).cond
        near = ref.cond_limit / ESTIMATE_FACTOR <= cond <= ref.cond_limit * ESTIMATE_FACTOR
        assert near and {verdict[0], other[0]} == {"solved", "SingularConfigurationError"}, \
            (verdict, other, cond)
        return "near the limit"
    return verdict[0]


def check(ref, nat, robot, seed):
    """Equal results on random states, or the same error (an ill-posed task set)."""
    solved = 0
    for i, (q, v, rng) in enumerate(states(robot, seed)):
        a = rng.standard_normal(ref.task_dim)
        inputs = {}
        if i == 1 and "momentum_rate" in ref.inputs:
            inputs["momentum_rate"] = rng.standard_normal(ref.n_momentum)
        if i == 1 and "body_accel" in ref.inputs:
            inputs["body_accel"] = rng.standard_normal(robot.body_nv)
        if same_verdict(ref, nat, q, v, a, **inputs) == "solved":
            assert_same(ref, nat, q, v, a, **inputs)
            solved += 1
    return solved


@pytest.mark.parametrize(("name", "kind", "controller"), CASES)
def test_every_robot_kind_and_controller(name, kind, controller):
    robot = ROBOTS[name]
    makers = FIXED if robot.base == "fixed" else FREE
    ref, nat = both(makers[controller], robot, endpoint_tasks(robot, kind))
    assert check(ref, nat, robot, seed=zlib.crc32(f"{name}{kind}{controller}".encode())) == 3


def anywhere(robot: ffct.Robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A state anywhere: joint angles uniform in [-pi, pi] (limits ignored).

    The body's pose is random too; every rate is uniform in [-1, 1] (rad/s, m/s).
    """
    q = pin.neutral(robot.model)
    if robot.base == "free-flyer":
        quat = rng.standard_normal(4)
        q[:7] = np.r_[rng.uniform(-1.0, 1.0, 3), quat / np.linalg.norm(quat)]
    elif robot.base == "planar":
        theta = rng.uniform(-np.pi, np.pi)
        q[:4] = np.r_[rng.uniform(-1.0, 1.0, 2), np.cos(theta), np.sin(theta)]
    q[robot.body_nq:] = rng.uniform(-np.pi, np.pi, robot.model.nq - robot.body_nq)
    return q, rng.uniform(-1.0, 1.0, robot.nv)


def check_anywhere(name: str, kind: str, controller: str, count: int) -> list[float]:
    """Torque differences on ``count`` states anywhere, in units of eps kappa scale."""
    robot = ROBOTS[name]
    makers = FIXED if robot.base == "fixed" else FREE
    ref, nat = both(makers[controller], robot, endpoint_tasks(robot, kind))
    # the bound's kappa reads the solve from the rule; the compiled step names its solver
    assert least_norm_solve(ref) == ("least-norm" in _native.step_for(nat).solver)
    rng = np.random.default_rng(zlib.crc32(f"anywhere {name}{kind}{controller}".encode()))
    ratios = []
    for _ in range(count):
        q, v = anywhere(robot, rng)
        a = rng.standard_normal(ref.task_dim)
        if same_verdict(ref, nat, q, v, a) == "solved":
            ratios.append(assert_same(ref, nat, q, v, a)[2])
    return ratios


@pytest.mark.parametrize(("name", "kind", "controller"), CASES)
def test_random_states_anywhere_agree_to_round_off_times_conditioning(name, kind, controller):
    """Angles uniform in [-pi, pi], rates up to 1 rad/s: kappa reaches 1e4 .. 1e7 here."""
    ratios = check_anywhere(name, kind, controller, 20)
    assert len(ratios) >= 18  # singular states are rare: the bound is what is tested


@pytest.mark.slow
@pytest.mark.parametrize(("name", "kind", "controller"), CASES)
def test_many_random_states_anywhere(name, kind, controller):
    """The measurement behind PATH_C (tests/roundoff.py), 400 states per case."""
    assert len(check_anywhere(name, kind, controller, 400)) >= 380


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof", "baxter-free-flyer",
                                  "spacecraft_dual_7dof (fixed)"])
@pytest.mark.parametrize("controller", ["simplified", "full-augmented", "full-structured",
                                        "full-thrusters", "fixed-base"])
@pytest.mark.parametrize("option", ["damping", "posture", "both"])
def test_damping_and_posture(name, controller, option):
    robot = ROBOTS[name]
    makers = FIXED if robot.base == "fixed" else FREE
    if controller not in makers:
        pytest.skip("not a controller for this base")
    q_ref = next(states(robot, 0))[0]
    options = {"damping": {"damping": 0.05},
               "posture": {"posture": Posture(q_ref, kp=4.0, kv=3.0)},
               "both": {"damping": 0.02, "posture": Posture(q_ref, kp=1.0, kv=0.5)}}[option]
    ref, nat = both(makers[controller], robot, endpoint_tasks(robot, kinds(robot)[-1]),
                    **options)
    assert check(ref, nat, robot, seed=5) == 3


def task_sets(robot: ffct.Robot) -> dict[str, list]:
    tips = [a.endpoint for a in robot.arms]
    flat = planar(robot)
    com = CenterOfMassTask("xy" if flat else "position")
    rel = RelativePoseTask(tips[1], tips[0], "xy" if flat else "pose") if len(tips) > 1 \
        else None
    out = {"one arm": [EndpointTask(tips[0], "xy" if flat else "pose")], "com": [com]}
    if rel is not None:
        out["relative"] = [rel]
        out["relative+arm"] = [rel, EndpointTask(tips[0], "xy" if flat else "position")]
    if robot.base != "fixed":
        out["body+arms"] = [BodyTask("xytheta" if flat else "pose"),
                            *endpoint_tasks(robot, "xy" if flat else "position")]
    return out


TASK_CASES = [(name, ts) for name in ("planar-two-arm", "spacecraft-dual-7dof",
                                      "spacecraft_dual_7dof (fixed)")
              for ts in task_sets(ROBOTS[name])]


@pytest.mark.parametrize(("name", "tasks"), TASK_CASES)
def test_row_sources(name, tasks):
    """Centre of mass, relative pose, body and partial task sets, where each is allowed."""
    robot = ROBOTS[name]
    task_list = task_sets(robot)[tasks]
    makers = FIXED if robot.base == "fixed" else FREE
    ran = 0
    for make in makers.values():
        try:
            ref, nat = both(make, robot, task_list)
        except ffct.TaskError:  # e.g. CoM rows under momentum rows, body tasks without columns
            continue
        ran += check(ref, nat, robot, seed=11)
    assert ran >= 3


def test_the_scaling_family_by_arms():
    """Four arms: the structured step solves by arms (the hub) and stays the reference."""
    robot = ffct.load(family_name(4))
    for kind in ("position", "pose"):
        for make in (FREE["full-structured"], FREE["simplified"]):
            ref, nat = both(make, robot, endpoint_tasks(robot, kind))
            assert check(ref, nat, robot, seed=3) == 3


# ---------------------------------------------------------------- cooperative
def closed_states(system, seed, count=3):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = pin.integrate(system.model, system.q_grasp, 0.2 * rng.standard_normal(system.nv))
        q, v = system.project(q, rng.standard_normal(system.nv))
        yield q, v, rng


@pytest.mark.parametrize("name", ["planar", "planar-rigid-point", "dual", "dual-rigid-point"])
@pytest.mark.parametrize("controller", ["simplified", "augmented", "structured"])
@pytest.mark.parametrize("options", [{}, {"load_sharing": "equal", "squeeze": 3.0},
                                     {"damping": 0.05, "posture": "q_grasp"}])
def test_cooperative(systems, name, controller, options):  # noqa: F811
    system = systems[name]
    options = dict(options)
    if options.get("posture") == "q_grasp":
        options["posture"] = Posture(system.q_grasp, kp=2.0)
    kind = "xy" if name == "planar-rigid-point" else None
    if controller == "simplified":
        make = lambda **o: CooperativeSimplifiedController(system, kind, **o)  # noqa: E731
    else:
        make = lambda **o: CooperativeFullOrderController(system, kind, method=controller,  # noqa: E731
                                                          **o)
    ref, nat = make(backend="python", **options), make(**options)
    assert nat.backend == "native"
    for q, v, rng in closed_states(system, seed=7):
        a = rng.standard_normal(ref.task_dim)
        r, n, _ = assert_same(ref, nat, q, v, a)
        scale = np.abs(r.grasp_wrenches).max()
        assert np.abs(n.grasp_wrenches - r.grasp_wrenches).max() <= 1e-11 * scale
        assert abs(n.squeeze - r.squeeze) <= 1e-11 * max(1.0, scale)


# ---------------------------------------------------------------- singular verdicts


@pytest.mark.parametrize("elbow", [0.0, 1e-6, 1e-3, 0.5, 5.0])
@pytest.mark.parametrize("cond_limit", [1e8, 1e4, 100.0])
def test_singular_and_near_singular_verdicts(elbow, cond_limit):
    """The planar robot with its left arm (nearly) stretched: the same verdict on both."""
    robot = ROBOTS["planar-two-arm"]
    q = robot.q_from_angles({"left_shoulder": 30, "left_elbow": elbow, "right_shoulder": -45,
                             "right_elbow": 90}, degrees=True)
    v, a = np.zeros(robot.nv), np.ones(4)
    tasks = endpoint_tasks(robot)
    for make in (SimplifiedController, FREE["full-augmented"], FREE["full-structured"]):
        for damping in (0.0, 0.05):
            ref, nat = both(make, robot, tasks, cond_limit=cond_limit, damping=damping)
            same_verdict(ref, nat, q, v, a)


def test_singular_verdicts_of_the_dual_arm_robot():
    """Stretched 7-DoF arms (elbow joint at 0) under pose tasks, and a fixed base."""
    for name in ("spacecraft-dual-7dof", "spacecraft_dual_7dof (fixed)"):
        robot = ROBOTS[name]
        q = robot.q_from_angles({j: (0.0 if i % 7 == 3 else 20.0)
                                 for i, j in enumerate(robot.joint_names)}, degrees=True)
        v = np.zeros(robot.nv)
        tasks = endpoint_tasks(robot, "pose")
        makers = FIXED if robot.base == "fixed" else FREE
        for make in makers.values():
            for cond_limit in (1e8, 1e3):
                ref, nat = both(make, robot, tasks, cond_limit=cond_limit)
                a = np.ones(ref.task_dim)
                same_verdict(ref, nat, q, v, a)
