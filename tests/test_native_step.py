"""The compiled step itself: its solvers, its checks, the body motions, its timers."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest
from roundoff import ESTIMATE_FACTOR, assert_paths_agree, inertial_scale, kappa

import ffct
from ffct import _native
from ffct.controllers import (
    FixedBaseController,
    FullOrderController,
    KnownBodyAccelerationController,
    Limits,
    SimplifiedController,
)
from ffct.spacecraft import family_name
from ffct.tasks import EndpointTask, endpoint_tasks
from ffct.tasks.base import BoundTask, Rows, Task, TaskState
from ffct.tasks.frame import EndpointTask as _Endpoint

pytestmark = pytest.mark.skipif(not _native.available, reason=_native.reason)

ROBOTS = {name: ffct.load(name) for name in ffct.names()}


def states(robot, seed, count=4, spread=0.3):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = pin.integrate(robot.model, ffct.ready_configuration(robot),
                          spread * rng.standard_normal(robot.nv))
        yield q, 0.5 * rng.standard_normal(robot.nv), rng


def structured(robot, kind, **options):
    return FullOrderController(robot, endpoint_tasks(robot, kind), method="structured",
                               backend="python", **options)


def test_solver_names():
    planar, dual, sc7 = ROBOTS["planar-two-arm"], ROBOTS["spacecraft-dual-7dof"], \
        ROBOTS["spacecraft-7dof"]
    cases = [(SimplifiedController(planar, endpoint_tasks(planar)), "lu,lu"),
             (SimplifiedController(dual, endpoint_tasks(dual, "pose")), "least-norm,least-norm"),
             (FullOrderController(planar, endpoint_tasks(planar)), "lu"),
             (FullOrderController(dual, endpoint_tasks(dual, "pose")), "kkt"),
             (FullOrderController(dual, endpoint_tasks(dual), thrusters=True), "least-norm"),
             (structured(planar, "xy"), "eliminate/lu"),
             (structured(dual, "pose"), "eliminate/least-norm"),
             (structured(ffct.load(family_name(4)), "pose"), "hub/least-norm"),
             (structured(sc7, "pose"), "eliminate/least-norm")]
    for controller, name in cases:
        assert _native.step_for(controller).solver == name
    assert _native.step_for(structured(dual, "pose"), method="hub").solver == "hub/least-norm"
    assert _native.step_for(structured(planar, "xy"), method="hub").solver == "hub/lu"
    assert _native.step_for(structured(sc7, "pose"), method="hub").solver == "hub/least-norm"


CASES = [(name, kind) for name, robot in ROBOTS.items()
         for kind in (("xy",) if robot.base == "planar" else ("position", "pose"))]


@pytest.mark.parametrize(("name", "kind"), [*CASES, (family_name(4), "pose")])
@pytest.mark.parametrize("damping", [0.0, 0.05])
def test_hub_equals_dense_elimination_and_bounds_its_estimate(name, kind, damping):
    """By arms or densely, the same accelerations; the hub's estimate bounds the reference's."""
    robot = ROBOTS.get(name) or ffct.load(name)
    ref = structured(robot, kind, damping=damping)
    hub = _native.step_for(ref, method="hub")
    dense = _native.step_for(ref, method="eliminate")
    for q, v, rng in states(robot, seed=3):
        a = rng.standard_normal(ref.task_dim)
        f1, qdd1, cond_hub, _ = hub.compute(q, v, a)
        f2, qdd2, cond_dense, _ = dense.compute(q, v, a)
        reference = ref.solve(ref.equation(q, v, a)).cond
        assert_paths_agree(f1, f2, kappa(ref, reference),
                           inertial_scale(robot.model, q, v, qdd2, f2), "hub - dense")
        for cond in (cond_hub, cond_dense):  # bounds below the limit: they prove the verdict
            assert reference * (1.0 - 1e-9) <= cond <= ref.cond_limit
    assert hub.fallbacks == 0
    # damped, the hub would weigh the task residuals by the units' row factors: the
    # nondimensional (scaled) rows of a real robot are then solved densely
    assert hub.solver.startswith("hub" if damping == 0.0 else "eliminate")


LIMIT_CASES = [("simplified", SimplifiedController, {}),
               ("augmented (LU)", FullOrderController, {}),
               ("augmented (KKT)", FullOrderController, {"kind": "pose"}),
               ("structured", FullOrderController, {"method": "structured"}),
               ("structured by arms", FullOrderController,
                {"method": "structured", "kind": "pose", "robot": family_name(3)}),
               ("thrusters", FullOrderController, {"thrusters": True, "kind": "pose"})]


@pytest.mark.parametrize(("label", "cls", "options"), LIMIT_CASES, ids=[c[0] for c in LIMIT_CASES])
def test_verdicts_at_the_limit_are_the_references(label, cls, options):
    """Near the limit the estimate decides (not a bound): the reference's verdict and value.

    Near means within ESTIMATE_FACTOR (4) of it, where the bounds (1e1 .. 1e4 x the
    estimate) cannot prove the verdict; nearer still the two estimators may disagree.
    """
    options = dict(options)
    robot = ffct.load(options.pop("robot", "spacecraft-dual-7dof"))
    tasks = endpoint_tasks(robot, options.pop("kind", "position"))
    for q, v, rng in states(robot, seed=12, count=3):
        a = rng.standard_normal(robot.nv and len(tasks) * (6 if tasks[0].kind == "pose" else 3))
        ref = cls(robot, tasks, backend="python", **options)
        cond = ref.solve(ref.equation(q, v, a)).cond
        for limit, fails in ((cond / ESTIMATE_FACTOR, True), (cond * ESTIMATE_FACTOR, False)):
            nat = cls(robot, tasks, cond_limit=limit, **options)
            assert nat.backend == "native"
            if fails:
                with pytest.raises(ffct.SingularConfigurationError) as info:
                    nat.compute(q, v, a)
                number = info.value.condition_number
                assert cond / ESTIMATE_FACTOR <= number <= ESTIMATE_FACTOR * cond
            else:
                nat.compute(q, v, a)


def test_hub_hands_doubtful_steps_to_the_dense_elimination():
    """When its bound does not prove the verdict, the reference's own estimate decides."""
    robot = ffct.load(family_name(4))  # 24 task rows: the hub by default
    tasks = endpoint_tasks(robot, "pose")
    for q, v, rng in states(robot, seed=4, count=2):
        a = rng.standard_normal(24)
        ref = structured(robot, "pose")
        limit = ESTIMATE_FACTOR * ref.solve(ref.equation(q, v, a)).cond  # the reference passes
        ref = structured(robot, "pose", cond_limit=limit)
        nat = FullOrderController(robot, tasks, method="structured", cond_limit=limit)
        step = _native.step_for(ref)
        assert step.solver == "hub/least-norm"
        f, qdd, cond, _ = step.compute(q, v, a)
        assert step.fallbacks == 1 and cond <= limit
        assert_paths_agree(nat.compute(q, v, a).generalized_force,
                           ref.compute(q, v, a).generalized_force, kappa(ref, cond),
                           inertial_scale(robot.model, q, v, qdd, f), "native - python")


