"""The controller base: shared validation, RNEA and result packaging.

Every controller solves one linear system for accelerations, then calls inverse
dynamics (``pin.rnea``) with them (DESIGN.md). Subclasses implement only
:meth:`Controller._accelerations`: build rows, solve. This base validates the task
set when the controller is built, owns the ``pin.Data`` and buffers, runs RNEA and
turns bad input into :class:`~ffct.errors.ConfigurationError` without paying for
checks on the happy path: Pinocchio checks sizes, and a non-finite input shows up
as a NaN condition estimate from the solve kernel, which triggers the diagnosis.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError, FfctError, TaskError
from ffct.robot import Robot
from ffct.solve import COND_LIMIT, QPSolve, check_condition
from ffct.tasks import LWA, BoundEndpointTask, EndpointTask, bind_tasks

_rnea = pin.rnea


@dataclass(frozen=True, slots=True)
class ControlResult:
    """What one control step produced.

    Attributes:
        generalized_force: RNEA's output at the planned accelerations, (nv,): the
            body rows are the residual wrench, the joint rows the torques.
        qdd: Generalized accelerations the controller planned, (nv,). The body block
            is Pinocchio's (body-frame spatial acceleration for a free-flyer).
        body_nv: Number of body rows (6, 3, or 0 for a fixed base).
    """

    generalized_force: np.ndarray
    qdd: np.ndarray
    body_nv: int

    @property
    def tau(self) -> np.ndarray:
        """Joint torques to apply [N m or N], (n_joints,), in v order."""
        return self.generalized_force[self.body_nv:]

    @property
    def body_wrench_residual(self) -> np.ndarray:
        """The body rows of RNEA, (body_nv,), body frame, linear then angular [N, N m].

        The wrench the plan needs on the body from outside: the full-order
        controller makes it equal the commanded external wrench (zero without
        thrusters); the simplified one leaves a residual that it ignores (Eq. 12).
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


# ControlResult's generated frozen __init__ sets each field through
# object.__setattr__ (~0.4 us for three fields); the hot path sets the slots
# directly through their descriptors instead (~0.25 us). Same object, same class.
_new_result = object.__new__
_set_force = ControlResult.generalized_force.__set__  # type: ignore[attr-defined]
_set_qdd = ControlResult.qdd.__set__  # type: ignore[attr-defined]
_set_body_nv = ControlResult.body_nv.__set__  # type: ignore[attr-defined]
_F64 = np.dtype(np.float64)


def _result(force: np.ndarray, qdd: np.ndarray, body_nv: int) -> ControlResult:
    """``ControlResult(force, qdd, body_nv)``, built without the dataclass __init__."""
    r = _new_result(ControlResult)
    _set_force(r, force)
    _set_qdd(r, qdd)
    _set_body_nv(r, body_nv)
    return r


@dataclass(frozen=True)
class Posture:
    """Secondary joint objective for redundant tasks (resolved in the task null space).

    The preferred joint acceleration is ``kp (q_ref - q) - kv v`` on the joint
    coordinates; the controller takes the acceleration closest to it (Euclidean norm
    over joint accelerations) that still meets every task.

    Attributes:
        q_ref: Reference configuration (nq,); ``None`` for velocity damping only.
        kp: Posture stiffness [1/s^2] (used only with ``q_ref``).
        kv: Joint velocity damping [1/s].
    """

    q_ref: np.ndarray | None = None
    kp: float = 1.0
    kv: float = 2.0



@dataclass(frozen=True)
class Limits:
    """Joint acceleration and torque limits, enforced with a proxsuite QP.

    With limits, a controller solves one QP per step instead of its linear system:
    same rows, same posture objective, plus the limits as inequalities. Tasks stay
    exact (the QP raises :class:`~ffct.errors.InfeasibleError` when the limits make
    them impossible) unless ``soft_tasks``, which trades task error for feasibility
    with weight ``task_weight`` against the posture objective.

    Attributes:
        accel: Joint acceleration bound(s) [rad/s^2 or m/s^2], scalar or one per joint.
        torque: Joint torque bound(s) [N m or N], scalar, one per joint, or "model"
            for the URDF's effort limits.
        soft_tasks: Task rows become a weighted objective (momentum rows stay exact).
        task_weight: Weight of the task error (against 1 for the posture objective).
    """

    accel: float | Sequence[float] | None = None
    torque: float | Sequence[float] | str | None = None
    soft_tasks: bool = False
    task_weight: float = 1e4


