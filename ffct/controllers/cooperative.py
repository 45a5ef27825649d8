"""Cooperative controllers: two arms move one grasped object, full-order and simplified.

The paper's cooperative-arm object control, with the closed kinematic chain written
as rows of the Jacobian equation ("closed kinematic chains as velocity
constraints", Koningstein et al., the paper's Ref. 5). On the system model of
:class:`~ffct.objects.CooperativeSystem` (robot + object, the object riding on one
hand), with ``a_o`` the object's acceleration (linear and angular, world axes, at
the object frame origin) and ``J_c = J_hand - J_site`` the closure (the closing
hand relative to the object's grasp site for it):

- Full-order (Eqs. 6-8 with the object): momentum-rate rows of the whole system,
  object included, the object task rows and the closure rows, over all columns::

      [ A_g ]        [ h-dot_des - A_g-dot v ]
      [ J_o ] qdd =  [ a_o_des   - J_o-dot v ]
      [ J_c ]        [ 0         - J_c-dot v ]

- Simplified (Eqs. 9-12 with the object): body acceleration zero, body velocity
  kept in the drift terms and in RNEA; the object and closure rows over the joint
  columns (the arms, and the object's pin joint for two point grasps)::

      [ J_o,m ]          [ a_o_des - J_o-dot v ]
      [ J_c,m ] qdd_m =  [ 0       - J_c-dot v ]

Inverse dynamics on the system model includes the object's inertia. The closed
chain's generalized force is ``M qdd + h - J_c^T lambda`` for any closure wrench
``lambda``: the joint torques are not unique, the difference being internal
(squeeze) forces in the object. ffct chooses ``lambda`` explicitly
(:class:`WrenchDistribution`): the pin joint (if any) must stay torque-free, the
squeeze along the line between the grasp points equals a setpoint (default 0), and
the rest follows the load-sharing rule, by default the least-squares joint torques.
Every choice produces the same motion of a rigid closed chain; only the internal
forces and the torques differ.

:func:`object_open_loop` measures ``T`` and ``f_NL`` of the object task (Eqs. 14-15)
on a plant, as the paper's Eq. (17) does for a 6.9 kg object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit

from ffct import kernels
from ffct.controllers.base import ControlResult, DenseRows, Posture
from ffct.controllers.full_order import FullOrderController
from ffct.controllers.simplified import Block, SimplifiedController
from ffct.errors import TaskError
from ffct.objects import CooperativeSystem
from ffct.solve import COND_LIMIT, check_condition
from ffct.tasks import LWA, TASK_ROWS, EndpointTask

_frame_jacobian = pin.getFrameJacobian
_frame_jacobian_dot = pin.getFrameJacobianTimeVariation
_gather_task = kernels.gather_task
_joint_jacobians_dot = pin.computeJointJacobiansTimeVariation

#: Load-sharing rules for the part of the grasp wrenches the squeeze leaves free.
LOAD_SHARING = ("min-torque", "equal")

_ROW_LABELS = ("x", "y", "z", "rx", "ry", "rz")
_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}  # as ffct.kernels


@dataclass(frozen=True, slots=True)
class CooperativeResult(ControlResult):
    """A cooperative control step: torques, planned accelerations and grasp wrenches.

    Attributes:
        generalized_force: ``M qdd + h - J_c^T lambda`` on the system model (nv,):
            body rows (the residual wrench), joint torques, and zero for the pin
            joint of two point grasps.
        qdd: Planned system accelerations (nv,).
        body_nv: Number of body rows.
        grasp_wrenches: Wrench each hand applies to the object, (2, 6), in
            ``grasp.frames`` order: force [N] and moment [N m] about the hand's
            grasp point, world axes (planar robots: x, y, theta rows only).
        squeeze: Internal force compressing the object along the line between the
            grasp points [N] (negative: tension).
        actuated: v indices of the robot's own joints in ``generalized_force``.

    ``tau`` is in system coordinates, ``(nv - body_nv,)`` like the plant's torque
    input, with a zero for the object's pin joint (two point grasps);
    :attr:`robot_tau` drops that zero.
    """

    grasp_wrenches: np.ndarray
    squeeze: float
    actuated: slice | np.ndarray

    @property
    def robot_tau(self) -> np.ndarray:
        """Torques of the robot's own joints [N m or N], (robot.n_joints,), its v order."""
        return self.generalized_force[self.actuated]


