"""What a robot was built from, to build it again: :class:`RobotRecipe`.

Every robot that :func:`ffct.load_robot`, :func:`ffct.catalog.load` or the ``ffct``
command builds carries its recipe as ``robot.recipe``: a catalog name, or a URDF
path with the file's SHA-256 (and the ``ffct compose`` spec the file was written
from, if any); the base kind; the joints locked, with their values; the endpoints
``{arm: frame}``; gravity; then the payloads and mass scalings applied to it, in
order (:meth:`~ffct.robot.model.Robot.with_payload`,
:meth:`~ffct.robot.model.Robot.with_scaled_masses`). A robot built directly from a
``pin.Model`` has none (``robot.recipe is None``).

The locked joints and the endpoints are the built robot's (read from it, not from
the arguments it was asked for), and :meth:`RobotRecipe.load` passes them
explicitly: whatever a loader chose on its own (gripper locks, default endpoints)
is replayed as it was, and a replay that builds another robot is refused
(:class:`~ffct.errors.RecipeError`). A run records its robot's recipe (metrics.json's
``"robot"``, every log's ``robot_recipe``), so ``ffct animate DIR`` and ``ffct view
DIR`` rebuild the robot without being told, and refuse if the URDF changed
(:class:`~ffct.errors.RobotFileChangedError`).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ffct.errors import RecipeError, RobotFileChangedError

if TYPE_CHECKING:
    from ffct.robot.model import Robot

__all__ = ["COMPOSE_MARK", "KINDS", "RECIPE_FORMAT", "RobotRecipe", "compose_spec_comment",
           "file_sha256", "read_compose_spec"]

#: Where a recipe's robot comes from: a catalog name, or a URDF file.
KINDS = ("catalog", "urdf")

#: Version of :meth:`RobotRecipe.to_dict`'s layout.
RECIPE_FORMAT = 1

#: Derivation steps, by their ``"op"``: ``payload``
#: (:meth:`~ffct.robot.Robot.with_payload`'s arguments) and ``scale``
#: (:meth:`~ffct.robot.Robot.with_scaled_masses`'s factors).
STEP_KEYS = {"payload": ("frame", "mass", "com", "inertia", "name"),
             "scale": ("body", "arms", "payload")}

#: Accepted difference between a recorded and a replayed lock value [rad or m].
LOCK_TOL = 1e-12


#: Marks the spec that ``ffct compose`` wrote a URDF from, in an XML comment of the file.
COMPOSE_MARK = "ffct compose spec:"

_COMPOSE_COMMENT = re.compile(rb"<!--\s*" + re.escape(COMPOSE_MARK.encode()) + rb"\s*(.*?)-->",
                              re.DOTALL)


def file_sha256(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes, as 64 hex digits."""
    return _sha256(Path(path).read_bytes())


def _sha256(data: bytes) -> str:
    import hashlib  # lazy (json too): a catalog robot's recipe needs neither

    return hashlib.sha256(data).hexdigest()


def compose_spec_comment(spec: Mapping[str, object]) -> str:
    """The text of the XML comment that records ``spec`` in a URDF ``ffct compose`` writes.

    ``xml.etree.ElementTree.Comment(compose_spec_comment(spec))``; the spec is JSON
    (a ``--``, which a comment cannot hold, is written with a JSON escape), read back by
    :func:`read_compose_spec` when the file is loaded, into the robot's recipe.
    """
    import json

    text = json.dumps(spec, sort_keys=True, default=str).replace("--", "-\\u002d")
    return f" {COMPOSE_MARK} {text} "


def read_compose_spec(urdf: bytes) -> dict[str, object] | None:
    """The ``ffct compose`` spec a URDF file's bytes record, or ``None`` (none, unreadable)."""
    found = _COMPOSE_COMMENT.search(urdf)
    if found is None:
        return None
    try:
        import json

        spec = json.loads(found.group(1).decode("utf-8"))
    except ValueError:
        return None
    return spec if isinstance(spec, dict) else None


