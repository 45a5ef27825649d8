"""Task-space PD feedback and reference trajectories, to close the loop around a controller.

The paper's feedback law, per task row, in inertial space::

    a_des = a_ref + Kv (v_ref - v) + Kp (x_ref - x),     Kp = 100 1/s^2, Kv = 22 1/s

with the orientation error ``log3(R_ref R^T)`` (world axes) for angular rows. With an
exact CT controller each row is then the linear system ``e'' + Kv e' + Kp e = 0``
(natural frequency 10 rad/s, damping ratio 1.1).

References are callables of time returning a :class:`ReferenceSample`:
:class:`HoldPoint`, :class:`Circle`, or :class:`Trajectory` around a user function.
:class:`Tracker` ties a controller, one reference per task and the PD law together.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ffct.controllers.base import Controller, ControlResult, TaskState
from ffct.errors import ConfigurationError, TaskError

#: The paper's PD gains: Kp = 100 [1/s^2], Kv = 22 [1/s].
PAPER_KP = 100.0
PAPER_KV = 22.0


@dataclass(frozen=True)
class ReferenceSample:
    """Reference pose, velocity and acceleration of a task frame, inertial frame.

    Attributes:
        position: [m], (3,).
        velocity: [m/s], (3,).
        acceleration: [m/s^2], (3,).
        rotation: Reference orientation (world from frame), (3, 3); ``None`` when
            only positions are tracked.
        angular_velocity: [rad/s], world axes, (3,).
        angular_acceleration: [rad/s^2], world axes, (3,).
    """

    position: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray | None = None
    angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))


class Reference(ABC):
    """A reference trajectory: ``reference(t) -> ReferenceSample``."""

    @abstractmethod
    def __call__(self, t: float) -> ReferenceSample:
        """The reference at time ``t`` [s]."""


def _vec3(x: object, what: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float).reshape(-1)
    if arr.size == 2:
        arr = np.r_[arr, 0.0]
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ConfigurationError(what, f"expected a finite 2- or 3-vector, got {x!r}")
    return arr


def _rotation(r: object | None, what: str) -> np.ndarray | None:
    if r is None:
        return None
    if np.ndim(r) == 0:  # a planar angle about z [rad]
        return pin.utils.rotate("z", float(r))
    arr = np.asarray(r, dtype=float)
    if arr.shape != (3, 3) or not np.allclose(arr @ arr.T, np.eye(3), atol=1e-9):
        raise ConfigurationError(what, "expected a rotation matrix or a planar angle [rad]")
    return arr


class HoldPoint(Reference):
    """Hold an inertially fixed pose.

    Args:
        position: Point to hold [m] (2D or 3D).
        rotation: Orientation to hold: a rotation matrix, a planar angle about z
            [rad], or ``None`` (position only).
    """

    def __init__(self, position: Sequence[float] | np.ndarray,
                 rotation: np.ndarray | float | None = None) -> None:
        self._sample = ReferenceSample(_vec3(position, "HoldPoint.position"),
                                       rotation=_rotation(rotation, "HoldPoint.rotation"))

    def __call__(self, t: float) -> ReferenceSample:
        """The held pose (independent of ``t``)."""
        return self._sample


class Circle(Reference):
    """Move a point around a circle at constant speed, holding an orientation.

    ``p(t) = c + r (cos(phi) u + sin(phi) w)`` with ``phi = phase + 2 pi s(t) / T``,
    where ``u``, ``w`` span the plane. With ``ramp > 0`` the angular rate rises
    smoothly from zero over ``ramp`` seconds (a quintic blend), so that a robot at
    rest on the circle is not asked for a velocity step.

    Args:
        center: Circle centre [m].
        radius: Radius [m], positive.
        period: Time per revolution at full speed [s], positive.
        normal: Plane normal (default z: the x-y plane); the sense of rotation is
            right-handed about it.
        phase: Starting angle [rad], measured from ``u`` (default: world x projected
            on the plane, or world y if x is normal to it).
        ramp: Spin-up time [s] (0: full speed from t = 0).
        rotation: Orientation to hold (matrix or planar angle), or ``None``.
    """

    def __init__(self, center: Sequence[float] | np.ndarray, radius: float, period: float,
                 normal: Sequence[float] = (0.0, 0.0, 1.0), phase: float = 0.0,
                 ramp: float = 0.0, rotation: np.ndarray | float | None = None) -> None:
        if not (radius > 0 and period > 0 and ramp >= 0):
            raise ConfigurationError("Circle", f"radius and period must be positive and ramp "
                                     f">= 0, got {radius}, {period}, {ramp}")
        self.center = _vec3(center, "Circle.center")
        n = _vec3(normal, "Circle.normal")
        n = n / np.linalg.norm(n)
        u = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        u = u - n * (u @ n)
        self.u = u / np.linalg.norm(u)
        self.w = np.cross(n, self.u)
        self.radius, self.period, self.phase, self.ramp = float(radius), float(period), \
            float(phase), float(ramp)
        self.rotation = _rotation(rotation, "Circle.rotation")

    def _angle(self, t: float) -> tuple[float, float, float]:
        """Angle, rate and acceleration of the circle parameter at time t."""
        rate = 2.0 * math.pi / self.period
        if self.ramp and t < self.ramp:
            x = max(t, 0.0) / self.ramp  # quintic ease-in: s' goes 0 -> 1 smoothly
            blend = 10 * x**3 - 15 * x**4 + 6 * x**5
            dblend = (30 * x**2 - 60 * x**3 + 30 * x**4) / self.ramp
            integral = self.ramp * (2.5 * x**4 - 3 * x**5 + x**6)
            return self.phase + rate * integral, rate * blend, rate * dblend
        offset = self.ramp / 2.0 if self.ramp else 0.0  # integral of the blend over a ramp
        return self.phase + rate * (t - offset), rate, 0.0

    def __call__(self, t: float) -> ReferenceSample:
        """The reference at time ``t`` [s]."""
        phi, dphi, ddphi = self._angle(t)
        c, s = math.cos(phi), math.sin(phi)
        radial = c * self.u + s * self.w
        tangent = -s * self.u + c * self.w
        r = self.radius
        return ReferenceSample(self.center + r * radial, r * dphi * tangent,
                               r * ddphi * tangent - r * dphi**2 * radial, self.rotation)


class Trajectory(Reference):
    """A reference from a user function.

    Args:
        function: ``f(t)`` returning a :class:`ReferenceSample`, or a tuple
            ``(position, velocity, acceleration)`` of 2- or 3-vectors.
    """

    def __init__(self, function: Callable[[float], ReferenceSample | tuple]) -> None:
        if not callable(function):
            raise ConfigurationError("Trajectory", "function must be callable")
        self.function = function

    def __call__(self, t: float) -> ReferenceSample:
        """The user function's reference at time ``t`` [s]."""
        out = self.function(t)
        if isinstance(out, ReferenceSample):
            return out
        try:
            p, v, a = out
        except (TypeError, ValueError):
            raise ConfigurationError("Trajectory", "the function must return a "
                                     "ReferenceSample or (position, velocity, "
                                     "acceleration)") from None
        return ReferenceSample(_vec3(p, "position"), _vec3(v, "velocity"),
                               _vec3(a, "acceleration"))