class WrenchDistribution:
    """Chooses the closure wrench, hence the joint torques, of a cooperative plan.

    With ``F = rnea(q, v, qdd)`` on the system model and ``lambda`` the wrench the
    object applies to the closing hand (closure rows, world axes, at its grasp
    point), the generalized force is ``F - J_c^T lambda``. ``lambda`` solves

        minimize   |A lambda - b|^2
        subject to pin joint torque = 0         (two point grasps)
                   squeeze          = setpoint

    by one KKT solve, where the objective is the load-sharing rule:

    - ``"min-torque"``: the least-squares joint torques, ``|tau|^2``;
    - ``"equal"``: the least internal wrench ``|W_1 - W_2|^2``, the hands'
      wrenches taken about the midpoint of the grasp points: each hand supplies
      half of the object's inertial wrench (Uchiyama's definition of zero internal
      force), apart from the squeeze setpoint.

    The squeeze is ``s = u . (f_1 - f_2) / 2`` with ``u`` the unit vector from the
    first grasp point to the second and ``f_i`` the force hand ``i`` applies to the
    object: positive when the hands press the object together. The arithmetic is
    one compiled call (:func:`distribute_wrenches`).

    Args:
        system: The cooperative system.
        load_sharing: "min-torque" or "equal".
        squeeze: Squeeze setpoint [N].
        cond_limit: Largest accepted condition number of the KKT matrix.
        what: Controller name for error messages.

    Raises:
        TaskError: Unknown load-sharing rule or a non-finite squeeze.
    """

    def __init__(self, system: CooperativeSystem, load_sharing: str = "min-torque",
                 squeeze: float = 0.0, cond_limit: float = COND_LIMIT,
                 what: str = "cooperative") -> None:
        if load_sharing not in LOAD_SHARING:
            raise TaskError(f"unknown load sharing {load_sharing!r}; choose one of "
                            f"{', '.join(LOAD_SHARING)}")
        try:
            squeeze = float(squeeze)
        except (TypeError, ValueError):
            raise TaskError(f"squeeze must be a number [N], got {squeeze!r}") from None
        if not math.isfinite(squeeze):
            raise TaskError(f"squeeze must be finite [N], got {squeeze!r}")
        self.system = system
        self.load_sharing = load_sharing
        self.squeeze = squeeze
        self.cond_limit = cond_limit
        self.what = f"{what} controller: grasp-wrench distribution (KKT matrix)"
        model = system.model
        self._rows = np.asarray(system.closure_rows, np.int64)
        self._act = np.arange(system.nv, dtype=np.int64)[system.actuated_v]
        self._pas = np.asarray(system.passive_v, np.int64)
        n = self._rows.size + self._pas.size + 1
        self._kkt = np.zeros((n, n))
        self._rhs = np.zeros(n)
        self._piv = np.empty(n, np.int64)
        self._ints = np.array([system.carrier, LOAD_SHARING.index(load_sharing),
                               int(system.planar)], np.int64)
        self._object_joint = system.object_joint_id
        self._inertia = system.object_inertia_joint.matrix()
        self._origin = model.frames[system.object_frame_id].placement.translation.copy()
        self._hands = [(model.frames[f].parentJoint, model.frames[f].placement.translation.copy())
                       for f in system.hand_frame_ids]

    def __call__(self, data: pin.Data, force: np.ndarray,
                 closure_jacobian: np.ndarray) -> tuple[np.ndarray, float]:
        """Subtract ``J_c^T lambda`` from ``force`` in place; grasp wrenches and squeeze.

        Args:
            data: The controller's data after its rows (``oMi``) and RNEA at the
                planned accelerations (``v``, ``a_gf``).
            force: RNEA's generalized force (nv,), modified in place.
            closure_jacobian: ``J_hand - J_site`` (6, nv), LOCAL_WORLD_ALIGNED.

        Returns:
            The grasp wrenches (2, 6) and the squeeze [N].

        Raises:
            SingularConfigurationError: A singular KKT matrix (an arm at a
                singularity, so that the torques do not determine the wrenches).
        """
        j = self._object_joint
        placement = data.oMi[j]
        (j0, h0), (j1, h1) = self._hands
        wrenches = np.empty((2, 6))
        cond, squeeze = distribute_wrenches(
            force, closure_jacobian, self._rows, self._act, self._pas,
            data.v[j].vector, data.a_gf[j].vector, self._inertia, placement.rotation,
            placement.translation, placement.act(self._origin), data.oMi[j0].act(h0),
            data.oMi[j1].act(h1), self._ints, self.squeeze, self._kkt, self._rhs, self._piv,
            wrenches)
        if not cond <= self.cond_limit:
            check_condition(cond, self.cond_limit, self.what)
        return wrenches, squeeze


