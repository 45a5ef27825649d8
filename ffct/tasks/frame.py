"""Endpoint task: the inertial acceleration of a frame (an arm endpoint, usually).

Rows: the selected rows of the frame's 6D motion, LOCAL_WORLD_ALIGNED (world axes at
the frame origin). Jacobian ``getFrameJacobian(LWA)``; drift the frame's classical
acceleration at zero generalized acceleration (``J-dot v``, the paper's Eq. 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import pinocchio as pin

from ffct.robot import Robot
from ffct.tasks.base import BoundTask, Rows, Task, TaskState, joint_columns
from ffct.tasks.kinds import LWA, TASK_ROWS, kind_rows


@dataclass(frozen=True)
class EndpointTask(Task):
    """Inertial acceleration objective for a frame.

    Attributes:
        frame: Frame name, e.g. ``"left_tip"``.
        kind: One of :data:`~ffct.tasks.kinds.TASK_ROWS` ("xy", "xytheta", "position",
            "orientation", "pose").
    """

    frame: str
    kind: str = "position"

    @property
    def dim(self) -> int:
        """Number of rows (components of the desired acceleration)."""
        return len(TASK_ROWS[self.kind])

    def bind(self, robot: Robot) -> BoundEndpointTask:
        """Validate the task on ``robot`` and resolve the frame.

        Raises:
            TaskError: Unknown kind, or a kind with rows a planar robot cannot move.
            FrameNotFoundError: The frame does not exist.
        """
        rows = kind_rows(self.kind, robot.base == "planar", f"frame '{self.frame}'")
        return BoundEndpointTask(self, robot, self.frame, rows)


class BoundEndpointTask(BoundTask):
    """A frame task resolved on one robot (see :class:`EndpointTask`).

    Args:
        task: The description.
        robot: The robot.
        frame: The frame's name.
        rows: Rows of the frame's 6D LOCAL_WORLD_ALIGNED motion.
        name: Name for labels (default: the frame's).

    Attributes:
        frame_id: Pinocchio frame index.
        frames: The frames this task controls (a frame appears in one task only).
    """

    def __init__(self, task: Task, robot: Robot, frame: str, rows: tuple[int, ...],
                 name: str | None = None) -> None:
        fid = robot.frame_id(frame)
        joint = robot.model.frames[fid].parentJoint
        super().__init__(task, robot, rows, joint_columns(robot, joint), name or frame)
        self.frame_id = fid
        self.frames = (frame,)

    def compute(self, data: pin.Data) -> Rows:
        """Frame Jacobian rows and classical acceleration at zero qdd, LOCAL_WORLD_ALIGNED."""
        model, fid, sel = self.model, self.frame_id, self.row_sel
        jac = pin.getFrameJacobian(model, data, fid, LWA)
        drift = pin.getFrameClassicalAcceleration(model, data, fid, LWA).vector
        return Rows(jac[sel], drift[sel])

    def state(self, data: pin.Data) -> TaskState:
        """The frame's pose and velocity in the inertial frame (velocity LOCAL_WORLD_ALIGNED)."""
        placement = pin.updateFramePlacement(self.model, data, self.frame_id)
        twist = pin.getFrameVelocity(self.model, data, self.frame_id, LWA)
        return TaskState(placement.translation.copy(), placement.rotation.copy(),
                         twist.linear.copy(), twist.angular.copy())


def endpoint_tasks(robot: Robot, kind: str | None = None) -> list[EndpointTask]:
    """One task per arm endpoint: "xy" on a planar robot, else ``kind`` or "position"."""
    kind = kind or ("xy" if robot.base == "planar" else "position")
    return [EndpointTask(a.endpoint, kind) for a in robot.arms]
