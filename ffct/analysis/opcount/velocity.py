"""What the body angular velocity terms cost: the paper's 47 of 265 operations.

:func:`count_planar_dynamics` evaluates :func:`~ffct.analysis.opcount.planar.planar_dynamics`
on counting scalars; :func:`velocity_term_cost` counts it with the body angular
velocity a variable and then a structural zero.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ffct.analysis.opcount.counter import (
    STRUCTURAL_ZERO,
    CountingScalar,
    OpCount,
    OpTally,
    Scalar,
    scalar_value,
)
from ffct.analysis.opcount.planar import (
    PlanarArmParams,
    PlanarDynamics,
    PlanarLinkParams,
    PlanarRobotParams,
    PlanarState,
    Vec2,
    evaluate_planar,
    paper_planar_robot,
    random_planar_state,
)

__all__ = ["PlanarDynamicsCount", "VelocityTermCost", "count_planar_dynamics", "velocity_term_cost"]


@dataclass(frozen=True)
class PlanarDynamicsCount:
    """Operations executed by one evaluation of :func:`planar_dynamics`.

    Attributes:
        formulation: ``"inertial"`` or ``"body"``.
        body_angular_velocity: Whether the body angular velocity was a variable
            (``False``: a structural zero).
        parameters_are_constants: Whether masses and lengths were derivation-time
            constants (folded; exact zeros skipped) or run-time variables.
        forward: Arithmetic of the outward (forward kinematics) pass.
        inverse: Arithmetic of the inward (inverse dynamics) pass.
        sin: Sine evaluations.
        cos: Cosine evaluations.
        values: The evaluated outputs (plain floats).
    """

    formulation: str
    body_angular_velocity: bool
    parameters_are_constants: bool
    forward: OpCount
    inverse: OpCount
    sin: int
    cos: int
    values: PlanarDynamics = field(repr=False, compare=False)

    @property
    def ops(self) -> OpCount:
        """Arithmetic of the whole evaluation (trigonometric calls excluded)."""
        return self.forward + self.inverse

    @property
    def trig(self) -> int:
        """Sine plus cosine evaluations."""
        return self.sin + self.cos


def _variable_params(robot: PlanarRobotParams, tally: OpTally) -> PlanarRobotParams:
    """The same robot with every parameter a run-time counting variable.

    The parameter classes are annotated ``float`` for users; here they deliberately
    hold counting scalars, which the algorithm handles like floats.
    """
    var: Callable[[float], float] = tally.variable  # type: ignore[assignment]

    def link(lk: PlanarLinkParams) -> PlanarLinkParams:
        offset = (var(lk.joint_offset[0]), var(lk.joint_offset[1]))
        return PlanarLinkParams(
            offset, (var(lk.com[0]), var(lk.com[1])), var(lk.mass), var(lk.inertia)
        )

    arms = tuple(
        PlanarArmParams(tuple(link(lk) for lk in a.links), (var(a.endpoint[0]), var(a.endpoint[1])))
        for a in robot.arms
    )
    return PlanarRobotParams(var(robot.base_mass), var(robot.base_inertia), arms)


def _to_float(out: PlanarDynamics) -> PlanarDynamics:
    def v2(p: Vec2) -> Vec2:
        return (scalar_value(p[0]), scalar_value(p[1]))

    return PlanarDynamics(
        tuple(v2(p) for p in out.endpoint_position),
        tuple(v2(p) for p in out.endpoint_velocity),
        tuple(v2(p) for p in out.endpoint_acceleration),
        tuple(tuple(scalar_value(t) for t in arm) for arm in out.joint_torque),
        v2(out.body_force),
        scalar_value(out.body_torque),
    )


def count_planar_dynamics(
    robot: PlanarRobotParams | None = None,
    state: PlanarState | None = None,
    *,
    formulation: str = "inertial",
    body_angular_velocity: bool = True,
    parameters_are_constants: bool = True,
) -> PlanarDynamicsCount:
    """Count the operations of one :func:`planar_dynamics` evaluation.

    Every state component becomes a :class:`CountingScalar` variable; with
    ``body_angular_velocity=False`` the body angular velocity is a structural zero
    instead, so the terms it multiplies vanish without cost, as in a hand-derived
    algorithm that assumes a non-rotating body.

    Args:
        robot: The robot; defaults to :func:`paper_planar_robot` (Table 1).
        state: Float state to evaluate at; defaults to a fixed random state. Its body
            angular velocity is ignored when ``body_angular_velocity`` is ``False``.
        formulation: See :func:`planar_dynamics`.
        body_angular_velocity: Include the body angular velocity as a variable.
        parameters_are_constants: Treat masses and lengths as derivation-time
            constants (products of constants fold, exact zeros such as Table 1's zero
            y-offsets are skipped); ``False`` makes them run-time variables.

    Returns:
        Forward and inverse pass counts, trigonometric calls and the output values.

    Raises:
        ValueError: On an unknown formulation or a mismatched state.
    """
    robot = paper_planar_robot() if robot is None else robot
    state = random_planar_state(robot, np.random.default_rng(0)) if state is None else state
    tally = OpTally()

    def var(x: Scalar) -> CountingScalar:
        return tally.variable(scalar_value(x))

    x, y, theta = state.body_pose
    vx, vy, om = state.body_velocity
    ax, ay, alpha = state.body_acceleration
    counted = PlanarState(
        (var(x), var(y), var(theta)),
        (var(vx), var(vy), var(om) if body_angular_velocity else STRUCTURAL_ZERO),
        (var(ax), var(ay), var(alpha)),
        tuple(tuple(var(x) for x in arm) for arm in state.q),
        tuple(tuple(var(x) for x in arm) for arm in state.qd),
        tuple(tuple(var(x) for x in arm) for arm in state.qdd),
    )
    model = robot if parameters_are_constants else _variable_params(robot, tally)
    snapshot: list[OpCount] = []
    out = evaluate_planar(model, counted, formulation, split=lambda: snapshot.append(tally.ops))
    forward = snapshot[0]
    return PlanarDynamicsCount(
        formulation,
        body_angular_velocity,
        parameters_are_constants,
        forward,
        tally.ops - forward,
        tally.sin,
        tally.cos,
        _to_float(out),
    )


@dataclass(frozen=True)
class VelocityTermCost:
    """Cost of the body-angular-velocity terms: with minus without (paper: 47 of 265).

    Attributes:
        with_velocity: Count with the body angular velocity a variable.
        without_velocity: Count with it a structural zero.
    """

    with_velocity: PlanarDynamicsCount
    without_velocity: PlanarDynamicsCount

    @property
    def delta(self) -> OpCount:
        """Additional arithmetic due to the body angular velocity."""
        return self.with_velocity.ops - self.without_velocity.ops


def velocity_term_cost(
    robot: PlanarRobotParams | None = None,
    *,
    formulation: str = "inertial",
    parameters_are_constants: bool = True,
) -> VelocityTermCost:
    """Count :func:`planar_dynamics` with and without the body angular velocity.

    The paper ("Computational Savings") reports 47 additional operations out of 265
    for its own (unpublished) planar algorithm on the Table 1 robot.

    Args:
        robot: The robot; defaults to :func:`paper_planar_robot`.
        formulation: See :func:`planar_dynamics`.
        parameters_are_constants: See :func:`count_planar_dynamics`.

    Returns:
        Both counts; ``delta`` is their difference.

    Raises:
        ValueError: On an unknown formulation.
    """
    with_velocity, without_velocity = (
        count_planar_dynamics(
            robot,
            formulation=formulation,
            body_angular_velocity=flag,
            parameters_are_constants=parameters_are_constants,
        )
        for flag in (True, False)
    )
    return VelocityTermCost(with_velocity, without_velocity)