@njit(**_JIT)
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@njit(**_JIT)
def _moved(wrench: np.ndarray, frm: np.ndarray, to: np.ndarray) -> np.ndarray:
    """The wrench (force, moment about ``frm``) with its moment taken about ``to``."""
    out = wrench.copy()
    out[3:] += _cross(frm - to, wrench[:3])
    return out


@njit(**_JIT)
def distribute_wrenches(force: np.ndarray, jc: np.ndarray, rows: np.ndarray,
                        act: np.ndarray, pas: np.ndarray, vel: np.ndarray, acc: np.ndarray,
                        inertia: np.ndarray, rot: np.ndarray, joint_pos: np.ndarray,
                        origin: np.ndarray, p0: np.ndarray, p1: np.ndarray, ints: np.ndarray,
                        squeeze: float, kkt: np.ndarray, rhs: np.ndarray, piv: np.ndarray,
                        wrenches: np.ndarray) -> tuple[float, float]:
    """The grasp-wrench distribution of :class:`WrenchDistribution`, in place.

    Inputs: RNEA's ``force`` (nv,), the closure Jacobian ``jc`` (6, nv) and its
    ``rows``; the actuated and passive v indices; the object joint's spatial
    velocity and gravity-free acceleration (local, (linear, angular)), the object's
    6x6 spatial inertia in that joint's frame, the joint's world rotation and
    position; the object frame origin and the two grasp points (world);
    ``ints = (carrier, rule: 0 min-torque / 1 equal, planar)``. Writes
    ``force - jc^T lambda`` into ``force`` and the hands' wrenches on the object
    (2, 6) into ``wrenches``. Returns the KKT condition estimate and the squeeze.
    """
    carrier, rule, planar = ints[0], ints[1], ints[2]
    c, na, npas = rows.shape[0], act.shape[0], pas.shape[0]
    # the object's inertial wrench (Newton-Euler), about its origin, world axes
    h = inertia @ vel
    f_loc = inertia @ acc
    f_loc[:3] += _cross(vel[3:], h[:3])
    f_loc[3:] += _cross(vel[3:], h[3:]) + _cross(vel[:3], h[:3])
    w_obj = np.empty(6)
    w_obj[:3] = rot @ f_loc[:3]
    w_obj[3:] = rot @ f_loc[3:] + _cross(joint_pos - origin, w_obj[:3])
    line = p1 - p0
    u = line / math.sqrt(line @ line)
    p_car, p_cl = (p0, p1) if carrier == 0 else (p1, p0)
    sign = 1.0 if carrier == 0 else -1.0  # f_0 - f_1 = sign (f_carrier - f_closing)
    if planar:
        wrows = np.array([0, 1, 5])
    else:
        wrows = np.arange(6)
    if rule == 0:  # least-squares joint torques: tau = F_act - jc_act^T lambda
        a = np.empty((na, c))
        b = np.empty(na)
        for i in range(na):
            for k in range(c):
                a[i, k] = jc[rows[k], act[i]]
            b[i] = force[act[i]]
    else:  # least internal wrench about the midpoint: w_mid + 2 X E lambda
        mid = 0.5 * (p_car + p_cl)
        w_mid = _moved(w_obj, origin, mid)
        arm = p_cl - mid
        nw = wrows.shape[0]
        xe = np.zeros((6, c))
        for k in range(c):
            r = rows[k]
            if r < 3:
                e = np.zeros(3)
                e[r] = 1.0
                xe[r, k] = 1.0
                xe[3:, k] = _cross(arm, e)
            else:
                xe[r, k] = 1.0
        a = np.empty((nw, c))
        b = np.empty(nw)
        for i in range(nw):
            for k in range(c):
                a[i, k] = -2.0 * xe[wrows[i], k]
            b[i] = w_mid[wrows[i]]
    n = c + npas + 1
    for i in range(n):
        for k in range(n):
            kkt[i, k] = 0.0
        rhs[i] = 0.0
    for i in range(c):
        for k in range(c):
            s = 0.0
            for r in range(a.shape[0]):
                s += a[r, i] * a[r, k]
            kkt[i, k] = s
        s = 0.0
        for r in range(a.shape[0]):
            s += a[r, i] * b[r]
        rhs[i] = s
    for i in range(npas):  # the pin joint stays torque-free
        for k in range(c):
            kkt[c + i, k] = jc[rows[k], pas[i]]
            kkt[k, c + i] = jc[rows[k], pas[i]]
        rhs[c + i] = force[pas[i]]
    # squeeze: sign u . (f_carrier - f_closing) / 2 with f_carrier - f_closing =
    # f_obj + 2 (E lambda)_linear
    us = 0.0
    for k in range(3):
        us += u[k] * w_obj[k]
    for k in range(c):
        r = rows[k]
        e = sign * u[r] if r < 3 else 0.0
        kkt[n - 1, k] = e
        kkt[k, n - 1] = e
    rhs[n - 1] = squeeze - sign * 0.5 * us
    cond = kernels.solve_square(kkt, rhs, piv)
    if not (cond == cond and cond != np.inf):
        return cond, np.nan
    for j in range(force.shape[0]):
        s = 0.0
        for k in range(c):
            s += jc[rows[k], j] * rhs[k]
        force[j] -= s
    w_cl = np.zeros(6)
    for k in range(c):
        w_cl[rows[k]] = -rhs[k]
    w_car = _moved(w_obj, origin, p_car) - _moved(w_cl, p_cl, p_car)
    closing = 1 - carrier
    for k in range(6):
        wrenches[carrier, k] = w_car[k]
        wrenches[closing, k] = w_cl[k]
    if planar:
        for k in (2, 3, 4):
            wrenches[0, k] = 0.0
            wrenches[1, k] = 0.0
    sq = 0.0
    for k in range(3):
        sq += u[k] * (wrenches[0, k] - wrenches[1, k])
    return cond, 0.5 * sq


