"""Free-floating robot models: a Pinocchio model, its body, its arms and their endpoints.

A :class:`Robot` wraps a ``pin.Model`` whose root joint is the robot body (a 6-DoF
free-flyer, a planar x-y-theta joint, or nothing for a fixed base), and knows

- the index ranges of the body and of the arm coordinates in ``q`` and ``v``;
- the arms (joint chains leaving the body) and their endpoint frames;
- the payloads attached to it, so that masses can be scaled per group.

Robots are immutable: :meth:`Robot.with_payload` and :meth:`Robot.with_scaled_masses`
return new robots built on copies of the model. Velocities follow Pinocchio's
conventions: the body's generalized velocity is expressed in the body frame (LOCAL),
inertial endpoint quantities in LOCAL_WORLD_ALIGNED (world axes at the frame origin).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ffct.errors import ArmNotFoundError, ConfigurationError, InvalidMassError, JointNotFoundError
from ffct.robot.arms import Arm, find_arms, index_ranges, shared_joints
from ffct.robot.payloads import (
    Payload,
    attach_payloads,
    check_factor,
    frame_index,
    scale_link_masses,
)
from ffct.robot.state import StateSpace
from ffct.robot.validation import BODY_NQ, BODY_NV, validate_model

if TYPE_CHECKING:
    from ffct.robot.recipe import RobotRecipe


class Robot(StateSpace):
    """A free-floating (or fixed-base) robot: a Pinocchio model plus its structure.

    Build robots with :func:`~ffct.robot.load_robot`, :func:`ffct.catalog.load` or
    :meth:`Robot.from_model`; do not mutate ``robot.model`` (derive new robots with
    :meth:`with_payload` and :meth:`with_scaled_masses` instead).

    The model is validated when the robot is built
    (:func:`ffct.robot.validation.validate_model`: root joint, planar joints, mimic
    joints, mass properties, joints that move no mass).

    Attributes:
        model: The Pinocchio model (payloads included). Gravity is zero unless the
            robot was built with ``gravity=True``.
        base: "free-flyer", "planar" or "fixed".
        name: Robot name.
        arms: The arms, in the order of their columns in v.
        payloads: The attached payloads.
        source: Where the robot came from (a URDF path or a catalog description).
        notes: What the loader decided for the user (endpoints, locked joints).
        locked: The joints locked when the model was built, ``{name: value}``
            (radians or metres).
        srdf: The robot's SRDF file (postures, end effectors), or ``None``.
        recipe: How to build this robot again
            (:class:`~ffct.robot.recipe.RobotRecipe`), set by the loaders
            (:func:`~ffct.robot.load_robot`, :func:`ffct.catalog.load`) and carried
            over by :meth:`with_payload` and :meth:`with_scaled_masses`; ``None`` for
            a robot built directly from a model.
    """

    def __init__(
        self,
        model: pin.Model,
        base: str,
        *,
        name: str | None = None,
        endpoints: Mapping[str, str] | Sequence[str] | None = None,
        payloads: Sequence[Payload] = (),
        source: str = "",
        gravity: bool = False,
        notes: Sequence[str] = (),
        locked: Mapping[str, float] | None = None,
        srdf: str | None = None,
    ) -> None:
        """Wrap a Pinocchio model whose root joint matches ``base``.

        Args:
            model: A Pinocchio model; it is copied, never modified.
            base: "free-flyer", "planar" or "fixed".
            name: Robot name; defaults to ``model.name``.
            endpoints: Endpoint frames, as ``{arm_name: frame_name}`` or a list of
                frame names (arm names then come from the joint names). ``None``
                discovers one arm per joint chain leaving the body, ending at the
                chain's last link.
            payloads: Payloads to attach.
            source: Description of where the model came from.
            gravity: Keep the model's gravity; by default it is set to zero.
            notes: What the loader decided (endpoints chosen, joints locked), one line
                each, for the user.
            locked: The joints locked when the model was built, ``{name: value}``.
            srdf: The SRDF file the robot was described with, if any.

        Raises:
            BaseKindError: Unknown base kind, or the model's root joint does not match.
            PlanarModelError: A planar base with joints acting out of the plane.
            EndpointError, FrameNotFoundError: Bad endpoint specification.
            InvalidMassError: A negative mass, an invalid inertia, or a non-positive
                body mass or inertia.
            MasslessJointError: Moving joints that move no mass.
            MimicJointError: The model has mimic joints.
        """
        bare = model.copy()
        if not gravity:
            bare.gravity = pin.Motion.Zero()
        self._bare_model = bare
        self.base: str = base
        self.name: str = name or model.name or "robot"
        self.source = source
        self.gravity = gravity
        self.notes: tuple[str, ...] = tuple(notes)
        self.locked: dict[str, float] = dict(locked or {})
        self.srdf: str | None = srdf
        self.recipe: RobotRecipe | None = None
        validate_model(bare, base, self.name)
        self._endpoint_spec = endpoints
        self.arms: tuple[Arm, ...] = find_arms(bare, base, endpoints, self.name)
        self.model: pin.Model = attach_payloads(bare, tuple(payloads))
        self.payloads: tuple[Payload, ...] = tuple(payloads)
        self._data = self.model.createData()

    # ------------------------------------------------------------------ building
    @classmethod
    def from_model(cls, model: pin.Model, base: str, **kwargs: object) -> Robot:
        """Build a robot from an existing Pinocchio model (see :meth:`__init__`)."""
        return cls(model, base, **kwargs)  # type: ignore[arg-type]

    def _derive(self, bare: pin.Model, payloads: Sequence[Payload], op: str,
                **step: object) -> Robot:
        robot = Robot(bare, self.base, name=self.name, endpoints=self._endpoint_spec
                      if self._endpoint_spec is not None else {a.name: a.endpoint
                                                                for a in self.arms},
                      payloads=payloads, source=self.source, gravity=self.gravity,
                      notes=self.notes, locked=self.locked, srdf=self.srdf)
        if self.recipe is not None:
            robot.recipe = self.recipe.with_step(op, **step)
        return robot

    def with_payload(
        self,
        frame: str,
        mass: float,
        com: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
        inertia: Sequence[Sequence[float]] | np.ndarray | None = None,
        name: str = "payload",
    ) -> Robot:
        """A new robot with a rigid payload attached to ``frame``.

        Args:
            frame: Attachment frame (an endpoint, usually).
            mass: Payload mass [kg], positive.
            com: Payload centre of mass in the attachment frame [m].
            inertia: Rotational inertia about the payload's centre of mass, in the
                attachment frame's axes [kg m^2]; default a point mass.
            name: Payload name; a frame with that name is added at its centre of mass.

        Raises:
            FrameNotFoundError: ``frame`` does not exist.
            InvalidMassError: Non-positive mass, or an inertia that is not symmetric
                positive semi-definite.
        """
        self.frame_id(frame)
        if any(p.name == name for p in self.payloads):
            raise InvalidMassError(f"robot already has a payload named '{name}'")
        com_arr = np.asarray(com, dtype=float).reshape(3)
        inertia_arr = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, float)
        payload = Payload(name, frame, float(mass), com_arr, inertia_arr)
        return self._derive(self._bare_model, (*self.payloads, payload), "payload",
                            frame=frame, mass=payload.mass, com=payload.com,
                            inertia=payload.inertia, name=name)

    def with_scaled_masses(self, body: float = 1.0, arms: float = 1.0,
                           payload: float = 1.0) -> Robot:
        """A new robot with body, arm and payload masses scaled.

        Mass and rotational inertia of each scaled link are multiplied by the same
        factor, keeping its centre of mass (the paper's "base mass (and inertia)").

        Args:
            body: Factor for the body (the root joint's inertia).
            arms: Factor for every other link.
            payload: Factor for every attached payload.

        Raises:
            InvalidMassError: A factor that is not positive and finite, or a body
                factor on a fixed-base robot.
        """
        for label, k in (("body", body), ("arms", arms), ("payload", payload)):
            check_factor(label, k)
        if self.base == "fixed" and body != 1.0:
            raise InvalidMassError("a fixed-base robot has no body mass to scale (body=1)")
        bare = scale_link_masses(self._bare_model, self.body_joint_id, body, arms)
        return self._derive(bare, [p.scaled(payload) for p in self.payloads], "scale",
                            body=float(body), arms=float(arms), payload=float(payload))

    # ------------------------------------------------------------------ structure
    @property
    def body_joint_id(self) -> int:
        """Pinocchio index of the body joint (0, the universe, for a fixed base)."""
        return 0 if self.base == "fixed" else 1

    @property
    def body_nq(self) -> int:
        """Number of body coordinates in q (7, 4 or 0)."""
        return BODY_NQ[self.base]

    @property
    def body_nv(self) -> int:
        """Number of body coordinates in v (6, 3 or 0): the unactuated block."""
        return BODY_NV[self.base]

    @property
    def body_q(self) -> slice:
        """Slice of the body coordinates in q."""
        return slice(0, self.body_nq)

    @property
    def body_v(self) -> slice:
        """Slice of the body coordinates in v (the body columns)."""
        return slice(0, self.body_nv)

    @property
    def joint_v(self) -> slice:
        """Slice of all actuated joint coordinates in v (the arm columns)."""
        return slice(self.body_nv, self.nv)

    @property
    def n_joints(self) -> int:
        """Number of actuated joint velocity coordinates (nv minus the body's)."""
        return self.nv - self.body_nv

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the actuated joints, in v order."""
        m = self.model
        return tuple(m.names[j] for j in range(self.body_joint_id + 1, m.njoints))

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Names of all frames of the model."""
        return tuple(f.name for f in self.model.frames)

    @property
    def endpoints(self) -> dict[str, str]:
        """Endpoint frame of each arm, ``{arm_name: frame_name}``."""
        return {a.name: a.endpoint for a in self.arms}

    @property
    def shared_joints(self) -> dict[str, dict[str, tuple[str, ...]]]:
        """Joints that arms share (a torso carrying two arms): ``{arm: {other: joints}}``."""
        return shared_joints(self.arms)

    def arm(self, name: str) -> Arm:
        """The arm called ``name``.

        Raises:
            ArmNotFoundError: No such arm.
        """
        for a in self.arms:
            if a.name == name:
                return a
        raise ArmNotFoundError(name, [a.name for a in self.arms], self.name)

    def frame_id(self, name: str) -> int:
        """Pinocchio index of the frame called ``name``.

        Raises:
            FrameNotFoundError: No such frame (the message lists the frames).
        """
        return frame_index(self.model, name)

    def joint_id(self, name: str) -> int:
        """Pinocchio index of the joint called ``name``.

        Raises:
            JointNotFoundError: No such joint (the message lists the joints).
        """
        if not isinstance(name, str) or not self.model.existJointName(name):
            raise JointNotFoundError(str(name), self.model.names[1:], self.name)
        return int(self.model.getJointId(name))

    # ------------------------------------------------------------------ mass properties
    @property
    def total_mass(self) -> float:
        """Total mass of the robot and its payloads [kg]."""
        return float(sum(self.model.inertias[j].mass for j in range(1, self.model.njoints)))

    @property
    def body_mass(self) -> float:
        """Mass of the body (root link and everything rigidly attached) [kg]."""
        if self.base == "fixed":
            return 0.0
        return float(self.model.inertias[1].mass)

    @property
    def body_inertia(self) -> np.ndarray:
        """Body rotational inertia about its centre of mass, body axes [kg m^2]."""
        if self.base == "fixed":
            return np.zeros((3, 3))
        return self.model.inertias[1].inertia.copy()

    @property
    def body_com(self) -> np.ndarray:
        """Body centre of mass in the body frame [m]."""
        if self.base == "fixed":
            return np.zeros(3)
        return self.model.inertias[1].lever.copy()

    def link_masses(self) -> dict[str, float]:
        """Mass of the inertia carried by each joint [kg], keyed by joint name."""
        m = self.model
        return {m.names[j]: float(m.inertias[j].mass) for j in range(1, m.njoints)}

    # ------------------------------------------------------------------ configurations
    def neutral(self) -> np.ndarray:
        """The neutral configuration (body at the origin, every joint at zero)."""
        return pin.neutral(self.model)

    def q_from_angles(
        self,
        angles: Mapping[str, float],
        degrees: bool = False,
        body: pin.SE3 | Sequence[float] | np.ndarray | None = None,
        q0: np.ndarray | None = None,
    ) -> np.ndarray:
        """Build a configuration from named joint angles.

        Args:
            angles: ``{joint_name: angle}``; joints not named keep their value in
                ``q0`` (default: the neutral configuration).
            degrees: Angles (and a planar body's theta) are in degrees.
            body: Body pose: for a planar base ``(x, y, theta)``; for a free-flyer a
                ``pin.SE3`` (world from body) or a 7-vector ``(x, y, z, qx, qy, qz,
                qw)``. Default: keep ``q0``'s.
            q0: Configuration to start from.

        Returns:
            The configuration vector, shape (nq,).

        Raises:
            JointNotFoundError: An unknown joint name.
            ConfigurationError: A joint that is not a 1-DoF rotation or translation,
                or a malformed body pose.
        """
        q = self.neutral() if q0 is None else self.check_q(q0, "q0").copy()
        scale = math.pi / 180.0 if degrees else 1.0
        m = self.model
        for name, value in angles.items():
            j = self.joint_id(name)
            if j == self.body_joint_id:
                raise ConfigurationError(name, "is the body joint; set the body pose "
                                         "with body=...")
            value = float(value)
            if not math.isfinite(value):
                raise ConfigurationError(name, f"angle must be finite, got {value}")
            idx, nqj, nvj = m.idx_qs[j], m.nqs[j], m.nvs[j]
            shortname = m.joints[j].shortname()
            if nqj == 1 and nvj == 1:
                is_prismatic = "Prismatic" in shortname or shortname.startswith("JointModelP")
                q[idx] = value if is_prismatic else value * scale
            elif nqj == 2 and nvj == 1:  # unbounded (continuous) revolute: cos, sin
                q[idx], q[idx + 1] = math.cos(value * scale), math.sin(value * scale)
            else:
                raise ConfigurationError(name, f"joint of type {shortname} has no single angle")
        if body is not None:
            q[self.body_q] = self._body_q(body, scale)
        return q

    def _body_q(self, body: pin.SE3 | Sequence[float] | np.ndarray, scale: float) -> np.ndarray:
        if self.base == "fixed":
            raise ConfigurationError("body", "a fixed-base robot has no body pose")
        if self.base == "planar":
            arr = np.asarray(body, dtype=float).reshape(-1)
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise ConfigurationError("body", "a planar body pose is (x, y, theta)")
            th = arr[2] * scale
            return np.array([arr[0], arr[1], math.cos(th), math.sin(th)])
        if isinstance(body, pin.SE3):
            return pin.SE3ToXYZQUAT(body)
        arr = np.asarray(body, dtype=float).reshape(-1)
        if arr.shape != (7,) or not np.all(np.isfinite(arr)):
            raise ConfigurationError("body", "a free-flyer body pose is a pin.SE3 or "
                                     "(x, y, z, qx, qy, qz, qw)")
        norm = float(np.linalg.norm(arr[3:]))
        if norm < 1e-9:
            raise ConfigurationError("body", "the body quaternion (qx, qy, qz, qw) is zero")
        arr[3:] /= norm
        return arr

    # ------------------------------------------------------------------ kinematics
    def _fk(self, q: object) -> np.ndarray:
        q = self.check_q(q)
        pin.framesForwardKinematics(self.model, self._data, q)
        return q

    def body_pose(self, q: object) -> pin.SE3:
        """Body placement in the inertial frame (world from body)."""
        self._fk(q)
        return self._data.oMi[self.body_joint_id].copy()

    def frame_placement(self, q: object, frame: str) -> pin.SE3:
        """Placement of ``frame`` in the inertial frame (world from frame)."""
        fid = self.frame_id(frame)
        self._fk(q)
        return self._data.oMf[fid].copy()

    def endpoint_positions(self, q: object) -> dict[str, np.ndarray]:
        """Inertial position of each arm's endpoint [m], ``{arm_name: (3,)}``."""
        self._fk(q)
        return {a.name: self._data.oMf[a.endpoint_id].translation.copy() for a in self.arms}

    def com(self, q: object) -> np.ndarray:
        """System centre of mass in the inertial frame [m]."""
        q = self.check_q(q)
        return pin.centerOfMass(self.model, self._data, q).copy()

    def momentum(self, q: object, v: object) -> np.ndarray:
        """System momentum about the centre of mass, world axes: (linear, angular).

        Units: [kg m/s] and [kg m^2/s]; shape (6,).
        """
        q = self.check_q(q)
        v = self.check_v(v)
        pin.computeCentroidalMomentum(self.model, self._data, q, v)
        return self._data.hg.vector.copy()

    # ------------------------------------------------------------------ display
    def display(self, q: object = None, viewer: object = None) -> object:
        """Show the robot at ``q`` in a live meshcat window in the browser (extra ``viz``).

        A shortcut to :func:`ffct.viz.live.display` (the one place a robot reaches up
        to the pictures): ``q`` defaults to the catalog's ready configuration; returns
        the :class:`~ffct.viz.live.LiveViewer` (``viewer.show(q)`` shows another
        configuration, ``robot.display(q, viewer)`` too). Without a display the
        picture is written to a temporary HTML file, and one line says where.

        Raises:
            ConfigurationError: A bad ``q``.
            FfctError: meshcat is missing.
        """
        from ffct.viz.live import display

        return display(self, q, viewer)  # type: ignore[arg-type]

    def summary(self) -> str:
        """A readable multi-line description (used by ``ffct info``).

        Each arm's columns are listed as slices of v; arms that share joints (a
        torso under two arms) list their true, non-contiguous columns and the
        shared joints.
        """
        lines = [f"robot      {self.name}"]
        if self.source:
            lines.append(f"source     {self.source}")
        lines += [
            f"base       {self.base} (body joint: "
            f"{self.model.names[self.body_joint_id] if self.base != 'fixed' else 'none'})",
            f"nq / nv    {self.nq} / {self.nv}  (body {self.body_nq} / {self.body_nv}, "
            f"joints {self.n_joints})",
            f"total mass {self.total_mass:.4f} kg",
        ]
        if self.base != "fixed":
            inertia = self.body_inertia
            diag = ", ".join(f"{x:.4g}" for x in np.diag(inertia))
            lines.append(f"body       mass {self.body_mass:.4f} kg, inertia diag ({diag}) kg m^2"
                         f" about its COM, COM at {np.round(self.body_com, 4).tolist()} m")
        lines.append(f"arms       {len(self.arms)}")
        shared = self.shared_joints
        for a in self.arms:
            arm_mass = sum(self.model.inertias[j].mass for j in a.joint_ids)
            lines.append(f"  {a.name}: {a.dof} DoF, {arm_mass:.4f} kg, endpoint '{a.endpoint}', "
                         f"{index_ranges(a.v_indices)}")
            lines.append(f"    joints: {', '.join(a.joint_names)}")
            for other, joints in shared.get(a.name, {}).items():
                lines.append(f"    shared with {other} (mass counted in both): "
                             f"{', '.join(joints)}")
        in_arms = {j for a in self.arms for j in a.joint_names}
        others = [n for n in self.joint_names if n not in in_arms]
        if others:
            lines.append(f"other joints: {', '.join(others)}")
        if self.locked:
            locked = ", ".join(f"{k}={v:g}" for k, v in self.locked.items())
            lines.append(f"locked     {locked} (rad, m if prismatic)")
        for p in self.payloads:
            lines.append(f"payload    '{p.name}' {p.mass:.4g} kg on frame '{p.frame}'")
        if self.srdf:
            lines.append(f"srdf       {self.srdf}")
        lines += [f"note       {n}" for n in self.notes]
        return "\n".join(lines)

    def __repr__(self) -> str:
        arms = ", ".join(f"{a.name}:{a.dof}" for a in self.arms)
        return (f"Robot({self.name!r}, base={self.base!r}, nv={self.nv}, arms=[{arms}], "
                f"mass={self.total_mass:.4g} kg)")
