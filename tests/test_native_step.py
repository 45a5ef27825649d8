"""The compiled step computes the torques of the Python controllers (to round-off)."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct import _native
from ffct.controllers import (
    FullOrderController,
    KnownBodyAccelerationController,
    Posture,
    SimplifiedController,
    VelocityNeglectingController,
)
from ffct.tasks import EndpointTask, bind_tasks, endpoint_tasks

#: The phase-1 compiled step assumes a constant body twist (qdd_b = 0).
TWIST = "constant-twist"

pytestmark = pytest.mark.skipif(not _native.available, reason=_native.reason)

ROBOTS = {name: ffct.load(name) for name in ffct.names()}
CASES = [(name, kind) for name, robot in ROBOTS.items()
         for kind in (("xy",) if robot.base == "planar" else ("position", "pose"))]
RTOL = 1e-12


def _states(robot: ffct.Robot, seed: int, count: int = 4) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q = pin.integrate(robot.model, ffct.ready_configuration(robot),
                          0.3 * rng.standard_normal(robot.nv))
        out.append((q, 0.5 * rng.standard_normal(robot.nv), rng))
    return out


def _assert_same(step: _native.NativeStep, controller: object, robot: ffct.Robot, seed: int,
                 extra: str | None = None) -> None:
    for q, v, rng in _states(robot, seed):
        a = rng.standard_normal(controller.task_dim)
        value = None if extra is None else rng.standard_normal(robot.body_nv)
        ref = controller.compute(q, v, a, **({} if extra is None else {extra: value}))
        force, qdd, cond = step.compute(q, v, a, value)
        scale = np.abs(ref.generalized_force).max()
        assert np.abs(force - ref.generalized_force).max() <= RTOL * scale
        assert np.abs(qdd - ref.qdd).max() <= RTOL * max(1.0, np.abs(ref.qdd).max())
        assert 1.0 <= cond < 1e8


def _tasks(name: str, kind: str) -> list[EndpointTask]:
    return endpoint_tasks(ROBOTS[name], kind)


@pytest.mark.parametrize(("name", "kind"), CASES)
def test_simplified(name: str, kind: str) -> None:
    robot = ROBOTS[name]
    c = SimplifiedController(robot, _tasks(name, kind), body_motion=TWIST)
    step = _native.step_for(c)
    assert step.solver == "blocks"
    _assert_same(step, c, robot, seed=1)


@pytest.mark.parametrize(("name", "kind"), CASES)
@pytest.mark.parametrize("method", ["augmented", "structured"])
def test_full_order(name: str, kind: str, method: str) -> None:
    robot = ROBOTS[name]
    c = FullOrderController(robot, _tasks(name, kind), method=method)
    _assert_same(_native.step_for(c), c, robot, seed=2)


@pytest.mark.parametrize(("name", "kind"), CASES)
def test_structured_by_blocks_equals_dense_elimination(name: str, kind: str) -> None:
    robot = ROBOTS[name]
    c = FullOrderController(robot, _tasks(name, kind), method="structured")
    hub, dense = _native.step_for(c), _native.step_for(c, method="eliminate")
    assert dense.solver == "eliminate"
    assert hub.solver == ("hub" if len(robot.arms) > 1 else "eliminate")
    for q, v, rng in _states(robot, seed=3):
        a = rng.standard_normal(c.task_dim)
        f1, _, _ = hub.compute(q, v, a)
        f2, _, _ = dense.compute(q, v, a)
        assert np.abs(f1 - f2).max() <= RTOL * np.abs(f2).max()


@pytest.mark.parametrize("name", ["spacecraft-dual-7dof", "baxter-free-flyer", "planar-two-arm"])
@pytest.mark.parametrize("method", ["augmented", "structured"])
def test_full_order_with_posture_damping_and_momentum_rate(name: str, method: str) -> None:
    robot = ROBOTS[name]
    kind = "xy" if robot.base == "planar" else "pose"
    q_ref = ffct.ready_configuration(robot)
    c = FullOrderController(robot, _tasks(name, kind), method=method, damping=0.05,
                            posture=Posture(q_ref, kp=4.0, kv=3.0))
    _assert_same(_native.step_for(c), c, robot, seed=4, extra="momentum_rate")


@pytest.mark.parametrize("name", ["spacecraft-dual-7dof", "panda-spacecraft", "planar-two-arm"])
def test_simplified_variants(name: str) -> None:
    robot = ROBOTS[name]
    kind = "xy" if robot.base == "planar" else "pose"
    tasks = _tasks(name, kind)
    posture = Posture(ffct.ready_configuration(robot), kp=4.0, kv=3.0)
    for c, extra in [(SimplifiedController(robot, tasks, posture=posture, body_motion=TWIST), None),
                     (SimplifiedController(robot, tasks, damping=0.05, body_motion=TWIST), None),
                     (KnownBodyAccelerationController(robot, tasks), "body_accel"),
                     (VelocityNeglectingController(robot, tasks, body_motion=TWIST), None)]:
        _assert_same(_native.step_for(c), c, robot, seed=5, extra=extra)


def test_unused_joints_follow_the_posture() -> None:
    """One arm tasked, the other free: its joints follow the posture objective."""
    robot = ROBOTS["spacecraft-dual-7dof"]
    tasks = [EndpointTask(robot.arms[0].endpoint, "pose")]
    posture = Posture(ffct.ready_configuration(robot), kp=2.0)
    for c in (SimplifiedController(robot, tasks, posture=posture, body_motion=TWIST),
              FullOrderController(robot, tasks, method="structured", posture=posture)):
        step = _native.step_for(c)
        _assert_same(step, c, robot, seed=6)
    assert step.solver == "hub"


def test_input_errors() -> None:
    robot = ROBOTS["planar-two-arm"]
    step = _native.step_for(SimplifiedController(robot, _tasks("planar-two-arm", "xy"),
                                                 body_motion=TWIST))
    q, v, a = ffct.ready_configuration(robot), np.zeros(robot.nv), np.zeros(4)
    with pytest.raises(ValueError, match="q: expected 8 entries, got 3"):
        step.compute(q[:3], v, a)
    with pytest.raises(TypeError, match="desired_accel: expected a contiguous 1-D float64 array"):
        step.compute(q, v, [0.0] * 4)
    with pytest.raises(ValueError, match="extra: expected 3 entries, got 6"):
        step.compute(q, v, a, np.zeros(6))


def test_option_errors() -> None:
    robot = ROBOTS["spacecraft-dual-7dof"]
    tasks = bind_tasks(robot, endpoint_tasks(robot))
    with pytest.raises(ValueError, match="unknown controller 'fixed'; controllers are: "
                                         "simplified, full-order"):
        _native.NativeStep(robot, tasks, controller="fixed")
    with pytest.raises(ValueError, match="unknown full-order method 'qp'; methods are: "
                                         "augmented, structured, eliminate"):
        _native.NativeStep(robot, tasks, controller="full-order", method="qp")
    with pytest.raises(ValueError, match="q_ref must have nq entries"):
        _native.NativeStep(robot, tasks, q_ref=np.zeros(3), kp=1.0)
    with pytest.raises(ValueError, match="a step needs at least one task"):
        _native.NativeStep(robot, [])
    with pytest.raises(ValueError, match="no compiled step for controller 'x'"):
        _native.step_for(type("C", (), {"name": "x"})())


def _raw_spec(robot: ffct.Robot, tasks: list[tuple[int, list[int]]], controller: str,
              method: str, **fields: object) -> object:
    ext = _native._ext
    spec = ext.StepSpec()
    spec.controller, spec.method, spec.body_nv = controller, method, robot.body_nv
    specs = []
    for fid, rows in tasks:
        t = ext.TaskSpec()
        t.frame_id, t.rows = fid, rows
        specs.append(t)
    spec.tasks = specs
    spec.momentum_rows = list(range(6))
    for k, val in fields.items():
        setattr(spec, k, val)
    return spec


def test_structure_errors() -> None:
    """The C++ side checks what the Python controllers check before it."""
    ext = _native._ext
    dual = ROBOTS["spacecraft-dual-7dof"]
    tool = dual.frame_id(dual.arms[0].endpoint)
    elbow = dual.model.getFrameId(dual.model.names[dual.arms[0].joint_ids[3]])
    pose, pos = [0, 1, 2, 3, 4, 5], [0, 1, 2]
    crowded = [(tool, pose), (elbow, pos)]  # 9 rows on the left arm's 7 joints
    cases = [
        (_raw_spec(dual, crowded, "simplified", "blocks"),
         "block solver: over-determined block (9 rows, 7 columns)"),
        (_raw_spec(dual, crowded, "full-order", "structured"),
         "hub solver: over-determined block"),
        (_raw_spec(dual, crowded * 2, "full-order", "augmented"),
         "dense solver: more rows than free columns"),
        (_raw_spec(dual, crowded * 2, "full-order", "eliminate"),
         "eliminating solver: more task rows than joints"),
        (_raw_spec(dual, [(tool, pose)], "full-order", "eliminate", momentum_rows=[0, 1]),
         "eliminating solver: needs as many hard rows as zero-weight (body) columns"),
        (_raw_spec(dual, [(10_000, pose)], "simplified", "blocks"), "frame id 10000 out of range"),
        (_raw_spec(dual, [(tool, [6])], "simplified", "blocks"), "task rows must be in 0..5"),
        (_raw_spec(dual, [(tool, pose)], "simplified", "blocks", body_nv=99),
         "body_nv out of range"),
        (_raw_spec(dual, [(tool, pose)], "simplified", "augmented"),
         "simplified method must be 'blocks'"),
        (_raw_spec(dual, [(tool, pose)], "full-order", "qp"),
         "unknown full-order method 'qp'; methods are: augmented, structured, eliminate"),
        (_raw_spec(dual, [(tool, pose)], "fixed", "blocks"),
         "unknown controller 'fixed'; controllers are: simplified, full-order"),
    ]
    for spec, message in cases:
        with pytest.raises(ValueError, match=re.escape(message)):
            ext.Step(dual.model, spec)


def test_non_finite_input_gives_nan_condition() -> None:
    robot = ROBOTS["spacecraft-dual-7dof"]
    for c in (SimplifiedController(robot, _tasks("spacecraft-dual-7dof", "pose"),
                                   body_motion=TWIST),
              FullOrderController(robot, _tasks("spacecraft-dual-7dof", "pose"),
                                  method="structured")):
        step = _native.step_for(c)
        q, v = ffct.ready_configuration(robot), np.zeros(robot.nv)
        a = np.zeros(c.task_dim)
        a[0] = np.nan
        assert np.isnan(step.compute(q, v, a)[2])
        v[3] = np.inf
        assert np.isnan(step.compute(q, v, np.zeros(c.task_dim))[2])


def test_benchmark_timers() -> None:
    """The C++-timed step and floors the benchmark uses run and reject unknown floors."""
    robot = ROBOTS["planar-two-arm"]
    c = SimplifiedController(robot, _tasks("planar-two-arm", "xy"), body_motion=TWIST)
    raw = _native.step_for(c).model_check
    q, v, a = ffct.ready_configuration(robot), np.zeros(robot.nv), np.zeros(4)
    assert raw.time_compute(q, v, a, None, 3) > 0.0
    for which in ("numba-simplified", "numba-full-order", "step"):
        assert raw.time_floor(which, q, v, 3) > 0.0
    with pytest.raises(ValueError, match="unknown floor 'x'; floors are: numba-simplified, "
                                         "numba-full-order, step"):
        raw.time_floor("x", q, v, 1)