def test_unused_joints_follow_the_posture():
    """One arm tasked, the other free: its joints follow the posture objective."""
    robot = ROBOTS["spacecraft-dual-7dof"]
    tasks = [EndpointTask(robot.arms[0].endpoint, "pose")]
    for make in (SimplifiedController, structured):
        ref = make(robot, tasks, backend="python") if make is SimplifiedController else \
            FullOrderController(robot, tasks, method="structured", backend="python")
        step = _native.step_for(ref, method="hub")
        for q, v, rng in states(robot, seed=6):
            a = rng.standard_normal(6)
            r = ref.compute(q, v, a)
            f, qdd, _, _ = step.compute(q, v, a)
            assert_paths_agree(f, r.generalized_force,
                               kappa(ref, ref.solve(ref.equation(q, v, a)).cond),
                               inertial_scale(robot.model, q, v, r.qdd, f), "native - python")
            if make is SimplifiedController:  # -kv v on the free arm
                np.testing.assert_allclose(qdd[13:], -2.0 * v[13:], rtol=1e-14)


# ---------------------------------------------------------------- body motions
def body_alone(robot):
    """A model of the robot's body only (its own inertia, the same joint)."""
    model = pin.Model()
    model.gravity = pin.Motion.Zero()  # free floating
    joint = pin.JointModelFreeFlyer() if robot.base == "free-flyer" else pin.JointModelPlanar()
    j = model.addJoint(0, joint, pin.SE3.Identity(), "body")
    model.appendBodyToJoint(j, robot.model.inertias[robot.body_joint_id], pin.SE3.Identity())
    return model