@dataclass(frozen=True)
class RobotRecipe:
    """How to build a robot again.

    Attributes:
        kind: "catalog" (``name`` is a catalog name) or "urdf" (``path``).
        name: The catalog name, or the robot's name (a URDF robot).
        base: "free-flyer", "planar" or "fixed".
        locked_joints: Joints of the source model locked in the robot, ``{joint:
            value}`` [rad, or m for a prismatic joint]; for a catalog robot its own
            locks included.
        endpoints: Endpoint frame of each arm, ``{arm: frame}``, in column order.
        path: The URDF file (absolute), for kind "urdf".
        sha256: The URDF file's SHA-256 when the robot was built, for kind "urdf".
        gravity: Gravity kept (``False``: free flight).
        frames: Endpoint frames the loader added to the URDF's (a link's centre of
            mass), ``{frame: {"joint": parent joint, "placement": 3 x 4 [R | p] in the
            joint's frame [m]}}``.
        srdf: The SRDF file the robot was described with (postures, end effectors).
        compose_spec: The ``ffct compose`` spec the URDF was written from, if any.
        steps: Payloads and mass scalings applied after loading, in order: dicts
            with ``"op"`` "payload" (frame, mass [kg], com [m], inertia [kg m^2],
            name) or "scale" (body, arms, payload factors).
    """

    kind: str
    name: str
    base: str
    locked_joints: Mapping[str, float] = field(default_factory=dict)
    endpoints: Mapping[str, str] = field(default_factory=dict)
    path: str | None = None
    sha256: str | None = None
    gravity: bool = False
    frames: Mapping[str, Mapping[str, object]] = field(default_factory=dict)
    srdf: str | None = None
    compose_spec: Mapping[str, object] | None = None
    steps: tuple[Mapping[str, object], ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise RecipeError(f"robot recipe: unknown kind {self.kind!r}; kinds are: "
                              f"{', '.join(KINDS)}")
        if self.kind == "urdf" and not (self.path and self.sha256):
            raise RecipeError("robot recipe: a 'urdf' recipe needs the file's path and sha256")
        object.__setattr__(self, "locked_joints", dict(self.locked_joints))
        object.__setattr__(self, "endpoints", dict(self.endpoints))
        object.__setattr__(self, "frames", {str(k): _frame(k, v) for k, v in self.frames.items()})
        object.__setattr__(self, "steps", tuple(dict(s) for s in self.steps))

    # ------------------------------------------------------------------ building
    @classmethod
    def of_urdf(cls, path: str | os.PathLike[str], robot: Robot,
                frames: Mapping[str, tuple[str, pin.SE3]] | None = None,
                compose_spec: Mapping[str, object] | None = None) -> RobotRecipe:
        """The recipe of ``robot``, just loaded from the URDF file at ``path``.

        Args:
            path: The URDF file.
            robot: The robot built from it.
            frames: Frames the loader added, ``{frame: (parent joint, placement)}``
                (:attr:`ffct.robot.discovery.LimbPlan.frames`); those the robot's
                endpoints use are recorded.
            compose_spec: The ``ffct compose`` spec of the file; default the one the file
                records (:func:`read_compose_spec`), if any.
        """
        file = Path(path).expanduser().resolve()
        data = file.read_bytes()
        if compose_spec is None:
            compose_spec = read_compose_spec(data)
        used = set(robot.endpoints.values())
        added = {k: {"joint": joint, "placement": placement.homogeneous[:3].tolist()}
                 for k, (joint, placement) in (frames or {}).items() if k in used}
        return cls("urdf", robot.name, robot.base, robot.locked, robot.endpoints,
                   path=str(file), sha256=_sha256(data),
                   gravity=robot.gravity, frames=added, srdf=robot.srdf,
                   compose_spec=compose_spec)

    @classmethod
    def of_catalog(cls, name: str, robot: Robot) -> RobotRecipe:
        """The recipe of ``robot``, just built by :func:`ffct.catalog.load` from ``name``."""
        return cls("catalog", name, robot.base, robot.locked, robot.endpoints,
                   gravity=robot.gravity)

    def rebuilt(self, robot: Robot) -> RobotRecipe:
        """This recipe with ``robot``'s locked joints and endpoints (after relocking)."""
        return replace(self, locked_joints=robot.locked, endpoints=robot.endpoints)

    def with_step(self, op: str, **arguments: object) -> RobotRecipe:
        """This recipe followed by one more derivation step (see :attr:`steps`)."""
        return replace(self, steps=(*self.steps, _step({"op": op, **arguments})))

    def with_source(self, robot: str | os.PathLike[str]) -> RobotRecipe:
        """The same robot (base, locks, endpoints, steps) from another catalog name or file.

        An example-robot-data name stands for its URDF file.

        Raises:
            UnknownRobotError: Neither a catalog name nor an existing file.
        """
        from ffct import catalog, spacecraft
        from ffct.errors import UnknownRobotError

        key = str(robot)
        if key in catalog.CATALOG or spacecraft.parse_family_name(key) is not None:
            return replace(self, kind="catalog", name=key, path=None, sha256=None,
                           frames={}, srdf=None, compose_spec=None)
        file = Path(key).expanduser()
        if not file.is_file() and key in catalog.example_robot_names():
            file = Path(catalog.example_robot_urdf(key))
        if not file.is_file():
            raise UnknownRobotError(key, catalog.CATALOG)
        file = file.resolve()
        return replace(self, kind="urdf", path=str(file), sha256=file_sha256(file),
                       compose_spec=None)

    # ------------------------------------------------------------------ replaying
    def check_file(self) -> None:
        """Check that a "urdf" recipe's file is still the one recorded.

        Raises:
            RobotFileChangedError: The file is gone or its SHA-256 differs.
        """
        if self.kind != "urdf":
            return
        assert self.path is not None and self.sha256 is not None
        if not Path(self.path).is_file():
            raise RobotFileChangedError(self.path, self.sha256, None)
        current = file_sha256(self.path)
        if current != self.sha256:
            raise RobotFileChangedError(self.path, self.sha256, current)

    def load(self) -> Robot:
        """Build the robot again, exactly as recorded.

        Nothing is decided again: a URDF robot is built from the file with exactly the
        recorded joints locked (:func:`~ffct.robot.loading.build_model`, which makes no
        automatic choice), the recorded frames added and the recorded endpoints; a
        catalog robot is built by name, then the recorded locks it lacks are applied.
        Then the steps, in order. The robot built must have the recorded locks and
        endpoints.

        Raises:
            RobotFileChangedError: A URDF file that is gone or changed (SHA-256).
            RecipeError: The replay built a robot with other locks or endpoints, or a
                recorded frame's joint is not in the file.
            FfctError: From loading (an unknown catalog name, a bad file...).
        """
        from ffct import catalog
        from ffct.robot.loading import build_model, relock
        from ffct.robot.model import Robot

        self.check_file()
        if self.kind == "urdf":
            model = build_model(str(self.path), self.base, self.locked_joints)
            for name, frame in self.frames.items():
                joint = str(frame["joint"])
                if not model.existJointName(joint):
                    raise RecipeError(f"robot recipe: frame '{name}' is on joint '{joint}', "
                                      f"which '{self.path}' does not have")
                rows = np.asarray(frame["placement"], dtype=float)
                model.addFrame(pin.Frame(name, model.getJointId(joint),
                                         pin.SE3(rows[:, :3], rows[:, 3]),
                                         pin.FrameType.OP_FRAME))
            robot = Robot(model, self.base, name=self.name, endpoints=self.endpoints or None,
                          source=str(self.path), gravity=self.gravity,
                          locked=self.locked_joints, srdf=self.srdf)
        else:
            robot = catalog.load(self.name)
            extra = {k: v for k, v in self.locked_joints.items() if k not in robot.locked}
            if extra or (self.endpoints and self.endpoints != robot.endpoints):
                robot = relock(robot, extra, self.endpoints or None)
        robot.recipe = replace(self, steps=())
        self._check_replay(robot)
        for step in self.steps:
            robot = _apply(robot, step)
        return robot

    def _check_replay(self, robot: Robot) -> None:
        locks, ends = robot.locked, robot.endpoints
        same_locks = set(locks) == set(self.locked_joints) and all(
            abs(locks[k] - v) <= LOCK_TOL for k, v in self.locked_joints.items())
        if same_locks and (not self.endpoints or ends == dict(self.endpoints)):
            return
        raise RecipeError(
            f"replaying the recipe of robot '{self.name}' built another robot: locked "
            f"{_pairs(locks)} and endpoints {_pairs(ends)}, recorded locked "
            f"{_pairs(self.locked_joints)} and endpoints {_pairs(self.endpoints)}; name the "
            "robot with --robot (and --lock, --endpoint) to override")

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, object]:
        """The recipe as JSON-ready values (metrics.json's ``"robot"``, a log's recipe)."""
        return {"format": RECIPE_FORMAT, "kind": self.kind, "name": self.name,
                "path": self.path, "sha256": self.sha256, "base": self.base,
                "locked_joints": dict(self.locked_joints), "endpoints": dict(self.endpoints),
                "gravity": self.gravity, "frames": {k: dict(v) for k, v in self.frames.items()},
                "srdf": self.srdf,
                "compose_spec": None if self.compose_spec is None else dict(self.compose_spec),
                "steps": [dict(s) for s in self.steps]}

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> RobotRecipe:
        """Read :meth:`to_dict`'s output back.

        Raises:
            RecipeError: Not a recipe: a missing or mistyped entry, an unknown kind or
                format, or a malformed step (the message names it).
        """
        if not isinstance(data, Mapping):
            raise RecipeError(f"robot recipe: expected a mapping, got {type(data).__name__}")
        fmt = data.get("format", RECIPE_FORMAT)
        if fmt != RECIPE_FORMAT:
            raise RecipeError(f"robot recipe: format {fmt!r} is not {RECIPE_FORMAT} (written "
                              "by another version of ffct); name the robot with --robot")
        for key in ("kind", "name", "base"):
            if not isinstance(data.get(key), str):
                raise RecipeError(f"robot recipe: '{key}' must be a string, got "
                                  f"{data.get(key)!r}")
        locked = _mapping(data, "locked_joints", numbers=True)
        endpoints = _mapping(data, "endpoints", numbers=False)
        for key in ("path", "sha256", "srdf"):
            if data.get(key) is not None and not isinstance(data[key], str):
                raise RecipeError(f"robot recipe: '{key}' must be a string, got {data[key]!r}")
        spec = data.get("compose_spec")
        if spec is not None and not isinstance(spec, Mapping):
            raise RecipeError(f"robot recipe: 'compose_spec' must be a mapping, got {spec!r}")
        frames = data.get("frames", {})
        if not isinstance(frames, Mapping):
            raise RecipeError(f"robot recipe: 'frames' must be a mapping, got {frames!r}")
        steps = data.get("steps", [])
        if not isinstance(steps, Sequence) or isinstance(steps, str):
            raise RecipeError(f"robot recipe: 'steps' must be a list, got {steps!r}")
        return cls(str(data["kind"]), str(data["name"]), str(data["base"]),
                   {k: float(v) for k, v in locked.items()}, endpoints,  # type: ignore[arg-type]
                   path=data.get("path"), sha256=data.get("sha256"),  # type: ignore[arg-type]
                   gravity=bool(data.get("gravity", False)), frames=frames,  # type: ignore[arg-type]
                   srdf=data.get("srdf"), compose_spec=spec,  # type: ignore[arg-type]
                   steps=tuple(_step(s) for s in steps))

    def describe(self) -> str:
        """One line: where the robot comes from and what was done to it."""
        where = (f"catalog robot '{self.name}'" if self.kind == "catalog"
                 else f"'{self.path}' (sha256 {str(self.sha256)[:12]}...)")
        parts = [where, f"{self.base} base"]
        if self.locked_joints:
            parts.append(f"locked {_pairs(self.locked_joints)}")
        if self.endpoints:
            parts.append(f"endpoints {_pairs(self.endpoints)}")
        if self.compose_spec is not None:
            parts.append("composed by ffct compose")
        parts += [f"then {s['op']}" for s in self.steps]
        return ", ".join(parts)


