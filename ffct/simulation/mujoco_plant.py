"""The MuJoCo plant: the robot simulated by MuJoCo, the controller's torques applied to it.

:class:`MujocoPlant` is a truth model for the :class:`~ffct.simulation.simulator.Simulator`
(optional extra ``mujoco``): the robot compiled into MuJoCo
(:func:`~ffct.simulation.mujoco_model.compile_robot`: its URDF or MJCF through MuJoCo's
own parser, a free joint at the body, masses checked against Pinocchio's), the
torques written to ``data.qfrc_applied`` and held over the control period,
MuJoCo's fourth-order Runge-Kutta integrator (``mjINT_RK4``) at the physics rate,
and the state handed back in Pinocchio's conventions by
:meth:`~ffct.simulation.mujoco_model.StateMap.to_pinocchio` at every control step.
The simulator's own integrator is not used: the plant integrates itself
(:meth:`MujocoPlant.advance`).

Use::

    plant = MujocoPlant(ffct.load("ur5"))
    sim = Simulator(plant, tracker.step, monitors)       # as with FreeFloatingPlant
    # or by name: run_scenario("endpoint", "ur5", plant="mujoco"); ffct simulate --plant mujoco

:class:`MujocoClosedChainPlant` is the cooperative scenario's: the object a body of
the hand it rides on (on a hinge for two point grasps), the other grasp a MuJoCo
equality (``weld`` for a rigid grasp, ``connect`` for a point), as stiff as MuJoCo
allows (``solimp`` 0.9999, the Baumgarte gains of the Pinocchio plant as ``solref``).

Differences from the Pinocchio plants, by construction: joint springs and friction
(:class:`~ffct.simulation.imperfections.JointDisturbance`) are evaluated at the
start of each physics step and held over it (Pinocchio's plant: at every integrator
stage), and so is a body wrench, held in world axes (MuJoCo's free-joint force);
MuJoCo's RK4 and ffct's Lie-group RK4 (CF4) differ at fourth order in the step.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ffct.objects import CooperativeSystem
from ffct.robot import Robot
from ffct.simulation.closed_chain import ClosedChainPlant, baumgarte_gains
from ffct.simulation.mujoco_model import (
    MujocoRobot,
    compile_robot,
    import_mujoco,
)
from ffct.simulation.plant import FreeFloatingPlant

__all__ = ["EQUALITY_IMPEDANCE", "MujocoClosedChainPlant", "MujocoPlant", "mujoco_plant"]

#: MuJoCo's largest constraint impedance (``mjMAXIMP``): the stiffest equality it makes.
EQUALITY_IMPEDANCE = 0.9999

Torque = Callable[[np.ndarray, np.ndarray], np.ndarray]


class MujocoPlant:
    """A free-floating robot simulated by MuJoCo (module docstring).

    Implements :class:`~ffct.simulation.plant.Plant` (``forward_dynamics``, ``momentum``,
    ``energy`` in Pinocchio's coordinates) and :meth:`advance`, which the simulator
    calls instead of its integrator.

    Args:
        robot: The true robot.
        source: What MuJoCo compiles: "auto" (the robot's URDF or MJCF, else its
            Pinocchio model), "file" or "pinocchio"
            (:func:`~ffct.simulation.mujoco_model.compile_robot`).
        timestep: Initial physics step [s] (:meth:`advance` sets the simulator's).

    Attributes:
        robot: The robot.
        compiled: The MuJoCo model, the state map and the check made when it was built.
        model: ``mujoco.MjModel``.
        data: ``mujoco.MjData`` (the plant's state between calls).
        notes: What was decided (the source, the agreement with Pinocchio's model).

    Raises:
        MissingExtraError: ``mujoco`` is not installed.
        MujocoModelError: The robot cannot be compiled, or not to its own masses.
    """

    name = "mujoco"

    def __init__(self, robot: Robot, *, source: str = "auto", timestep: float = 1e-3,
                 compiled: MujocoRobot | None = None) -> None:
        self._mj = import_mujoco()
        self.robot = robot
        self.compiled = compiled or compile_robot(robot, source=source, timestep=timestep)
        self.model = self.compiled.model
        self.data = self._mj.MjData(self.model)
        self.state = self.compiled.state
        self.notes = self.compiled.notes
        self._pin = FreeFloatingPlant(robot)  # momentum and energy of the mapped state
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    # -- the simulator's step ----------------------------------------------------------
    def advance(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                body_wrench: np.ndarray | None, dt: float, steps: int,
                disturbance: Torque | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Integrate ``steps`` MuJoCo RK4 steps of ``dt`` [s] under held torques.

        Args:
            q: Configuration (nq,), Pinocchio's conventions; MuJoCo's state is kept
                between calls and only rewritten when ``q, v`` are not what the last
                call returned.
            v: Velocity (nv,).
            tau: Joint torques (n_joints,), held.
            body_wrench: Body wrench (body frame), held in world axes over each step.
            dt: Physics step [s].
            steps: Number of steps.
            disturbance: ``f(q, v) -> torques`` (joint springs and friction), evaluated
                at the start of each step.

        Returns:
            The configuration and velocity after the steps, Pinocchio's conventions.
        """
        mj, m, d, state = self._mj, self.model, self.data, self.state
        last = self._last
        if last is None or not (np.array_equal(last[0], q) and np.array_equal(last[1], v)):
            state.to_mujoco(q, v, (d.qpos, d.qvel))
            d.qacc_warmstart[:] = 0.0
        m.opt.timestep = dt
        q_now = q
        for k in range(steps):
            torque = tau
            if disturbance is not None:
                if k:
                    q_now, v_now = state.to_pinocchio(d.qpos, d.qvel)
                else:
                    v_now = v
                torque = tau + disturbance(q_now, v_now)
            if body_wrench is not None and k:
                q_now = state.to_pinocchio(d.qpos, d.qvel)[0]
            state.generalized_force(q_now, torque, body_wrench, d.qfrc_applied)
            mj.mj_step(m, d)
        q_new, v_new = state.to_pinocchio(d.qpos, d.qvel)
        self._last = (q_new, v_new)
        return q_new.copy(), v_new.copy()

    # -- the Plant protocol ----------------------------------------------------------
    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                         body_wrench: np.ndarray | None = None) -> np.ndarray:
        """Accelerations (nv,) in Pinocchio's coordinates, from MuJoCo's ``mj_forward``."""
        mj, m, d, state = self._mj, self.model, self.data, self.state
        state.to_mujoco(q, v, (d.qpos, d.qvel))
        state.generalized_force(q, tau, body_wrench, d.qfrc_applied)
        mj.mj_forward(m, d)
        self._last = None  # the state was overwritten
        return state.acceleration_to_pinocchio(q, v, d.qacc)

    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """System momentum (linear, angular) about the centre of mass, world axes (6,)."""
        return self._pin.momentum(q, v)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic (plus potential, with gravity) energy [J]."""
        return self._pin.energy(q, v)

    def __repr__(self) -> str:
        return f"MujocoPlant({self.robot.name!r}, {self.compiled.source})"


class MujocoClosedChainPlant(MujocoPlant):
    """A robot holding an object with two hands, simulated by MuJoCo (module docstring).

    The state is in system coordinates, as for
    :class:`~ffct.simulation.closed_chain.ClosedChainPlant` (``plant.robot`` is the
    system's assembly: robot + object + the pin of two point grasps).

    Args:
        system: Robot + object + grasp (the true masses).
        baumgarte: Stiffness and damping of the closure ``(Kp, Kd)`` [1/s^2, 1/s]
            (MuJoCo's ``solref = (-Kp, -Kd)``); default the Pinocchio plant's.
        timestep: Initial physics step [s].

    Raises:
        MissingExtraError, MujocoModelError: As :class:`MujocoPlant`.
    """

    def __init__(self, system: CooperativeSystem, *,
                 baumgarte: tuple[float, float] | None = None,
                 timestep: float = 1e-3) -> None:
        mujoco = import_mujoco()
        self.system = system
        kp, kd = baumgarte or baumgarte_gains()
        hand = system.model.frames[system.closing_frame_id]
        site = system.model.frames[system.site_frame_id]
        closure = (hand.name, site.name, system.closure_type == pin.ContactType.CONTACT_6D)

        def close(spec: object) -> None:
            eq = spec.add_equality(  # type: ignore[attr-defined]
                type=mujoco.mjtEq.mjEQ_WELD if closure[2] else mujoco.mjtEq.mjEQ_CONNECT,
                objtype=mujoco.mjtObj.mjOBJ_SITE, name1=closure[0], name2=closure[1])
            eq.solref = [-kp, -kd]
            eq.solimp = [EQUALITY_IMPEDANCE, EQUALITY_IMPEDANCE, 0.001, 0.5, 2.0]
            spec.option.tolerance = 1e-14  # type: ignore[attr-defined]
            spec.option.iterations = 100  # type: ignore[attr-defined]

        compiled = compile_robot(system.assembly, source="pinocchio", timestep=timestep,
                                 sites=(hand.name, site.name), edit=close)
        super().__init__(system.assembly, compiled=compiled)
        self._chain = ClosedChainPlant(system, baumgarte=(kp, kd))
        self.notes = (*self.notes, f"closure at '{hand.name}': a MuJoCo "
                      f"{'weld' if closure[2] else 'connect'} equality, solref ({-kp:g}, "
                      f"{-kd:g}), impedance {EQUALITY_IMPEDANCE}")

    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Momentum of robot + object (linear, angular) about their centre of mass (6,)."""
        return self._chain.momentum(q, v)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic energy of robot + object [J]."""
        return self._chain.energy(q, v)

    def closure_error(self, q: np.ndarray) -> np.ndarray:
        """Closure error on the closure rows: position [m], orientation [rad]."""
        return self.system.closure_error(q)


def mujoco_plant(plant: object) -> MujocoPlant:
    """The MuJoCo counterpart of a Pinocchio plant (the same robot, or the same grasp).

    Raises:
        ConfigurationError: A plant of another kind.
    """
    from ffct.errors import ConfigurationError

    if isinstance(plant, MujocoPlant):
        return plant
    if isinstance(plant, ClosedChainPlant):
        return MujocoClosedChainPlant(plant.system, baumgarte=plant.baumgarte)
    if isinstance(plant, FreeFloatingPlant):
        return MujocoPlant(plant.robot)
    raise ConfigurationError("plant", f"no MuJoCo counterpart of a {type(plant).__name__}; "
                             "MuJoCo simulates FreeFloatingPlant and ClosedChainPlant robots")