def expected_body_accel(robot, motion, q, v):
    nb = robot.body_nv
    if motion == "constant-twist":
        return np.zeros(nb)
    if motion == "zero":
        if nb == 3:
            return np.array([v[2] * v[1], -v[2] * v[0], 0.0])
        return np.r_[-np.cross(v[3:6], v[:3]), np.zeros(3)]
    model = body_alone(robot)  # free drift: the body alone under no force
    return pin.aba(model, model.createData(), q[: model.nq], v[:nb], np.zeros(nb))


@pytest.mark.parametrize("name", ["planar-two-arm", "spacecraft-dual-7dof", "baxter-free-flyer"])
@pytest.mark.parametrize("motion", _native.BODY_MOTIONS)
def test_body_motions(name, motion):
    """The assumed body acceleration: zero twist rate, zero inertial acceleration, free drift."""
    robot = ROBOTS[name]
    ref = SimplifiedController(robot, endpoint_tasks(robot), backend="python")
    step = _native.step_for(ref, body_motion=motion)
    for q, v, rng in states(robot, seed=8):
        v[: robot.body_nv] *= 4.0  # a spinning body
        a = rng.standard_normal(ref.task_dim)
        body = expected_body_accel(robot, motion, q, v)
        r = ref.compute(q, v, a, body_accel=body)
        f, qdd, _, _ = step.compute(q, v, a)
        np.testing.assert_allclose(qdd[: robot.body_nv], body, rtol=1e-12, atol=1e-12)
        assert_paths_agree(f, r.generalized_force,
                           kappa(ref, ref.solve(ref.equation(q, v, a, body_accel=body)).cond),
                           inertial_scale(robot.model, q, v, r.qdd, f), "native - python")
        given = rng.standard_normal(robot.body_nv)  # a given body acceleration wins
        f, qdd, _, _ = step.compute(q, v, a, given)
        np.testing.assert_array_equal(qdd[: robot.body_nv], given)


def test_free_drift_of_a_body_without_arms_is_exact():
    """The body alone, spinning: free drift is the plant's motion, so the plan is exact."""
    robot = ROBOTS["spacecraft-dual-7dof"]
    q, v, _ = next(states(robot, seed=9))
    v[3:6] = [1.5, -0.7, 2.0]
    expected = expected_body_accel(robot, "free-drift", q, v)
    inertia = robot.model.inertias[robot.body_joint_id]
    twist = pin.Motion(v[:6])
    wrench = inertia * pin.Motion(expected) + twist.cross(inertia * twist)
    np.testing.assert_allclose(wrench.vector, 0.0, atol=1e-12 * inertia.mass)


# ---------------------------------------------------------------- errors
def test_step_input_errors():
    robot = ROBOTS["planar-two-arm"]
    step = _native.step_for(SimplifiedController(robot, endpoint_tasks(robot)))
    q, v, a = ffct.ready_configuration(robot), np.zeros(robot.nv), np.zeros(4)
    with pytest.raises(ValueError, match=re.escape("q: expected 8 entries, got shape (3,)")):
        step.compute(q[:3], v, a)
    with pytest.raises(ValueError, match=re.escape("v: expected 7 entries, got shape (2-D)")):
        step.compute(q, np.zeros((7, 1)), a)
    with pytest.raises(TypeError, match="desired_accel: expected numbers"):
        step.compute(q, v, ["x"] * 4)
    with pytest.raises(ValueError, match=re.escape("extra: expected 3 entries, got shape (6,)")):
        step.compute(q, v, a, np.zeros(6))
    f1 = step.compute(list(q), tuple(v), [0.0] * 4)[0]  # array-likes are converted
    np.testing.assert_array_equal(f1, step.compute(q, v, a)[0])
    full = _native.step_for(FullOrderController(robot, endpoint_tasks(robot), thrusters=True))
    with pytest.raises(ValueError, match=re.escape("extra: expected 0 entries, got shape (3,)")):
        full.compute(q, v, a, np.zeros(3))
    given = _native.step_for(KnownBodyAccelerationController(robot, endpoint_tasks(robot)),
                             body_motion="constant-twist")
    spec = _native.spec_for(SimplifiedController(robot, endpoint_tasks(robot)))
    spec.body_motion = "given"
    raw = _native._ext.Step(robot.model, spec)
    with pytest.raises(ValueError, match="body_accel: this step needs the body acceleration"):
        raw.compute(q, v, a)
    assert np.isfinite(given.compute(q, v, a, np.zeros(3))[0]).all()


