"""The spacecraft robots: a box-shaped bus carrying 7-DoF arms, as URDF text and models.

One generator for every 3D robot of ffct:

- the shipped URDFs ``urdf/spacecraft_7dof.urdf`` and ``urdf/spacecraft_dual_7dof.urdf``
  (:data:`ROBOTS`, written by ``urdf/make_spacecraft.py``; mass properties and their
  sources in ``urdf/README.md``);
- the benchmarks' scaling family ``spacecraft-<k>x7dof``: the same bus with ``k``
  identical arms (n = 6 + 7 k), built in memory by :func:`multi_arm_spacecraft`.
  Arms are mounted on the six faces of the bus, joint 1 along the face's outward
  normal, first at the face centres, then at four off-centre slots per face (up to
  :data:`MAX_ARMS`). Each arm's Jacobian relative to its mount is the same as the
  catalog arm's, so every arm of the family is as well conditioned at the ready
  configuration as ``spacecraft-7dof``'s. Arms may overlap in space: ffct models no
  collisions, and the family exists to time controllers against n.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.errors import RobotFileError
from ffct.robot import Robot

# --- Spacecraft bus ------------------------------------------------------------------
# A box-shaped servicing-spacecraft bus. Its inertia is that of a uniform box of the
# same mass and size, taken about the (deliberately offset) centre of mass: the
# offset stands for an asymmetric interior (propellant tank, avionics) and keeps
# code from assuming the COM sits at the body-frame origin. y_com = 0 keeps the
# dual-arm robot mirror-symmetric about the body x-z plane.
BODY_SIZE = (1.2, 1.2, 1.0)  # [m] x, y, z
BODY_MASS = 400.0  # [kg]
BODY_COM = (0.02, 0.0, -0.03)  # [m] in the body frame

# --- 7-DoF S-R-S arm (iiwa-like), one entry per link i = 1..7 --------------------------
# Link i starts at joint i and extends along its own +z; joint i+1 sits at its far end.
# All link frames are aligned at q = 0 (arm straight out along the mount's +z).
ARM_AXES = ("z", "y", "z", "y", "z", "y", "z")
ARM_LENGTHS = (0.25, 0.25, 0.25, 0.25, 0.25, 0.10, 0.10)  # [m]
ARM_RADII = (0.07, 0.07, 0.06, 0.06, 0.05, 0.045, 0.04)  # [m] solid cylinders
ARM_MASSES = (5.0, 5.0, 4.0, 4.0, 3.0, 2.0, 1.0)  # [kg]
ARM_LIMITS_DEG = (170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 170.0)  # [deg] symmetric
ARM_EFFORT = (100.0, 100.0, 80.0, 80.0, 50.0, 30.0, 20.0)  # [N m]
ARM_VELOCITY = (1.5, 1.5, 1.75, 1.75, 2.25, 2.5, 2.5)  # [rad/s]
TOOL_OFFSET = 0.10  # [m] tool point beyond the flange (end of link 7), along link-7 z

# --- Mounting on the +x face ---------------------------------------------------------
# Joint-1 axis (mount z) points out of the +x face; mount y = body -y, so mount x =
# body +z and positive pitch (joints 2, 4, 6) tilts the arm up, in the body x-z plane.
# With the same mount rotation for both arms, the mirror image (about the body x-z
# plane) of a pose has equal pitch angles and negated roll angles (joints 1, 3, 5, 7).
MOUNT_RPY = (math.pi, -math.pi / 2, 0.0)  # URDF rpy of columns (z, -y, x); checked
SINGLE_MOUNT_XYZ = (BODY_SIZE[0] / 2, 0.0, 0.0)  # [m]
DUAL_MOUNT_Y = 0.40  # [m] left at +y, right at -y

# Ready configuration [deg], the same for every arm (rolls 0, so it is its own mirror).
READY_DEG = (0.0, 45.0, 0.0, -90.0, 0.0, 45.0, 0.0)


@dataclass(frozen=True)
class LinkInertial:
    """Mass properties of one link, about its COM, in its link frame."""

    name: str
    mass: float  # [kg]
    com: tuple[float, float, float]  # [m]
    inertia: tuple[float, float, float]  # [kg m^2] ixx, iyy, izz (principal, diagonal)


def box_inertia(m: float, a: float, b: float, c: float) -> tuple[float, float, float]:
    """Principal moments of a uniform box (edges a, b, c along x, y, z) about its COM."""
    return (m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)


def cylinder_inertia(m: float, r: float, h: float) -> tuple[float, float, float]:
    """Principal moments of a uniform solid cylinder (axis z, radius r, length h)."""
    i_xy = m * (3 * r * r + h * h) / 12
    return (i_xy, i_xy, m * r * r / 2)


def _f(x: float) -> str:
    return f"{x:.15g}" if abs(x) > 1e-15 else "0"


def _v(xs: tuple[float, ...] | list[float]) -> str:
    return " ".join(_f(x) for x in xs)


def _inertial(li: LinkInertial, ind: str) -> str:
    ixx, iyy, izz = li.inertia
    return (
        f"{ind}<inertial>\n"
        f'{ind}  <origin xyz="{_v(li.com)}" rpy="0 0 0"/>\n'
        f'{ind}  <mass value="{_f(li.mass)}"/>\n'
        f'{ind}  <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" '
        f'izz="{_f(izz)}"/>\n'
        f"{ind}</inertial>\n"
    )


def _shape(kind: str, xyz: tuple[float, ...], geom: str, material: str, ind: str) -> str:
    mat = f'{ind}  <material name="{material}"/>\n' if kind == "visual" else ""
    return (
        f"{ind}<{kind}>\n"
        f'{ind}  <origin xyz="{_v(xyz)}" rpy="0 0 0"/>\n'
        f"{ind}  <geometry>{geom}</geometry>\n"
        f"{mat}"
        f"{ind}</{kind}>\n"
    )


def body_inertial() -> LinkInertial:
    """The bus's mass properties."""
    return LinkInertial("body", BODY_MASS, BODY_COM, box_inertia(BODY_MASS, *BODY_SIZE))