def _closure_rows(model: pin.Model, data: pin.Data, hand: int, site: int, v: np.ndarray,
                  zero: np.ndarray, plan: tuple[np.ndarray, int], aug: np.ndarray,
                  rhs: np.ndarray) -> np.ndarray:
    """Write the closure rows into the stacked system; return ``J_c`` (6, nv).

    The closing hand relative to its grasp site must have zero relative acceleration,
    LOCAL_WORLD_ALIGNED.
    """
    jc = _frame_jacobian(model, data, hand, LWA)
    jc -= _frame_jacobian(model, data, site, LWA)
    djc = _frame_jacobian_dot(model, data, hand, LWA)
    djc -= _frame_jacobian_dot(model, data, site, LWA)
    index, offset = plan
    _gather_task(jc, djc, v, zero, index, offset, aug, rhs)
    return jc


def _check_system(system: object, kind: str | None, momentum: bool, name: str) -> str:
    """Validate the system and the size of the Jacobian equation; the task kind."""
    if not isinstance(system, CooperativeSystem):
        raise TaskError(f"{name} controller: expected an ffct.objects.CooperativeSystem, got "
                        f"{type(system).__name__}")
    kind = system.default_task_kind if kind is None else kind
    if kind not in TASK_ROWS:
        return kind  # EndpointTask.bind raises the error that lists the kinds
    nb, nv = system.body_nv, system.nv
    m, c = len(TASK_ROWS[kind]), len(system.closure_rows)
    rows = (nb if momentum else 0) + m + c
    cols = nv if momentum else nv - nb
    if rows > cols:
        what = f"{nb} momentum + " if momentum else ""
        raise TaskError(
            f"{name} Jacobian: over-determined, {what}{m} object ({kind!r}) + {c} closure "
            f"rows for {cols} columns with grasps {'/'.join(system.grasp.kinds)}; use fewer "
            "object rows (e.g. kind 'xy' or 'position'), or point grasps (a planar robot's "
            "two-link arms cannot hold an object rigidly and still move it in x, y, theta)")
    return kind