def test_non_finite_input_gives_nan_condition():
    robot = ROBOTS["spacecraft-dual-7dof"]
    for c in (SimplifiedController(robot, endpoint_tasks(robot, "pose")),
              FullOrderController(robot, endpoint_tasks(robot, "pose"), method="structured")):
        step = _native.step_for(c)
        q, v = ffct.ready_configuration(robot), np.zeros(robot.nv)
        a = np.zeros(c.task_dim)
        a[0] = np.nan
        assert np.isnan(step.compute(q, v, a)[2])
        v[3] = np.inf
        assert np.isnan(step.compute(q, v, np.zeros(c.task_dim))[2])
        q[9] = np.nan  # a joint angle: refused before the kinematics (it used to crash)
        with pytest.raises(ValueError, match="q: entries are NaN or infinite"):
            step.compute(q, np.zeros(robot.nv), np.zeros(c.task_dim))


def spec_of(robot, tasks=None, cls=SimplifiedController, **options):
    return _native.spec_for(cls(robot, tasks or endpoint_tasks(robot, "pose"), **options))


def raw_row(kind, rows, frame=-1, reference=-1):
    r = _native._ext.RowSpec()
    r.kind, r.rows, r.frame, r.reference = kind, rows, frame, reference
    return r


def edit(spec, **fields):
    for key, value in fields.items():
        setattr(spec, key, value)
    return spec


def test_spec_errors():
    """The C++ side checks the specification the Python side builds."""
    dual = ROBOTS["spacecraft-dual-7dof"]
    tool = dual.frame_id(dual.arms[0].endpoint)
    elbow = dual.model.getFrameId(dual.model.names[dual.arms[0].joint_ids[3]])
    over = spec_of(dual, split_arms=True)
    over.tasks = [raw_row("frame", [0, 1, 2, 3, 4, 5], tool), raw_row("frame", [0, 1, 2], elbow)]
    over.blocks = [edit(_native._ext.BlockSpec(), task=list(range(9)), columns=list(range(6, 13)))]
    full = spec_of(dual, cls=FullOrderController, method="structured")
    block = full.blocks[0]
    cases = [
        (over, "over-determined block (9 rows, 7 columns)"),
        (edit(spec_of(dual), tasks=[raw_row("frame", [0], 10_000)]),
         "frame id 10000 out of range"),
        (edit(spec_of(dual), tasks=[raw_row("frame", [6], tool)]), "frame rows must be in 0..5"),
        (edit(spec_of(dual), tasks=[raw_row("com", [3])]), "com rows must be in 0..2"),
        (edit(spec_of(dual), tasks=[raw_row("joint", [0])]),
         "unknown row source 'joint'; sources are: frame, com, relative, closure, momentum"),
        (edit(spec_of(dual), tasks=[raw_row("momentum", [0])]),
         "momentum rows are hard rows, not task rows"),
        (edit(spec_of(dual), hard=[raw_row("closure", [0], tool, elbow),
                                   raw_row("momentum", [0])]),
         "momentum rows must come first"),
        (edit(spec_of(dual), tasks=[]), "a step needs at least one task"),
        (edit(spec_of(dual), body_nv=99), "body_nv out of range"),
        (edit(spec_of(dual), weights=[1.0]), "weights must have nv entries"),
        (edit(spec_of(dual), fixed=[99]), "fixed column out of range"),
        (edit(spec_of(dual), unused=[-1]), "unused column out of range"),
        (edit(spec_of(dual), blocks=[edit(_native._ext.BlockSpec(), hard=[0])]),
         "block hard row out of range"),
        (edit(spec_of(dual), blocks=[edit(_native._ext.BlockSpec(), task=[99])]),
         "block task row out of range"),
        (edit(spec_of(dual), blocks=[edit(_native._ext.BlockSpec(), columns=[99])]),
         "block column out of range"),
        (edit(spec_of(dual, cls=FullOrderController, method="structured"), method="qp"),
         "unknown structured method 'qp'; methods are: auto, eliminate, hub"),
        (edit(full, blocks=[edit(block, eliminate=7)]), "eliminating solver: no body block"),
        (edit(spec_of(dual), body_motion="spin"),
         "unknown body motion 'spin'; motions are: constant-twist, zero, free-drift, given"),
        (edit(spec_of(dual), body_motion="zero", body_nv=2, fixed=[0, 1]),
         "body motion 'zero' needs a free-flyer or planar body"),
        (edit(spec_of(dual), body_motion="free-drift", body_joint=0), "body_joint out of range"),
        (edit(spec_of(dual), extra="torque"),
         "unknown extra input 'torque'; inputs are: none, momentum_rate, body_accel"),
        (edit(spec_of(dual), extra="momentum_rate"), "a momentum_rate input needs momentum rows"),
        (edit(spec_of(dual), q_ref=[0.0] * 3, kp=1.0), "q_ref must have nq entries"),
    ]
    for spec, message in cases:
        with pytest.raises(ValueError, match=re.escape(message)):
            _native._ext.Step(dual.model, spec)


