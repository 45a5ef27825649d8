"""A scalar planar recursive kinematics and inverse dynamics of a body with revolute arms.

:func:`planar_dynamics` is forward kinematics plus Newton-Euler inverse dynamics for a
3-DoF body carrying revolute arms (the paper's laboratory robot, Table 1, by
default), in an inertial-frame or a body-frame recursion; it runs on floats or on
counting scalars (:mod:`~ffct.analysis.opcount.velocity` counts it).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np

from ffct.analysis.opcount.counter import (
    STRUCTURAL_ONE,
    STRUCTURAL_ZERO,
    CountingScalar,
    Scalar,
    scalar_cos,
    scalar_sin,
    scalar_value,
)

__all__ = ["FORMULATIONS", "PlanarArmParams", "PlanarDynamics", "PlanarLinkParams",
           "PlanarRobotParams", "PlanarState", "paper_planar_robot", "planar_dynamics",
           "random_planar_state"]


FORMULATIONS = ("inertial", "body")
"""Valid ``formulation`` values of :func:`planar_dynamics`."""



Vec2: TypeAlias = "tuple[Scalar, Scalar]"


@dataclass(frozen=True)
class PlanarLinkParams:
    """One planar link on a revolute joint about z.

    Attributes:
        joint_offset: Joint position in the parent frame (body or previous link) [m].
        com: Centre of mass in the link frame [m].
        mass: Link mass [kg].
        inertia: Moment of inertia about the COM, z axis [kg m^2].
    """

    joint_offset: tuple[float, float]
    com: tuple[float, float]
    mass: float
    inertia: float

    def __post_init__(self) -> None:
        """Validate the fields."""
        if not scalar_value(self.mass) > 0.0 or not scalar_value(self.inertia) > 0.0:
            raise ValueError(
                f"link mass and inertia must be positive, got {self.mass}, {self.inertia}"
            )


@dataclass(frozen=True)
class PlanarArmParams:
    """A serial planar arm mounted on the body.

    Attributes:
        links: Links from the shoulder outwards (at least one).
        endpoint: Endpoint position in the last link frame [m].
    """

    links: tuple[PlanarLinkParams, ...]
    endpoint: tuple[float, float]

    def __post_init__(self) -> None:
        """Validate the fields."""
        if len(self.links) == 0:
            raise ValueError("a planar arm needs at least one link")


@dataclass(frozen=True)
class PlanarRobotParams:
    """A planar free-flying robot: a 3-DoF body (x, y, theta) carrying arms.

    The body's centre of mass is at the body frame origin.

    Attributes:
        base_mass: Body mass [kg].
        base_inertia: Body moment of inertia about its COM [kg m^2].
        arms: The arms (at least one).
    """

    base_mass: float
    base_inertia: float
    arms: tuple[PlanarArmParams, ...]

    def __post_init__(self) -> None:
        """Validate the fields."""
        if not scalar_value(self.base_mass) > 0.0 or not scalar_value(self.base_inertia) > 0.0:
            raise ValueError("base mass and inertia must be positive")
        if len(self.arms) == 0:
            raise ValueError("a planar robot needs at least one arm")

    @property
    def joints_per_arm(self) -> tuple[int, ...]:
        """Number of joints of each arm."""
        return tuple(len(arm.links) for arm in self.arms)


def paper_planar_robot() -> PlanarRobotParams:
    """The paper's laboratory robot, Table 1: 50 kg body, two mirrored 2-link arms.

    Returns:
        Table 1 in SI units (lengths in m, the table's mm divided by 1000).
    """

    def arm(sign: float) -> PlanarArmParams:
        upper = PlanarLinkParams((0.148, sign * 0.148), (0.059, sign * 0.002), 1.92, 0.02)
        lower = PlanarLinkParams((0.305, 0.0), (0.200, 0.0), 0.34, 0.012)
        return PlanarArmParams((upper, lower), (0.295, 0.0))

    return PlanarRobotParams(50.0, 3.2, (arm(1.0), arm(-1.0)))


@dataclass(frozen=True)
class PlanarState:
    """State and accelerations of a planar free-flying robot, world (inertial) frame.

    Attributes:
        body_pose: ``(x [m], y [m], theta [rad])`` of the body frame.
        body_velocity: ``(vx, vy [m/s], omega [rad/s])``: world-frame velocity of the
            body origin and body angular velocity.
        body_acceleration: ``(ax, ay [m/s^2], alpha [rad/s^2])``, classical.
        q: Joint angles per arm [rad].
        qd: Joint rates per arm [rad/s].
        qdd: Joint accelerations per arm [rad/s^2].
    """

    body_pose: tuple[Scalar, Scalar, Scalar]
    body_velocity: tuple[Scalar, Scalar, Scalar]
    body_acceleration: tuple[Scalar, Scalar, Scalar]
    q: tuple[tuple[Scalar, ...], ...]
    qd: tuple[tuple[Scalar, ...], ...]
    qdd: tuple[tuple[Scalar, ...], ...]


@dataclass(frozen=True)
class PlanarDynamics:
    """Outputs of :func:`planar_dynamics`, all in the world frame.

    Attributes:
        endpoint_position: Per arm, endpoint position [m].
        endpoint_velocity: Per arm, endpoint velocity [m/s].
        endpoint_acceleration: Per arm, endpoint classical acceleration [m/s^2]
            (the drift term of Eq. (7) when the accelerations are zero).
        joint_torque: Per arm, joint torques [N m].
        body_force: Force to apply to the body [N].
        body_torque: Torque to apply to the body about its COM [N m]; with the body
            force, the residual the simplified controller reports.
    """

    endpoint_position: tuple[Vec2, ...]
    endpoint_velocity: tuple[Vec2, ...]
    endpoint_acceleration: tuple[Vec2, ...]
    joint_torque: tuple[tuple[Scalar, ...], ...]
    body_force: Vec2
    body_torque: Scalar


@dataclass(frozen=True)
class _Frame:
    c: Scalar
    s: Scalar
    phi: Scalar
    w: Scalar
    alpha: Scalar
    w2: Scalar
    p: Vec2
    v: Vec2
    a: Vec2


@dataclass(frozen=True)
class _LinkKin:
    r_joint: Vec2  # joint position relative to the parent's joint (or body origin)
    p: Vec2  # joint position
    r_com: Vec2  # COM relative to this joint
    a_com: Vec2  # COM acceleration (relative, in the body formulation)
    v_joint: Vec2
    w: Scalar
    alpha: Scalar


@dataclass(frozen=True)
class _Forward:
    arms: list[_ArmKin]
    endpoint_position: list[Vec2]
    endpoint_velocity: list[Vec2]
    endpoint_acceleration: list[Vec2]
    c0: Scalar  # cos(theta), reused by the inward pass
    s0: Scalar
    a_body: Vec2  # body acceleration in the frame the inward pass works in


@dataclass(frozen=True)
class _ArmKin:
    links: tuple[_LinkKin, ...]
    a_com: tuple[Vec2, ...]  # inertial COM accelerations (body frame in "body")
    alpha: tuple[Scalar, ...]  # inertial link angular accelerations


def _rot(c: Scalar, s: Scalar, r: tuple[Scalar, Scalar]) -> Vec2:
    return (c * r[0] - s * r[1], s * r[0] + c * r[1])


def _rot_t(c: Scalar, s: Scalar, r: Vec2) -> Vec2:
    return (c * r[0] + s * r[1], c * r[1] - s * r[0])


def _cross(r: Vec2, f: Vec2) -> Scalar:
    return r[0] * f[1] - r[1] * f[0]


def _point(parent: _Frame, r: Vec2) -> tuple[Vec2, Vec2, Vec2]:
    """Position, velocity and acceleration of a point at offset ``r`` on ``parent``."""
    p = (parent.p[0] + r[0], parent.p[1] + r[1])
    v = (parent.v[0] - parent.w * r[1], parent.v[1] + parent.w * r[0])
    a = _accel(parent.a, parent.alpha, parent.w2, r)
    return p, v, a


def _accel(a0: Vec2, alpha: Scalar, w2: Scalar, r: Vec2) -> Vec2:
    """``a0 + alpha x r - w^2 r`` (planar rigid-body acceleration transfer)."""
    return (a0[0] - alpha * r[1] - w2 * r[0], a0[1] + alpha * r[0] - w2 * r[1])


def _chain(
    base: _Frame,
    arm: PlanarArmParams,
    q: Sequence[Scalar],
    qd: Sequence[Scalar],
    qdd: Sequence[Scalar],
) -> tuple[tuple[_LinkKin, ...], Vec2, Vec2, Vec2]:
    """Outward recursion along one arm from ``base``: links, endpoint p, v, a."""
    parent = base
    links: list[_LinkKin] = []
    for link, qi, qdi, qddi in zip(arm.links, q, qd, qdd, strict=True):
        r = _rot(parent.c, parent.s, link.joint_offset)
        pj, vj, aj = _point(parent, r)
        phi = parent.phi + qi
        c, s = scalar_cos(phi), scalar_sin(phi)
        w = parent.w + qdi
        alpha = parent.alpha + qddi
        w2 = w * w
        rc = _rot(c, s, link.com)
        links.append(_LinkKin(r, pj, rc, _accel(aj, alpha, w2, rc), vj, w, alpha))
        parent = _Frame(c, s, phi, w, alpha, w2, pj, vj, aj)
    re = _rot(parent.c, parent.s, arm.endpoint)
    pe, ve, ae = _point(parent, re)
    return tuple(links), pe, ve, ae


def _is_structural_zero(x: Scalar) -> bool:
    return isinstance(x, CountingScalar) and x.is_zero


def _forward_inertial(robot: PlanarRobotParams, st: PlanarState) -> _Forward:
    x, y, th = st.body_pose
    vx, vy, om = st.body_velocity
    ax, ay, al = st.body_acceleration
    c0, s0 = scalar_cos(th), scalar_sin(th)
    base = _Frame(c0, s0, th, om, al, om * om, (x, y), (vx, vy), (ax, ay))
    arms, pes, ves, aes = [], [], [], []
    for arm, q, qd, qdd in zip(robot.arms, st.q, st.qd, st.qdd, strict=True):
        links, pe, ve, ae = _chain(base, arm, q, qd, qdd)
        arms.append(_ArmKin(links, tuple(k.a_com for k in links), tuple(k.alpha for k in links)))
        pes.append(pe)
        ves.append(ve)
        aes.append(ae)
    return _Forward(arms, pes, ves, aes, c0, s0, (ax, ay))


def _forward_body(robot: PlanarRobotParams, st: PlanarState, zero: Scalar, one: Scalar) -> _Forward:
    """Fixed-base (body-relative) arm kinematics plus the body-motion terms, body frame.

    Inertial acceleration of a point at ``p`` (body frame) with body-relative velocity
    and acceleration ``v_rel``, ``a_rel``: ``a_B + alpha x p - omega^2 p +
    2 omega x v_rel + a_rel``. When omega is a structural zero the relative COM
    velocities are needed by nothing, so they are not computed (dead code).
    """
    x, y, th = st.body_pose
    vx, vy, om = st.body_velocity
    ax, ay, al = st.body_acceleration
    c0, s0 = scalar_cos(th), scalar_sin(th)
    a_body = _rot_t(c0, s0, (ax, ay))
    w2b = om * om
    two_om = om + om
    rel = _Frame(one, zero, zero, zero, zero, zero, (zero, zero), (zero, zero), (zero, zero))

    def inertial(p: Vec2, v_rel: Vec2, a_rel: Vec2) -> Vec2:
        return (
            a_body[0] - al * p[1] - w2b * p[0] - two_om * v_rel[1] + a_rel[0],
            a_body[1] + al * p[0] - w2b * p[1] + two_om * v_rel[0] + a_rel[1],
        )

    arms, pes, ves, aes = [], [], [], []
    for arm, q, qd, qdd in zip(robot.arms, st.q, st.qd, st.qdd, strict=True):
        links, pe, ve, ae = _chain(rel, arm, q, qd, qdd)
        a_com, alpha = [], []
        for k in links:
            pc = (k.p[0] + k.r_com[0], k.p[1] + k.r_com[1])
            if _is_structural_zero(om):
                vc: Vec2 = (zero, zero)
            else:
                vc = (k.v_joint[0] - k.w * k.r_com[1], k.v_joint[1] + k.w * k.r_com[0])
            a_com.append(inertial(pc, vc, k.a_com))
            alpha.append(al + k.alpha)
        arms.append(_ArmKin(links, tuple(a_com), tuple(alpha)))
        ae_body = inertial(pe, ve, ae)
        ve_body = (ve[0] - om * pe[1], ve[1] + om * pe[0])
        pw = _rot(c0, s0, pe)
        vw = _rot(c0, s0, ve_body)
        pes.append((x + pw[0], y + pw[1]))
        ves.append((vx + vw[0], vy + vw[1]))
        aes.append(_rot(c0, s0, ae_body))
    return _Forward(arms, pes, ves, aes, c0, s0, a_body)


def _inverse(
    robot: PlanarRobotParams,
    arms: Sequence[_ArmKin],
    a_body: Vec2,
    alpha_body: Scalar,
    zero: Scalar,
) -> tuple[tuple[tuple[Scalar, ...], ...], Vec2, Scalar]:
    """Backward Newton-Euler pass (zero gravity): joint torques and body wrench."""
    fb: Vec2 = (robot.base_mass * a_body[0], robot.base_mass * a_body[1])
    nb = robot.base_inertia * alpha_body
    taus = []
    for arm, kin in zip(robot.arms, arms, strict=True):
        force: Vec2 = (zero, zero)  # from the child link (none beyond the last)
        moment = zero
        r_child: Vec2 = (zero, zero)
        arm_tau: list[Scalar] = []
        for link, k, a_com, alpha in zip(
            reversed(arm.links),
            reversed(kin.links),
            reversed(kin.a_com),
            reversed(kin.alpha),
            strict=True,
        ):
            f = (link.mass * a_com[0], link.mass * a_com[1])
            moment = link.inertia * alpha + _cross(k.r_com, f) + _cross(r_child, force) + moment
            force = (f[0] + force[0], f[1] + force[1])
            arm_tau.append(moment)
            r_child = k.r_joint
        taus.append(tuple(reversed(arm_tau)))
        fb = (fb[0] + force[0], fb[1] + force[1])
        nb = nb + _cross(r_child, force) + moment
    return tuple(taus), fb, nb


def _validate(robot: PlanarRobotParams, st: PlanarState, formulation: str) -> None:
    if formulation not in FORMULATIONS:
        raise ValueError(
            f"unknown formulation {formulation!r}; valid formulations are: "
            + ", ".join(repr(f) for f in FORMULATIONS)
        )
    for name in ("q", "qd", "qdd"):
        got = tuple(len(v) for v in getattr(st, name))
        if got != robot.joints_per_arm:
            raise ValueError(
                f"state.{name} has {got} joints per arm; the robot has {robot.joints_per_arm}"
            )


def _kit(st: PlanarState) -> tuple[Scalar, Scalar]:
    counting = any(
        isinstance(v, CountingScalar)
        for v in (*st.body_pose, *st.body_velocity, *st.body_acceleration)
    )
    return (STRUCTURAL_ZERO, STRUCTURAL_ONE) if counting else (0.0, 1.0)


def evaluate_planar(
    robot: PlanarRobotParams,
    st: PlanarState,
    formulation: str,
    split: Callable[[], None] | None = None,
) -> PlanarDynamics:
    _validate(robot, st, formulation)
    zero, one = _kit(st)
    if formulation == "inertial":
        fwd = _forward_inertial(robot, st)
    else:
        fwd = _forward_body(robot, st, zero, one)
    if split is not None:
        split()
    taus, fb, nb = _inverse(robot, fwd.arms, fwd.a_body, st.body_acceleration[2], zero)
    if formulation == "body":  # the body wrench was accumulated in the body frame
        fb = _rot(fwd.c0, fwd.s0, fb)
    return PlanarDynamics(
        tuple(fwd.endpoint_position),
        tuple(fwd.endpoint_velocity),
        tuple(fwd.endpoint_acceleration),
        taus,
        fb,
        nb,
    )


def planar_dynamics(
    robot: PlanarRobotParams, state: PlanarState, *, formulation: str = "inertial"
) -> PlanarDynamics:
    """Planar recursive forward kinematics and Newton-Euler inverse dynamics.

    The algorithm the paper's 47/265 claim is about ("Computational Savings"): an
    outward pass computes absolute link angles (one sine and cosine each), angular
    rates and accelerations, and the positions, velocities and accelerations of the
    joints, COMs and endpoints; an inward pass accumulates link forces and moments
    into joint torques and the body wrench (zero gravity, no external forces).

    Scalars may be floats or :class:`CountingScalar` (see
    :func:`count_planar_dynamics`). Passing a structural zero as the body angular
    velocity drops every term it multiplies.

    Args:
        robot: The robot's mass properties and geometry.
        state: Body pose, velocity and acceleration (world frame) and joint values.
        formulation: ``"inertial"`` recurses on world-frame quantities from the body;
            ``"body"`` runs the fixed-base arm recursion in the body frame and adds the
            body-motion (centripetal, Coriolis, body acceleration) terms per point.

    Returns:
        Endpoint kinematics, joint torques and body wrench, world frame.

    Raises:
        ValueError: On an unknown formulation or a state that does not fit the robot.
    """
    return evaluate_planar(robot, state, formulation)


def random_planar_state(
    robot: PlanarRobotParams, rng: np.random.Generator, *, wrap: Callable[[float], Scalar] = float
) -> PlanarState:
    """Random body pose, velocities, accelerations and joint values.

    Args:
        robot: The robot (for the joint counts).
        rng: Random generator.
        wrap: Applied to every value (e.g. ``tally.variable`` to count).

    Returns:
        A state with components uniform in [-1, 1] (angles in [-pi, pi]).
    """

    def vals(k: int, scale: float = 1.0) -> tuple[Scalar, ...]:
        return tuple(wrap(float(v)) for v in rng.uniform(-scale, scale, k))

    x, y = vals(2)
    (theta,) = vals(1, math.pi)
    joints = robot.joints_per_arm
    q = tuple(vals(k, math.pi) for k in joints)
    vx, vy, omega = vals(3)
    ax, ay, alpha = vals(3)
    qd = tuple(vals(k) for k in joints)
    qdd = tuple(vals(k) for k in joints)
    return PlanarState((x, y, theta), (vx, vy, omega), (ax, ay, alpha), q, qd, qdd)
