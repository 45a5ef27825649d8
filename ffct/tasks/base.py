"""What a task is: a description, bound to a robot, that produces rows.

A :class:`Task` is a plain description (frames by name and a kind). A controller
*binds* it to its robot once, at construction (:meth:`Task.bind`), which validates
it and resolves indices. The :class:`BoundTask` then gives, at every control step,

- :meth:`BoundTask.compute`: its :class:`Rows`, the Jacobian ``J`` over all of v and
  the drift ``d`` (the task acceleration at zero generalized acceleration, ``J-dot v``),
  so that ``a = J qdd + d``; read from the controller's ``pin.Data`` after one
  kinematics pass shared by all tasks (:func:`task_kinematics`);
- :meth:`BoundTask.state`: the measured :class:`TaskState` that feedback uses;
- ``rows`` (which rows of its 6D motion), ``columns`` (the joint columns that can move
  it), ``dim``, ``label`` and ``row_labels``.

Controllers only stack rows; a new task type is one module that subclasses these two
classes, and no controller changes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.errors import TaskError
from ffct.robot import Robot
from ffct.tasks.kinds import AXES, row_index

#: Kinematic quantity a task can need beyond frame placements and joint Jacobians.
CENTER_OF_MASS = "center-of-mass"


@dataclass(frozen=True)
class Rows:
    """Rows of a Jacobian equation: ``a = jacobian @ qdd + drift``.

    Attributes:
        jacobian: (m, nv), over all of v.
        drift: (m,), the rows' acceleration at zero generalized acceleration with the
            state's velocity (``J-dot v``) [m/s^2, rad/s^2, or N and N m for momentum rows].
    """

    jacobian: np.ndarray
    drift: np.ndarray


@dataclass(frozen=True)
class TaskState:
    """Measured state of a task, in the task's own space (for feedback).

    For a frame task the frame's pose and velocity in the inertial frame; for a
    relative task the frame relative to its reference, in the reference's axes; for
    the centre of mass its position and velocity (rotation identity).

    Attributes:
        position: [m], (3,).
        rotation: Orientation, (3, 3) (world from frame for a frame task).
        linear_velocity: [m/s], (3,), same axes as ``position``.
        angular_velocity: [rad/s], (3,), same axes; ``d rotation/dt = [w]x rotation``.
    """

    position: np.ndarray
    rotation: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray


class Task(ABC):
    """A task description; :meth:`bind` resolves it on a robot."""

    #: Row selection of the task's 6D motion (see :mod:`ffct.tasks.kinds`).
    kind: str

    @abstractmethod
    def bind(self, robot: Robot) -> BoundTask:
        """Validate the task on ``robot`` and resolve its indices.

        Raises:
            TaskError: The task does not fit the robot.
            FrameNotFoundError: A frame the robot lacks.
        """


class BoundTask(ABC):
    """A task resolved on one robot (built by :meth:`Task.bind`).

    Args:
        task: The description.
        robot: The robot it is bound to.
        rows: Rows of the task's 6D motion it controls.
        columns: Joint v indices that can move it (the body columns excluded).
        name: Short name for labels (``left_tip``, ``com``).

    Attributes:
        kinematics: Quantities beyond frame placements and joint Jacobians that
            :meth:`compute` reads from the data (e.g. :data:`CENTER_OF_MASS`).
        momentum_dependence: Non-empty when the rows are combinations of the system's
            momentum-rate rows (so a controller that stacks those cannot also
            stack these); says why.
    """

    kinematics: frozenset[str] = frozenset()
    momentum_dependence: str = ""

    def __init__(self, task: Task, robot: Robot, rows: Sequence[int], columns: Sequence[int],
                 name: str) -> None:
        self.task = task
        self.model: pin.Model = robot.model
        self.nv = robot.nv
        self.rows: tuple[int, ...] = tuple(int(r) for r in rows)
        self.row_sel = row_index(self.rows)
        self.columns: tuple[int, ...] = tuple(sorted(int(c) for c in columns))
        self.name = name

    @property
    def dim(self) -> int:
        """Number of rows (components of the desired acceleration)."""
        return len(self.rows)

    @property
    def label(self) -> str:
        """Readable name, e.g. ``left_tip[xy]``."""
        return f"{self.name}[{self.task.kind}]"

    @property
    def row_labels(self) -> tuple[str, ...]:
        """One label per row, ``name.axis`` (``left_tip.x``, ``com.z``)."""
        return tuple(f"{self.name}.{AXES[r]}" for r in self.rows)

    @abstractmethod
    def compute(self, data: pin.Data) -> Rows:
        """The task's rows at the state of ``data`` (after :func:`task_kinematics`)."""

    @abstractmethod
    def state(self, data: pin.Data) -> TaskState:
        """The measured state, from ``data`` after :func:`state_kinematics`."""

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.label}>"