def _object_task(system: CooperativeSystem, kind: str) -> EndpointTask:
    return EndpointTask(system.object_frame, kind)


class CooperativeFullOrderController(FullOrderController):
    """Full-order cooperative CT controller: momentum, object and closure rows.

    The paper's full-order Jacobian equation (Eqs. 6-8) for the cooperative task:
    momentum-rate rows of robot + object, object task rows and closure rows, solved
    for all accelerations; then RNEA with the object's inertia and the grasp-wrench
    distribution. ``desired_accel`` is the object's acceleration on the task rows
    (LOCAL_WORLD_ALIGNED at the object frame origin: "xytheta" planar, "pose" 3D).

    Args:
        system: The cooperative system (the controller's model of it).
        kind: Object task kind (default "xytheta" for a planar robot, "pose" in 3D).
        load_sharing: "min-torque" (default) or "equal"; see
            :class:`WrenchDistribution`.
        squeeze: Squeeze setpoint [N] (default 0: no internal force).
        method: "augmented" or "structured" (see
            :class:`~ffct.controllers.full_order.FullOrderController`).
        damping: Damped least squares on the object and closure rows alike (a
            damped plan may violate the closure; the plant's closure then acts).
        posture: Secondary objective for redundant systems (joint and pin columns).
        cond_limit: Largest accepted condition number.

    Raises:
        TaskError: Not a cooperative system, an over-determined equation, or bad
            options.
    """

    name = "cooperative-full-order"

    def __init__(self, system: CooperativeSystem, kind: str | None = None, *,
                 load_sharing: str = "min-torque", squeeze: float = 0.0,
                 method: str = "augmented", damping: float = 0.0,
                 posture: Posture | None = None, cond_limit: float = COND_LIMIT) -> None:
        kind = _check_system(system, kind, True, "cooperative full-order")
        super().__init__(system.assembly, [_object_task(system, kind)], method=method,
                         damping=damping, posture=posture, cond_limit=cond_limit)
        self.system = system
        self.wrenches = WrenchDistribution(system, load_sharing, squeeze, cond_limit, self.name)
        nb, nv, m = self.nb, self.nv, self.task_dim
        c = len(system.closure_rows)
        self.closure_dim = c
        self.redundant = m + c < nv - nb
        self._aug = np.zeros((nb + m + c, nv))
        self._rhs = np.zeros(nb + m + c)
        self._closure_plan = (kernels.block_index(system.closure_rows, range(c), []), nb + m)
        self._zero_closure = np.zeros(c)
        self._hand, self._site = system.closing_frame_id, system.site_frame_id
        self._jc = np.zeros((6, nv))
        if method == "structured":
            self._solve = kernels.full_structured
        elif self.redundant or self.damping2:
            self._solve = kernels.full_kkt
        else:
            self._solve = None

    def _accelerations(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                       momentum_rate: np.ndarray | None = None) -> tuple[np.ndarray,
                                                                         np.ndarray, float]:
        model, data, aug, rhs = self.model, self.data, self._aug, self._rhs
        rate = self._rate(momentum_rate)
        # A_g and A_g-dot of robot + object; also data.J and data.dJ for the frame rows
        pin.computeCentroidalMapTimeVariation(model, data, q, v)
        kernels.momentum_rows(data.Ag, data.dAg, v, rate, self.momentum_rows, aug, rhs)
        for fid, index, offset in self._plan:  # the object task
            _gather_task(_frame_jacobian(model, data, fid, LWA),
                         _frame_jacobian_dot(model, data, fid, LWA), v, desired, index, offset,
                         aug, rhs)
        # the closure: the relative acceleration of the two grasps is zero
        self._jc = _closure_rows(model, data, self._hand, self._site, v, self._zero_closure,
                                 self._closure_plan, aug, rhs)
        qdd = np.empty(self.nv)
        if self._solve is None:  # one LU of the square augmented Jacobian (Eq. 8)
            cond = kernels.full_augmented(aug, rhs, qdd)
        else:
            cond = self._solve(aug, rhs, self.nb, v, self._params, self._xref, qdd)
        return qdd, v, cond

    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray,
                **kwargs: np.ndarray | None) -> CooperativeResult:
        """One control step (see :meth:`Controller.compute`), with the grasp wrenches.

        Args:
            q: System configuration (system.nq,).
            v: System velocity (system.nv,).
            desired_accel: Desired object acceleration on the task rows.
            **kwargs: ``momentum_rate`` (system momentum rate, thrusters).

        Raises:
            ConfigurationError, SingularConfigurationError: As the other controllers.
        """
        res = super().compute(q, v, desired_accel, **kwargs)
        return _finish(res, self.wrenches, self.data, self._jc, self.system)

    def _dense_rows(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                    momentum_rate: np.ndarray | None = None) -> DenseRows:
        base = super()._dense_rows(q, v, desired, momentum_rate)
        jc, rhs = _closure_rows_dense(self.model, self.data, self.system, v)
        hard = (np.vstack([base.hard[0], jc]), np.concatenate([base.hard[1], rhs]))
        return DenseRows(hard, base.task, base.variables, base.fixed, base.v_model)


