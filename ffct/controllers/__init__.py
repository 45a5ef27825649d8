"""Computed-torque controllers: which rows, which columns, one solve, RNEA.

All share one call per control step, ``compute(q, v, desired_accel) ->
ControlResult`` (:class:`~ffct.controllers.base.Controller`). :data:`CONTROLLERS`
maps the names the CLI and reports use to factories; :func:`make_controller` builds
one by name.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from types import MappingProxyType
from typing import TYPE_CHECKING

from ffct.controllers.base import Controller, ControlResult, Limits, Posture, TaskState
from ffct.controllers.body_motion import BODY_MOTIONS, DEFAULT_BODY_MOTION, BodyMotion
from ffct.controllers.fixed_base import FixedBaseController
from ffct.controllers.full_order import FullOrderController
from ffct.controllers.simplified import (
    ARM_INERTIA_WARNING,
    ArmInertiaRatio,
    KnownBodyAccelerationController,
    SimplifiedController,
    VelocityNeglectingController,
)
from ffct.errors import TaskError, suggestion
from ffct.robot import Robot
from ffct.tasks import Task

if TYPE_CHECKING:
    from ffct.controllers.batch import ControlBatch
    from ffct.controllers.cooperative import (
        COOPERATIVE_CONTROLLERS,
        CooperativeFullOrderController,
        CooperativeResult,
        CooperativeSimplifiedController,
    )

# The cooperative controllers (and the grasped objects they import), and the batched
# results of compute_many, on first use (PEP 562): a fresh process's first step with an
# endpoint controller needs neither.
_LAZY = {name: "ffct.controllers.cooperative" for name in (
    "COOPERATIVE_CONTROLLERS", "CooperativeFullOrderController", "CooperativeResult",
    "CooperativeSimplifiedController")}
_LAZY["ControlBatch"] = "ffct.controllers.batch"


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'ffct.controllers' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})

#: Controller factories by name: ``CONTROLLERS[name](robot, tasks, **options)``.
CONTROLLERS: Mapping[str, Callable[..., Controller]] = MappingProxyType({
    "full": FullOrderController,
    "simplified": SimplifiedController,
    "known-body-accel": KnownBodyAccelerationController,
    "no-body-velocity": VelocityNeglectingController,
    "fixed-base": FixedBaseController,
    "full-structured": partial(FullOrderController, method="structured"),
})


def takes_body_motion(factory: Callable[..., Controller] | str) -> bool:
    """Whether a controller factory (or a name of :data:`CONTROLLERS`) takes ``body_motion=``.

    The simplified controllers do (:mod:`ffct.controllers.body_motion`); the
    full-order, fixed-base and known-body-acceleration ones (Eq. 13: the body
    acceleration is given) do not.

    Raises:
        TaskError: An unknown controller name.
    """
    if isinstance(factory, str):
        if factory not in CONTROLLERS:
            raise TaskError(f"unknown controller {factory!r}; "
                            f"{suggestion(factory, CONTROLLERS)}controllers are: "
                            f"{', '.join(CONTROLLERS)}")
        factory = CONTROLLERS[factory]
    import inspect

    return "body_motion" in inspect.signature(factory).parameters


def make_controller(name: str, robot: Robot, tasks: Sequence[Task],
                    **kwargs: object) -> Controller:
    """Build the controller called ``name`` (see :data:`CONTROLLERS`).

    Raises:
        TaskError: Unknown name (the message lists the valid ones).
    """
    if name not in CONTROLLERS:
        raise TaskError(f"unknown controller {name!r}; {suggestion(name, CONTROLLERS)}"
                        f"controllers are: {', '.join(CONTROLLERS)}")
    return CONTROLLERS[name](robot, tasks, **kwargs)


__all__ = [
    "ARM_INERTIA_WARNING",
    "BODY_MOTIONS",
    "CONTROLLERS",
    "COOPERATIVE_CONTROLLERS",
    "DEFAULT_BODY_MOTION",
    "ArmInertiaRatio",
    "BodyMotion",
    "ControlBatch",
    "ControlResult",
    "Controller",
    "CooperativeFullOrderController",
    "CooperativeResult",
    "CooperativeSimplifiedController",
    "FixedBaseController",
    "FullOrderController",
    "KnownBodyAccelerationController",
    "Limits",
    "Posture",
    "SimplifiedController",
    "TaskState",
    "VelocityNeglectingController",
    "make_controller",
    "takes_body_motion",
]