def joint_columns(robot: Robot, joint: int) -> list[int]:
    """The joint (not body) v columns that move joint ``joint``: its supporting joints."""
    model = robot.model
    cols: list[int] = []
    for j in model.supports[joint]:
        if j > robot.body_joint_id:
            cols += range(model.idx_vs[j], model.idx_vs[j] + model.nvs[j])
    return cols


def bind_tasks(robot: Robot, tasks: Sequence[Task] | Task) -> tuple[BoundTask, ...]:
    """Bind every task to ``robot``; at least one task, each frame task's frame once.

    Raises:
        TaskError: No task, something that is not a task (a frame name, say), a
            duplicated frame, or an invalid task.
    """
    if isinstance(tasks, Task):
        tasks = [tasks]
    elif isinstance(tasks, str):
        raise TaskError(f"expected a task or a list of tasks, got the string {tasks!r}; for a "
                        f"frame use ffct.EndpointTask({tasks!r}, kind)")
    elif not isinstance(tasks, Iterable):
        raise TaskError(f"expected a task or a list of tasks, got {type(tasks).__name__}; use "
                        "ffct.EndpointTask(frame, kind)")
    tasks = list(tasks)
    if not tasks:
        raise TaskError("a controller needs at least one task")
    for t in tasks:
        if not isinstance(t, Task):
            raise TaskError(f"not a task: {t!r}; use ffct.EndpointTask(frame, kind)")
    bound = tuple(t.bind(robot) for t in tasks)
    frames = [f for b in bound for f in getattr(b, "frames", ())]
    dup = {f for f in frames if frames.count(f) > 1}
    if dup:
        raise TaskError(f"frame(s) {', '.join(sorted(dup))} appear in several tasks; "
                        "merge them into one task (e.g. kind='pose')")
    return bound


def kinematics_needed(tasks: Sequence[BoundTask]) -> frozenset[str]:
    """Union of the tasks' :attr:`BoundTask.kinematics`."""
    return frozenset().union(*(t.kinematics for t in tasks))


def task_kinematics(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray,
                    zero: np.ndarray, needs: frozenset[str]) -> None:
    """The kinematics pass every task's :meth:`BoundTask.compute` reads.

    Forward kinematics at zero acceleration (so frame accelerations are the drifts),
    the joint Jacobians, and what :func:`extra_kinematics` adds for ``needs``.
    """
    pin.forwardKinematics(model, data, q, v, zero)
    pin.computeJointJacobians(model, data)
    extra_kinematics(model, data, needs)


def extra_kinematics(model: pin.Model, data: pin.Data, needs: frozenset[str]) -> None:
    """The quantities beyond frames that tasks need, after the joint Jacobians.

    The centre of mass at the acceleration level (its drift) and its Jacobian.
    """
    if CENTER_OF_MASS in needs:
        pin.centerOfMass(model, data, pin.KinematicLevel.ACCELERATION, True)
        pin.jacobianCenterOfMass(model, data, False)


def state_kinematics(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray,
                     needs: frozenset[str]) -> None:
    """The kinematics pass every task's :meth:`BoundTask.state` reads (positions, velocities)."""
    pin.forwardKinematics(model, data, q, v)
    if CENTER_OF_MASS in needs:
        pin.centerOfMass(model, data, pin.KinematicLevel.VELOCITY, True)


def stacked_rows(robot: Robot, tasks: Sequence[BoundTask | Task], q: np.ndarray,
                 v: np.ndarray) -> Rows:
    """The tasks' rows stacked, bound afresh on ``robot`` (e.g. a plant's robot).

    Slow (binds and allocates); for analyses and tests, not a control loop.
    """
    bound = [(t.task if isinstance(t, BoundTask) else t).bind(robot) for t in tasks]
    model = robot.model
    data = model.createData()
    task_kinematics(model, data, np.asarray(q, float), np.asarray(v, float), np.zeros(model.nv),
                    kinematics_needed(bound))
    rows = [b.compute(data) for b in bound]
    return Rows(np.vstack([r.jacobian for r in rows]), np.concatenate([r.drift for r in rows]))