def check_gains(kp: float, kv: float, what: str = "TaskSpacePD") -> None:
    """Refuse PD gains that no control rate can make work.

    Args:
        kp: Position gain [1/s^2].
        kv: Velocity gain [1/s].
        what: Name of the gains' owner in the message.

    Raises:
        ConfigurationError: A gain that is not finite and positive.
    """
    for name, value, unit in (("kp", kp, "1/s^2"), ("kv", kv, "1/s")):
        if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                and math.isfinite(value) and value > 0):
            raise ConfigurationError(
                f"{what}.{name}", f"must be finite and positive [{unit}], got {value!r} (with "
                f"{name} <= 0 the error dynamics e'' + kv e' + kp e = 0 are unstable or "
                "undamped whatever the control rate; the paper uses kp = 100, kv = 22)")


def pose_error(rotation_ref: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Orientation error ``log3(R_ref R^T)`` [rad], world axes."""
    return pin.log3(rotation_ref @ rotation.T)


@dataclass(frozen=True)
class TaskSpacePD:
    """The paper's PD law in task space, Kp = 100 1/s^2 and Kv = 22 1/s by default.

    Attributes:
        kp: Position gain [1/s^2], finite and positive.
        kv: Velocity gain [1/s], finite and positive.

    Raises:
        ConfigurationError: A gain that is not finite and positive (:func:`check_gains`).
    """

    kp: float = PAPER_KP
    kv: float = PAPER_KV

    def __post_init__(self) -> None:
        """Validate the gains when the law is built."""
        check_gains(self.kp, self.kv)

    def full(self, state: TaskState, ref: ReferenceSample) -> np.ndarray:
        """Desired 6D acceleration (linear, angular), LOCAL_WORLD_ALIGNED."""
        lin = ref.acceleration + self.kv * (ref.velocity - state.linear_velocity) \
            + self.kp * (ref.position - state.position)
        if ref.rotation is None:
            ang = -self.kv * state.angular_velocity
        else:
            ang = ref.angular_acceleration + self.kv * (ref.angular_velocity
                                                        - state.angular_velocity) \
                + self.kp * pose_error(ref.rotation, state.rotation)
        return np.concatenate([lin, ang])


class Tracker:
    """Closed loop: a controller, one reference per task, and the PD law.

    Args:
        controller: Any :class:`~ffct.controllers.base.Controller`.
        references: One reference per task, in the controller's task order.
        pd: The feedback law (paper gains by default).

    Raises:
        TaskError: Wrong number of references, or a rotation task without a
            reference orientation.
    """

    def __init__(self, controller: Controller, references: Sequence[Reference],
                 pd: TaskSpacePD | None = None) -> None:
        refs = list(references)
        if len(refs) != len(controller.tasks):
            raise TaskError(f"{len(controller.tasks)} tasks ({', '.join(controller.task_labels)})"
                            f" need as many references, got {len(refs)}")
        for t, r in zip(controller.tasks, refs, strict=True):
            if not callable(r):
                raise TaskError(f"reference for {t.label} is not callable: {r!r}")
            needs_rotation = any(row >= 3 for row in t.rows)
            if needs_rotation and r(0.0).rotation is None:
                raise TaskError(f"task {t.label} controls orientation: its reference needs a "
                                "rotation")
        self.controller = controller
        self.references = refs
        self.pd = pd or TaskSpacePD()

    def desired(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray,
                                                                     list[ReferenceSample]]:
        """Desired task accelerations at time ``t`` (stacked) and the reference samples."""
        states = self.controller.task_state(q, v)
        samples = [r(t) for r in self.references]
        rows = [self.pd.full(s, ref)[list(task.rows)] for s, ref, task
                in zip(states, samples, self.controller.tasks, strict=True)]
        return np.concatenate(rows), samples

    def step(self, t: float, q: np.ndarray, v: np.ndarray,
             **kwargs: np.ndarray | None) -> ControlResult:
        """One closed-loop control step at time ``t``: PD, then the controller."""
        a_des, _ = self.desired(t, q, v)
        return self.controller.compute(q, v, a_des, **kwargs)

