"""The closed-chain plant: a robot and the object its two hands hold, as one truth model.

The object rides on one hand (the carrier, see :class:`~ffct.objects.CooperativeSystem`)
and the loop is closed at the other by a bilateral constraint solved with
Pinocchio's constraint dynamics (``pin.RigidConstraintModel``,
``pin.initConstraintDynamics``, ``pin.constraintDynamics``): a 6D weld for a rigid
grasp, a 3D point constraint for a point grasp, in LOCAL_WORLD_ALIGNED. The
constraint is solved at the acceleration level,

    M qdd + h = S^T tau + J_c^T lambda,    J_c qdd + J_c-dot v = -Kp e - Kd e-dot,

with Baumgarte stabilisation ``-Kp e - Kd e-dot`` of the closure error ``e`` (the
closing hand relative to the object's grasp site), so that a fixed-step integration
does not let the grasp drift apart.

Use in a simulator::

    system = CooperativeSystem.grasping(robot, obj, q_robot)   # grasp at q_robot
    plant = ClosedChainPlant(system)                # Baumgarte tuned for dt = 1 ms
    q, v = system.q_grasp.copy(), np.zeros(system.nv)          # system coordinates
    for k in range(steps):
        qdd = plant.forward_dynamics(q, v, tau)     # tau: (plant.robot.n_joints,)
        v = v + dt * qdd
        q = pin.integrate(plant.model, q, dt * v)   # the system's model, not the robot's
    pose = plant.object_pose(q)                      # pin.SE3, world from object
    twist = plant.object_velocity(q, v)              # (6,) linear, angular; world axes
    accel = plant.object_acceleration(q, v, qdd)     # (6,) classical, world axes

``plant.robot`` is the system as a :class:`~ffct.robot.Robot` (``system.assembly``):
a simulator written for :class:`~ffct.simulation.plant.FreeFloatingPlant` (check the
state, integrate, log frames with ``plant.robot``) runs unchanged. For two point grasps
on a planar robot the system has one coordinate more than the robot (the object's pin
joint, last for the catalog robot): the state is ``(plant.nq,)``, ``(plant.nv,)`` and
the torques ``(plant.robot.n_joints,)``, whose pin entry is ignored (the pin is
unactuated; the cooperative controllers put a zero there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError
from ffct.objects import CooperativeSystem
from ffct.robot import StateSpace

LWA = pin.LOCAL_WORLD_ALIGNED

#: Integration step the default Baumgarte gains are tuned for [s] (the simulator's 1 kHz).
DEFAULT_STEP = 1e-3


def baumgarte_gains(dt: float = DEFAULT_STEP, bandwidth: float = 0.3,
                    damping_ratio: float = 0.1) -> tuple[float, float]:
    """Baumgarte gains ``(Kp, Kd)`` [1/s^2, 1/s] for a fixed integration step ``dt``.

    The closure error then obeys ``e'' + Kd e' + Kp e = (integration error)`` with
    natural frequency ``omega = bandwidth / dt`` and damping ratio
    ``damping_ratio``. A semi-implicit Euler step leaves a steady error of about
    ``Kd / Kp`` times the per-step position error divided by ``dt``, hence the high
    frequency and the light damping; ``omega dt`` must stay well below 2 for the
    step to be stable. The defaults give Kp = 9e4 1/s^2, Kd = 60 1/s at 1 kHz.

    Args:
        dt: Integration step [s].
        bandwidth: ``omega dt`` (dimensionless), in (0, 1].
        damping_ratio: Damping ratio of the error dynamics, >= 0.

    Raises:
        ConfigurationError: A non-positive step, or a bandwidth outside (0, 1].
    """
    if not (dt > 0 and 0 < bandwidth <= 1.0 and damping_ratio >= 0):
        raise ConfigurationError("baumgarte_gains", f"need dt > 0, 0 < bandwidth <= 1 and "
                                 f"damping_ratio >= 0; got {dt}, {bandwidth}, {damping_ratio}")
    omega = bandwidth / dt
    return omega * omega, 2.0 * damping_ratio * omega


@dataclass(frozen=True)
class ClosedChainResponse:
    """Accelerations and grasp forces of one evaluation of the closed-chain dynamics.

    Attributes:
        qdd: System accelerations (nv,).
        closure_force: Pinocchio's constraint force ``lambda_c`` on the closure rows:
            the wrench the object applies to the closing hand, world axes, at its
            grasp point.
        grasp_wrenches: Wrench each hand applies to the object (2, 6), force [N] and
            moment [N m] about its grasp point, world axes, ``grasp.frames`` order
            (planar robots: x, y, theta rows only).
    """

    qdd: np.ndarray
    closure_force: np.ndarray
    grasp_wrenches: np.ndarray


class ClosedChainPlant(StateSpace):
    """Truth model of a robot holding an object: constrained forward dynamics.

    Implements :class:`ffct.simulation.plant.Plant`. The state is in system
    coordinates (``plant.nq``, ``plant.nv``, checked by ``plant.check_q`` and
    ``plant.check_v``), the torques too (``plant.robot.n_joints
    = nv - body_nv``); the pin joint of two point grasps is free, its torque entry
    ignored.

    Args:
        system: Robot + object + grasp (the true masses).
        baumgarte: Closure stabilisation gains ``(Kp, Kd)`` [1/s^2, 1/s]; default
            :func:`baumgarte_gains` for a 1 ms step. ``(0, 0)`` disables it.
        accuracy: Accuracy of Pinocchio's proximal constraint solver.
        mu: Its proximal regularization (> 0: a planar robot's out-of-plane closure
            rows are identically zero).
        max_iter: Its iteration limit.

    Attributes:
        robot: The system as a robot (``system.assembly``: robot + object + pin).
        system: The cooperative system.
        model: Pinocchio model of robot + object (integrate the state with it).
        data: Its data.
    """

    def __init__(self, system: CooperativeSystem, *,
                 baumgarte: tuple[float, float] | None = None, accuracy: float = 1e-12,
                 mu: float = 1e-12, max_iter: int = 20) -> None:
        if not isinstance(system, CooperativeSystem):
            raise ConfigurationError("system", f"expected an ffct.objects.CooperativeSystem, "
                                     f"got {type(system).__name__}")
        kp, kd = baumgarte_gains() if baumgarte is None else (float(b) for b in baumgarte)
        if not (np.isfinite(kp) and np.isfinite(kd) and kp >= 0 and kd >= 0):
            raise ConfigurationError("baumgarte", f"gains must be finite and >= 0, got "
                                     f"{baumgarte!r}")
        self.system = system
        self.robot = system.assembly
        self.model = system.model
        self.data = system.model.createData()
        self.baumgarte = (kp, kd)
        model = self.model
        hand = model.frames[system.closing_frame_id]
        site = model.frames[system.site_frame_id]
        constraint = pin.RigidConstraintModel(system.closure_type, model, hand.parentJoint,
                                              hand.placement, site.parentJoint, site.placement,
                                              LWA)
        constraint.name = f"{system.object.name}_closure"
        constraint.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(kp, kd))
        self._models = pin.StdVec_RigidConstraintModel()
        self._models.append(constraint)
        self._datas = pin.StdVec_RigidConstraintData()
        self._datas.append(constraint.createData())
        pin.initConstraintDynamics(model, self.data, self._models, self._datas)
        self._prox = pin.ProximalSettings(accuracy, mu, max_iter)
        self._force = np.zeros(model.nv)
        self._nb = system.body_nv
        self._passive = system.passive_v
        self._free_pin = bool(system.passive_v.size)
        self._rows = list(system.closure_rows)
        self._out_of_plane = [2, 3, 4] if system.planar else []
        self._kin = model.createData()

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                         body_wrench: np.ndarray | None = None) -> np.ndarray:
        """System accelerations (nv,) under joint torques and an optional body wrench.

        One call to ``pin.constraintDynamics``; no input checking (the hot path of
        a simulator).

        Args:
            q: System configuration (nq,).
            v: System velocity (nv,).
            tau: Joint torques (plant.robot.n_joints,) [N m or N], system v order;
                the pin joint's entry is ignored.
            body_wrench: External wrench on the body (thrusters), body frame, linear
                then angular: (6,) for a free-flyer, (3,) (fx, fy, mz) planar.
        """
        force = self._force
        force[self._nb:] = tau
        if self._free_pin:
            force[self._passive] = 0.0
        force[: self._nb] = 0.0 if body_wrench is None else body_wrench
        # returns a new array (Pinocchio copies data.ddq out)
        return pin.constraintDynamics(self.model, self.data, q, v, force, self._models,
                                      self._datas, self._prox)

    def response(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                 body_wrench: np.ndarray | None = None) -> ClosedChainResponse:
        """Forward dynamics with the closure force and the grasp wrenches (checked inputs).

        Args:
            q: System configuration (nq,).
            v: System velocity (nv,).
            tau: Joint torques (plant.robot.n_joints,).
            body_wrench: Optional body wrench, as for :meth:`forward_dynamics`.

        Raises:
            ConfigurationError: Wrong sizes or non-finite entries.
        """
        q = self.check_q(q)
        v = self.check_v(v)
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.robot.n_joints,) or not np.all(np.isfinite(tau)):
            raise ConfigurationError("tau", f"expected a finite vector of shape "
                                     f"({self.robot.n_joints},) (system joints, the pin "
                                     f"included), got shape {tau.shape}")
        if body_wrench is not None:
            body_wrench = np.asarray(body_wrench, dtype=float)
            if body_wrench.shape != (self._nb,):
                raise ConfigurationError("body_wrench", f"expected shape ({self._nb},), got "
                                         f"{body_wrench.shape}")
        qdd = self.forward_dynamics(q, v, tau, body_wrench)
        closure = np.array(self.data.lambda_c, dtype=float)[self._rows]
        system, kin = self.system, self._kin
        pin.forwardKinematics(self.model, kin, q, v, qdd)
        pin.updateFramePlacements(self.model, kin)
        j = system.object_joint_id
        w_obj = system.object_inertial_wrench(kin, kin.a[j] - kin.oMi[j].actInv(self.model.gravity))
        origin = kin.oMf[system.object_frame_id].translation
        p = [kin.oMf[f].translation for f in system.hand_frame_ids]
        w_closing = np.zeros(6)  # the closing hand's wrench on the object
        w_closing[self._rows] = -closure
        p_carrier, p_closing = p[system.carrier], p[system.closing]
        w_carrier = np.r_[w_obj[:3] - w_closing[:3],
                          w_obj[3:] + np.cross(origin - p_carrier, w_obj[:3])
                          - w_closing[3:] - np.cross(p_closing - p_carrier, w_closing[:3])]
        wrenches = np.empty((2, 6))
        wrenches[system.carrier], wrenches[system.closing] = w_carrier, w_closing
        wrenches[:, self._out_of_plane] = 0.0
        return ClosedChainResponse(qdd, closure, wrenches)

    # ------------------------------------------------------------------ Plant protocol
    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Momentum of robot + object (linear, angular) about their centre of mass (6,)."""
        pin.computeCentroidalMomentum(self.model, self._kin, q, v)
        return self._kin.hg.vector.copy()

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic (plus potential, with gravity) energy of robot + object [J]."""
        kinetic = pin.computeKineticEnergy(self.model, self._kin, q, v)
        return float(kinetic + pin.computePotentialEnergy(self.model, self._kin, q))

    # ------------------------------------------------------------------ measurements
    def object_pose(self, q: np.ndarray) -> pin.SE3:
        """Object frame in the world (world from object)."""
        return self.system.object_pose(q)

    def object_velocity(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Object twist (linear [m/s], angular [rad/s]) at its frame origin, world axes."""
        return self.system.object_velocity(q, v)

    def object_acceleration(self, q: np.ndarray, v: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Object classical acceleration (linear, angular) at its frame origin, world axes."""
        return self.system.object_acceleration(q, v, qdd)

    def closure_error(self, q: np.ndarray) -> np.ndarray:
        """Closure error on the closure rows: position [m], orientation [rad]."""
        return self.system.closure_error(q)

    def __repr__(self) -> str:
        kp, kd = self.baumgarte
        return f"ClosedChainPlant({self.system!r}, baumgarte=({kp:.3g}, {kd:.3g}))"
