"""Centre-of-mass task: the acceleration of the system's centre of mass.

Rows: the system CoM's position rows, world axes (``kind`` "position", or "xy" on a
planar robot). Jacobian ``jacobianCenterOfMass``; drift the CoM acceleration at zero
generalized acceleration (``centerOfMass`` at the acceleration level).

What the rows mean depends on the controller:

- Full-order with thrusters (``FullOrderController(..., thrusters=True)``): the CoM
  acceleration the plan produces, exactly; the body rows of RNEA are the external
  force (thrusters) it takes, which is the total mass times the CoM acceleration.
- Full-order without thrusters: not allowed. The CoM rows are the linear
  momentum-rate rows divided by the total mass, already fixed by momentum
  conservation (:attr:`BoundCenterOfMassTask.momentum_dependence`).
- Simplified: the CoM acceleration the joints would produce if the body did not
  accelerate (Eq. 9). On a free-floating plant without external force the system CoM
  cannot accelerate at all, so the task then moves the CoM relative to the body; the
  rows are exact on a fixed-base robot, or when the body follows the assumed
  acceleration (thrusters, Eq. 13).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from ffct.robot import Robot
from ffct.tasks.base import CENTER_OF_MASS, BoundTask, Rows, Task, TaskState
from ffct.tasks.kinds import kind_rows

#: Kinds of a centre-of-mass task: rows of the CoM's linear acceleration, world axes.
COM_ROWS = MappingProxyType({"position": (0, 1, 2), "xy": (0, 1)})


@dataclass(frozen=True)
class CenterOfMassTask(Task):
    """Acceleration objective for the system centre of mass, world axes.

    Attributes:
        kind: "position" (3D) or "xy".
    """

    kind: str = "position"

    def bind(self, robot: Robot) -> BoundCenterOfMassTask:
        """Check the kind against the robot.

        Raises:
            TaskError: Unknown kind, or "position" on a planar robot.
        """
        rows = kind_rows(self.kind, robot.base == "planar", "the centre of mass", COM_ROWS)
        return BoundCenterOfMassTask(self, robot, rows)


class BoundCenterOfMassTask(BoundTask):
    """A centre-of-mass task resolved on one robot (see :class:`CenterOfMassTask`)."""

    kinematics = frozenset({CENTER_OF_MASS})
    momentum_dependence = ("the centre of mass of a free-floating robot accelerates only under "
                           "external force: its rows are the linear momentum-rate rows divided "
                           "by the total mass")

    def __init__(self, task: Task, robot: Robot, rows: tuple[int, ...]) -> None:
        super().__init__(task, robot, rows, range(robot.body_nv, robot.nv), "com")

    def compute(self, data: pin.Data) -> Rows:
        """CoM Jacobian rows and CoM acceleration at zero qdd, world axes."""
        sel = self.row_sel
        return Rows(data.Jcom[sel], data.acom[0][sel])

    def state(self, data: pin.Data) -> TaskState:
        """CoM position and velocity, world axes (rotation: identity)."""
        return TaskState(data.com[0].copy(), np.eye(3), data.vcom[0].copy(), np.zeros(3))