class Controller(ABC):
    """Computed-torque controller: ``compute(q, v, desired_accel) -> ControlResult``.

    Args:
        robot: The controller's model of the robot (it may differ from the plant's).
        tasks: Endpoint tasks; ``desired_accel`` stacks their rows in this order.
        damping: Damped-least-squares factor for the task rows (0: exact, and raise
            :class:`~ffct.errors.SingularConfigurationError` near singularities).
        posture: Secondary objective for redundant task sets (default: damp joint
            velocities with kv = 2 1/s).
        cond_limit: Largest accepted condition number of a solved matrix (1-norm
            estimate; the momentum rows are in [kg], the task rows in [m]).
        limits: Joint acceleration and torque limits (solved as a QP).

    Raises:
        TaskError: Invalid or over-determined tasks, or bad options.
    """

    #: Short name used by the CLI and reports.
    name: str = "controller"
    #: What the solved matrix is called in error messages.
    matrix_name: str = "Jacobian"

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask, *,
                 damping: float = 0.0, posture: Posture | None = None,
                 cond_limit: float = COND_LIMIT, limits: Limits | None = None) -> None:
        if not isinstance(robot, Robot):
            raise TaskError(f"expected an ffct.Robot, got {type(robot).__name__}")
        if not (math.isfinite(damping) and damping >= 0.0):
            raise TaskError(f"damping must be >= 0, got {damping!r}")
        if not cond_limit > 1.0:
            raise TaskError(f"cond_limit must be > 1, got {cond_limit!r}")
        self.robot = robot
        self.model: pin.Model = robot.model
        self.data: pin.Data = robot.model.createData()
        self.tasks: tuple[BoundEndpointTask, ...] = bind_tasks(robot, tasks)
        self.damping = float(damping)
        self.damping2 = self.damping ** 2
        self.posture = posture if posture is not None else Posture()
        if self.posture.q_ref is not None:
            robot.check_q(self.posture.q_ref, "posture.q_ref")
        self._kp = float(self.posture.kp) if self.posture.q_ref is not None else 0.0
        self._kv = float(self.posture.kv)
        self._params = np.array([self.damping2, self._kp, self._kv])  # kernels' scalars
        self.cond_limit = float(cond_limit)
        self.nv = robot.nv
        self.nb = robot.body_nv
        self.task_dim = sum(t.dim for t in self.tasks)
        offsets = np.cumsum([0] + [t.dim for t in self.tasks])
        self.task_slices = tuple(slice(int(a), int(b)) for a, b in zip(offsets[:-1], offsets[1:],
                                                                       strict=True))
        self._desired_shape = (self.task_dim,)
        self._xref = np.zeros(self.nv)  # posture error, stays zero without q_ref
        self.limits = limits
        self._qp = None
        if limits is not None:
            self._qp_bounds = self._limit_arrays(limits)

    @property
    def task_labels(self) -> tuple[str, ...]:
        """Labels of the tasks, in the order of the rows of ``desired_accel``."""
        return tuple(t.label for t in self.tasks)

    def compute(self, q: np.ndarray, v: np.ndarray, desired_accel: np.ndarray,
                **kwargs: np.ndarray | None) -> ControlResult:
        """One control step: planned accelerations, then torques by RNEA.

        Args:
            q: Configuration (nq,).
            v: Generalized velocity (nv,).
            desired_accel: Desired task accelerations, the tasks' rows stacked,
                LOCAL_WORLD_ALIGNED [m/s^2, rad/s^2].
            **kwargs: Controller-specific inputs (``momentum_rate`` for the full-order
                controller, ``body_accel`` for the known-body-acceleration one).

        Raises:
            ConfigurationError: Wrong sizes, NaN or infinite inputs.
            SingularConfigurationError: A (nearly) singular Jacobian equation.
            InfeasibleError: Limits that the tasks cannot meet (with ``limits``).
        """
        a = desired_accel
        if type(a) is not np.ndarray or a.dtype is not _F64 or a.shape != self._desired_shape:
            a = self._desired_array(a)
        try:
            if self._kp:
                self._xref[:] = pin.difference(self.model, q, self.posture.q_ref)
            if self.limits is not None:
                qdd, v_model = self._accelerations_qp(q, v, a, **kwargs)
            else:
                qdd, v_model, cond = (self._accelerations(q, v, a, **kwargs) if kwargs
                                      else self._accelerations(q, v, a))
                if not cond <= self.cond_limit:
                    self._condition_failed(cond, q, v, a, kwargs)
            force = _rnea(self.model, self.data, q, v_model, qdd)
        except FfctError:
            raise
        except (ValueError, TypeError, RuntimeError, IndexError) as exc:
            self._diagnose(q, v, a, kwargs)
            raise ConfigurationError("inputs", str(exc)) from None
        return _result(force, qdd, self.nb)

    def _desired_array(self, desired_accel: object) -> np.ndarray:
        """``desired_accel`` as a float64 array of the task shape, or raise."""
        a = np.asarray(desired_accel, dtype=float)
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
        if self.damping2 and math.isfinite(cond):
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

    @abstractmethod
    def _accelerations(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                       **kwargs: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, float]:
        """Planned accelerations (nv,), the velocity RNEA must use, condition estimate."""

    # ---------------------------------------------------------------- QP with limits
    @abstractmethod
    def _dense_rows(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                    **kwargs: np.ndarray | None) -> DenseRows:
        """The controller's rows over all of v, for the QP (numpy, not the hot path)."""

    def _limit_arrays(self, limits: Limits) -> tuple[np.ndarray, np.ndarray]:
        nj = self.robot.n_joints

        def expand(value: object, label: str) -> np.ndarray:
            arr = np.broadcast_to(np.asarray(value, dtype=float), (nj,)).copy() \
                if np.ndim(value) == 0 else np.asarray(value, dtype=float)
            if arr.shape != (nj,) or not np.all(arr > 0):
                raise TaskError(f"limits.{label} must be positive, a scalar or one per joint "
                                f"({nj}), got {value!r}")
            return arr

        accel = np.full(nj, np.inf) if limits.accel is None else expand(limits.accel, "accel")
        if limits.torque is None:
            torque = np.full(nj, np.inf)
        elif isinstance(limits.torque, str):
            if limits.torque != "model":
                raise TaskError(f"limits.torque must be a number, one per joint or 'model', "
                                f"got {limits.torque!r}")
            torque = expand(self.model.effortLimit[self.nb:], "torque ('model' effort limits)")
        else:
            torque = expand(limits.torque, "torque")
        if not limits.task_weight > 0:
            raise TaskError("limits.task_weight must be positive")
        return accel, torque

    def _accelerations_qp(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                          **kwargs: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        rows = self._dense_rows(q, v, desired, **kwargs)
        nb, nv = self.nb, self.nv
        var, fixed = rows.variables, rows.fixed
        fix = np.setdiff1d(np.arange(nv), var)
        a_h, b_h = rows.hard
        a_t, b_t = rows.task
        b_h = b_h - a_h[:, fix] @ fixed[fix]
        b_t = b_t - a_t[:, fix] @ fixed[fix]
        a_h, a_t = a_h[:, var], a_t[:, var]
        joint_var = var >= nb
        weights = joint_var.astype(float)
        x0 = np.zeros(var.size)
        x0[joint_var] = self._kp * self._xref[var[joint_var]] - self._kv * v[var[joint_var]]
        hess = np.diag(np.maximum(weights, 1e-9))  # unpenalized body columns: tiny weight
        grad = -weights * x0
        if self.limits.soft_tasks:
            w = self.limits.task_weight
            hess = hess + w * a_t.T @ a_t
            grad = grad - w * a_t.T @ b_t
            a_eq, b_eq = a_h, b_h
        else:
            a_eq, b_eq = np.vstack([a_h, a_t]), np.concatenate([b_h, b_t])
        accel_lim, torque_lim = self._qp_bounds
        mass = pin.crba(self.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        bias = pin.nonLinearEffects(self.model, self.data, q, rows.v_model)
        offset = mass[nb:, fix] @ fixed[fix] + bias[nb:]
        c = mass[nb:, var]
        lb = np.full(var.size, -np.inf)
        ub = np.full(var.size, np.inf)
        lb[joint_var] = -accel_lim[var[joint_var] - nb]
        ub[joint_var] = accel_lim[var[joint_var] - nb]
        if self._qp is None:
            self._qp = QPSolve(var.size, b_eq.size, c.shape[0], lb, ub,
                               what=f"{self.name} controller QP")
        x = self._qp(hess, grad, a_eq, b_eq, c, -torque_lim - offset, torque_lim - offset)
        qdd = fixed.copy()
        qdd[var] = x
        return qdd, rows.v_model

    # ---------------------------------------------------------------- helpers
    def _task_rows_dense(self, v_model: np.ndarray, desired: np.ndarray) -> tuple[np.ndarray,
                                                                                np.ndarray]:
        """Stacked task Jacobian (m, nv) and ``a_des - J-dot v`` from Pinocchio (numpy)."""
        jac = np.vstack([pin.getFrameJacobian(self.model, self.data, t.frame_id, LWA)[t.row_sel]
                         for t in self.tasks])
        djac = np.vstack([pin.getFrameJacobianTimeVariation(self.model, self.data, t.frame_id,
                                                            LWA)[t.row_sel]
                          for t in self.tasks])
        return jac, desired - djac @ v_model

    def task_state(self, q: np.ndarray, v: np.ndarray) -> list[TaskState]:
        """Measured pose and velocity of every task frame, LOCAL_WORLD_ALIGNED.

        Not part of :meth:`compute`; closed loops call it to evaluate feedback.
        """
        q = self.robot.check_q(q)
        v = self.robot.check_v(v)
        pin.forwardKinematics(self.model, self.data, q, v)
        out = []
        for t in self.tasks:
            placement = pin.updateFramePlacement(self.model, self.data, t.frame_id)
            twist = pin.getFrameVelocity(self.model, self.data, t.frame_id, LWA)
            out.append(TaskState(placement.translation.copy(), placement.rotation.copy(),
                                 twist.linear.copy(), twist.angular.copy()))
        return out

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(robot={self.robot.name!r}, "
                f"tasks=[{', '.join(self.task_labels)}])")


@dataclass(frozen=True)
class DenseRows:
    """A controller's Jacobian equation over all of v (for the QP path and analysis).

    Attributes:
        hard: (A, b) rows that always hold exactly (the momentum rows), maybe empty.
        task: (A, b) task rows.
        variables: Columns solved for; the others are fixed.
        fixed: qdd values of the fixed columns (nv,).
        v_model: The velocity the controller's drift and RNEA use.
    """

    hard: tuple[np.ndarray, np.ndarray]
    task: tuple[np.ndarray, np.ndarray]
    variables: np.ndarray
    fixed: np.ndarray
    v_model: np.ndarray


@dataclass(frozen=True)
class TaskState:
    """Measured state of a task frame in the inertial frame.

    Attributes:
        position: Frame origin [m], (3,).
        rotation: Frame orientation (world from frame), (3, 3).
        linear_velocity: Origin velocity [m/s], world axes, (3,).
        angular_velocity: Angular velocity [rad/s], world axes, (3,).
    """

    position: np.ndarray
    rotation: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray
