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
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin

from ffct.errors import (
    ArmNotFoundError,
    BaseKindError,
    ConfigurationError,
    EndpointError,
    FrameNotFoundError,
    InvalidMassError,
    JointNotFoundError,
    PlanarModelError,
    RobotFileError,
)

BaseKind = Literal["free-flyer", "planar", "fixed"]
BASE_KINDS: tuple[str, ...] = ("free-flyer", "planar", "fixed")

#: Number of body velocity coordinates (the unactuated block of v) per base kind.
BODY_NV = {"free-flyer": 6, "planar": 3, "fixed": 0}
#: Number of body configuration coordinates per base kind.
BODY_NQ = {"free-flyer": 7, "planar": 4, "fixed": 0}
_ROOT_JOINT_TYPE = {"free-flyer": "JointModelFreeFlyer", "planar": "JointModelPlanar"}
_FLOATING_TYPES = {"JointModelFreeFlyer", "JointModelPlanar", "JointModelSpherical",
                   "JointModelSphericalZYX", "JointModelTranslation"}


@dataclass(frozen=True)
class Arm:
    """A joint chain leaving the robot body, ending at an endpoint frame.

    Attributes:
        name: Arm name ("left", "right", "arm", ...).
        joint_names: Joint names from the body outwards.
        joint_ids: Pinocchio joint indices, same order.
        q_indices: Indices of the arm's coordinates in q.
        v_indices: Indices of the arm's coordinates in v (the arm's columns).
        endpoint: Name of the endpoint frame.
        endpoint_id: Pinocchio frame index of the endpoint.
    """

    name: str
    joint_names: tuple[str, ...]
    joint_ids: tuple[int, ...]
    q_indices: tuple[int, ...]
    v_indices: tuple[int, ...]
    endpoint: str
    endpoint_id: int

    @property
    def dof(self) -> int:
        """Number of velocity coordinates of the arm."""
        return len(self.v_indices)


@dataclass(frozen=True)
class Payload:
    """A rigid payload attached to a frame.

    Attributes:
        name: Payload name; a frame of that name marks its centre of mass.
        frame: Frame the payload is attached to.
        mass: Mass [kg].
        com: Centre of mass in the attachment frame [m], shape (3,).
        inertia: Rotational inertia about the centre of mass, attachment-frame axes
            [kg m^2], shape (3, 3).
    """

    name: str
    frame: str
    mass: float
    com: np.ndarray = field(repr=False)
    inertia: np.ndarray = field(repr=False)

    def scaled(self, factor: float) -> Payload:
        """The same payload with mass and inertia multiplied by ``factor``."""
        return Payload(self.name, self.frame, self.mass * factor, self.com,
                       self.inertia * factor)


def _check_inertia_matrix(what: str, mass: float, inertia: np.ndarray,
                          strict: bool = True) -> None:
    if not (np.isfinite(mass) and mass > 0.0):
        raise InvalidMassError(f"{what}: mass must be positive and finite, got {mass!r} kg")
    inertia = np.asarray(inertia, dtype=float)
    if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
        raise InvalidMassError(f"{what}: inertia must be a finite 3x3 matrix")
    if not np.allclose(inertia, inertia.T, atol=1e-12 * max(1.0, np.abs(inertia).max())):
        raise InvalidMassError(f"{what}: inertia matrix is not symmetric")
    eig = np.linalg.eigvalsh(inertia)
    tol = 1e-12 * max(1.0, float(np.abs(eig).max()))
    if (strict and eig.min() <= 0.0) or eig.min() < -tol:
        kind = "positive definite" if strict else "positive semi-definite"
        raise InvalidMassError(
            f"{what}: inertia must be {kind}; its principal moments are "
            f"{', '.join(f'{e:.4g}' for e in eig)} kg m^2")


def _scaled_inertia(inertia: pin.Inertia, factor: float) -> pin.Inertia:
    """Scale mass and rotational inertia together, keeping the centre of mass."""
    return pin.Inertia(inertia.mass * factor, inertia.lever.copy(), inertia.inertia * factor)


def _arm_name(joint_names: Sequence[str]) -> str:
    tokens = [n.split("_") for n in joint_names]
    common: list[str] = []
    for parts in zip(*tokens, strict=False):
        if all(p == parts[0] for p in parts):
            common.append(parts[0])
        else:
            break
    if len(joint_names) == 1:  # a single joint: its name minus the last token
        common = tokens[0][:-1]
    return "_".join(common)


class Robot:
    """A free-floating (or fixed-base) robot: a Pinocchio model plus its structure.

    Build robots with :func:`load_robot`, :func:`ffct.catalog.load` or
    :meth:`Robot.from_model`; do not mutate ``robot.model`` (derive new robots with
    :meth:`with_payload` and :meth:`with_scaled_masses` instead).

    Attributes:
        model: The Pinocchio model (payloads included). Gravity is zero unless the
            robot was built with ``gravity=True``.
        base: "free-flyer", "planar" or "fixed".
        name: Robot name.
        arms: The arms, in the order of their columns in v.
        payloads: The attached payloads.
        source: Where the robot came from (a URDF path or a catalog description).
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

        Raises:
            BaseKindError: Unknown base kind, or the model's root joint does not match.
            PlanarModelError: A planar base with joints acting out of the plane.
            EndpointError, FrameNotFoundError: Bad endpoint specification.
            InvalidMassError: A non-positive body mass or inertia.
        """
        if base not in BASE_KINDS:
            raise BaseKindError(base, BASE_KINDS)
        bare = model.copy()
        if not gravity:
            bare.gravity = pin.Motion.Zero()
        self._bare_model = bare
        self.base: str = base
        self.name: str = name or model.name or "robot"
        self.source = source
        self.gravity = gravity
        self._check_root()
        if base == "planar":
            self._check_planar()
        self._check_body_mass()
        self.payloads: tuple[Payload, ...] = ()
        self.model: pin.Model = bare
        self._endpoint_spec = endpoints
        self.arms: tuple[Arm, ...] = self._find_arms(endpoints)
        self.model = self._assemble(tuple(payloads))
        self.payloads = tuple(payloads)
        self._data = self.model.createData()

    # ------------------------------------------------------------------ building
    @classmethod
    def from_model(cls, model: pin.Model, base: str, **kwargs: object) -> Robot:
        """Build a robot from an existing Pinocchio model (see :meth:`__init__`)."""
        return cls(model, base, **kwargs)  # type: ignore[arg-type]

    def _check_root(self) -> None:
        m = self._bare_model
        root_type = m.joints[1].shortname() if m.njoints > 1 else ""
        if self.base == "fixed":
            if root_type in _FLOATING_TYPES and m.parents[1] == 0:
                raise BaseKindError(
                    self.base, BASE_KINDS,
                    f"base='fixed' but the model's root joint '{m.names[1]}' is a "
                    f"{root_type}")
            return
        expected = _ROOT_JOINT_TYPE[self.base]
        if root_type != expected:
            raise BaseKindError(
                self.base, BASE_KINDS,
                f"base={self.base!r} needs a {expected} root joint, but the model's first "
                f"joint is {root_type or 'missing'}")

    def _check_planar(self) -> None:
        m = self._bare_model
        data = m.createData()
        pin.computeJointJacobians(m, data, pin.neutral(m))
        out_of_plane = []
        for j in range(2, m.njoints):
            cols = slice(m.idx_vs[j], m.idx_vs[j] + m.nvs[j])
            if np.abs(data.J[2:5, cols]).max(initial=0.0) > 1e-9:
                out_of_plane.append(m.names[j])
        if out_of_plane:
            raise PlanarModelError(out_of_plane)

    def _check_body_mass(self) -> None:
        m = self._bare_model
        for j in range(1, m.njoints):
            if not m.inertias[j].mass >= 0.0:
                raise InvalidMassError(f"robot '{self.name}': the link carried by joint "
                                       f"'{m.names[j]}' has a negative mass "
                                       f"{m.inertias[j].mass:.4g} kg")
        if self.base == "fixed":
            return
        body = self._bare_model.inertias[1]
        if self.base == "planar":
            if not (body.mass > 0 and body.inertia[2, 2] > 0):
                raise InvalidMassError(
                    f"robot '{self.name}': a planar body needs a positive mass and z "
                    f"inertia, got {body.mass:.4g} kg and {body.inertia[2, 2]:.4g} kg m^2")
        else:
            _check_inertia_matrix(f"robot '{self.name}' body", body.mass, body.inertia)

    def _find_arms(self, endpoints: Mapping[str, str] | Sequence[str] | None) -> tuple[Arm, ...]:
        m = self._bare_model
        body = self.body_joint_id
        if endpoints is None:
            arms = [self._discover_arm(c) for c in range(1, m.njoints)
                    if m.parents[c] == body and c != body]
        else:
            if isinstance(endpoints, str):
                endpoints = [endpoints]
            items = (list(endpoints.items()) if isinstance(endpoints, Mapping)
                     else [(None, f) for f in endpoints])
            arms = [self._arm_to_frame(arm_name, frame) for arm_name, frame in items]
        if not arms:
            raise EndpointError(f"robot '{self.name}' has no joints outside its body: no arms")
        names = [a.name for a in arms]
        for i, a in enumerate(arms):  # unnamed or clashing names get arm0, arm1, ...
            if not a.name or names.count(a.name) > 1:
                arms[i] = replace(a, name=f"arm{i}")
        arms.sort(key=lambda a: a.v_indices[0])
        return tuple(arms)

    def _chain_arm(self, name: str | None, joint_ids: Sequence[int], frame_id: int) -> Arm:
        m = self._bare_model
        jn = tuple(m.names[j] for j in joint_ids)
        q_idx: list[int] = []
        v_idx: list[int] = []
        for j in joint_ids:
            q_idx += range(m.idx_qs[j], m.idx_qs[j] + m.nqs[j])
            v_idx += range(m.idx_vs[j], m.idx_vs[j] + m.nvs[j])
        return Arm(name if name is not None else _arm_name(jn), jn, tuple(joint_ids),
                   tuple(q_idx), tuple(v_idx), m.frames[frame_id].name, frame_id)

    def _discover_arm(self, first_joint: int) -> Arm:
        m = self._bare_model
        subtree = sorted(int(j) for j in m.subtrees[first_joint])
        leaves = [j for j in subtree if not any(m.parents[k] == j for k in subtree)]
        if len(leaves) != 1:
            raise EndpointError(
                f"the joint chain starting at '{m.names[first_joint]}' branches into "
                f"{', '.join(m.names[j] for j in leaves)}; name the endpoint frames with "
                "endpoints={'arm_name': 'frame_name', ...}, or lock the branch joints "
                "(grippers) with locked_joints=[...]")
        leaf = leaves[0]
        links = [i for i, f in enumerate(m.frames)
                 if f.parentJoint == leaf and f.type == pin.FrameType.BODY]
        if not links:
            raise EndpointError(f"no link frame is attached to joint '{m.names[leaf]}'")
        chain = [j for j in m.supports[leaf] if j in subtree]
        return self._chain_arm(None, chain, links[-1])

    def _arm_to_frame(self, arm_name: str | None, frame: str) -> Arm:
        m = self._bare_model
        fid = self._frame_id_in(m, frame)
        joint = m.frames[fid].parentJoint
        body = self.body_joint_id
        chain = [int(j) for j in m.supports[joint] if j != 0 and j != body]
        if self.base != "fixed":
            chain = [j for j in chain if body in m.supports[j]]
        if not chain:
            raise EndpointError(
                f"endpoint frame '{frame}' is attached to the robot body, not to an arm")
        return self._chain_arm(arm_name, chain, fid)

    def _assemble(self, payloads: tuple[Payload, ...]) -> pin.Model:
        """The bare model plus payload inertias and payload frames."""
        model = self._bare_model.copy()
        for p in payloads:
            fid = self._frame_id_in(model, p.frame)
            if model.existFrame(p.name):
                raise InvalidMassError(
                    f"payload name '{p.name}' clashes with an existing frame; choose "
                    "another name")
            _check_inertia_matrix(f"payload '{p.name}'", p.mass, p.inertia, strict=False)
            frame = model.frames[fid]
            local = pin.Inertia(p.mass, np.asarray(p.com, float), np.asarray(p.inertia, float))
            joint = frame.parentJoint
            model.inertias[joint] = model.inertias[joint] + frame.placement.act(local)
            com_placement = frame.placement * pin.SE3(np.eye(3), np.asarray(p.com, float))
            model.addFrame(pin.Frame(p.name, joint, com_placement, pin.FrameType.OP_FRAME))
        return model

    def _derive(self, bare: pin.Model, payloads: Sequence[Payload]) -> Robot:
        return Robot(bare, self.base, name=self.name, endpoints=self._endpoint_spec
                     if self._endpoint_spec is not None else {a.name: a.endpoint
                                                               for a in self.arms},
                     payloads=payloads, source=self.source, gravity=self.gravity)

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
        return self._derive(self._bare_model, (*self.payloads, payload))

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
            if not (isinstance(k, (int, float)) and math.isfinite(k) and k > 0):
                raise InvalidMassError(f"mass factor {label}={k!r} must be positive and finite")
        if self.base == "fixed" and body != 1.0:
            raise InvalidMassError("a fixed-base robot has no body mass to scale (body=1)")
        bare = self._bare_model.copy()
        for j in range(1, bare.njoints):
            k = body if j == self.body_joint_id else arms
            if k != 1.0:
                bare.inertias[j] = _scaled_inertia(bare.inertias[j], k)
        payloads = [p.scaled(payload) for p in self.payloads]
        return self._derive(bare, payloads)

    # ------------------------------------------------------------------ structure
    @property
    def nq(self) -> int:
        """Size of the configuration vector q."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of the velocity vector v (the number of generalized speeds n)."""
        return self.model.nv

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

    def arm(self, name: str) -> Arm:
        """The arm called ``name``.

        Raises:
            ArmNotFoundError: No such arm.
        """
        for a in self.arms:
            if a.name == name:
                return a
        raise ArmNotFoundError(name, [a.name for a in self.arms], self.name)

    @staticmethod
    def _frame_id_in(model: pin.Model, name: str) -> int:
        if not isinstance(name, str) or not model.existFrame(name):
            raise FrameNotFoundError(str(name), [f.name for f in model.frames], model.name)
        return int(model.getFrameId(name))

    def frame_id(self, name: str) -> int:
        """Pinocchio index of the frame called ``name``.

        Raises:
            FrameNotFoundError: No such frame (the message lists the frames).
        """
        return self._frame_id_in(self.model, name)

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

    def check_q(self, q: object, what: str = "q") -> np.ndarray:
        """Return ``q`` as a float array after checking its size, finiteness and norms.

        Raises:
            ConfigurationError: Wrong size, NaN or infinite entries, or a body
                orientation that is not normalized (quaternion, or cos/sin pair).
        """
        arr = _as_vector(q, self.nq, what)
        if self.base != "fixed":
            rot = arr[3:7] if self.base == "free-flyer" else arr[2:4]
            norm = float(np.linalg.norm(rot))
            if abs(norm - 1.0) > 1e-6:
                part = "quaternion q[3:7]" if self.base == "free-flyer" else "(cos, sin) q[2:4]"
                raise ConfigurationError(
                    what, f"the body orientation {part} must have unit norm, got {norm:.6g}")
        return arr

    def check_v(self, v: object, what: str = "v") -> np.ndarray:
        """Return ``v`` as a float array after checking its size and finiteness."""
        return _as_vector(v, self.nv, what)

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
        arr[3:] /= np.linalg.norm(arr[3:])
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
    def summary(self) -> str:
        """A readable multi-line description (used by ``ffct info``)."""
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
        for a in self.arms:
            arm_mass = sum(self.model.inertias[j].mass for j in a.joint_ids)
            lines.append(f"  {a.name}: {a.dof} DoF, {arm_mass:.4f} kg, endpoint '{a.endpoint}', "
                         f"v[{a.v_indices[0]}:{a.v_indices[-1] + 1}]")
            lines.append(f"    joints: {', '.join(a.joint_names)}")
        in_arms = {j for a in self.arms for j in a.joint_names}
        others = [n for n in self.joint_names if n not in in_arms]
        if others:
            lines.append(f"other joints: {', '.join(others)}")
        for p in self.payloads:
            lines.append(f"payload    '{p.name}' {p.mass:.4g} kg on frame '{p.frame}'")
        return "\n".join(lines)

    def __repr__(self) -> str:
        arms = ", ".join(f"{a.name}:{a.dof}" for a in self.arms)
        return (f"Robot({self.name!r}, base={self.base!r}, nv={self.nv}, arms=[{arms}], "
                f"mass={self.total_mass:.4g} kg)")


def _as_vector(x: object, size: int, what: str) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(what, f"not a numeric vector ({exc})") from None
    if arr.ndim != 1 or arr.shape[0] != size:
        raise ConfigurationError(what, f"expected shape ({size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.isfinite(arr)).tolist()
        raise ConfigurationError(what, f"entries {bad} are NaN or infinite")
    return arr


def _read_urdf(path: str | os.PathLike[str], base: str) -> pin.Model:
    p = Path(path)
    if not p.is_file():
        raise RobotFileError(str(path), "file not found" if not p.exists() else "not a file")
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as exc:
        raise RobotFileError(str(path), f"not well-formed XML ({exc})") from None
    if root.tag != "robot":
        raise RobotFileError(str(path), f"root element is <{root.tag}>, expected <robot>")
    if not root.findall("link"):
        raise RobotFileError(str(path), "the URDF has no <link>")
    try:
        if base == "free-flyer":
            return pin.buildModelFromUrdf(str(p), pin.JointModelFreeFlyer())
        if base == "planar":
            return pin.buildModelFromUrdf(str(p), pin.JointModelPlanar())
        return pin.buildModelFromUrdf(str(p))
    except (ValueError, RuntimeError) as exc:
        raise RobotFileError(str(path), f"Pinocchio rejected it ({exc})") from None


def lock_joints(model: pin.Model, locked: Iterable[str] | Mapping[str, float],
                degrees: bool = False) -> pin.Model:
    """A reduced copy of ``model`` with the named joints locked.

    Args:
        model: The full model.
        locked: Joint names (locked at zero), or ``{name: angle}``.
        degrees: The angles of a mapping are in degrees.

    Raises:
        JointNotFoundError: A name that is not a joint of the model.
        ConfigurationError: An attempt to lock the floating root joint.
    """
    values = dict(locked) if isinstance(locked, Mapping) else dict.fromkeys(locked, 0.0)
    if not values:
        return model.copy()
    q_ref = pin.neutral(model)
    ids = []
    scale = math.pi / 180.0 if degrees else 1.0
    for name, angle in values.items():
        if not model.existJointName(name):
            raise JointNotFoundError(name, model.names[1:], model.name)
        j = int(model.getJointId(name))
        if model.joints[j].shortname() in _FLOATING_TYPES and model.parents[j] == 0:
            raise ConfigurationError(name, "the root (body) joint cannot be locked")
        idx, nqj = model.idx_qs[j], model.nqs[j]
        if nqj == 1:
            q_ref[idx] = float(angle) * scale
        elif nqj == 2:
            q_ref[idx:idx + 2] = math.cos(angle * scale), math.sin(angle * scale)
        ids.append(j)
    return pin.buildReducedModel(model, sorted(ids), q_ref)


def load_robot(
    urdf: str | os.PathLike[str],
    base: str = "free-flyer",
    *,
    endpoints: Mapping[str, str] | Sequence[str] | None = None,
    locked_joints: Iterable[str] | Mapping[str, float] = (),
    gravity: bool = False,
    name: str | None = None,
) -> Robot:
    """Load a robot from a URDF file.

    Args:
        urdf: Path to the URDF file.
        base: "free-flyer" (a 6-DoF root joint is added), "planar" (x, y, theta) or
            "fixed" (the root link is fixed to the world).
        endpoints: Endpoint frames, ``{arm_name: frame}`` or a list of frames;
            default: one arm per joint chain leaving the body, ending at its last link.
        locked_joints: Joints to lock (grippers, heads): names, or ``{name: angle}``
            in radians.
        gravity: Keep gravity (default zero gravity: free flight).
        name: Robot name; default the URDF's.

    Returns:
        The robot.

    Raises:
        BaseKindError: Unknown base kind.
        RobotFileError: Missing, unreadable or malformed file.
        PlanarModelError, EndpointError, FrameNotFoundError, JointNotFoundError,
        InvalidMassError: See :class:`Robot`.
    """
    if base not in BASE_KINDS:
        raise BaseKindError(base, BASE_KINDS)
    model = _read_urdf(urdf, base)
    model = lock_joints(model, locked_joints)
    return Robot(model, base, name=name, endpoints=endpoints, source=str(urdf),
                 gravity=gravity)