def test_wrench_spec_errors():
    from ffct.controllers.cooperative import CooperativeFullOrderController
    from ffct.simulation.scenarios.paper import paper_cooperative_system

    system = paper_cooperative_system()
    controller = CooperativeFullOrderController(system)

    def wrench(**fields):
        spec = _native.spec_for(controller)
        w = spec.wrench
        for key, value in fields.items():
            setattr(w, key, value)
        spec.wrench = w
        return spec

    no_closure = _native.spec_for(SimplifiedController(system.assembly,
                                                       [EndpointTask(system.object_frame, "xy")]))
    no_closure.wrench = _native.spec_for(controller).wrench
    cases = [
        (no_closure, "a wrench distribution needs closure rows"),
        (wrench(inertia=[1.0]), "wrench distribution: malformed specification"),
        (wrench(rows=[7]), "wrench distribution: rows must be in 0..5"),
        (wrench(actuated=[99]), "wrench distribution: bad actuated column"),
        (wrench(passive=[-1]), "wrench distribution: bad passive column"),
        (wrench(hand_joints=[0, 99]), "wrench distribution: bad hand joint"),
        (wrench(object_joint=0), "wrench distribution: bad object joint"),
    ]
    for spec, message in cases:
        with pytest.raises(ValueError, match=re.escape(message)):
            _native._ext.Step(system.model, spec)


class _ScaledTask(Task):
    """A user task: an endpoint's rows, scaled (a new task type is one module)."""

    kind = "position"

    def bind(self, robot):
        return _ScaledBound(_Endpoint(robot.arms[0].endpoint).bind(robot))


class _ScaledBound(BoundTask):
    def __init__(self, inner):
        self.inner, self.task = inner, inner.task
        self.model, self.nv, self.rows, self.row_sel = inner.model, inner.nv, inner.rows, \
            inner.row_sel
        self.columns, self.name, self.frames = inner.columns, "scaled", ()

    def compute(self, data):
        rows = self.inner.compute(data)
        return Rows(2.0 * rows.jacobian, 2.0 * rows.drift)

    def state(self, data) -> TaskState:
        return self.inner.state(data)


