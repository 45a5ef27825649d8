"""Body task: the attitude or pose of the robot body, for station keeping.

A frame task (:mod:`ffct.tasks.frame`) on the body joint's frame, the frame in which
Pinocchio expresses the body block of v: rows LOCAL_WORLD_ALIGNED at the body
origin. No joint column moves it, so it belongs to controllers that solve for the
body columns: with ``FullOrderController(..., thrusters=True)`` the body is actuated
and a body task plus arm tasks is station keeping and arm control in one call, the
thrusters' wrench being the body rows of RNEA (``ControlResult.body_wrench_residual``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ffct.errors import TaskError
from ffct.robot import Robot
from ffct.tasks.base import Task
from ffct.tasks.frame import BoundEndpointTask
from ffct.tasks.kinds import kind_rows


@dataclass(frozen=True)
class BodyTask(Task):
    """Inertial acceleration objective for the robot body.

    Attributes:
        kind: "orientation" (attitude), "pose", "position"; "xytheta" or "xy" on a
            planar robot.
    """

    kind: str = "pose"

    def bind(self, robot: Robot) -> BoundEndpointTask:
        """Resolve the body frame of ``robot``.

        Raises:
            TaskError: A fixed-base robot (no body to move), or a bad kind.
        """
        if robot.base == "fixed":
            raise TaskError("a body task needs a free-floating robot; this one has "
                            "base='fixed'")
        rows = kind_rows(self.kind, robot.base == "planar", "the robot body")
        frame = robot.model.names[robot.body_joint_id]
        return BoundEndpointTask(self, robot, frame, rows, name="body")
