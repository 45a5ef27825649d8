"""Control objectives: each task type one module, each producing rows.

A task is a description (:class:`Task`); bound to a robot (:meth:`Task.bind`) it
computes its :class:`Rows` (Jacobian over all of v and drift, ``a = J qdd + drift``)
from the controller's ``pin.Data`` and its measured :class:`TaskState`
(:mod:`ffct.tasks.base`). Task kinds select rows of a 6D motion
(:mod:`ffct.tasks.kinds`).

- :class:`EndpointTask` (:mod:`ffct.tasks.frame`): a frame's inertial acceleration.
- :class:`BodyTask` (:mod:`ffct.tasks.body`): the body's attitude or pose.
- :class:`CenterOfMassTask` (:mod:`ffct.tasks.com`): the system centre of mass.
- :class:`RelativePoseTask` (:mod:`ffct.tasks.relative`): one frame relative to another.

:func:`fit_endpoint_tasks` (:mod:`ffct.tasks.fit`) gives each arm of a robot the
largest endpoint task its joints can track.

To add a task type, write one module with a :class:`Task` and a :class:`BoundTask`
subclass; controllers stack whatever rows their tasks give.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ffct.tasks.base import (
    CENTER_OF_MASS,
    BoundTask,
    Rows,
    Task,
    TaskState,
    bind_tasks,
    extra_kinematics,
    kinematics_needed,
    stacked_rows,
    state_kinematics,
    task_kinematics,
)
from ffct.tasks.frame import BoundEndpointTask, EndpointTask, endpoint_tasks
from ffct.tasks.kinds import AXES, LWA, PLANAR_ROWS, TASK_ROWS, kind_rows, row_index

if TYPE_CHECKING:
    from ffct.tasks.body import BodyTask
    from ffct.tasks.com import COM_ROWS, BoundCenterOfMassTask, CenterOfMassTask
    from ffct.tasks.fit import TaskFit, fit_endpoint_tasks, fitting_kinds
    from ffct.tasks.relative import BoundRelativePoseTask, RelativePoseTask

# The other task types on first use (PEP 562): endpoint tasks are what a first control
# step needs.
_LAZY = {
    "BodyTask": "ffct.tasks.body",
    "COM_ROWS": "ffct.tasks.com",
    "BoundCenterOfMassTask": "ffct.tasks.com",
    "CenterOfMassTask": "ffct.tasks.com",
    "TaskFit": "ffct.tasks.fit",
    "fit_endpoint_tasks": "ffct.tasks.fit",
    "fitting_kinds": "ffct.tasks.fit",
    "BoundRelativePoseTask": "ffct.tasks.relative",
    "RelativePoseTask": "ffct.tasks.relative",
}


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'ffct.tasks' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = [
    "AXES",
    "CENTER_OF_MASS",
    "COM_ROWS",
    "LWA",
    "PLANAR_ROWS",
    "TASK_ROWS",
    "BodyTask",
    "BoundCenterOfMassTask",
    "BoundEndpointTask",
    "BoundRelativePoseTask",
    "BoundTask",
    "CenterOfMassTask",
    "EndpointTask",
    "RelativePoseTask",
    "Rows",
    "Task",
    "TaskFit",
    "TaskState",
    "bind_tasks",
    "endpoint_tasks",
    "extra_kinematics",
    "fit_endpoint_tasks",
    "fitting_kinds",
    "kind_rows",
    "kinematics_needed",
    "row_index",
    "stacked_rows",
    "state_kinematics",
    "task_kinematics",
]