def _pairs(mapping: Mapping[str, object]) -> str:
    if not mapping:
        return "(none)"
    return ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                     for k, v in mapping.items())


def _mapping(data: Mapping[str, object], key: str, numbers: bool) -> Mapping[str, object]:
    """``data[key]``, checked: names to finite numbers (``numbers``) or to names."""
    value = data.get(key, {})
    types: tuple[type, ...] = (int, float) if numbers else (str,)
    if not isinstance(value, Mapping) or not all(
            isinstance(k, str) and isinstance(v, types) and not isinstance(v, bool)
            for k, v in value.items()):
        raise RecipeError(f"robot recipe: '{key}' must map names to "
                          f"{'numbers' if numbers else 'frame names'}, got {value!r}")
    if numbers and not all(math.isfinite(float(v)) for v in value.values()):  # type: ignore[arg-type]
        raise RecipeError(f"robot recipe: '{key}' values must be finite, got {value!r}")
    return value


def _frame(name: object, frame: object) -> dict[str, object]:
    """An added frame as plain JSON values, checked.

    Raises:
        RecipeError: Not ``{"joint": name, "placement": 3 x 4 finite numbers}``.
    """
    if isinstance(frame, Mapping) and isinstance(frame.get("joint"), str):
        try:
            rows = np.asarray(frame.get("placement"), dtype=float)
        except (TypeError, ValueError):
            rows = np.zeros(0)
        if rows.shape == (3, 4) and np.all(np.isfinite(rows)):
            return {"joint": frame["joint"], "placement": rows.tolist()}
    raise RecipeError(f"robot recipe: frame {name!r} must be {{'joint': name, 'placement': "
                      f"3 x 4 numbers}}, got {frame!r}")


