"""A URDF's arms found as a user would point them out: endpoints, grippers, locks.

Run on the full model of a URDF (every joint free, mimic joints as independent
joints), before any joint is locked. It decides:

**Gripper joints** (locked, at their SRDF posture value or neutral, clipped into
their limits), the union of:

- mimic joints and the joints they follow (Pinocchio's forward dynamics, which the
  plants integrate, has no mimic joints; ffct will not give a robot a motor it does
  not have);
- the fingers of a hand: every joint beyond a joint whose child joints together
  move less than :data:`HAND_MASS_FRACTION` of the mass its limb moves (a parallel
  gripper's two fingers, a five-finger hand);
- a joint named like a gripper (:data:`GRIPPER_NAMES`) beyond at least three
  joints that are not (a single jaw, as on the SO-100 or the Z1), and everything it
  carries;
- joints off the arms that move no mass (:func:`ffct.robot.inertia.massless_joints`).

**Arms.** With the gripper joints removed, every leaf of the joint tree ends a
chain from the body. A chain is an arm when it has at least :data:`ARM_MIN_DOF`
joints of its own (3 in 3D, 2 on a planar base; joints shared with another chain,
a torso, do not count), or when the caller shortened it by locking joints beyond
it; when no chain is, every chain that has a joint is one (a double pendulum).
The others (heads, wheels, casters, sensor mounts) are locked when the endpoints
are discovered; named endpoints leave them free.

**Endpoints**, one frame per arm among those its last joint carries (its own link,
the tool frames fixed to it, and the frames of the gripper locked onto it), by
priority: an SRDF end effector or chain tip; a frame named like a tool
(:data:`TOOL_NAMES`, in that order: ``tcp``, ``tool0``, ``tool``, ``grasp``,
``end_effector``, ``eef``, ``ee``, ``flange``, ``hand``, ``gripper``, ``tip``,
``foot``); else the last link the joint carries.

Every decision is one line of :attr:`LimbPlan.notes`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ffct.robot.inertia import massless_joints
from ffct.robot.payloads import frame_index
from ffct.robot.validation import is_prismatic

if TYPE_CHECKING:
    from ffct.robot.srdf import Srdf

__all__ = ["ARM_MIN_DOF", "GRIPPER_NAMES", "HAND_MASS_FRACTION", "TOOL_NAMES", "LimbPlan",
           "choose_endpoint", "describe_locks", "gripper_joints", "plan_limbs", "tool_rank"]

#: A joint whose child joints move less than this fraction of its limb's mass is a hand.
HAND_MASS_FRACTION = 0.1
#: Joint names of distal gripper joints (case-insensitive search).
GRIPPER_NAMES = re.compile(r"finger|gripper|jaw|thumb|knuckle", re.IGNORECASE)
#: Frame names of endpoints, by priority (tokens of the name, or a substring for
#: the multi-word ones).
TOOL_NAMES = ("tcp", "tool0", "tool", "grasp", "end_effector", "endeffector", "eef", "ee",
              "flange", "hand", "gripper", "tip", "foot")
_NOT_TOOLS = re.compile(r"finger|knuckle|camera|optical|sensor|imu|laser", re.IGNORECASE)
#: Joints of its own a chain needs to be an arm, by base kind.
ARM_MIN_DOF = {"free-flyer": 3, "fixed": 3, "planar": 2}


@dataclass(frozen=True)
class LimbPlan:
    """What :func:`plan_limbs` decided.

    Attributes:
        endpoints: The discovered endpoint frames, one per arm (``None`` when the
            caller named them).
        locks: Joints to lock ``{name: value}`` (radians, metres): gripper and
            off-arm joints, mimic joints excepted (they follow their locked leaders);
            the caller's own locks are not repeated here.
        reasons: Why each automatically locked joint is locked, mimic joints included
            (``{name: reason}``); a reason starting with "off the arms" marks a
            joint of a chain that is not an arm.
        notes: One line per decision about the endpoints.
        frames: Endpoint frames to add, ``{name: (parent joint, placement in the
            joint's frame)}`` (a chain that ends with no frame off its last axis).
    """

    endpoints: tuple[str, ...] | None
    locks: Mapping[str, float]
    reasons: Mapping[str, str] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    frames: Mapping[str, tuple[str, pin.SE3]] = field(default_factory=dict)


def _tokens(name: str) -> list[str]:
    return [t for t in re.split(r"[^0-9a-zA-Z]+|_", name.lower()) if t]


def tool_rank(name: str) -> int | None:
    """Priority of ``name`` as an endpoint frame (lower is better), or ``None``."""
    if _NOT_TOOLS.search(name):
        return None
    lower, tokens = name.lower(), _tokens(name)
    for rank, key in enumerate(TOOL_NAMES):
        if ("_" in key and key in lower) or key in tokens or (
                len(key) > 3 and any(t.startswith(key) for t in tokens)):
            return rank
    return None


def _lock_value(model: pin.Model, joint: int, posture: Mapping[str, float]) -> float:
    """A joint's lock value: its SRDF posture value, else 0, clipped into its limits."""
    name = model.names[joint]
    value = float(posture.get(name, 0.0))
    if model.nqs[joint] == 1:
        i = model.idx_qs[joint]
        lo, hi = float(model.lowerPositionLimit[i]), float(model.upperPositionLimit[i])
        if lo <= hi:
            value = min(max(value, lo), hi)
    return value


def _subtree_masses(model: pin.Model) -> list[float]:
    """Each joint's subtree mass [kg], in one backward pass over the joints."""
    masses = [float(y.mass) for y in model.inertias]
    parents = model.parents
    for j in range(model.njoints - 1, 0, -1):
        masses[parents[j]] += masses[j]
    return masses


def _children(model: pin.Model) -> dict[int, list[int]]:
    kids: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        kids[int(model.parents[j])].append(j)
    return kids


def _limb_root(model: pin.Model, joint: int, body: int) -> int:
    while int(model.parents[joint]) != body and int(model.parents[joint]) != 0:
        joint = int(model.parents[joint])
    return joint


def gripper_joints(model: pin.Model, body: int, mimics: Iterable[tuple[str, str]]
                   ) -> dict[int, str]:
    """Gripper joints of ``model``, ``{joint index: why}`` (see the module docstring)."""
    kids = _children(model)
    out: dict[int, str] = {}

    def carry(j: int, why: str) -> None:
        for k in model.subtrees[j]:
            out.setdefault(int(k), why)

    for joint, leader in mimics:
        for name, why in ((joint, f"mimics '{leader}'"), (leader, "led by mimic joints")):
            if model.existJointName(name):
                j = int(model.getJointId(name))
                if j > body:
                    out.setdefault(j, why)
    subtree = _subtree_masses(model)
    for h in range(body + 1, model.njoints):
        if int(model.parents[h]) < body or not kids[h]:
            continue
        moved = sum(subtree[c] for c in kids[h])
        limb = subtree[_limb_root(model, h, body)]
        if len(kids[h]) >= 2 and moved < HAND_MASS_FRACTION * limb:
            for c in kids[h]:
                carry(c, f"a finger of the hand on '{model.names[h]}'")
    need = 3
    for j in range(body + 1, model.njoints):
        if int(model.parents[j]) == body or not GRIPPER_NAMES.search(model.names[j]):
            continue
        above = [k for k in model.supports[j][1:-1] if int(k) > body]
        if sum(1 for k in above if not GRIPPER_NAMES.search(model.names[int(k)])) >= need:
            carry(j, "named like a gripper")  # on an arm of its own joints (a jaw)
    return out


def _chains(model: pin.Model, body: int, removed: set[int]) -> list[list[int]]:
    """Joint chains from the body to each leaf of the tree without ``removed``."""
    kept = [j for j in range(body + 1, model.njoints)
            if j not in removed and int(model.parents[j]) >= body]
    keep = set(kept)
    leaves = [j for j in kept if not any(int(model.parents[k]) == j for k in keep)]
    return [[int(k) for k in model.supports[leaf] if int(k) in keep] for leaf in leaves]


def _candidate_frames(model: pin.Model, leaf: int, locked: set[int]) -> list[int]:
    """Frames that end up on ``leaf``: its own, and those of joints locked beyond it."""
    carried = {leaf} | {int(k) for k in model.subtrees[leaf] if int(k) in locked}
    return [i for i, f in enumerate(model.frames)
            if int(f.parentJoint) in carried and f.type in (pin.FrameType.BODY,
                                                           pin.FrameType.OP_FRAME)]


def choose_endpoint(model: pin.Model, leaf: int, locked: set[int],
                    srdf: Srdf | None) -> tuple[str, str]:
    """The endpoint frame of the arm ending at joint ``leaf``, and why it was chosen."""
    frames = _candidate_frames(model, leaf, locked)
    names = [model.frames[i].name for i in frames]
    if srdf is not None:
        for link in srdf.endpoint_links:
            if link in names:
                return link, "the SRDF's end effector"
    own = [model.frames[i].name for i in frames if int(model.frames[i].parentJoint) == leaf]
    ranked = sorted(((r, k, n) for k, n in enumerate(own)
                     if (r := tool_rank(n)) is not None))
    if ranked:
        return ranked[0][2], f"named like a {TOOL_NAMES[ranked[0][0]]} frame"
    links = [model.frames[i].name for i in frames if int(model.frames[i].parentJoint) == leaf
             and model.frames[i].type == pin.FrameType.BODY]
    return (links or own)[-1], "the last link of the chain"


def on_joint_axis(model: pin.Model, frame: int, tol: float = 1e-9) -> bool:
    """Whether the frame's origin stays put when its parent joint alone moves."""
    data = model.createData()
    joint = int(model.frames[frame].parentJoint)
    jac = pin.computeFrameJacobian(model, data, pin.neutral(model), frame, pin.LOCAL)
    cols = slice(model.idx_vs[joint], model.idx_vs[joint] + model.nvs[joint])
    return bool(np.abs(jac[:3, cols]).max(initial=0.0) < tol)


def centre_of_mass_frame(model: pin.Model, frame: int) -> pin.SE3 | None:
    """A tip frame's placement at the last link's centre of mass, or ``None``.

    For a chain whose last link frame sits on its joint's axis; the placement is in
    the joint's frame. ``None`` when the centre of mass is on the axis too.
    """
    joint = int(model.frames[frame].parentJoint)
    lever = np.array(model.inertias[joint].lever)
    probe = model.copy()
    fid = probe.addFrame(pin.Frame("__ffct_probe", joint, pin.SE3(np.eye(3), lever),
                                   pin.FrameType.OP_FRAME))
    if model.inertias[joint].mass <= 0.0 or on_joint_axis(probe, fid):
        return None
    return pin.SE3(np.eye(3), lever)


def plan_limbs(
    model: pin.Model,
    base: str,
    *,
    mimics: Sequence[tuple[str, str]] = (),
    endpoints: Mapping[str, str] | Sequence[str] | str | None = None,
    locked: Iterable[str] = (),
    keep: Iterable[str] = (),
    srdf: Srdf | None = None,
) -> LimbPlan:
    """Decide the arms, endpoints and locks of a URDF's full model (module docstring).

    Args:
        model: The full model (root joint as the base asks, every joint free).
        base: "free-flyer", "planar" or "fixed".
        mimics: ``(mimic joint, leader)`` pairs from the URDF.
        endpoints: The caller's endpoints, or ``None`` to discover them.
        locked: Joints the caller locks (not decided here).
        keep: Joints never to lock automatically; keeping a mimic joint or its leader
            keeps both (the loader then refuses the mimic joint, naming it), and so
            does locking one of them in ``locked``.
        srdf: The robot's SRDF, for endpoint frames and lock values.
    """
    body = 0 if base == "fixed" else 1
    ids = {n: int(model.getJointId(n)) for n in model.names[1:]}
    keep_ids = {ids[n] for n in keep if n in ids}
    caller = {ids[n] for n in locked if n in ids}
    for joint, leader in mimics:  # a mimic pair kept, or locked by the caller, is theirs
        pair = {ids[n] for n in (joint, leader) if n in ids}
        if pair & (keep_ids | caller):
            keep_ids |= pair - caller
    posture = srdf.posture() if srdf is not None else {}
    reasons = {j: why for j, why in gripper_joints(model, body, mimics).items()
               if j not in keep_ids and j not in caller}
    notes: list[str] = []
    found: tuple[str, ...] | None = None
    in_arms: set[int] = set()
    added: dict[str, tuple[str, pin.SE3]] = {}
    if endpoints is None:
        chains = _chains(model, body, set(reasons) | caller)
        need = ARM_MIN_DOF.get(base, 3)
        own = []
        for c in chains:
            shared = {j for other in chains if other is not c for j in other}
            own.append(sum(int(model.nvs[j]) for j in c if j not in shared))
        kids = _children(model)
        # a chain the caller shortened by locking joints beyond it stays an arm
        shortened = [any(k in caller for k in kids[c[-1]]) if c else False for c in chains]
        arms = [c for c, n, cut in zip(chains, own, shortened, strict=True)
                if n >= need or cut] or [c for c in chains if c]
        in_arms = {j for c in arms for j in c}
        for c in chains:
            for j in c:
                if j not in in_arms and j not in keep_ids:
                    reasons.setdefault(j, "off the arms (a head, a wheel, a sensor mount)")
        chosen, why = [], []
        for c in arms:
            frame, reason = choose_endpoint(model, c[-1], set(reasons) | caller, srdf)
            fid = frame_index(model, frame)
            if reason == "the last link of the chain" and on_joint_axis(model, fid):
                placement = centre_of_mass_frame(model, fid)
                if placement is not None:
                    added[f"{frame}_com"] = (model.names[c[-1]], placement)
                    frame = f"{frame}_com"
                    reason = ("a frame added at the last link's centre of mass: the link "
                              "frame lies on its joint's axis")
            chosen.append(frame)
            why.append(f"{frame} ({reason})")
        found = tuple(chosen)
        if chosen:
            notes.append(f"endpoints: {', '.join(why)}")
    for name in massless_joints(model, body + 1) if model.nv else ():
        j = ids[name]
        if j not in in_arms and j not in keep_ids and j not in caller:
            reasons.setdefault(j, "moves no mass")
    reasons = {j: w for j, w in reasons.items() if j not in in_arms}
    mimic_ids = {ids[m] for m, _ in mimics if m in ids}
    locks = {model.names[j]: _lock_value(model, j, posture)
             for j in sorted(reasons) if j not in mimic_ids}
    return LimbPlan(found, locks, {model.names[j]: w for j, w in sorted(reasons.items())},
                    tuple(notes), added)


def describe_locks(model: pin.Model, values: Mapping[str, float],
                   reasons: Mapping[str, str]) -> list[str]:
    """One note for the gripper joints and one for the joints off the arms that were locked.

    Args:
        model: The full model (for joint types).
        values: Every locked joint's value (mimic joints included).
        reasons: Why each joint was locked automatically (:attr:`LimbPlan.reasons`).
    """
    groups: dict[str, list[str]] = {"gripper": [], "off": []}
    for name, why in reasons.items():
        if name not in values:
            continue
        j = int(model.getJointId(name))
        prismatic = is_prismatic(model, j)
        value = values[name]
        text = f"{name}={value:.4g} m" if prismatic else f"{name}={math.degrees(value):.4g} deg"
        groups["off" if why.startswith("off the arms") else "gripper"].append(text)
    notes = []
    if groups["gripper"]:
        notes.append(f"locked {len(groups['gripper'])} gripper joint(s): "
                     f"{', '.join(groups['gripper'])}")
    if groups["off"]:
        notes.append(f"locked {len(groups['off'])} joint(s) off the arms (heads, wheels, "
                     f"sensor mounts): {', '.join(groups['off'])}")
    if notes:
        notes[-1] += "; --keep-joint NAME keeps one free"
    return notes