def arm_inertials(prefix: str) -> list[LinkInertial]:
    """Mass properties of the seven arm links."""
    return [
        LinkInertial(
            f"{prefix}_link{i + 1}",
            ARM_MASSES[i],
            (0.0, 0.0, ARM_LENGTHS[i] / 2),
            cylinder_inertia(ARM_MASSES[i], ARM_RADII[i], ARM_LENGTHS[i]),
        )
        for i in range(7)
    ]


def body_xml() -> str:
    """The root link `body`."""
    geom = f'<box size="{_v(BODY_SIZE)}"/>'
    ind = "    "
    return (
        '  <link name="body">\n'
        + _inertial(body_inertial(), ind)
        + _shape("visual", (0, 0, 0), geom, "bus_gold", ind)
        + _shape("collision", (0, 0, 0), geom, "", ind)
        + "  </link>\n"
    )


def arm_xml(prefix: str, mount_xyz: tuple[float, float, float],
            mount_rpy: tuple[float, float, float] = MOUNT_RPY) -> str:
    """Seven revolute joints and links plus the fixed tool frame, hung on `body`."""
    axis = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}
    out = [f"  <!-- '{prefix}' arm: 7-DoF S-R-S, mounted at {_v(mount_xyz)} on body -->\n"]
    ind = "    "
    parent = "body"
    for i, li in enumerate(arm_inertials(prefix)):
        n = i + 1
        if i == 0:
            origin = f'<origin xyz="{_v(mount_xyz)}" rpy="{_v(mount_rpy)}"/>'
        else:
            origin = f'<origin xyz="0 0 {_f(ARM_LENGTHS[i - 1])}" rpy="0 0 0"/>'
        lim = math.radians(ARM_LIMITS_DEG[i])
        out.append(
            f'  <joint name="{prefix}_joint{n}" type="revolute">\n'
            f'    <parent link="{parent}"/>\n'
            f'    <child link="{li.name}"/>\n'
            f"    {origin}\n"
            f'    <axis xyz="{axis[ARM_AXES[i]]}"/>\n'
            f'    <limit lower="{_f(-lim)}" upper="{_f(lim)}" effort="{_f(ARM_EFFORT[i])}" '
            f'velocity="{_f(ARM_VELOCITY[i])}"/>\n'
            "  </joint>\n"
        )
        geom = f'<cylinder radius="{_f(ARM_RADII[i])}" length="{_f(ARM_LENGTHS[i])}"/>'
        out.append(
            f'  <link name="{li.name}">\n'
            + _inertial(li, ind)
            + _shape("visual", li.com, geom, "arm_grey", ind)
            + _shape("collision", li.com, geom, "", ind)
            + "  </link>\n"
        )
        parent = li.name
    out.append(
        f'  <joint name="{prefix}_tool_joint" type="fixed">\n'
        f'    <parent link="{parent}"/>\n'
        f'    <child link="{prefix}_tool"/>\n'
        f'    <origin xyz="0 0 {_f(ARM_LENGTHS[-1] + TOOL_OFFSET)}" rpy="0 0 0"/>\n'
        "  </joint>\n"
        f'  <link name="{prefix}_tool"/>\n'
    )
    return "".join(out)


Mount = tuple[str, tuple[float, float, float]] | tuple[
    str, tuple[float, float, float], tuple[float, float, float]]
"""An arm's prefix and mount position on the bus [m], optionally its mount rpy [rad]."""


