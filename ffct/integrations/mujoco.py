"""ffct's controllers in a user's own MuJoCo loop (optional extra ``mujoco``).

Keep your MuJoCo simulation; let ffct compute the torques::

    import mujoco
    import ffct
    import ffct.mujoco

    model = mujoco.MjModel.from_xml_path("robot.xml")     # yours: a free-flying robot
    data = mujoco.MjData(model)
    control = ffct.mujoco.Controller(model, data, [ffct.EndpointTask("tool", "pose")],
                                     robot="robot.xml", controller="simplified")
    for k in range(steps):
        if k % 16 == 0:                 # your control rate: torques held in between
            control.step()              # reads qpos/qvel, writes data.qfrc_applied
        mujoco.mj_step(model, data)

:class:`Controller` reads ``data.qpos`` and ``data.qvel``, maps them to Pinocchio's
conventions (:class:`~ffct.simulation.mujoco_model.StateMap`: joints by name, the
free joint's world-frame linear velocity turned into the body frame), runs ffct's
closed loop (the task-space PD law and a full-order, simplified or any
:data:`ffct.controllers.CONTROLLERS` controller) and writes the joint torques to
``data.qfrc_applied`` (or to ``data.ctrl`` through the robot's motors, divided by
their gear and gain). Other bodies of the scene (objects, targets) are left alone.

The robot ffct controls is ``robot`` (a :class:`~ffct.robot.Robot`, a catalog name,
a URDF or MJCF path). When the controller is built it is checked against the MuJoCo
model: the same joint names, body masses and mass matrix at a random state
(:func:`~ffct.simulation.mujoco_model.compare_models`, to ``rtol``), and the same
gravity; a robot that is not the MuJoCo one is refused with
:class:`~ffct.errors.MujocoModelError`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from ffct.controllers import ControlResult, make_controller
from ffct.errors import ConfigurationError, MujocoModelError
from ffct.feedback import HoldPoint, Reference, TaskSpacePD, Tracker
from ffct.robot import Robot
from ffct.simulation.mujoco_model import (
    ModelComparison,
    StateMap,
    compare_models,
    import_mujoco,
    robot_mjcf,
    root_dof,
)
from ffct.tasks import Task

__all__ = ["ACTUATIONS", "Controller", "robot_mjcf"]

#: Where :meth:`Controller.step` writes the torques.
ACTUATIONS = ("qfrc_applied", "ctrl")
#: Default agreement required between the robot and the MuJoCo model (relative): the
#: six significant digits of an MJCF that MuJoCo saved.
CHECK_RTOL = 1e-5


def _robot(robot: Robot | str | os.PathLike[str]) -> Robot:
    if isinstance(robot, Robot):
        return robot
    from ffct import catalog

    return catalog.load(robot)


class Controller:
    """ffct's closed loop acting on a MuJoCo ``model``/``data`` pair (module docstring).

    Args:
        model: The user's ``mujoco.MjModel`` (a free joint, or slide x, slide y and
            hinge z, on the robot's body).
        data: Its ``mujoco.MjData``, read and written by :meth:`step`.
        tasks: ffct tasks on the robot (:class:`~ffct.tasks.EndpointTask`, ...).
        references: One reference per task (:mod:`ffct.feedback`); default: hold
            each task's state at ``data``'s current state.
        robot: The robot ffct controls: a :class:`~ffct.robot.Robot`, a catalog name,
            or the URDF/MJCF path the MuJoCo model was made from.
        controller: A controller name of :data:`ffct.controllers.CONTROLLERS` ("full",
            "simplified", ...).
        pd: The task-space PD law (default the paper's Kp = 100, Kv = 22).
        actuation: "qfrc_applied" (generalized forces, no actuators needed) or "ctrl"
            (one motor per robot joint: ``ctrl = tau / (gear gain)``).
        rtol: Relative agreement required of masses and mass matrix
            (:data:`CHECK_RTOL`); ``None`` skips the check.
        **options: Keyword arguments of the controller (``body_motion``, ``limits``).

    Attributes:
        robot: The robot.
        state: The map between MuJoCo's state and Pinocchio's.
        controller: The ffct controller.
        tracker: PD law + references + controller.
        comparison: The check of the robot against the MuJoCo model (or ``None``).
        last: The last :class:`~ffct.controllers.ControlResult`.

    Raises:
        MissingExtraError: ``mujoco`` is not installed.
        MujocoModelError: The MuJoCo model is not the robot (joints, masses).
        ConfigurationError: Different gravity, an unknown actuation, or robot joints
            without a motor for ``actuation="ctrl"``.
        TaskError: Tasks or references that do not fit the robot.
    """

    def __init__(self, model: object, data: object, tasks: Sequence[Task] | Task,
                 references: Sequence[Reference] | None = None, *,
                 robot: Robot | str | os.PathLike[str], controller: str = "full",
                 pd: TaskSpacePD | None = None, actuation: str = "qfrc_applied",
                 rtol: float | None = CHECK_RTOL, **options: object) -> None:
        self._mj = import_mujoco("ffct.mujoco.Controller")
        if actuation not in ACTUATIONS:
            raise ConfigurationError("actuation", f"unknown '{actuation}'; choose one of: "
                                     f"{', '.join(ACTUATIONS)}")
        self.model, self.data = model, data
        self.robot = _robot(robot)
        self.state = StateMap(self.robot, model, root_dof(model, self.robot), others=True)
        gravity = np.asarray(model.opt.gravity, dtype=float)  # type: ignore[attr-defined]
        if np.abs(gravity - self.robot.model.gravity.linear).max() > 1e-12:
            raise ConfigurationError(
                "gravity", f"the MuJoCo model's gravity {gravity.tolist()} m/s^2 is not the "
                f"robot's {self.robot.model.gravity.linear.tolist()}; set "
                "model.opt.gravity[:] = 0 (free flight) or load the robot with gravity=True")
        self.comparison: ModelComparison | None = None
        if rtol is not None:
            self.comparison = compare_models(self.robot, model, self.state)
            if not self.comparison.agrees(rtol, total=False):
                raise MujocoModelError(self.robot.name, f"the MuJoCo model is not this robot: "
                                       f"{self.comparison.describe()} (rtol {rtol:g})")
        self.actuation = actuation
        self._motors = self._motor_map() if actuation == "ctrl" else None
        task_list = [tasks] if isinstance(tasks, Task) else list(tasks)
        self.controller = make_controller(controller, self.robot, task_list, **options)
        if references is None:
            q, v = self.read()
            references = [HoldPoint(s.position, rotation=s.rotation if any(
                r >= 3 for r in t.rows) else None) for s, t in
                zip(self.controller.task_state(q, v), self.controller.tasks, strict=True)]
        self.tracker = Tracker(self.controller, list(references), pd)
        self.last: ControlResult | None = None

    def _motor_map(self) -> tuple[np.ndarray, np.ndarray]:
        """Actuator index and ``gear * gain`` per robot joint (Pinocchio's v order)."""
        mj, m = self._mj, self.model
        trn, gain = np.asarray(m.actuator_trntype), np.asarray(m.actuator_gaintype)  # type: ignore[attr-defined]
        bias, dyn = np.asarray(m.actuator_biastype), np.asarray(m.actuator_dyntype)  # type: ignore[attr-defined]
        gear, prm = np.asarray(m.actuator_gear), np.asarray(m.actuator_gainprm)  # type: ignore[attr-defined]
        target = np.asarray(m.actuator_trnid)  # type: ignore[attr-defined]
        dofadr = np.asarray(m.jnt_dofadr)  # type: ignore[attr-defined]
        by_dof: dict[int, tuple[int, float]] = {}
        for a in range(len(trn)):
            motor = (trn[a] == int(mj.mjtTrn.mjTRN_JOINT)
                     and gain[a] == int(mj.mjtGain.mjGAIN_FIXED)
                     and bias[a] == int(mj.mjtBias.mjBIAS_NONE)
                     and dyn[a] == int(mj.mjtDyn.mjDYN_NONE))
            if motor:
                by_dof[int(dofadr[target[a, 0]])] = (a, float(gear[a, 0] * prm[a, 0]))
        ids, scale, missing = [], [], []
        for joint in sorted(self.state.joints, key=lambda jt: jt.v):
            found = by_dof.get(joint.dof)
            if found is None or found[1] == 0.0:
                missing.append(joint.name)
            else:
                ids.append(found[0])
                scale.append(found[1])
        if missing:
            raise ConfigurationError("actuation", f"'ctrl' needs a motor (a joint actuator "
                                     f"with a fixed gain and no bias) on every robot joint; "
                                     f"none on: {', '.join(missing)}; use "
                                     "actuation='qfrc_applied'")
        return np.asarray(ids, dtype=np.intp), np.asarray(scale)

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """The robot's state now, Pinocchio's ``(q, v)``, from ``data.qpos``, ``data.qvel``."""
        return self.state.to_pinocchio(self.data.qpos, self.data.qvel)  # type: ignore[attr-defined]

    def torques(self, t: float | None = None) -> np.ndarray:
        """Joint torques (n_joints,) [N m or N] for the state in ``data`` at time ``t``.

        Args:
            t: Time of the references [s]; default ``data.time``.
        """
        q, v = self.read()
        time = float(self.data.time) if t is None else float(t)  # type: ignore[attr-defined]
        self.last = self.tracker.step(time, q, v)
        return self.last.tau

    def step(self, t: float | None = None) -> ControlResult:
        """Compute the torques and write them to ``data`` (hold them until the next step).

        ``actuation="qfrc_applied"``: the robot's entries of ``data.qfrc_applied``
        (the body's six are zeroed: no thrusters); ``"ctrl"``: the motors' inputs.
        """
        tau = self.torques(t)
        if self._motors is None:
            self.state.generalized_force(self.read()[0], tau, None,
                                         self.data.qfrc_applied)  # type: ignore[attr-defined]
        else:
            ids, scale = self._motors
            self.data.ctrl[ids] = tau / scale  # type: ignore[attr-defined]
        assert self.last is not None
        return self.last

    def __repr__(self) -> str:
        return (f"ffct.mujoco.Controller({self.robot.name!r}, "
                f"{type(self.controller).__name__}, actuation={self.actuation!r})")

