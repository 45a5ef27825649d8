"""Relative pose task: one frame's motion relative to another (two hands, bimanual).

With ``R`` the reference frame's rotation (world from reference), ``r = p_f - p_ref``
and ``w`` the reference's angular velocity (world axes), the task quantity is the
frame's position ``R^T r`` and orientation ``R^T R_f`` in the reference's axes; its
velocity ``R^T (v_f - v_ref - w x r)`` and ``R^T (w_f - w)``. Their derivatives give the
rows from the two frames' LOCAL_WORLD_ALIGNED Jacobians ``J = [J_lin; J_ang]`` and
drifts ``d`` (classical accelerations at zero qdd):

    J_rel_lin = R^T (J_f_lin - J_ref_lin + [r]x J_ref_ang)
    J_rel_ang = R^T (J_f_ang - J_ref_ang)
    d_rel_lin = R^T (d_f_lin - d_ref_lin + r x d_ref_ang - 2 w x (v_f - v_ref)
                     + w x (w x r))
    d_rel_ang = R^T (d_f_ang - d_ref_ang - w x w_f)

A motion of the whole robot moves both frames alike, so the body columns of the rows
are zero: only the joints of the two chains move the task.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.errors import TaskError
from ffct.robot import Robot
from ffct.tasks.base import BoundTask, Rows, Task, TaskState, joint_columns
from ffct.tasks.kinds import LWA, kind_rows


@dataclass(frozen=True)
class RelativePoseTask(Task):
    """Acceleration objective for ``frame`` relative to ``reference``, reference axes.

    Attributes:
        frame: The moving frame, e.g. ``"right_tool"``.
        reference: The frame it is measured from, e.g. ``"left_tool"``.
        kind: One of :data:`~ffct.tasks.kinds.TASK_ROWS` ("xytheta" or "xy" planar).
    """

    frame: str
    reference: str
    kind: str = "pose"

    def bind(self, robot: Robot) -> BoundRelativePoseTask:
        """Resolve both frames on ``robot``.

        Raises:
            TaskError: The same frame twice, or a bad kind.
            FrameNotFoundError: A frame the robot lacks.
        """
        if self.frame == self.reference:
            raise TaskError(f"relative pose task: frame and reference are both '{self.frame}'")
        rows = kind_rows(self.kind, robot.base == "planar",
                         f"frame '{self.frame}' relative to '{self.reference}'")
        return BoundRelativePoseTask(self, robot, rows)


class BoundRelativePoseTask(BoundTask):
    """A relative pose task resolved on one robot (see :class:`RelativePoseTask`)."""

    def __init__(self, task: RelativePoseTask, robot: Robot, rows: tuple[int, ...]) -> None:
        self.frame_id = robot.frame_id(task.frame)
        self.reference_id = robot.frame_id(task.reference)
        frames = robot.model.frames
        cols = {c for f in (self.frame_id, self.reference_id)
                for c in joint_columns(robot, frames[f].parentJoint)}
        super().__init__(task, robot, rows, cols, f"{task.frame}/{task.reference}")

    def _frames(self, data: pin.Data) -> tuple[np.ndarray, np.ndarray, pin.Motion, pin.Motion]:
        """Reference rotation, ``r = p_f - p_ref``, and the two LWA twists."""
        model = self.model
        ref = pin.updateFramePlacement(model, data, self.reference_id)
        frm = pin.updateFramePlacement(model, data, self.frame_id)
        v_ref = pin.getFrameVelocity(model, data, self.reference_id, LWA)
        v_f = pin.getFrameVelocity(model, data, self.frame_id, LWA)
        return ref.rotation, frm.translation - ref.translation, v_ref, v_f

    def compute(self, data: pin.Data) -> Rows:
        """Relative Jacobian and drift (module docstring), reference axes."""
        model = self.model
        rot, r, v_ref, v_f = self._frames(data)
        j_f = pin.getFrameJacobian(model, data, self.frame_id, LWA)
        j_ref = pin.getFrameJacobian(model, data, self.reference_id, LWA)
        a_f = pin.getFrameClassicalAcceleration(model, data, self.frame_id, LWA)
        a_ref = pin.getFrameClassicalAcceleration(model, data, self.reference_id, LWA)
        w = v_ref.angular
        rt = rot.T
        jac = np.empty((6, self.nv))
        jac[:3] = rt @ (j_f[:3] - j_ref[:3] + pin.skew(r) @ j_ref[3:])
        jac[3:] = rt @ (j_f[3:] - j_ref[3:])
        drift = np.empty(6)
        drift[:3] = rt @ (a_f.linear - a_ref.linear + np.cross(r, a_ref.angular)
                          - 2.0 * np.cross(w, v_f.linear - v_ref.linear)
                          + np.cross(w, np.cross(w, r)))
        drift[3:] = rt @ (a_f.angular - a_ref.angular - np.cross(w, v_f.angular))
        sel = self.row_sel
        return Rows(jac[sel], drift[sel])

    def state(self, data: pin.Data) -> TaskState:
        """Pose and velocity of the frame relative to the reference, reference axes."""
        rot, r, v_ref, v_f = self._frames(data)
        rt = rot.T
        rotation = rt @ data.oMf[self.frame_id].rotation
        w = v_ref.angular
        return TaskState(rt @ r, rotation, rt @ (v_f.linear - v_ref.linear - np.cross(w, r)),
                         rt @ (v_f.angular - w))
