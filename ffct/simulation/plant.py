"""Plants: the truth models that controllers act on, in simulation and analysis.

A plant maps a state and the applied generalized force to accelerations. It owns its
robot (the *true* masses, which may differ from the controller's model), its
``pin.Data``, and nothing else; integration in time is the simulator's business.

- :class:`FreeFloatingPlant`: Pinocchio's articulated-body algorithm (``pin.aba``)
  with no force on the body unless a body wrench (thrusters) is given.

Other plants (the closed kinematic chain of a grasped object, MuJoCo's simulation of
either, :mod:`ffct.simulation.mujoco_plant`) implement the same :class:`Plant`
protocol; :func:`plant_of_kind` turns a Pinocchio plant into the one named by
:data:`PLANTS`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError
from ffct.robot import Robot

#: The plants a scenario runs on, by name: Pinocchio's (the default) or MuJoCo's
#: (optional extra ``mujoco``).
PLANTS = ("pinocchio", "mujoco")


def check_plant_kind(kind: str) -> str:
    """``kind`` if it names a plant of :data:`PLANTS`.

    Raises:
        ConfigurationError: Another name (the message lists the valid ones).
    """
    if kind not in PLANTS:
        raise ConfigurationError("plant", f"unknown plant '{kind}'; plants are: "
                                 f"{', '.join(PLANTS)}")
    return kind


def plant_of_kind(plant: Plant, kind: str) -> Plant:
    """``plant`` simulated by ``kind`` ("pinocchio": itself; "mujoco": MuJoCo's counterpart).

    Raises:
        ConfigurationError: An unknown kind, or a plant MuJoCo has no counterpart of.
        MissingExtraError: "mujoco" without the ``mujoco`` package.
        MujocoModelError: A robot MuJoCo cannot compile to its own masses.
    """
    if check_plant_kind(kind) == "pinocchio":
        return plant
    from ffct.simulation.mujoco_plant import mujoco_plant

    return mujoco_plant(plant)


@runtime_checkable
class Plant(Protocol):
    """What simulators and open-loop analyses need from a truth model."""

    robot: Robot

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                         body_wrench: np.ndarray | None = None) -> np.ndarray:
        """Generalized accelerations (nv,) for joint torques ``tau`` (n_joints,)."""
        ...

    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """System momentum (linear, angular) about the centre of mass, world axes (6,)."""
        ...

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic (plus potential, with gravity) energy [J]."""
        ...


class FreeFloatingPlant:
    """A free-floating robot: ``M qdd + h = [body_wrench; tau]`` solved by ``pin.aba``.

    Args:
        robot: The true robot (its own masses, possibly perturbed from the
            controller's).
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self._force = np.zeros(robot.nv)
        self._nb = robot.body_nv
        self._fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self._fext.append(pin.Force.Zero())
        self._body6 = np.zeros(6)
        self._planar_rows = [0, 1, 5]

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                         body_wrench: np.ndarray | None = None) -> np.ndarray:
        """Accelerations (nv,) under joint torques and an optional body wrench.

        Args:
            q: Configuration (nq,).
            v: Velocity (nv,).
            tau: Joint torques (n_joints,).
            body_wrench: External wrench on the body, body frame, linear then angular:
                (6,) for a free-flyer, (3,) (fx, fy, mz) for a planar body.
        """
        force = self._force
        force[self._nb:] = tau
        if body_wrench is None or self._nb == 0:
            # the WORLD convention is ~10% faster and equal to round-off
            return pin.aba(self.model, self.data, q, v, force, pin.Convention.WORLD)
        if self._nb == 6:
            self._body6[:] = body_wrench
        else:
            self._body6[:] = 0.0
            self._body6[self._planar_rows] = body_wrench
        self._fext[1] = pin.Force(self._body6)
        return pin.aba(self.model, self.data, q, v, force, self._fext)

    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """System momentum (linear, angular) about the centre of mass, world axes (6,)."""
        pin.computeCentroidalMomentum(self.model, self.data, q, v)
        return self.data.hg.vector.copy()

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus potential energy [J] (potential is zero without gravity)."""
        kinetic = pin.computeKineticEnergy(self.model, self.data, q, v)
        return float(kinetic + pin.computePotentialEnergy(self.model, self.data, q))


def task_accelerations(robot: Robot, frame_ids: list[int], rows: list[list[int]],
                       q: np.ndarray, v: np.ndarray, qdd: np.ndarray,
                       data: pin.Data | None = None) -> np.ndarray:
    """Actual task accelerations (stacked rows), LOCAL_WORLD_ALIGNED, for a motion.

    Args:
        robot: The robot whose frames are measured.
        frame_ids: Frame index per task.
        rows: Rows of the 6D classical acceleration (linear, angular) per task.
        q: Configuration (nq,).
        v: Velocity (nv,).
        qdd: Acceleration (nv,).
        data: Optional ``pin.Data`` to reuse.
    """
    model = robot.model
    data = data if data is not None else model.createData()
    pin.forwardKinematics(model, data, q, v, qdd)
    return np.concatenate([
        pin.getFrameClassicalAcceleration(model, data, f, pin.LOCAL_WORLD_ALIGNED).vector[r]
        for f, r in zip(frame_ids, rows, strict=True)])
