"""Robot + grasped object as one Pinocchio model, with the closure at the closing hand.

See :mod:`ffct.objects` for the conventions (frames, rows, state).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ffct.errors import GraspError, InvalidMassError
from ffct.objects.grasp import Grasp
from ffct.objects.rigid_object import RigidObject
from ffct.robot import Robot, StateSpace
from ffct.tasks import PLANAR_ROWS

LWA = pin.LOCAL_WORLD_ALIGNED

#: Closest two grasp points may be [m]: the squeeze direction is the line between them.
MIN_GRASP_SEPARATION = 1e-3


class CooperativeSystem(StateSpace):
    """A robot holding a rigid object with two hands: one Pinocchio model, one closure.

    Args:
        robot: The robot (its masses are the system's; derive variants with
            :meth:`with_scaled_masses`).
        obj: The object.
        grasp: The grasp.
        q_grasp: Optional robot configuration at grasp time; it is checked against
            the grasp (the hands must be where the grasp places them) and kept as
            :attr:`q_grasp`, in system coordinates.
        tol: Closure tolerance of that check [m and rad].

    Attributes:
        robot: The robot.
        object: The object.
        grasp: The grasp.
        model: Pinocchio model of robot + object (+ the passive pin joint).
        assembly: The same model as an :class:`~ffct.robot.Robot` (body and arms as
            the robot's); the controllers work on it.
        carrier: Index in ``grasp.frames`` of the hand the object rides on.
        closing: Index of the other hand, where the loop is closed.
        closure_rows: Rows of the 6D relative motion that the closure constrains.
        closure_type: ``pin.ContactType`` of the closure (6D or 3D).
        passive_v: v indices of the passive (unactuated) grasp joint, maybe empty.
        actuated_v: v indices of the robot's joints in system coordinates.
        object_frame_id: Frame of the object (origin and axes of the object frame).
        site_frame_id: The object's grasp site for the closing hand.
        hand_frame_ids: The two grasping frames, in ``grasp.frames`` order.
        q_grasp: System configuration at grasp time, or ``None``.

    Raises:
        GraspError: Grasp frames on the body or on one arm, point grasps on both
            hands of a 3D robot (the object could spin about the grasp line),
            grasp points too close, a non-planar placement on a planar robot, a
            name clash, or a ``q_grasp`` where the hands are not where the grasp
            places them.
        FrameNotFoundError: A grasp frame that does not exist.
        InvalidMassError: An object whose inertia about the pin axis is zero.
    """

    def __init__(self, robot: Robot, obj: RigidObject, grasp: Grasp,
                 q_grasp: object | None = None, tol: float = 1e-6) -> None:
        if not isinstance(robot, Robot):
            raise GraspError(f"expected an ffct.Robot, got {type(robot).__name__}")
        if not isinstance(obj, RigidObject):
            raise GraspError(f"expected an ffct.objects.RigidObject, got {type(obj).__name__}")
        if not isinstance(grasp, Grasp):
            raise GraspError(f"expected an ffct.objects.Grasp, got {type(grasp).__name__}")
        if robot.base == "fixed":
            raise GraspError("cooperative manipulation needs a free-floating robot; "
                             f"'{robot.name}' has a fixed base")
        self.robot = robot
        self.object = obj
        self.grasp = grasp
        self.planar = robot.base == "planar"
        self.body_nv = robot.body_nv
        frame_ids = [robot.frame_id(f) for f in grasp.frames]  # FrameNotFoundError
        self._check_hands(frame_ids)
        self._check_planar_placements()
        sep = np.linalg.norm(grasp.placements[0].translation - grasp.placements[1].translation)
        if sep < MIN_GRASP_SEPARATION:
            raise GraspError(f"the two grasp points are {sep:.3g} m apart (minimum "
                             f"{MIN_GRASP_SEPARATION} m): the hands must hold distinct points")
        for name in (obj.name, self._site_name):
            if robot.model.existFrame(name):
                raise GraspError(f"frame name '{name}' (object '{obj.name}') clashes with a "
                                 "frame of the robot; give the object another name")
        kinds = grasp.kinds
        if kinds == ("point", "point") and not self.planar:
            raise GraspError("two point grasps cannot hold a 3D object: it could spin freely "
                             "about the line between the grasp points; make one grasp rigid")
        # the object rides on a rigidly grasping hand if there is one; otherwise (two
        # pins) on the hand whose arm comes last, so that the pin joint goes last in v
        if kinds[0] != kinds[1]:
            self.carrier = kinds.index("rigid")
        else:
            joints = [robot.model.frames[f].parentJoint for f in frame_ids]
            self.carrier = int(joints[1] > joints[0])
        self.closing = 1 - self.carrier
        self.pinned = kinds[self.carrier] == "point"
        closing_kind = kinds[self.closing]
        if closing_kind == "rigid":
            self.closure_type = pin.ContactType.CONTACT_6D
            self.closure_rows = PLANAR_ROWS if self.planar else (0, 1, 2, 3, 4, 5)
        else:
            self.closure_type = pin.ContactType.CONTACT_3D
            self.closure_rows = (0, 1) if self.planar else (0, 1, 2)
        self.model = self._build_model()
        self.data = self.model.createData()
        self.assembly = Robot(self.model, robot.base, name=f"{robot.name}+{obj.name}",
                              endpoints=robot.endpoints, gravity=robot.gravity,
                              source=f"{robot.name} holding '{obj.name}'")
        self._index_maps()
        self.q_grasp = None if q_grasp is None else self.configuration(q_grasp, tol)

    # ------------------------------------------------------------------ building
    @classmethod
    def grasping(cls, robot: Robot, obj: RigidObject, q: object,
                 frames: Sequence[str] | None = None, kinds: Sequence[str] | str | None = None,
                 object_pose: pin.SE3 | Sequence[float] | None = None) -> CooperativeSystem:
        """Grasp ``obj`` with the hands where they are at robot configuration ``q``.

        See :meth:`Grasp.at_configuration` for the arguments; ``q`` is kept as
        :attr:`q_grasp`.
        """
        return cls(robot, obj, Grasp.at_configuration(robot, q, frames, kinds, object_pose),
                   q_grasp=q)

    @property
    def _site_name(self) -> str:
        return f"{self.object.name}_site"

    def _check_hands(self, frame_ids: list[int]) -> None:
        m = self.robot.model
        joints = [m.frames[f].parentJoint for f in frame_ids]
        for f, j in zip(self.grasp.frames, joints, strict=True):
            if j <= self.robot.body_joint_id:
                raise GraspError(f"grasp frame '{f}' is attached to the robot body, not to an "
                                 "arm; grasp with the arms' endpoints")
        if joints[0] in m.supports[joints[1]] or joints[1] in m.supports[joints[0]]:
            raise GraspError(f"grasp frames '{self.grasp.frames[0]}' and "
                             f"'{self.grasp.frames[1]}' are on the same arm; grasp with two arms")

    def _check_planar_placements(self) -> None:
        if not self.planar:
            return
        for f, p in zip(self.grasp.frames, self.grasp.placements, strict=True):
            if abs(p.rotation[2, 2] - 1.0) > 1e-9:
                raise GraspError(f"placement of '{f}' in the object frame turns out of the "
                                 "plane; a planar robot's object frame may only turn about z")

    def _build_model(self) -> pin.Model:
        robot, obj, grasp = self.robot, self.object, self.grasp
        base = robot.model
        carrier_frame = base.frames[base.getFrameId(grasp.frames[self.carrier])]
        hand_object = grasp.placements[self.carrier].inverse()  # carrier hand -> object
        object_site = grasp.placements[self.closing]  # object -> closing hand
        if not self.pinned:  # welded to the carrier's link: no new coordinate
            model = base.copy()
            joint = carrier_frame.parentJoint
            joint_object = carrier_frame.placement * hand_object
            model.appendBodyToJoint(joint, joint_object.act(obj.spatial_inertia()),
                                    pin.SE3.Identity())
            model.addFrame(pin.Frame(obj.name, joint, joint_object, pin.FrameType.OP_FRAME))
            model.addFrame(pin.Frame(self._site_name, joint, joint_object * object_site,
                                     pin.FrameType.OP_FRAME))
            self.object_inertia_joint = joint_object.act(obj.spatial_inertia())
            return model
        # two point grasps (planar): the object turns about the carrier's grasp point
        pin_name = f"{obj.name}_pin"
        if base.existJointName(pin_name):
            raise GraspError(f"joint name '{pin_name}' clashes with a joint of the robot; give "
                             "the object another name")
        about_pin = hand_object.act(obj.spatial_inertia())
        if about_pin.inertia[2, 2] + about_pin.mass * (about_pin.lever[0] ** 2
                                                       + about_pin.lever[1] ** 2) <= 0.0:
            raise InvalidMassError(f"object '{obj.name}' has no inertia about its pin at "
                                   f"'{grasp.frames[self.carrier]}': give it a rotational "
                                   "inertia or a centre of mass away from the grasp point")
        part = pin.Model()
        part.name = obj.name
        j = part.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), pin_name)
        part.appendBodyToJoint(j, about_pin, pin.SE3.Identity())
        part.addFrame(pin.Frame(obj.name, j, hand_object, pin.FrameType.OP_FRAME))
        part.addFrame(pin.Frame(self._site_name, j, hand_object * object_site,
                                pin.FrameType.OP_FRAME))
        # appendModel keeps the depth-first joint order Pinocchio's algorithms rely on
        model = pin.appendModel(base, part, base.getFrameId(grasp.frames[self.carrier]),
                                pin.SE3.Identity())
        model.gravity = base.gravity
        model.name = base.name
        self.object_inertia_joint = about_pin
        return model

    def _index_maps(self) -> None:
        m, r = self.model, self.robot.model
        q_idx, v_idx = [], []
        for j in range(1, r.njoints):
            k = m.getJointId(r.names[j])
            q_idx += range(m.idx_qs[k], m.idx_qs[k] + m.nqs[k])
            v_idx += range(m.idx_vs[k], m.idx_vs[k] + m.nvs[k])
        self.robot_q = np.asarray(q_idx, np.intp)
        self.robot_v = np.asarray(v_idx, np.intp)
        self.passive_v = np.setdiff1d(np.arange(m.nv), self.robot_v)
        self.passive_q = np.setdiff1d(np.arange(m.nq), self.robot_q)
        act = self.robot_v[self.body_nv:]
        self.actuated_v: slice | np.ndarray = (
            slice(int(act[0]), int(act[-1]) + 1) if act.size and np.all(np.diff(act) == 1)
            else act)
        self.object_frame_id = int(m.getFrameId(self.object.name))
        self.site_frame_id = int(m.getFrameId(self._site_name))
        self.hand_frame_ids = tuple(int(m.getFrameId(f)) for f in self.grasp.frames)
        self.object_joint_id = int(m.frames[self.object_frame_id].parentJoint)
        self.closing_frame_id = self.hand_frame_ids[self.closing]

    def with_scaled_masses(self, body: float = 1.0, arms: float = 1.0,
                           obj: float = 1.0) -> CooperativeSystem:
        """The same system with body, arm and object masses (and inertias) scaled.

        Args:
            body: Factor for the robot body.
            arms: Factor for the arm links.
            obj: Factor for the object.

        Raises:
            InvalidMassError: A factor that is not positive and finite.
        """
        if not (isinstance(obj, (int, float)) and math.isfinite(obj) and obj > 0):
            raise InvalidMassError(f"mass factor obj={obj!r} must be positive and finite")
        system = CooperativeSystem(self.robot.with_scaled_masses(body=body, arms=arms),
                                   self.object.scaled(obj), self.grasp)
        system.q_grasp = None if self.q_grasp is None else self.q_grasp.copy()
        return system

    # ------------------------------------------------------------------ coordinates
    @property
    def object_frame(self) -> str:
        """Name of the object frame in :attr:`model`."""
        return self.object.name

    @property
    def default_task_kind(self) -> str:
        """Object task kind the controllers use by default: "xytheta" or "pose"."""
        return "xytheta" if self.planar else "pose"

    def robot_configuration(self, q: object) -> np.ndarray:
        """The robot's configuration (robot.nq,) within a system configuration."""
        return self.check_q(q)[self.robot_q]

    def robot_velocity(self, v: object) -> np.ndarray:
        """The robot's velocity (robot.nv,) within a system velocity."""
        return self.check_v(v)[self.robot_v]

    def configuration(self, q_robot: object, tol: float = 1e-6) -> np.ndarray:
        """The system configuration for robot configuration ``q_robot``.

        Sets the pin joint's angle (two point grasps) so that the object's grasp
        site meets the closing hand, then checks the closure.

        Args:
            q_robot: Robot configuration (robot.nq,).
            tol: Largest accepted closure error [m, and rad for rigid grasps].

        Raises:
            ConfigurationError: Wrong size or non-finite entries.
            GraspError: The hands are not where the grasp places them.
        """
        q_robot = self.robot.check_q(q_robot, "q_robot")
        q = pin.neutral(self.model)
        q[self.robot_q] = q_robot
        if self.pinned:
            q[self.passive_q[0]] = 0.0
            d = self.data
            pin.framesForwardKinematics(self.model, d, q)
            hand = d.oMf[self.hand_frame_ids[self.carrier]]
            site = hand.actInv(d.oMf[self.site_frame_id].translation)
            target = hand.actInv(d.oMf[self.closing_frame_id].translation)
            q[self.passive_q[0]] = math.atan2(target[1], target[0]) - math.atan2(site[1],
                                                                                 site[0])
        err = self.closure_error(q)
        lin = float(np.linalg.norm(err[: self._n_linear]))
        ang = float(np.linalg.norm(err[self._n_linear:]))
        if lin > tol or ang > tol:
            parts = [f"position error {lin:.3g} m"]
            if err.size > self._n_linear:
                parts.append(f"orientation error {math.degrees(ang):.3g} deg")
            raise GraspError(
                f"at this configuration the hand '{self.grasp.frames[self.closing]}' is not "
                f"where the grasp places it ({', '.join(parts)}; tolerance {tol:g}); move "
                "the arms to the grasp, or build the grasp from this configuration with "
                "Grasp.at_configuration / CooperativeSystem.grasping")
        return q

    @property
    def _n_linear(self) -> int:
        return sum(1 for r in self.closure_rows if r < 3)

    # ------------------------------------------------------------------ closure
    def closure_error(self, q: object) -> np.ndarray:
        """Closure error, the closing hand relative to the object's grasp site.

        Position difference [m] (world axes) and, for a rigid closure, the
        orientation error [rad] (rotation vector, world axes), on
        :attr:`closure_rows`.
        """
        q = self.check_q(q)
        d = self.data
        pin.framesForwardKinematics(self.model, d, q)
        hand, site = d.oMf[self.closing_frame_id], d.oMf[self.site_frame_id]
        err = np.r_[hand.translation - site.translation,
                    site.rotation @ pin.log3(site.rotation.T @ hand.rotation)]
        return err[list(self.closure_rows)]

    def closure_jacobian(self, q: object) -> np.ndarray:
        """Jacobian of the closure's relative velocity (closure rows, nv), LWA."""
        q = self.check_q(q)
        d = self.data
        pin.computeJointJacobians(self.model, d, q)
        pin.updateFramePlacements(self.model, d)
        jac = (pin.getFrameJacobian(self.model, d, self.closing_frame_id, LWA)
               - pin.getFrameJacobian(self.model, d, self.site_frame_id, LWA))
        return jac[list(self.closure_rows)]

    def project(self, q: object, v: object | None = None, tol: float = 1e-14,
                max_iter: int = 30) -> tuple[np.ndarray, np.ndarray]:
        """The nearest closure-consistent state (body pose kept).

        Gauss-Newton on the closure error over the joint coordinates (least-norm
        steps), then the velocity projected onto the closure's null space.

        Returns:
            ``(q, v)`` with closure error below ``tol`` and zero closure velocity
            (``v`` is zero if not given).

        Raises:
            GraspError: No convergence (the hands cannot reach the grasp).
        """
        q = self.check_q(q).copy()
        nb = self.body_nv
        for _ in range(max_iter):
            err = self.closure_error(q)
            if np.abs(err).max() < tol:
                break
            jac = self.closure_jacobian(q)[:, nb:]
            step = np.zeros(self.nv)
            step[nb:] = -np.linalg.lstsq(jac, err, rcond=None)[0]
            q = pin.integrate(self.model, q, step)
        else:
            raise GraspError(f"cannot close the grasp near this configuration (closure error "
                             f"{np.abs(self.closure_error(q)).max():.3g} after {max_iter} "
                             "iterations); the hands cannot reach it")
        v = np.zeros(self.nv) if v is None else self.check_v(v).copy()
        jac = self.closure_jacobian(q)
        v -= np.linalg.pinv(jac) @ (jac @ v)
        return q, v

    # ------------------------------------------------------------------ the object
    def object_pose(self, q: object) -> pin.SE3:
        """Object frame in the world (world from object)."""
        q = self.check_q(q)
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.object_frame_id).copy()

    def object_velocity(self, q: object, v: object) -> np.ndarray:
        """Object twist (linear [m/s], angular [rad/s]) at its frame origin, world axes."""
        q, v = self.check_q(q), self.check_v(v)
        pin.forwardKinematics(self.model, self.data, q, v)
        return pin.getFrameVelocity(self.model, self.data, self.object_frame_id, LWA).vector

    def object_acceleration(self, q: object, v: object, qdd: object) -> np.ndarray:
        """Object classical acceleration at its frame origin, world axes (6,).

        Linear [m/s^2] (the second derivative of the origin's position) then
        angular [rad/s^2]: the quantity the object task controls.
        """
        q, v = self.check_q(q), self.check_v(v)
        pin.forwardKinematics(self.model, self.data, q, v, self.check_v(qdd, "qdd"))
        return pin.getFrameClassicalAcceleration(self.model, self.data, self.object_frame_id,
                                                 LWA).vector

    def grasp_points(self, q: object) -> np.ndarray:
        """World positions of the two grasping frames (2, 3) [m], ``grasp.frames`` order."""
        q = self.check_q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array([self.data.oMf[f].translation for f in self.hand_frame_ids])

    def object_wrench(self, q: object, v: object, qdd: object) -> np.ndarray:
        """Total wrench the hands must apply to move the object as ``(q, v, qdd)`` says.

        Newton-Euler for the object alone: the rate of change of its momentum, minus
        its weight if the model has gravity, as (force [N], moment [N m]) about the
        object frame origin, world axes. On a planar robot only the rows x, y,
        theta are the hands' business.
        """
        q, v = self.check_q(q), self.check_v(v)
        d = self.data
        pin.forwardKinematics(self.model, d, q, v, self.check_v(qdd, "qdd"))
        j = self.object_joint_id
        return self.object_inertial_wrench(d, d.a[j] - d.oMi[j].actInv(self.model.gravity))

    def object_inertial_wrench(self, data: pin.Data, accel: pin.Motion) -> np.ndarray:
        """The object's inertial wrench about its frame origin, world axes.

        From ``data.v`` and ``data.oMi`` and the object joint's gravity-free spatial
        acceleration ``accel`` (local frame; RNEA's ``data.a_gf``).
        """
        j = self.object_joint_id
        inertia = self.object_inertia_joint
        vel = data.v[j]
        local = inertia * accel + vel.cross(inertia * vel)
        world = data.oMi[j].act(local)
        origin = data.oMi[j].act(self.model.frames[self.object_frame_id].placement).translation
        return np.r_[world.linear, world.angular - np.cross(origin, world.linear)]

    def __repr__(self) -> str:
        kinds = "/".join(self.grasp.kinds)
        return (f"CooperativeSystem(robot={self.robot.name!r}, object={self.object.name!r} "
                f"{self.object.mass:.4g} kg, grasp={self.grasp.frames} {kinds}, nv={self.nv})")


