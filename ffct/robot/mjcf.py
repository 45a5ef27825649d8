"""Reading MJCF files (MuJoCo's format, e.g. MuJoCo Menagerie's robots) with Pinocchio.

:func:`read_mjcf` checks what ffct needs of the file and reads it with Pinocchio's MJCF
parser (``pin.buildModelFromMJCF``, which computes a body's inertia from its geoms
when it has no ``<inertial>``, as MuJoCo does):

- **One robot.** The world holds one top-level body (geoms, sites, lights and cameras
  beside it, such as a floor, are ignored); it is the robot's body.
- **The base.** A free joint on that body becomes Pinocchio's free-flyer (``base
  "free-flyer"``); a body without joints gets one added, as for a URDF, or stays
  fixed (``base="fixed"``). A free joint loaded as fixed, other joints on the top
  body, or a planar base are refused with :class:`~ffct.errors.BaseKindError`.
- **Actuators** are not read: ffct computes joint torques [N m or N], so their gear
  ratios and gains do not apply; :attr:`MjcfModel.notes` says so.
- **Coupled joints.** A joint equality (``<equality><joint joint1 joint2
  polycoef>``, MuJoCo's coupled gripper fingers) is returned as a
  :class:`~ffct.robot.urdf.Mimic` (``joint1 = polycoef[0] + polycoef[1] joint2``)
  and so locked with its leader by the loader, as a URDF mimic joint is. Tendons and
  other equalities are not part of Pinocchio's model.

Joint damping, friction loss, springs and limits are not used by ffct's plants (as
for a URDF); a joint's armature is (Pinocchio adds it to the mass matrix, and so
does the MuJoCo plant).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.errors import BaseKindError, RobotFileError
from ffct.robot.urdf import UNLIMITED, Mimic

__all__ = ["MJCF_BASE_KINDS", "MjcfModel", "is_mjcf", "read_mjcf"]

#: The base kinds an MJCF robot loads with.
MJCF_BASE_KINDS = ("free-flyer", "fixed")


@dataclass(frozen=True)
class MjcfModel:
    """A Pinocchio model read from an MJCF file.

    Attributes:
        model: The model (root joint as asked).
        mimics: Joint equalities, as mimic joints (locked with their leaders).
        notes: What was not read (actuators), one line each.
        path: The file.
    """

    model: pin.Model
    mimics: tuple[Mimic, ...]
    notes: tuple[str, ...]
    path: str


def is_mjcf(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is an MJCF file (an ``.xml`` or ``.mjcf`` whose root is ``<mujoco>``)."""
    p = Path(path)
    if p.suffix.lower() not in (".xml", ".mjcf") or not p.is_file():
        return False
    try:
        for _, element in ET.iterparse(p, events=("start",)):
            return element.tag == "mujoco"
    except ET.ParseError:
        return False
    return False


def _free(body: ET.Element) -> tuple[bool, list[str]]:
    """Whether the body has a free joint, and the names of its other joints."""
    free, other = False, []
    for el in body:
        if el.tag == "freejoint" or (el.tag == "joint" and el.get("type") == "free"):
            free = True
        elif el.tag == "joint":
            other.append(el.get("name") or "(unnamed)")
    return free, other


def _numbers(text: str | None) -> list[float]:
    return [float(x) for x in (text or "").split()]


def read_mjcf(path: str | os.PathLike[str], base: str = "free-flyer") -> MjcfModel:
    """Read an MJCF robot into a Pinocchio model (module docstring).

    Args:
        path: The MJCF file (read, never modified).
        base: "free-flyer" or "fixed".

    Raises:
        RobotFileError: A missing or malformed file, not MJCF, not one top-level
            body, or a file Pinocchio cannot read (its message).
        BaseKindError: A base the file cannot have (module docstring).
    """
    p = Path(path)
    if not p.is_file():
        raise RobotFileError(str(path), "file not found" if not p.exists() else "not a file")
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as exc:
        raise RobotFileError(str(path), f"not well-formed XML ({exc})") from None
    if root.tag != "mujoco":
        raise RobotFileError(str(path), f"root element is <{root.tag}>, expected <mujoco>")
    if base not in MJCF_BASE_KINDS:
        raise BaseKindError(base, MJCF_BASE_KINDS, f"an MJCF robot loads free-flying or "
                            f"fixed, not {base!r}")
    bodies = [b for world in root.iter("worldbody") for b in world.findall("body")]
    if len(bodies) != 1:
        names = ", ".join(b.get("name") or "(unnamed)" for b in bodies) or "none"
        raise RobotFileError(str(path), f"the world holds {len(bodies)} top-level bodies "
                             f"({names}); ffct reads one robot: keep its body alone under "
                             "<worldbody>")
    top = bodies[0]
    free, other = _free(top)
    label = top.get("name") or "(unnamed)"
    if other:
        raise BaseKindError(base, MJCF_BASE_KINDS, f"the top body '{label}' has joints "
                            f"({', '.join(other)}); ffct's body is a free or a fixed one")
    if free and base == "fixed":
        raise BaseKindError(base, MJCF_BASE_KINDS, f"the top body '{label}' has a free joint: "
                            "load it with base='free-flyer'")
    try:
        if base == "free-flyer" and not free:
            model = pin.buildModelFromMJCFAndRootJoint(str(p), pin.JointModelFreeFlyer(),
                                                        "root_joint")
        else:
            model = pin.buildModelFromMJCF(str(p))
    except (RuntimeError, ValueError) as exc:
        raise RobotFileError(str(path), f"Pinocchio cannot read it: {exc}") from None
    model.name = root.get("model") or p.stem
    for name in ("lowerPositionLimit", "upperPositionLimit", "lowerVelocityLimit",
                 "upperVelocityLimit", "velocityLimit", "lowerEffortLimit", "upperEffortLimit",
                 "effortLimit"):
        # an unlimited joint's limits as a URDF's (Pinocchio's MJCF parser writes inf)
        setattr(model, name, np.nan_to_num(getattr(model, name), posinf=UNLIMITED,
                                           neginf=-UNLIMITED))
    mimics = []
    for eq in root.iter("equality"):
        for el in eq.findall("joint"):
            joint, leader = el.get("joint1"), el.get("joint2")
            if not joint or not leader:
                continue
            coef = _numbers(el.get("polycoef")) or [0.0, 1.0]
            coef += [0.0] * (2 - len(coef))
            mimics.append(Mimic(joint, leader, coef[1], coef[0], True))
    notes = []
    actuators = [a for act in root.iter("actuator") for a in act]
    if actuators:
        geared = [f"{a.get('joint')} {a.get('gear')}" for a in actuators
                  if a.get("gear") not in (None, "1", "1 0 0 0 0 0") and a.get("joint")]
        notes.append(f"the MJCF's {len(actuators)} actuator(s) are not used: ffct commands "
                     "joint torques [N m]"
                     + (f" (gear ratios ignored: {', '.join(geared[:4])}"
                        f"{', ...' if len(geared) > 4 else ''})" if geared else ""))
    return MjcfModel(model, tuple(mimics), tuple(notes), str(p))
