"""Table 1 of the paper as numbers: the planar robot rebuilt from what the paper prints.

Table 1 gives the laboratory robot's mass properties to a few digits (masses to
0.01 kg, the upper arm's inertia to 0.01 kg m^2, positions to the millimetre). This
module holds those printed numbers (:data:`TABLE1`), rebuilds the robot from them
(:func:`table1_robot`, the catalog's ``planar-two-arm`` for the printed values), and
answers two questions a reproduction from Table 1 must ask:

- **How precise can it be?** :func:`printed_precision_band` moves every printed
  number by half a unit of its last printed digit, one at a time, and adds the
  changes of a quantity computed from the robot (e.g. each entry of T): the
  first-order worst case of what Table 1's rounding leaves open.
- **About which point are the link inertias?** The catalog reads them about each
  link's centre of mass. About the joint is the other common convention;
  :func:`com_inertia_from_joint` converts (parallel-axis theorem) and refuses a
  link for which that reading is impossible (the lower arm: 0.012 - 0.34 * 0.2^2 < 0),
  and :func:`inertia_about_joint` applies it to chosen links.

Frames and units: positions in the body (for the mounts) or the parent link frame
[m], masses [kg], inertias about the z axis [kg m^2] (the planar robot's only
rotational inertia; the catalog URDF sets ixx = iyy = izz, and so does this module).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from ffct.catalog import load
from ffct.errors import AnalysisError, InvalidMassError
from ffct.robot import Robot

__all__ = [
    "ARM_SIDES",
    "TABLE1",
    "Table1Entry",
    "com_inertia_from_joint",
    "inertia_about_joint",
    "printed_precision_band",
    "table1_robot",
    "table1_values",
]

ARM_SIDES = ("left", "right")
_LINKS = ("upper", "lower")


@dataclass(frozen=True)
class Table1Entry:
    """One number of Table 1.

    Attributes:
        name: Parameter name, e.g. ``"right upper mass"``, ``"left mount y"``.
        value: The printed value in SI units [kg, kg m^2, m].
        half_unit: Half a unit of the last printed digit, in the same unit (the
            rounding the printed value leaves open).
        printed: The value as Table 1 prints it, with its unit.
    """

    name: str
    value: float
    half_unit: float
    printed: str


def _arm_entries(side: str) -> list[Table1Entry]:
    s = 1.0 if side == "left" else -1.0
    mm = 0.5e-3
    return [
        Table1Entry(f"{side} mount x", 0.148, mm, "148 mm"),
        Table1Entry(f"{side} mount y", s * 0.148, mm, f"{s * 148:+.0f} mm"),
        Table1Entry(f"{side} upper com x", 0.059, mm, "59 mm"),
        Table1Entry(f"{side} upper com y", s * 0.002, mm, f"{s * 2:+.0f} mm"),
        Table1Entry(f"{side} upper mass", 1.92, 0.005, "1.92 kg"),
        Table1Entry(f"{side} upper inertia", 0.02, 0.005, "0.02 kg m^2"),
        Table1Entry(f"{side} lower mount x", 0.305, mm, "305 mm"),
        Table1Entry(f"{side} lower mount y", 0.0, mm, "0 mm"),
        Table1Entry(f"{side} lower com x", 0.200, mm, "200 mm"),
        Table1Entry(f"{side} lower com y", 0.0, mm, "0 mm"),
        Table1Entry(f"{side} lower mass", 0.34, 0.005, "0.34 kg"),
        Table1Entry(f"{side} lower inertia", 0.012, 0.0005, "0.012 kg m^2"),
        Table1Entry(f"{side} endpoint x", 0.295, mm, "295 mm"),
        Table1Entry(f"{side} endpoint y", 0.0, mm, "0 mm"),
    ]


#: Every number of Table 1, in the table's order (base, then left and right arm).
TABLE1: tuple[Table1Entry, ...] = (
    Table1Entry("base mass", 50.0, 0.05, "50.0 kg"),
    Table1Entry("base inertia", 3.2, 0.05, "3.2 kg m^2"),
    *_arm_entries("left"),
    *_arm_entries("right"),
)


def table1_values() -> Mapping[str, float]:
    """The printed values by name (read-only)."""
    return MappingProxyType({e.name: e.value for e in TABLE1})


def _inertia(mass: float, com: Iterable[float], izz: float) -> pin.Inertia:
    return pin.Inertia(float(mass), np.asarray(list(com), dtype=float),
                       np.eye(3) * float(izz))


def table1_robot(overrides: Mapping[str, float] | None = None) -> Robot:
    """The planar two-arm robot built from Table 1's numbers.

    Args:
        overrides: Values [SI] replacing printed ones, by :attr:`Table1Entry.name`.

    Returns:
        The robot (named ``planar-two-arm``, so the catalog's ready configuration
        applies); with no overrides it equals the catalog robot.

    Raises:
        AnalysisError: An override name that is not in Table 1 (the message lists them).
        InvalidMassError: A non-positive mass or inertia.
    """
    values = dict(table1_values())
    unknown = sorted(set(overrides or {}) - set(values))
    if unknown:
        raise AnalysisError(f"not in Table 1: {unknown}; its parameters are: "
                            f"{', '.join(values)}")
    values.update(overrides or {})
    base = load("planar-two-arm")
    model = base.model.copy()
    body = base.body_joint_id
    model.inertias[body] = _inertia(values["base mass"], model.inertias[body].lever,
                                    values["base inertia"])
    for side in ARM_SIDES:
        shoulder = model.getJointId(f"{side}_shoulder")
        elbow = model.getJointId(f"{side}_elbow")
        v = {k[len(side) + 1:]: x for k, x in values.items() if k.startswith(side + " ")}
        model.jointPlacements[shoulder] = pin.SE3(np.eye(3), np.array(
            [v["mount x"], v["mount y"], 0.0]))
        model.jointPlacements[elbow] = pin.SE3(np.eye(3), np.array(
            [v["lower mount x"], v["lower mount y"], 0.0]))
        for joint, link in ((shoulder, "upper"), (elbow, "lower")):
            if not (v[f"{link} mass"] > 0 and v[f"{link} inertia"] > 0):
                raise InvalidMassError(f"{side} {link} arm: mass and inertia must be positive, "
                                       f"got {v[f'{link} mass']} kg, {v[f'{link} inertia']} "
                                       "kg m^2")
            model.inertias[joint] = _inertia(v[f"{link} mass"], (v[f"{link} com x"],
                                                                v[f"{link} com y"], 0.0),
                                             v[f"{link} inertia"])
        tip = np.array([v["endpoint x"], v["endpoint y"], 0.0])
        for name in (f"{side}_tip_joint", f"{side}_tip"):
            frame = model.frames[model.getFrameId(name)]
            frame.placement = pin.SE3(np.eye(3), tip)
            model.frames[model.getFrameId(name)] = frame
    return Robot(model, "planar", name=base.name, endpoints=base.endpoints,
                 source="paper, Table 1 (ffct.analysis.table1)")


def com_inertia_from_joint(inertia_joint: float, mass: float, com: Iterable[float],
                           what: str = "link") -> float:
    """A planar inertia read about the joint, converted to the centre of mass [kg m^2].

    Parallel-axis theorem: ``I_com = I_joint - m |c|^2`` with ``c`` the centre of mass
    in the link frame (whose origin is the joint).

    Raises:
        InvalidMassError: The reading is impossible (``I_com <= 0``: a link cannot
            have less inertia about its joint than its mass has there).
    """
    c = np.asarray(list(com), dtype=float)
    shift = float(mass * (c @ c))
    out = float(inertia_joint) - shift
    if not out > 0:
        raise InvalidMassError(f"{what}: {inertia_joint:g} kg m^2 about the joint is "
                               f"impossible, the mass alone gives {shift:.4g} kg m^2 there "
                               f"({mass:g} kg at {math.hypot(*c[:2]) * 1e3:.0f} mm), "
                               f"so the inertia about the centre of mass would be {out:.4g}")
    return out


def inertia_about_joint(links: Iterable[str] = ("upper",),
                        overrides: Mapping[str, float] | None = None) -> Robot:
    """Table 1's robot with the inertias of ``links`` read about the joint.

    Args:
        links: ``"upper"`` and/or ``"lower"`` (both arms alike).
        overrides: As for :func:`table1_robot` (applied before the reading).

    Raises:
        AnalysisError: An unknown link name.
        InvalidMassError: A link for which the reading is impossible (``"lower"``).
    """
    links = tuple(links)
    bad = sorted(set(links) - set(_LINKS))
    if bad:
        raise AnalysisError(f"unknown links {bad}; links are: {', '.join(_LINKS)}")
    values = {**table1_values(), **(overrides or {})}
    changed = {}
    for side in ARM_SIDES:
        for link in links:
            key = f"{side} {link}"
            changed[f"{key} inertia"] = com_inertia_from_joint(
                values[f"{key} inertia"], values[f"{key} mass"],
                (values[f"{key} com x"], values[f"{key} com y"]), f"the {key} arm")
    return table1_robot({**(overrides or {}), **changed})


def printed_precision_band(evaluate: Callable[[Robot], np.ndarray],
                           entries: Iterable[Table1Entry] = TABLE1) -> np.ndarray:
    """How much Table 1's rounding can move a quantity computed from the robot.

    Every printed number is moved by half a unit of its last digit, one at a time;
    the absolute changes of ``evaluate(robot)`` are added (first-order worst case).

    Args:
        evaluate: ``evaluate(robot) -> array`` (e.g. the nominal T).
        entries: The numbers to move (default all of Table 1).

    Returns:
        The band, the shape of ``evaluate``'s output.
    """
    nominal = np.asarray(evaluate(table1_robot()), dtype=float)
    band = np.zeros_like(nominal)
    for e in entries:
        moved = np.asarray(evaluate(table1_robot({e.name: e.value + e.half_unit})), float)
        band += np.abs(moved - nominal)
    return band
