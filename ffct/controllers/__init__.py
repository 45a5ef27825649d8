"""Computed-torque controllers: full-order, simplified and their variants.

All share one call per control step, ``compute(q, v, desired_accel) ->
ControlResult``. :data:`CONTROLLERS` maps the names the CLI and reports use to the
classes; :func:`make_controller` builds one by name.
"""

from __future__ import annotations

from collections.abc import Sequence

from ffct.controllers.base import Controller, ControlResult, DenseRows, Limits, Posture, TaskState
from ffct.controllers.cooperative import (
    COOPERATIVE_CONTROLLERS,
    CooperativeFullOrderController,
    CooperativeResult,
    CooperativeSimplifiedController,
)
from ffct.controllers.fixed_base import FixedBaseController
from ffct.controllers.full_order import FullOrderController
from ffct.controllers.simplified import (
    KnownBodyAccelerationController,
    SimplifiedController,
    VelocityNeglectingController,
)
from ffct.errors import TaskError
from ffct.robot import Robot
from ffct.tasks import EndpointTask

CONTROLLERS: dict[str, type[Controller]] = {
    "full": FullOrderController,
    "simplified": SimplifiedController,
    "known-body-accel": KnownBodyAccelerationController,
    "no-body-velocity": VelocityNeglectingController,
    "fixed-base": FixedBaseController,
}


def make_controller(name: str, robot: Robot, tasks: Sequence[EndpointTask],
                    **kwargs: object) -> Controller:
    """Build the controller called ``name`` (see :data:`CONTROLLERS`).

    ``"full-structured"`` is the full-order controller with ``method="structured"``.

    Raises:
        TaskError: Unknown name (the message lists the valid ones).
    """
    if name == "full-structured":
        return FullOrderController(robot, tasks, method="structured", **kwargs)  # type: ignore[arg-type]
    if name not in CONTROLLERS:
        raise TaskError(f"unknown controller {name!r}; controllers are: "
                        f"{', '.join([*CONTROLLERS, 'full-structured'])}")
    return CONTROLLERS[name](robot, tasks, **kwargs)  # type: ignore[arg-type]


__all__ = [
    "CONTROLLERS",
    "COOPERATIVE_CONTROLLERS",
    "ControlResult",
    "Controller",
    "CooperativeFullOrderController",
    "CooperativeResult",
    "CooperativeSimplifiedController",
    "DenseRows",
    "FixedBaseController",
    "FullOrderController",
    "KnownBodyAccelerationController",
    "Limits",
    "Posture",
    "SimplifiedController",
    "TaskState",
    "VelocityNeglectingController",
    "make_controller",
]
