"""The controller base: rows -> one solve -> RNEA.

Every controller computes one step the same way (DESIGN.md)::

    compute(q, v, a_des):
        kinematics once                       (_kinematics: one Pinocchio pass)
        eq = equation(q, v, a_des)            (the rows it stacks, the columns it solves for)
        qdd = solve(eq)                       (ffct.solve; a proxsuite QP with limits)
        generalized force = rnea(q, v_model, qdd)

A controller is only a choice of rows and columns, made in one place,
:meth:`Controller.equation`, from two attributes:

- ``momentum_rows`` (non-empty for the full-order controller, Eqs. 6-8): the system's
  momentum-rate rows are stacked on the task rows, and every column is solved for;
- ``solves_body`` (False for the simplified controller, Eqs. 9-12): the body columns
  are not solved for but fixed at the assumed body acceleration,
  :meth:`Controller._body_acceleration` (zero: Eq. 9; known: Eq. 13), while the
  body velocity stays in the drifts and in RNEA (Eq. 11).

Cooperative controllers add closure rows to the hard rows (``Controller._constraint_rows``)
and distribute the grasp wrenches after RNEA (``Controller._finish``). The QP path (limits)
solves the same Equation.

Two backends compute the same step (``backend=``, :attr:`Controller.backend`): the
Python reference above, and by default, when it is available and the controller is
made only of what it knows, the compiled step (:mod:`ffct._native`: the same rows,
rule and blocks in one C++ call). Bad input becomes :class:`~ffct.errors.ConfigurationError`
without checks on the happy path: Pinocchio checks sizes, and a non-finite input shows
up as a NaN condition number, which triggers the diagnosis. The one check made at
every step is the norm of q's unit blocks (a quaternion, a planar (cos, sin) pair):
Pinocchio accepts a non-unit one and silently scales the rotation it stands for.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ffct.controllers.backend import NativeBackend
from ffct.controllers.options import Limits, Posture, check_redundancy, limit_bounds
from ffct.controllers.units import (
    characteristic_length,
    characteristic_mass,
    column_scale,
    row_scale,
)
from ffct.errors import ConfigurationError, FfctError, TaskError
from ffct.robot import Robot
from ffct.robot.state import UNIT_NORM_TOL
from ffct.solve import (
    COND_LIMIT,
    Equation,
    Solution,
    Structure,
    check_condition,
    solve_equation,
)
from ffct.tasks import (
    PLANAR_ROWS,
    BoundTask,
    Rows,
    Task,
    TaskState,
    bind_tasks,
    extra_kinematics,
    kinematics_needed,
    row_index,
    state_kinematics,
)

if TYPE_CHECKING:
    from ffct.controllers.batch import ControlBatch
    from ffct.solve.qp import EquationQP

__all__ = ["ControlResult", "Controller", "Limits", "Posture", "TaskState"]

_F64 = np.dtype(np.float64)

@dataclass(frozen=True, slots=True)
class ControlResult:
    """What one control step produced.

    Attributes:
        generalized_force: RNEA's output at the planned accelerations, (nv,): the
            body rows are the residual wrench, the joint rows the torques.
        qdd: Generalized accelerations the controller planned, (nv,). The body block
            is Pinocchio's (body-frame spatial acceleration for a free-flyer).
        body_nv: Number of body rows (6, 3, or 0 for a fixed base).
        arm_inertia_ratio: The simplified controllers' a-priori indicator of their
            model error at this state
            (:class:`~ffct.controllers.simplified.ArmInertiaRatio`: the arms'
            locked inertia over the body's, summed over the body's directions of
            motion; it bounds the relative error of the arms' accelerations in
            their kinetic-energy norm). ``None`` for the other controllers.
    """

    generalized_force: np.ndarray
    qdd: np.ndarray
    body_nv: int
    arm_inertia_ratio: float | None = field(default=None, kw_only=True)

    @property
    def tau(self) -> np.ndarray:
        """Joint torques to apply [N m or N], (n_joints,), in v order."""
        return self.generalized_force[self.body_nv:]

    @property
    def body_wrench_residual(self) -> np.ndarray:
        """The body rows of RNEA, (body_nv,), body frame, linear then angular [N, N m].

        The wrench the plan needs on the body from outside: the full-order
        controller makes it equal the commanded external wrench (zero without
        thrusters; with ``thrusters=True`` it is the thrusters' wrench); the
        simplified one leaves a residual that it ignores (Eq. 12).
        """
        return self.generalized_force[: self.body_nv]

    def applied_force(self, body_wrench: np.ndarray | None = None) -> np.ndarray:
        """The generalized force (nv,) a plant receives: torques, and no body force.

        Args:
            body_wrench: External wrench on the body (thrusters), body frame; default 0.
        """
        out = self.generalized_force.copy()
        out[: self.body_nv] = 0.0 if body_wrench is None else body_wrench
        return out


def _result_maker() -> Callable[[np.ndarray, np.ndarray, int, float | None], ControlResult]:
    """``ControlResult(force, qdd, body_nv, arm_inertia_ratio=ratio)`` at half the cost.

    The frozen dataclass's ``__init__`` sets each field through ``object.__setattr__``;
    the slots' own descriptors do the same in a quarter of a microsecond less, which is
    a tenth of a compiled step on a small robot.
    """
    slots = ControlResult.__dict__
    set_force, set_qdd, set_nb, set_ratio = (
        slots[name].__set__ for name in ("generalized_force", "qdd", "body_nv",
                                         "arm_inertia_ratio"))
    new = object.__new__

    def result(force: np.ndarray, qdd: np.ndarray, body_nv: int,
               ratio: float | None) -> ControlResult:
        out = new(ControlResult)
        set_force(out, force)
        set_qdd(out, qdd)
        set_nb(out, body_nv)
        set_ratio(out, ratio)
        return out

    return result


_result = _result_maker()


def _stack(rows: list[Rows], nv: int) -> Rows:
    """Rows stacked in order (one source: as is)."""
    if len(rows) == 1:
        return rows[0]
    m = sum(r.drift.shape[0] for r in rows)
    jac, drift = np.empty((m, nv)), np.empty(m)
    i = 0
    for r in rows:
        k = r.drift.shape[0]
        jac[i: i + k] = r.jacobian
        drift[i: i + k] = r.drift
        i += k
    return Rows(jac, drift)


def _frozen_zeros(n: int) -> np.ndarray:
    z = np.zeros(n)
    z.setflags(write=False)
    return z


class Controller(NativeBackend):
    """Computed-torque controller: ``compute(q, v, desired_accel) -> ControlResult``.

    This base is the fixed-base form (task rows over every column, Eqs. 1-5);
    subclasses choose rows and columns through ``momentum_rows`` and ``solves_body``
    (module docstring), read in one place, :meth:`equation`.

    Args:
        robot: The controller's model of the robot (it may differ from the plant's).
        tasks: Tasks (:mod:`ffct.tasks`); ``desired_accel`` stacks their rows in this
            order.
        damping: Damped-least-squares factor for the task rows (0: exact, and raise
            :class:`~ffct.errors.SingularConfigurationError` near singularities).
        posture: Secondary objective for redundant task sets (default: damp joint
            velocities with kv = 2 1/s).
        cond_limit: Largest accepted condition number of a solved matrix (1-norm,
            of the nondimensional matrix: free of the units of mass and length, see
            :mod:`ffct.solve.dense`).
        limits: Joint acceleration and torque limits (solved as a QP).
        backend: "auto" (the compiled step when available and applicable, else the
            Python reference), "native" (required) or "python" (:mod:`ffct._native`).
        redundancy: How redundant task sets are resolved
            (:data:`~ffct.controllers.options.REDUNDANCIES`): "least-norm" (default)
            or "inertia-weighted" (the model's mass matrix as the metric).

    Raises:
        TaskError: Invalid or over-determined tasks, bad options, or a backend that
            is unknown or not possible.
    """

    #: Short name used by the CLI and reports.
    name: str = "controller"
    #: What the solved matrix is called in error messages.
    matrix_name: str = "Jacobian"
    #: Keyword inputs of :meth:`compute` this controller takes.
    inputs: tuple[str, ...] = ()
    #: Rows of the 6D momentum rate stacked as hard rows (empty: none).
    momentum_rows: tuple[int, ...] = ()
    #: Whether the body columns are solved for (else fixed at _body_acceleration).
    solves_body: bool = True
    #: Whether the drifts and RNEA see the body at rest (the ablation).
    neglects_body_velocity: bool = False
    #: Whether the structured algorithm eliminates the body columns.
    structured: bool = False
    #: Whether the kinematics pass computes the composite inertias (``oYcrb``), for
    #: :meth:`_indicator`.
    composite_inertia: bool = False
    #: Condition number of the last step's solved equation (nondimensional; NaN before
    #: the first step and on the QP path): what a closed loop watches for singularities.
    last_condition: float = math.nan
    #: The solve of the Equation, ``solver(eq, damping, structured) -> Solution``: the
    #: numpy/LAPACK reference; a compiled backend with the same signature replaces it.
    solver: Callable[[Equation, float, bool], Solution] = staticmethod(solve_equation)

    def __init__(self, robot: Robot, tasks: Sequence[Task] | Task, *, damping: float = 0.0,
                 posture: Posture | None = None, cond_limit: float = COND_LIMIT,
                 limits: Limits | None = None, backend: str = "auto",
                 redundancy: str = "least-norm") -> None:
        if not isinstance(robot, Robot):
            raise TaskError(f"expected an ffct.Robot, got {type(robot).__name__}")
        self.redundancy = check_redundancy(redundancy, limits)
        if not (math.isfinite(damping) and damping >= 0.0):
            raise TaskError(f"damping must be >= 0, got {damping!r}")
        if not cond_limit > 1.0:
            raise TaskError(f"cond_limit must be > 1, got {cond_limit!r}")
        self.robot = robot
        self.model: pin.Model = robot.model
        self.data: pin.Data = robot.model.createData()
        self.tasks: tuple[BoundTask, ...] = bind_tasks(robot, tasks)
        self.damping = float(damping)
        self.posture = posture if posture is not None else Posture()
        if self.posture.q_ref is not None:
            robot.check_q(self.posture.q_ref, "posture.q_ref")
        self._kp = float(self.posture.kp) if self.posture.q_ref is not None else 0.0
        self._kv = float(self.posture.kv)
        self.cond_limit = float(cond_limit)
        self.nv = robot.nv
        self.nb = robot.body_nv
        self.task_dim = sum(t.dim for t in self.tasks)
        offsets = np.cumsum([0] + [t.dim for t in self.tasks])
        self.task_slices = tuple(slice(int(a), int(b)) for a, b in zip(offsets[:-1], offsets[1:],
                                                                       strict=True))
        self._desired_shape = (self.task_dim,)
        self._needs = kinematics_needed(self.tasks)
        # q's unit-norm blocks (quaternions, (cos, sin) pairs), checked at every step
        self._unit_blocks = tuple((b.start, b.stop) for b in robot.unit_blocks)
        self._zero = _frozen_zeros(self.nv)
        self._no_rows = Rows(np.zeros((0, self.nv)), np.zeros(0))
        self.limits = limits
        self._qp: EquationQP | None = None
        if limits is not None:
            self._qp_bounds = limit_bounds(robot, limits)
        self._check_tasks()
        self._setup()
        # the metric's constant factor 1 / (m l^2): a dimensionless objective block
        self._metric_scale = 1.0 / (characteristic_mass(self.model)
                                    * characteristic_length(self.model) ** 2)
        self._attach_backend(backend)

    def _check_tasks(self) -> None:
        """Raise :class:`~ffct.errors.TaskError` for a task set this controller cannot solve."""
        if self.task_dim > self.nv:
            raise TaskError(f"{self.name} Jacobian: over-determined, {self.task_dim} task rows "
                            f"for {self.nv} columns")

    def _constraint_count(self) -> int:
        """Number of hard rows after the momentum rows (:meth:`_constraint_rows`)."""
        return 0

    def _constraint_row_kinds(self) -> tuple[int, ...]:
        """The 6D rows (0-2 linear, 3-5 angular) the constraint rows select (none here)."""
        return ()

    def _setup(self) -> None:
        """Build the column structure and the QP, from the choices of rows and columns."""
        nb, nv = self.nb, self.nv
        self.n_momentum = len(self.momentum_rows)
        self._momentum_sel = row_index(self.momentum_rows) if self.momentum_rows else None
        self.n_hard = self.n_momentum + self._constraint_count()
        self._zero_hard = _frozen_zeros(self.n_hard)
        free = range(nv) if self.solves_body else range(nb, nv)
        weights = np.ones(nv)
        if self.momentum_rows:
            weights[:nb] = 0.0  # the momentum rows determine the body: no posture on it
        # the units' scales that make every solved matrix nondimensional (scale-free
        # condition numbers, ffct.solve.dense)
        length, mass = characteristic_length(self.model), characteristic_mass(self.model)
        hard_scale = np.r_[row_scale(self.momentum_rows, length, mass),
                           row_scale(self._constraint_row_kinds(), length)]
        task_scale = np.concatenate([row_scale(t.rows, length) for t in self.tasks])
        self.structure = Structure.build(nv, free, weights, self.n_momentum, self._blocks(free),
                                         column_scale(self.model, length),
                                         (hard_scale, task_scale))
        self.redundant = any(b.redundant for b in self.structure.blocks)
        if self.limits is not None:
            accel, torque = self._qp_bounds
            from ffct.solve.qp import EquationQP  # lazy: only controllers with limits

            self._qp = EquationQP(np.r_[np.full(nb, np.inf), accel], torque,
                                  self.limits.soft_tasks, self.limits.task_weight,
                                  f"{self.name} controller QP")

    def _blocks(self, free: Sequence[int]) -> list[tuple[Sequence[int], Sequence[int],
                                                         Sequence[int]]]:
        """Independent blocks ``(hard rows, task rows, columns)``: here one of everything."""
        return [(range(self.n_hard), range(self.task_dim), free)]

    @property
    def task_labels(self) -> tuple[str, ...]:
        """Labels of the tasks, in the order of the rows of ``desired_accel``."""
        return tuple(t.label for t in self.tasks)

    # ---------------------------------------------------------------- one step
    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray,
                **inputs: np.ndarray | None) -> ControlResult:
        """One control step: rows, one solve, then torques by RNEA.

        Args:
            q: Configuration (nq,), any array-like.
            v: Generalized velocity (nv,).
            desired_accel: Desired task accelerations, the tasks' rows stacked [m/s^2,
                rad/s^2] (LOCAL_WORLD_ALIGNED for frame tasks).
            **inputs: Controller-specific inputs (:attr:`inputs`: ``momentum_rate`` for
                the full-order controller, ``body_accel`` for the simplified ones).

        Raises:
            ConfigurationError: Wrong sizes, NaN or infinite inputs, unknown inputs, a
                quaternion or (cos, sin) pair in ``q`` whose norm is off 1 by more than
                :data:`~ffct.robot.state.UNIT_NORM_TOL` (the message names the entries).
            SingularConfigurationError: A (nearly) singular Jacobian equation.
            InfeasibleError: Limits that the tasks cannot meet (with ``limits``).
        """
        a = desired_accel
        if type(a) is not np.ndarray or a.dtype is not _F64 or a.shape != self._desired_shape:
            a = self._desired_array(a)
        if inputs:
            self._check_inputs(inputs)
        if self._step is not None:
            return self._compute_native(q, v, a, inputs)
        try:
            if type(q) is not np.ndarray or q.dtype is not _F64:
                q = np.asarray(q, dtype=float)
            for start, stop in self._unit_blocks:  # a non-unit quaternion scales rotations
                part = q[start:stop]
                if abs(math.sqrt(part @ part) - 1.0) > UNIT_NORM_TOL:
                    self.robot.check_q(q)  # raises, naming the entries
            if type(v) is not np.ndarray or v.dtype is not _F64:
                v = np.asarray(v, dtype=float)
            eq = self.equation(q, v, a, **inputs)
            if self._qp is None:
                sol = self.solve(eq)
                self.last_condition = sol.cond
                if not sol.cond <= self.cond_limit:
                    self._condition_failed(sol.cond, q, v, a, inputs)
                qdd = sol.qdd
            else:
                self.last_condition = math.nan
                qdd = self._qp(eq, self._torque_rows(q, eq.v_model))
            force = pin.rnea(self.model, self.data, q, eq.v_model, qdd)
        except FfctError:
            raise
        except (ValueError, TypeError, RuntimeError, IndexError) as exc:
            self._diagnose(q, v, a, inputs)
            lines = str(exc).strip().splitlines() or [type(exc).__name__]
            raise ConfigurationError("inputs", lines[0]) from None
        return self._finish(force, qdd, eq)

    def compute_many(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray, *,
                     threads: int = 1, **inputs: np.ndarray | None) -> ControlBatch:
        """:meth:`compute` at N states, each argument stacked (one row per state).

        ``q`` (N, nq), ``v`` (N, nv), ``desired_accel`` (N, task_dim), each input (N,
        its size). On the compiled step the loop over the states runs in C++ (the GIL released,
        optionally on ``threads`` threads) with the one-by-one calls' numbers
        (:mod:`ffct.controllers.batch`).

        Raises:
            ConfigurationError: Arrays of the wrong shapes, ``threads`` < 1.
            FfctError: What :meth:`compute` raises at the first state it refuses.
        """
        from ffct.controllers.batch import compute_many  # on first use: not a first step's

        return compute_many(self, q, v, desired_accel, threads=threads, **inputs)

    def _finish_native(self, out: tuple) -> ControlResult:
        """The result from the compiled step's ``(force, qdd, cond, ratio)``."""
        return _result(out[0], out[1], self.nb, self._native_ratio(out[3]))

    def _native_ratio(self, value: float) -> float | None:
        """The indicator from the compiled step's value (:meth:`_indicator`): none here."""
        return None

    def equation(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                 momentum_rate: np.ndarray | None = None,
                 body_accel: np.ndarray | None = None) -> Equation:
        """The rows this controller stacks and the columns it solves for, at ``(q, v)``.

        The one place where the full-order controller (Eq. 8) and the simplified one
        (Eq. 12) differ (two lines): the momentum-rate rows and the body columns.

        Args:
            q: Configuration (nq,).
            v: Velocity (nv,).
            desired: Desired task accelerations (task_dim,).
            momentum_rate: Commanded momentum rate (full order; default 0).
            body_accel: Known body acceleration this step (simplified, Eq. 13).
        """
        v_model = self._model_velocity(v)
        self._kinematics(q, v_model)
        task = _stack([t.compute(self.data) for t in self.tasks], self.nv)
        # Full order (Eq. 8) and simplified (Eq. 12) differ in these two lines only:
        # momentum-rate rows (Eq. 7) or none; body columns solved for, or fixed at the
        # assumed body acceleration (Eq. 9: zero, Eq. 13: known).
        hard, target = self._momentum(momentum_rate) if self.momentum_rows else ([], None)
        fixed = self._zero if self.solves_body else self._fixed(q, v_model, body_accel)
        constraint = self._constraint_rows()
        if constraint is not None:  # closed chains: exact closure rows
            hard.append(constraint)
        x0 = v_model * -self._kv  # the posture target on the joint columns
        if self._kp:
            x0 += self._kp * pin.difference(self.model, q, self.posture.q_ref)
        x0[: self.nb] = 0.0
        return Equation(self.structure, _stack(hard, self.nv) if hard else self._no_rows,
                        self._zero_hard if target is None else target, task, desired, fixed,
                        x0, v_model, self._metric(q))

    def _metric(self, q: np.ndarray) -> np.ndarray | None:
        """The objective's metric (inertia-weighted redundancy), else ``None``.

        The model's mass matrix over ``m l^2`` (characteristic mass and length: a
        constant factor, which changes no solution and makes the objective block
        dimensionless); only redundant blocks read it.
        """
        if self.redundancy == "least-norm" or not self.redundant:
            return None
        mass = pin.crba(self.model, self.data, q)
        return (np.triu(mass) + np.triu(mass, 1).T) * self._metric_scale

    def _momentum(self, momentum_rate: np.ndarray | None) -> tuple[list[Rows], np.ndarray | None]:
        """The momentum-rate rows ``h-dot = A_g qdd + A_g-dot v`` and their target."""
        rows = Rows(self.data.Ag[self._momentum_sel], self.data.dhg.vector[self._momentum_sel])
        if momentum_rate is None:
            return [rows], None  # momentum conserved
        target = np.zeros(self.n_hard)
        target[: self.n_momentum] = self._momentum_rate(momentum_rate)
        return [rows], target

    def _fixed(self, q: np.ndarray, v: np.ndarray, body_accel: np.ndarray | None) -> np.ndarray:
        """Accelerations of the fixed columns: the body block, assumed or given."""
        fixed = np.zeros(self.nv)
        fixed[: self.nb] = (self._body_acceleration(q, v) if body_accel is None
                            else self._checked_body_accel(body_accel))
        return fixed

    def solve(self, eq: Equation) -> Solution:
        """Solve an Equation this controller built (no limits), with :attr:`solver`."""
        return self.solver(eq, self.damping, self.structured)

    # ---------------------------------------------------------------- the model's parts
    def _kinematics(self, q: np.ndarray, v_model: np.ndarray) -> None:
        """The step's one kinematics pass: every row reads ``self.data`` afterwards."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v_model, self._zero)  # drifts: qdd = 0
        if self.momentum_rows or self.composite_inertia:
            # A_g, the joint Jacobians, and the composite inertias (oYcrb)
            pin.computeCentroidalMap(model, data, q)
            if self.momentum_rows:
                pin.computeCentroidalMomentumTimeVariation(model, data)  # A_g-dot v, qdd = 0
        else:
            pin.computeJointJacobians(model, data)
        if self._needs:
            extra_kinematics(model, data, self._needs)

    def _model_velocity(self, v: np.ndarray) -> np.ndarray:
        """The velocity the rows and RNEA use: v, or v with the body at rest (ablation)."""
        if not self.neglects_body_velocity:
            return v
        v_model = v.copy()
        v_model[: self.nb] = 0.0
        return v_model

    def _body_acceleration(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The assumed body block of qdd where the body columns are fixed, at velocity ``v``.

        ``v`` is the model's velocity (the body's is zero in the velocity ablation).
        Here zero; the simplified controllers choose (``body_motion``, Eq. 9; Eq. 13).
        """
        return self._zero[: self.nb]

    def _indicator(self) -> float | None:
        """The step's a-priori model-error indicator (the simplified controllers'), or None."""
        return None

    def _constraint_rows(self) -> Rows | None:
        """Hard rows after the momentum rows (closure rows of a closed chain); none here."""
        return None

    def _finish(self, force: np.ndarray, qdd: np.ndarray, eq: Equation) -> ControlResult:
        """The step's result from RNEA's generalized force (``self.data`` after RNEA)."""
        return ControlResult(force, qdd, self.nb, arm_inertia_ratio=self._indicator())

    # ---------------------------------------------------------------- inputs
    def _momentum_rate(self, momentum_rate: object) -> np.ndarray:
        rate = np.asarray(momentum_rate, dtype=float)
        if rate.shape != (self.n_momentum,):
            raise ConfigurationError("momentum_rate", f"expected shape ({self.n_momentum},) "
                                     "(linear, then angular, about the centre of mass, world "
                                     f"axes), got {rate.shape}")
        return rate

    def _checked_body_accel(self, body_accel: object) -> np.ndarray:
        ba = np.asarray(body_accel, dtype=float)
        if ba.shape != (self.nb,):
            raise ConfigurationError("body_accel", f"expected shape ({self.nb},), got "
                                     f"{ba.shape}")
        return ba

    def _check_inputs(self, inputs: dict) -> None:
        for key in inputs:
            if key not in self.inputs:
                valid = ", ".join(self.inputs) or "none"
                raise ConfigurationError(key, f"the {self.name} controller takes no {key!r} "
                                         f"input; its inputs are: {valid}")

    def _desired_array(self, desired_accel: object) -> np.ndarray:
        """``desired_accel`` as a float64 array of the task shape, or raise."""
        try:
            a = np.asarray(desired_accel, dtype=float)
        except (TypeError, ValueError):
            raise ConfigurationError("desired_accel", f"expected numbers, got "
                                     f"{desired_accel!r}") from None
        if a.shape != self._desired_shape:
            raise ConfigurationError(
                "desired_accel", f"expected shape {self._desired_shape} (tasks "
                f"{', '.join(self.task_labels)}), got {a.shape}")
        return a

    def _condition_failed(self, cond: float, q: object, v: object, a: np.ndarray,
                          extra: dict) -> None:
        if math.isnan(cond):
            self._diagnose(q, v, a, extra)
            raise FfctError(f"{self.name}: the solve produced NaN for finite inputs")
        if self.damping and math.isfinite(cond):
            return  # damped least squares: ill-conditioning is what damping is for
        check_condition(cond, self.cond_limit, f"{self.name} controller: {self.matrix_name}")

    def _diagnose(self, q: object, v: object, a: np.ndarray, extra: dict) -> None:
        """Raise the ConfigurationError that explains bad inputs, if any."""
        self.robot.check_q(q)
        self.robot.check_v(v)
        if not np.all(np.isfinite(a)):
            raise ConfigurationError("desired_accel", f"entries "
                                     f"{np.flatnonzero(~np.isfinite(a)).tolist()} are NaN "
                                     "or infinite")
        for key, value in extra.items():
            if value is not None and not np.all(np.isfinite(np.asarray(value, float))):
                raise ConfigurationError(key, "contains NaN or infinite entries")

    # ---------------------------------------------------------------- QP with limits
    def _torque_rows(self, q: np.ndarray, v_model: np.ndarray) -> Rows:
        """Joint torques as rows, ``tau = M[joints] qdd + h[joints]`` (for the QP)."""
        mass = pin.crba(self.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        bias = pin.nonLinearEffects(self.model, self.data, q, v_model)
        return Rows(mass[self.nb:], bias[self.nb:])

    # ---------------------------------------------------------------- feedback
    def task_state(self, q: np.ndarray, v: np.ndarray) -> list[TaskState]:
        """Measured state of every task (see :class:`~ffct.tasks.TaskState`).

        Not part of :meth:`compute`; closed loops call it to evaluate feedback.
        """
        q = self.robot.check_q(q)
        v = self.robot.check_v(v)
        state_kinematics(self.model, self.data, q, v, self._needs)
        return [t.state(self.data) for t in self.tasks]

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(robot={self.robot.name!r}, "
                f"tasks=[{', '.join(self.task_labels)}])")


def momentum_rows_of(robot: Robot) -> tuple[int, ...]:
    """The rows of the 6D momentum rate a robot's body can change (planar: x, y, rz)."""
    if robot.base == "fixed":
        return ()
    return PLANAR_ROWS if robot.base == "planar" else (0, 1, 2, 3, 4, 5)
