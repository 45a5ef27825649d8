"""Control objectives: endpoint tasks in inertial space.

A task says which rows of a frame's 6D motion (Pinocchio's LOCAL_WORLD_ALIGNED
ordering: linear x, y, z, then angular x, y, z, world axes at the frame origin) the
controller must produce accelerations for:

=============  ====  ============================================================
kind           rows  meaning
=============  ====  ============================================================
``xy``         2     planar endpoint position (the paper's endpoint task)
``xytheta``    3     planar position and the angle about z
``position``   3     3D position
``orientation`` 3    3D angular acceleration
``pose``       6     linear then angular acceleration
=============  ====  ============================================================

A task is a plain description (a frame name and a kind). Controllers *bind* each task
to a robot once, at construction, which validates the frame and resolves its
Pinocchio index and the v columns that can move it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.errors import TaskError
from ffct.robot import Robot

LWA = pin.LOCAL_WORLD_ALIGNED

#: Rows of the 6D LOCAL_WORLD_ALIGNED motion (linear, angular) used by each task kind.
TASK_ROWS: dict[str, tuple[int, ...]] = {
    "xy": (0, 1),
    "xytheta": (0, 1, 5),
    "position": (0, 1, 2),
    "orientation": (3, 4, 5),
    "pose": (0, 1, 2, 3, 4, 5),
}
#: Rows that a planar robot can move: linear x, y and angular z.
PLANAR_ROWS = (0, 1, 5)


def row_index(rows: Sequence[int]) -> slice | np.ndarray:
    """A basic slice when ``rows`` are contiguous (numpy views are cheaper), else an array."""
    rows = tuple(rows)
    if rows == tuple(range(rows[0], rows[0] + len(rows))):
        return slice(rows[0], rows[0] + len(rows))
    return np.asarray(rows, dtype=np.intp)


@dataclass(frozen=True)
class EndpointTask:
    """Inertial acceleration objective for a frame (an arm endpoint, usually).

    Attributes:
        frame: Frame name, e.g. ``"left_tip"``.
        kind: One of :data:`TASK_ROWS` ("xy", "xytheta", "position", "orientation",
            "pose").
    """

    frame: str
    kind: str = "position"

    @property
    def dim(self) -> int:
        """Number of rows (components of the desired acceleration)."""
        return len(TASK_ROWS[self.kind])

    def bind(self, robot: Robot) -> BoundEndpointTask:
        """Validate the task on ``robot`` and resolve its indices.

        Raises:
            TaskError: Unknown kind, or a kind with rows a planar robot cannot move.
            FrameNotFoundError: The frame does not exist.
        """
        if self.kind not in TASK_ROWS:
            raise TaskError(f"unknown task kind {self.kind!r} for frame '{self.frame}'; "
                            f"kinds are: {', '.join(TASK_ROWS)}")
        rows = TASK_ROWS[self.kind]
        if robot.base == "planar" and not set(rows) <= set(PLANAR_ROWS):
            raise TaskError(f"task {self.kind!r} on '{self.frame}' has rows a planar robot "
                            "cannot move; use 'xy' or 'xytheta'")
        fid = robot.frame_id(self.frame)
        model = robot.model
        joint = model.frames[fid].parentJoint
        cols: list[int] = []
        for j in model.supports[joint]:
            if j > robot.body_joint_id:
                cols += range(model.idx_vs[j], model.idx_vs[j] + model.nvs[j])
        return BoundEndpointTask(self, fid, rows, row_index(rows), tuple(sorted(cols)))


@dataclass(frozen=True)
class BoundEndpointTask:
    """An endpoint task resolved on one robot (built by :meth:`EndpointTask.bind`).

    Attributes:
        task: The task description.
        frame_id: Pinocchio frame index.
        rows: Rows of the 6D motion this task uses.
        row_sel: Those rows as a slice or index array.
        columns: Joint v indices that move the frame (the body columns excluded).
    """

    task: EndpointTask
    frame_id: int
    rows: tuple[int, ...]
    row_sel: slice | np.ndarray
    columns: tuple[int, ...]

    @property
    def dim(self) -> int:
        """Number of rows."""
        return len(self.rows)

    @property
    def label(self) -> str:
        """Readable name, e.g. ``left_tip[xy]``."""
        return f"{self.task.frame}[{self.task.kind}]"

    def jacobian_and_drift(self, model: pin.Model, data: pin.Data) -> tuple[np.ndarray,
                                                                            np.ndarray]:
        """Task Jacobian over all of v and drift, LOCAL_WORLD_ALIGNED.

        The drift is the frame's classical acceleration at zero generalized
        acceleration (``J-dot v``, Eq. 3), so ``a = J qdd + drift``. Needs
        ``forwardKinematics(q, v, 0)`` and ``computeJointJacobians`` on ``data``.
        """
        jac = pin.getFrameJacobian(model, data, self.frame_id, LWA)
        drift = pin.getFrameClassicalAcceleration(model, data, self.frame_id, LWA).vector
        return jac[self.row_sel], drift[self.row_sel]


def bind_tasks(robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask) -> tuple[
        BoundEndpointTask, ...]:
    """Bind every task to ``robot``; at least one task, each frame at most once.

    Raises:
        TaskError: No task, a duplicated frame, or an invalid task.
    """
    if isinstance(tasks, EndpointTask):
        tasks = [tasks]
    tasks = list(tasks)
    if not tasks:
        raise TaskError("a controller needs at least one task")
    for t in tasks:
        if not hasattr(t, "bind"):
            raise TaskError(f"not a task: {t!r}; use ffct.EndpointTask(frame, kind)")
    bound = tuple(t.bind(robot) for t in tasks)
    frames = [b.task.frame for b in bound if isinstance(b, BoundEndpointTask)]
    dup = {f for f in frames if frames.count(f) > 1}
    if dup:
        raise TaskError(f"frame(s) {', '.join(sorted(dup))} appear in several tasks; "
                        "merge them into one task (e.g. kind='pose')")
    return bound


def endpoint_tasks(robot: Robot, kind: str | None = None) -> list[EndpointTask]:
    """One task per arm endpoint: "xy" on a planar robot, else ``kind`` or "position"."""
    kind = kind or ("xy" if robot.base == "planar" else "position")
    return [EndpointTask(a.endpoint, kind) for a in robot.arms]