def _step(step: object) -> dict[str, object]:
    """A derivation step as plain JSON values, checked.

    Raises:
        RecipeError: Not a step of :data:`STEP_KEYS`.
    """
    if not isinstance(step, Mapping) or step.get("op") not in STEP_KEYS:
        raise RecipeError(f"robot recipe: a step must be a mapping with 'op' in "
                          f"{', '.join(STEP_KEYS)}, got {step!r}")
    keys = STEP_KEYS[str(step["op"])]
    missing = [k for k in keys if k not in step]
    if missing:
        raise RecipeError(f"robot recipe: {step['op']} step lacks {', '.join(missing)}")
    out: dict[str, object] = {"op": step["op"]}
    for k in keys:
        value = step[k]
        if hasattr(value, "tolist"):  # numpy arrays and scalars
            value = value.tolist()
        out[k] = value
    return out


def _apply(robot: Robot, step: Mapping[str, object]) -> Robot:
    if step["op"] == "payload":
        return robot.with_payload(str(step["frame"]), float(step["mass"]),  # type: ignore[arg-type]
                                  step["com"], step["inertia"],  # type: ignore[arg-type]
                                  name=str(step["name"]))
    return robot.with_scaled_masses(float(step["body"]), float(step["arms"]),  # type: ignore[arg-type]
                                    float(step["payload"]))  # type: ignore[arg-type]