def test_what_stays_on_python():
    dual = ROBOTS["spacecraft-dual-7dof"]
    tasks = endpoint_tasks(dual)

    class Mine(SimplifiedController):
        def _body_acceleration(self, q, v):
            return np.ones(6)

    limits = Limits(torque=100.0)
    cases = [(SimplifiedController(dual, tasks, limits=limits),
              "limits are solved as a QP on the Python path"),
             (Mine(dual, tasks), "Mine overrides _body_acceleration"),
             (SimplifiedController(dual, [_ScaledTask()]),
              "task scaled[position] is a _ScaledBound, which the compiled step does not know")]
    for controller, reason in cases:
        assert controller.backend == "python"  # auto: silently
        assert _native.unsupported_reason(controller) == reason
        with pytest.raises(_native.Unsupported, match=re.escape(reason)):
            _native.step_for(controller)
    with pytest.raises(ffct.TaskError, match=re.escape(
            "simplified controller: backend='native' is not possible: task scaled[position] is a "
            "_ScaledBound, which the compiled step does not know; use backend='auto' or "
            "'python'")):
        SimplifiedController(dual, [_ScaledTask()], backend="native")
    with pytest.raises(ffct.TaskError, match="unknown backend 'c'; backends are: auto, native, "
                                             "python"):
        SimplifiedController(dual, tasks, backend="c")
    with pytest.raises(ValueError, match="unknown method 'qp'; methods are: auto, eliminate, hub"):
        _native.step_for(SimplifiedController(dual, tasks), method="qp")
    with pytest.raises(ValueError, match="unknown body motion 'spin'; motions are: "
                                         "constant-twist, zero, free-drift"):
        _native.step_for(SimplifiedController(dual, tasks), body_motion="spin")
    mine = SimplifiedController(dual, tasks)
    mine.body_motion = "spin"  # an attribute the compiled step reads
    assert _native.unsupported_reason(mine) == ("body motion 'spin' is not one of "
                                                "constant-twist, zero, free-drift")
    user = SimplifiedController(dual, [_ScaledTask()])
    q, v = ffct.ready_configuration(dual), np.zeros(dual.nv)
    assert np.isfinite(user.compute(q, v, np.ones(3)).tau).all()


def test_benchmark_timers():
    """The C++-timed step and floors the benchmark uses run; no floor without a step."""
    robot = ROBOTS["planar-two-arm"]
    for c in (SimplifiedController(robot, endpoint_tasks(robot)),
              FullOrderController(robot, endpoint_tasks(robot), method="structured")):
        step = _native.step_for(c)
        q, v, a = ffct.ready_configuration(robot), np.zeros(robot.nv), np.zeros(4)
        assert step.time_compute(q, v, a, None, 3) > 0.0
        assert step.time_floor(q, v, 3) > 0.0
        stages = step.time_stages(q, v, a, None, 3)
        assert tuple(stages) == _native.STAGES and stages["wrenches"] == 0.0
        assert min(stages["kinematics"], stages["solve"], stages["rnea"]) > 0.0
        assert _native.floor_timer(c, q, v)(3) > 0.0
    limited = SimplifiedController(robot, endpoint_tasks(robot), limits=Limits(torque=10.0))
    with pytest.raises(ValueError, match="limits are solved as a QP on the Python path"):
        _native.floor_timer(limited, q, v)


def test_fixed_base_step():
    robot = ffct.load_robot(ffct.catalog.urdf_dir() / "planar_two_arm.urdf", base="fixed")
    c = FixedBaseController(robot, [EndpointTask(robot.arms[0].endpoint, "xy")])
    assert c.backend == "native" and _native.step_for(c).solver == "least-norm"


def test_controllers_pickle_with_their_backend():
    """A pickled controller (sent to a worker process) rebuilds its compiled step there."""
    import pickle

    from ffct.controllers.cooperative import CooperativeFullOrderController
    from ffct.simulation.scenarios.paper import paper_cooperative_system

    robot = ROBOTS["spacecraft-dual-7dof"]
    system = paper_cooperative_system()
    for c, q, v, a in [
            (FullOrderController(robot, endpoint_tasks(robot, "pose"), method="structured"),
             ffct.ready_configuration(robot), np.full(robot.nv, 0.1), np.ones(12)),
            (KnownBodyAccelerationController(robot, endpoint_tasks(robot), body_accel=np.ones(6)),
             ffct.ready_configuration(robot), np.full(robot.nv, 0.1), np.ones(6)),
            (CooperativeFullOrderController(system), system.q_grasp, np.zeros(system.nv),
             np.ones(3))]:
        copy = pickle.loads(pickle.dumps(c))
        assert copy.backend == c.backend == "native"
        np.testing.assert_array_equal(copy.compute(q, v, a).generalized_force,
                                      c.compute(q, v, a).generalized_force)