class CooperativeSimplifiedController(SimplifiedController):
    """Simplified cooperative CT controller: body acceleration zero, body velocity kept.

    The paper's simplified controller (Eqs. 9-12) for the cooperative task: the
    object and closure rows over the joint columns (both arms, and the object's pin
    joint for two point grasps) in one solve, with drift terms and RNEA at the full
    state, body velocity included. The body rows of RNEA are a residual, ignored.

    Args:
        system: The cooperative system (the controller's model of it).
        kind: Object task kind (default "xytheta" planar, "pose" in 3D).
        load_sharing: "min-torque" (default) or "equal"; see
            :class:`WrenchDistribution`.
        squeeze: Squeeze setpoint [N].
        damping: Damped least squares on the object and closure rows.
        posture: Secondary objective for redundant systems.
        cond_limit: Largest accepted condition number.

    Raises:
        TaskError: Not a cooperative system, an over-determined equation, or bad
            options.
    """

    name = "cooperative-simplified"
    matrix_name = "cooperative arm Jacobian"

    def __init__(self, system: CooperativeSystem, kind: str | None = None, *,
                 load_sharing: str = "min-torque", squeeze: float = 0.0,
                 damping: float = 0.0, posture: Posture | None = None,
                 cond_limit: float = COND_LIMIT) -> None:
        kind = _check_system(system, kind, False, "cooperative simplified")
        super().__init__(system.assembly, [_object_task(system, kind)], split_arms=False,
                         damping=damping, posture=posture, cond_limit=cond_limit)
        self.system = system
        self.wrenches = WrenchDistribution(system, load_sharing, squeeze, cond_limit, self.name)
        nb, nv, m = self.nb, self.nv, self.task_dim
        c = len(system.closure_rows)
        self.closure_dim = c
        rows = np.arange(m + c, dtype=np.int64)
        cols = np.arange(nb, nv, dtype=np.int64)
        # the closure couples the arms: one block, every joint column (the parent's
        # per-arm blocks and their kernel state are not used)
        self.blocks = (Block((0,), rows, cols),)
        self._xref = np.zeros(nv)  # the base writes the posture error here
        fid = self.tasks[0].frame_id
        self._object_plan = (fid, kernels.block_index(self.tasks[0].rows, range(m), []), 0)
        self._closure_plan = (kernels.block_index(system.closure_rows, range(c), []), m)
        self._zero_closure = np.zeros(c)
        self._hand, self._site = system.closing_frame_id, system.site_frame_id
        self._rows_all = np.zeros((m + c, nv))
        self._rhs_all = np.zeros(m + c)
        self._a_joint = np.zeros((m + c, nv - nb))
        self._b_joint = np.zeros(m + c)
        self._jc = np.zeros((6, nv))

    def _accelerations(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                       body_accel: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray,
                                                                      float]:
        model, data, aug, rhs = self.model, self.data, self._rows_all, self._rhs_all
        nb = self.nb
        # Eq. (11): Jacobians and J-dot at the full state, body velocity included
        _joint_jacobians_dot(model, data, q, v)
        fid, index, offset = self._object_plan
        _gather_task(_frame_jacobian(model, data, fid, LWA),
                     _frame_jacobian_dot(model, data, fid, LWA), v, desired, index, offset,
                     aug, rhs)
        self._jc = _closure_rows(model, data, self._hand, self._site, v, self._zero_closure,
                                 self._closure_plan, aug, rhs)
        qdd = np.zeros(self.nv)
        a_joint, b_joint = self._a_joint, self._b_joint
        a_joint[:] = aug[:, nb:]
        b_joint[:] = rhs
        if body_accel is not None:  # Eq. (13): a known body acceleration, a constant
            qdd[:nb] = self._body_accel(body_accel)
            b_joint -= aug[:, :nb] @ qdd[:nb]
        # Eq. (9) otherwise: zero body acceleration. Eq. (12) with the closure rows:
        # [J_o; J_c] over the joint columns (LU if square, else least change from the
        # posture acceleration)
        cond = kernels.dense_solve(a_joint, b_joint, v[nb:], self._params, self._xref[nb:],
                                   qdd[nb:])
        return qdd, v, cond

    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray,
                **kwargs: np.ndarray | None) -> CooperativeResult:
        """One control step (see :meth:`Controller.compute`), with the grasp wrenches.

        Args:
            q: System configuration (system.nq,).
            v: System velocity (system.nv,).
            desired_accel: Desired object acceleration on the task rows.
            **kwargs: ``body_accel``: a known body acceleration (body_nv,), Pinocchio's
                body block of ``qdd``, taken as a constant (Eq. 13); default zero.
        """
        res = super().compute(q, v, desired_accel, **kwargs)
        return _finish(res, self.wrenches, self.data, self._jc, self.system)

    def _dense_rows(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                    body_accel: np.ndarray | None = None) -> DenseRows:
        base = super()._dense_rows(q, v, desired, body_accel)
        hard = _closure_rows_dense(self.model, self.data, self.system, v)
        return DenseRows(hard, base.task, base.variables, base.fixed, base.v_model)