def robot_xml(name: str, arms: Sequence[Mount]) -> str:
    """A complete URDF document: the bus and one 7-DoF arm per mount."""
    header = (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by urdf/make_spacecraft.py; edit that script, not this file. -->\n"
        "<!-- Mass properties and their sources: urdf/README.md. -->\n"
        f'<robot name="{name}">\n'
        '  <material name="bus_gold"><color rgba="0.85 0.65 0.13 1"/></material>\n'
        '  <material name="arm_grey"><color rgba="0.6 0.6 0.65 1"/></material>\n'
    )
    return header + body_xml() + "".join(arm_xml(*mount) for mount in arms) + "</robot>\n"


ROBOTS: dict[str, list[Mount]] = {
    "spacecraft_7dof": [("arm", SINGLE_MOUNT_XYZ)],
    "spacecraft_dual_7dof": [
        ("left", (BODY_SIZE[0] / 2, DUAL_MOUNT_Y, 0.0)),
        ("right", (BODY_SIZE[0] / 2, -DUAL_MOUNT_Y, 0.0)),
    ],
}


# --- The scaling family ----------------------------------------------------------------
#: Name pattern of the family: ``spacecraft-<k>x7dof``.
FAMILY_PATTERN = re.compile(r"^spacecraft-(\d+)x7dof$")
_FACES = (  # outward normal, mount x axis (tangent), the two in-face offset axes [m]
    ((1, 0, 0), (0, 0, 1), (0.0, 0.3, 0.25)),
    ((-1, 0, 0), (0, 0, 1), (0.0, 0.3, 0.25)),
    ((0, 1, 0), (0, 0, 1), (0.3, 0.0, 0.25)),
    ((0, -1, 0), (0, 0, 1), (0.3, 0.0, 0.25)),
    ((0, 0, 1), (1, 0, 0), (0.3, 0.3, 0.0)),
    ((0, 0, -1), (1, 0, 0), (0.3, 0.3, 0.0)),
)
_SLOTS = ((0, 0), (1, 1), (-1, -1), (1, -1), (-1, 1))  # centre, then off-centre corners
#: Largest number of arms of the family (five slots on each of six faces).
MAX_ARMS = len(_FACES) * len(_SLOTS)


def family_name(k: int) -> str:
    """Name of the family member with ``k`` arms, ``spacecraft-<k>x7dof``."""
    return f"spacecraft-{k}x7dof"


def _mount_rpy(normal: np.ndarray, x_axis: np.ndarray) -> tuple[float, float, float]:
    """URDF rpy of the mount frame with z along ``normal`` and x along ``x_axis``."""
    rot = np.column_stack([x_axis, np.cross(normal, x_axis), normal])
    r, p, y = pin.rpy.matrixToRpy(rot)
    return float(r), float(p), float(y)


def multi_arm_mounts(k: int) -> list[Mount]:
    """Mounts (prefix ``arm<i>``, position, rpy) of the family member with ``k`` arms.

    Raises:
        RobotFileError: ``k`` outside ``1..MAX_ARMS``.
    """
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= MAX_ARMS:
        raise RobotFileError(family_name(k), f"the family has 1 to {MAX_ARMS} arms, got {k!r}")
    half = np.array(BODY_SIZE) / 2
    mounts: list[Mount] = []
    for i in range(k):
        slot, face = divmod(i, len(_FACES))
        normal, x_axis, offset = (np.array(a, dtype=float) for a in _FACES[face])
        tangents = [j for j in range(3) if normal[j] == 0.0]
        xyz = normal * half[np.flatnonzero(normal)[0]]
        for sign, j in zip(_SLOTS[slot], tangents, strict=True):
            xyz[j] += sign * offset[j]
        pos = (float(xyz[0]), float(xyz[1]), float(xyz[2]))
        mounts.append((f"arm{i + 1}", pos, _mount_rpy(normal, x_axis)))
    return mounts


@functools.cache
def multi_arm_spacecraft(k: int) -> Robot:
    """The bus with ``k`` 7-DoF arms, ``spacecraft-<k>x7dof`` (n = 6 + 7 k), in memory.

    Endpoints are the arms' tool frames ``arm<i>_tool`` (arm names ``arm1`` ...).
    Robots are immutable, so the result is cached per ``k``.

    Raises:
        RobotFileError: ``k`` outside ``1..MAX_ARMS``.
    """
    name = family_name(k)
    mounts = multi_arm_mounts(k)
    model = pin.buildModelFromXML(robot_xml(name, mounts), pin.JointModelFreeFlyer())
    return Robot(model, "free-flyer", name=name,
                 endpoints={m[0]: f"{m[0]}_tool" for m in mounts},
                 source=f"ffct.spacecraft.multi_arm_spacecraft({k})")


def family_ready_deg(robot: Robot) -> dict[str, float]:
    """Ready joint angles [deg] of a family member: :data:`READY_DEG` on every arm."""
    return {f"{arm.name}_joint{j + 1}": READY_DEG[j] for arm in robot.arms for j in range(7)}


def parse_family_name(name: str) -> int | None:
    """``k`` if ``name`` is ``spacecraft-<k>x7dof``, else None."""
    match = FAMILY_PATTERN.match(name)
    return int(match.group(1)) if match else None
