"""The fixed-base arm (Eqs. 1-5) as the limit the free-floating controllers tend to.

As the body grows heavy, a free-floating robot becomes its arms on a fixed base.
:func:`fixed_base_twin` builds that limit (the body bolted to the world where it
is), and :func:`fixed_base_limit` compares, at one state and over body mass factors,
the torques and the open-loop T of the simplified (Eqs. 9-12) and full-order
(Eqs. 6-8) controllers with those of the fixed-base controller (Eqs. 1-5) on the
twin. What the paper says in words becomes checkable:

- "The resulting reduced Jacobian matrix is the (original) fixed-base manipulator
  Jacobian, however, the nonlinear terms ... are not the same": with the body at
  rest, the simplified controller's torques *are* the fixed-base controller's, at
  every body mass; with the body turning they differ by the body-velocity terms.
- The full-order controller's torques tend to the fixed-base ones as ``1/k`` for a
  body mass (and inertia) factor ``k``, while its T stays the identity; the
  simplified controller's T tends to the identity as ``1/k``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.analysis.open_loop import open_loop_error
from ffct.controllers import FixedBaseController, FullOrderController, SimplifiedController
from ffct.errors import BaseKindError
from ffct.robot import Robot
from ffct.tasks import EndpointTask

__all__ = ["FixedBaseLimit", "fixed_base_limit", "fixed_base_twin"]


def fixed_base_twin(robot: Robot, q: np.ndarray) -> Robot:
    """The robot's arms on a fixed base: the body locked at its pose in ``q``.

    The body's joint is removed with ``pin.buildReducedModel``; arm joints keep their
    names and order, so the twin's configuration is ``q``'s joint part.

    Raises:
        BaseKindError: The robot already has a fixed base.
    """
    if robot.base == "fixed":
        raise BaseKindError(robot.base, ("free-flyer", "planar"),
                            "fixed_base_twin needs a free-floating robot")
    reduced = pin.buildReducedModel(robot.model, [robot.body_joint_id], robot.check_q(q))
    return Robot(reduced, "fixed", name=f"{robot.name} (fixed base)",
                 endpoints={a.name: a.endpoint for a in robot.arms},
                 source=f"{robot.source}, body locked")


@dataclass(frozen=True)
class FixedBaseLimit:
    """Free-floating controllers against the fixed-base controller, over body factors.

    Arrays are (len(factors),). Torque differences are the largest joint-torque
    difference [N m], relative to the largest fixed-base torque.

    Attributes:
        factors: Body mass and inertia factors.
        simplified_torque: ``max|tau_simplified - tau_fixed| / max|tau_fixed|``.
        full_torque: ``max|tau_full - tau_fixed| / max|tau_fixed|``.
        simplified_t: ``max|T - I|`` of the simplified controller on the robot.
        full_t: ``max|T - I|`` of the full-order controller on the robot.
        fixed_t: ``max|T - I|`` of the fixed-base controller on the twin.
        tau_fixed: The fixed-base controller's torques [N m].
    """

    factors: np.ndarray
    simplified_torque: np.ndarray
    full_torque: np.ndarray
    simplified_t: np.ndarray
    full_t: np.ndarray
    fixed_t: float
    tau_fixed: np.ndarray

    def slope(self, which: str, decades: float = 2.0) -> float:
        """Log-log slope of ``which`` (an attribute name) over the last ``decades``."""
        y = getattr(self, which)
        top = self.factors >= self.factors[-1] / 10.0 ** decades * (1 - 1e-12)
        return float(np.polyfit(np.log10(self.factors[top]), np.log10(y[top]), 1)[0])


def fixed_base_limit(robot: Robot, tasks: Sequence[EndpointTask], q: np.ndarray,
                     v: np.ndarray, a_des: np.ndarray,
                     factors: Sequence[float] = tuple(10.0 ** k for k in range(7))
                     ) -> FixedBaseLimit:
    """Compare the three controllers at ``(q, v, a_des)`` over body mass factors.

    Args:
        robot: A free-floating robot.
        tasks: Endpoint tasks.
        q: Configuration (nq,).
        v: Velocity (nv,); its joint part is the twin's velocity.
        a_des: Desired task accelerations.
        factors: Body mass and inertia factors (increasing).

    Raises:
        BaseKindError: A fixed-base robot.
    """
    twin = fixed_base_twin(robot, q)
    q, v = robot.check_q(q), robot.check_v(v)
    nbq, nb = robot.body_nq, robot.body_nv
    qm, vm = q[nbq:], v[nb:]
    fixed = FixedBaseController(twin, tasks)
    tau_fixed = fixed.compute(qm, vm, a_des).tau
    fixed_t = float(np.abs(open_loop_error(fixed, None, qm, vm).T
                           - np.eye(fixed.task_dim)).max())
    scale = float(np.abs(tau_fixed).max())
    out = np.empty((4, len(factors)))
    for i, k in enumerate(factors):
        heavy = robot.with_scaled_masses(body=float(k))
        for j, ctrl in enumerate((SimplifiedController(heavy, tasks),
                                  FullOrderController(heavy, tasks, method="structured"))):
            out[j, i] = np.abs(ctrl.compute(q, v, a_des).tau - tau_fixed).max() / scale
            err = open_loop_error(ctrl, None, q, v)
            out[2 + j, i] = np.abs(err.T - np.eye(ctrl.task_dim)).max()
    return FixedBaseLimit(np.asarray(factors, float), out[0], out[1], out[2], out[3], fixed_t,
                          tau_fixed)