def _closure_rows_dense(model: pin.Model, data: pin.Data, system: CooperativeSystem,
                        v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closure rows ``(J_c, -J_c-dot v)`` over all of v (needs the Jacobians in data)."""
    rows = list(system.closure_rows)
    h, s = system.closing_frame_id, system.site_frame_id
    jc = (pin.getFrameJacobian(model, data, h, LWA) - pin.getFrameJacobian(model, data, s, LWA))
    djc = (pin.getFrameJacobianTimeVariation(model, data, h, LWA)
           - pin.getFrameJacobianTimeVariation(model, data, s, LWA))
    return jc[rows].copy(), -(djc @ v)[rows]


def _finish(res: ControlResult, wrenches: WrenchDistribution, data: pin.Data,
            closure_jacobian: np.ndarray, system: CooperativeSystem) -> CooperativeResult:
    force = res.generalized_force
    grasp, squeeze = wrenches(data, force, closure_jacobian)
    return CooperativeResult(force, res.qdd, res.body_nv, grasp, squeeze, system.actuated_v)


#: The cooperative controllers by the names reports use.
COOPERATIVE_CONTROLLERS: dict[str, type] = {
    "cooperative-full": CooperativeFullOrderController,
    "cooperative-simplified": CooperativeSimplifiedController,
}
