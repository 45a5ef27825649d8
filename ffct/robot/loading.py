"""Loading robots from URDF files: the model, locked joints, mimic joints.

:func:`load_robot` = :func:`build_model` (read, check and repair the file; lock
joints) + :class:`~ffct.robot.model.Robot` (validate the model, find the arms).

Mimic joints. A URDF ``<mimic>`` joint follows another joint (its *leader*):
``q = multiplier * q_leader + offset``. Pinocchio 4.1 can build mimic joints, but
its forward dynamics (``pin.aba``, which ffct's plants integrate) does not support
them, and treating a mimic joint as an independent actuated joint would silently
give the robot a motor it does not have. So ffct honours a mimic joint by locking
it with its leader: lock the leader (``locked_joints=["finger_joint1"]``) and every
joint that mimics it is locked at ``multiplier * angle + offset``; a mimic joint
whose leader is a fixed joint is locked at its offset. A mimic joint whose leader
stays free, or that is locked alone, is refused with :class:`MimicJointError`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence

import pinocchio as pin

from ffct.errors import (
    BaseKindError,
    ConfigurationError,
    JointNotFoundError,
    MimicJointError,
    RobotFileError,
)
from ffct.robot.model import Robot
from ffct.robot.urdf import Mimic, read_urdf
from ffct.robot.validation import BASE_KINDS, FLOATING_JOINT_TYPES

#: Accepted mismatch between an explicitly locked mimic joint and its leader's value.
MIMIC_TOL = 1e-9


def locked_values(locked: str | Iterable[str] | Mapping[str, float]) -> dict[str, float]:
    """Joints to lock as ``{name: value}``: a name, names (locked at 0), or a mapping.

    A single string is one joint name (not a sequence of one-letter names).

    Raises:
        ConfigurationError: A name that is not a string, or a value that is not a
            finite number.
    """
    if isinstance(locked, str):
        locked = [locked]
    if isinstance(locked, Mapping):
        items = list(locked.items())
    else:
        items = [(name, 0.0) for name in locked]
    values: dict[str, float] = {}
    for name, value in items:
        if not isinstance(name, str):
            raise ConfigurationError("locked_joints", f"joint names must be strings, got "
                                     f"{name!r}")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ConfigurationError(name, f"locked value must be a number, got "
                                     f"{value!r}") from None
        if not math.isfinite(number):
            raise ConfigurationError(name, f"locked value must be finite, got {value!r}")
        values[name] = number
    return values


def lock_joints(model: pin.Model, locked: str | Iterable[str] | Mapping[str, float],
                degrees: bool = False) -> pin.Model:
    """A reduced copy of ``model`` with the named joints locked.

    Args:
        model: The full model.
        locked: A joint name, joint names (locked at zero), or ``{name: value}``
            (an angle [rad, or deg with ``degrees``] or a prismatic position [m]).
        degrees: The angles of a mapping are in degrees (prismatic positions stay
            in metres).

    Raises:
        JointNotFoundError: A name that is not a joint of the model.
        ConfigurationError: An attempt to lock the floating root joint, a value that
            is not finite, or a non-zero value for a joint without a single angle.
    """
    values = locked_values(locked)
    if not values:
        return model.copy()
    q_ref = pin.neutral(model)
    ids = []
    scale = math.pi / 180.0 if degrees else 1.0
    for name, value in values.items():
        if not model.existJointName(name):
            raise JointNotFoundError(name, model.names[1:], model.name)
        j = int(model.getJointId(name))
        shortname = model.joints[j].shortname()
        if shortname in FLOATING_JOINT_TYPES and model.parents[j] == 0:
            raise ConfigurationError(name, "the root (body) joint cannot be locked")
        idx, nqj = model.idx_qs[j], model.nqs[j]
        angle = value if "Prismatic" in shortname or shortname.startswith("JointModelP") \
            else value * scale
        if nqj == 1:
            q_ref[idx] = angle
        elif nqj == 2:
            q_ref[idx:idx + 2] = math.cos(angle), math.sin(angle)
        elif value != 0.0:
            raise ConfigurationError(name, f"a {shortname} has no single angle; it can only "
                                     "be locked at its neutral configuration (value 0)")
        ids.append(j)
    return _reduced(model, sorted(ids), q_ref)


def _reduced(model: pin.Model, ids: Sequence[int], q_ref: object) -> pin.Model:
    """``pin.buildReducedModel``, also when a locked joint shares its name with a link.

    Pinocchio 4.1 cannot look up such a joint's frame after the reduction (two frames
    match the name); the joint is renamed for the reduction, and its frame (now a
    fixed joint's) gets its name back afterwards.
    """
    names = {f.name for f in model.frames if f.type != pin.FrameType.JOINT}
    clash = [j for j in ids if model.names[j] in names]
    if not clash:
        return pin.buildReducedModel(model, list(ids), q_ref)
    work = model.copy()
    renamed = {}
    for j in clash:
        original = work.names[j]
        temporary = f"{original}__ffct_locked"
        renamed[temporary] = original
        work.names[j] = temporary
        for i, f in enumerate(work.frames):
            if f.name == original and f.type == pin.FrameType.JOINT:
                frame = work.frames[i]
                frame.name = temporary
                work.frames[i] = frame
    reduced = pin.buildReducedModel(work, list(ids), q_ref)
    for i, f in enumerate(reduced.frames):
        if f.name in renamed:
            frame = reduced.frames[i]
            frame.name = renamed[f.name]
            reduced.frames[i] = frame
    return reduced


def _lock_mimics(mimics: Sequence[Mimic], values: dict[str, float]) -> dict[str, float]:
    """``values`` plus every mimic joint, locked with its leader (see the module doc).

    Raises:
        MimicJointError: A mimic joint whose leader is not locked, or that is locked
            at another value than its leader implies.
    """
    values = dict(values)
    explicit = set(values)
    pending = {m.joint: m for m in mimics}
    progress = True
    while pending and progress:
        progress = False
        for m in list(pending.values()):
            if m.leader in values and m.leader not in pending:
                leader = values[m.leader]
            elif not m.leader_moves:
                leader = 0.0
            else:
                continue
            implied = m.multiplier * leader + m.offset
            if m.joint in explicit and abs(values[m.joint] - implied) > MIMIC_TOL:
                raise MimicJointError(
                    m.joint, m.leader,
                    f"it is locked at {values[m.joint]:g} but its leader's value {leader:g} "
                    f"implies {m.multiplier:g} * {leader:g} + {m.offset:g} = {implied:g}; "
                    f"lock only '{m.leader}' (its mimic joints follow it)")
            values[m.joint] = implied
            del pending[m.joint]
            progress = True
    if pending:
        m = next(iter(pending.values()))
        leaders = []
        for p in pending.values():
            top = p
            while top.leader in pending:
                top = pending[top.leader]
            if top.leader not in leaders:
                leaders.append(top.leader)
        relation = f"{m.joint} = {m.multiplier:g} * {m.leader} + {m.offset:g}"
        if m.joint in explicit:
            reason = (f"{relation}, so it cannot be locked while '{m.leader}' moves; lock "
                      f"'{m.leader}' instead (its mimic joints are locked with it)")
        else:
            reason = (f"{relation}; ffct's plants use Pinocchio's forward dynamics (pin.aba), "
                      "which does not support mimic joints, and ffct will not turn a mimic "
                      "joint into an independent actuated joint; lock its leader, e.g. "
                      f"locked_joints={leaders!r} (the {len(pending)} mimic joint(s) "
                      "following them are then locked with them)")
        raise MimicJointError(m.joint, m.leader, reason)
    return values


def build_model(
    urdf: str | os.PathLike[str],
    base: str = "free-flyer",
    locked_joints: str | Iterable[str] | Mapping[str, float] = (),
) -> pin.Model:
    """The Pinocchio model of a URDF file, checked, repaired, with joints locked.

    See :func:`build_locked_model`, which also returns the joints locked.
    """
    return build_locked_model(urdf, base, locked_joints)[0]


def build_locked_model(
    urdf: str | os.PathLike[str],
    base: str = "free-flyer",
    locked_joints: str | Iterable[str] | Mapping[str, float] = (),
) -> tuple[pin.Model, dict[str, float]]:
    """The Pinocchio model of a URDF (or MJCF) file, and the joints locked in it.

    Args:
        urdf: Path to the URDF file, or to an MJCF file (:mod:`ffct.robot.mjcf`) (read,
            never modified; see
            :mod:`ffct.robot.urdf` for the checks and the repairs, each repair
            reported by a :class:`~ffct.errors.UrdfRepairWarning`).
        base: "free-flyer", "planar" or "fixed".
        locked_joints: A joint name, joint names (locked at 0), or ``{name: value}``
            in radians (metres for prismatic joints). Mimic joints are locked with
            their leaders (module docstring).

    Raises:
        BaseKindError: Unknown base kind.
        RobotFileError, UrdfError, LinkInertialError: A file that cannot be read.
        JointNotFoundError, ConfigurationError: Bad ``locked_joints``.
        MimicJointError: A mimic joint whose leader is not locked.

    Returns:
        ``(model, locked)``: the checked, repaired, reduced model, and every joint
        locked in it as ``{name: value}`` (those asked for and the mimic joints
        locked with them), for :attr:`Robot.locked`.
    """
    from ffct.robot.mjcf import is_mjcf, read_mjcf

    if base not in BASE_KINDS:
        raise BaseKindError(base, BASE_KINDS)
    values = locked_values(locked_joints)
    if is_mjcf(urdf):  # an MJCF file (a robot's recipe replays its file)
        read_mj = read_mjcf(urdf, base)
        full, mimics = read_mj.model, read_mj.mimics
        mimics = tuple(m for m in mimics if full.existJointName(m.joint)
                       and full.existJointName(m.leader))
    else:
        read = read_urdf(urdf, base)
        full, mimics = read.model, read.description.mimics
    for name in values:  # unknown names first: the mimic message would mislead
        if not full.existJointName(name):
            raise JointNotFoundError(name, full.names[1:], full.name)
    values = _lock_mimics(mimics, values)
    return lock_joints(full, values), values


def load_robot(
    urdf: str | os.PathLike[str],
    base: str = "free-flyer",
    *,
    endpoints: Mapping[str, str] | Sequence[str] | None = None,
    locked_joints: str | Iterable[str] | Mapping[str, float] = (),
    keep_joints: str | Iterable[str] = (),
    srdf: str | os.PathLike[str] | bool | None = None,
    gravity: bool = False,
    name: str | None = None,
) -> Robot:
    """Load a robot from a URDF (or MJCF) file, as a user would point its arms out.

    An MJCF file (``.xml`` or ``.mjcf`` with a ``<mujoco>`` root, e.g. a MuJoCo
    Menagerie robot) is read by :func:`ffct.robot.mjcf.read_mjcf` (its free joint is
    the body; joint equalities are mimic joints; actuators are not read, with a note)
    and goes through the same discovery and locking. A URDF is checked and repaired
    first (:mod:`ffct.robot.urdf`: errors name the element of the link or joint that
    is wrong; each repair gives one :class:`~ffct.errors.UrdfRepairWarning`). Then
    :mod:`ffct.robot.discovery` finds the arms and their endpoint frames (unless
    ``endpoints`` names them) and locks what the controllers should not move:
    grippers (mimic joints and the joints they follow, the fingers of a hand, a jaw),
    joints that move no mass off the arms, and, when the endpoints are discovered,
    the joints of chains that are not arms (heads, wheels). Each is locked at its
    SRDF posture value, else at zero (clipped into its limits), and
    :attr:`Robot.notes` says what was decided. Then the model is validated
    (:class:`~ffct.robot.model.Robot`): a moving joint left
    that moves no mass is refused with :class:`~ffct.errors.MasslessJointError`.

    Args:
        urdf: Path to the URDF file, or to an MJCF file.
        base: "free-flyer" (a 6-DoF root joint is added), "planar" (x, y, theta) or
            "fixed" (the root link is fixed to the world); an MJCF robot is
            "free-flyer" or "fixed".
        endpoints: Endpoint frames, ``{arm_name: frame}`` or a list of frames;
            default: discovered (:mod:`ffct.robot.discovery`).
        locked_joints: Joints to lock (grippers, heads): a name, names, or
            ``{name: value}`` in radians (metres for prismatic joints); mimic
            joints are locked with their leaders.
        keep_joints: Joints never locked automatically (a mimic joint kept, or its
            leader, is refused with :class:`~ffct.errors.MimicJointError`).
        srdf: The robot's SRDF (postures, end effectors): a path, ``None`` to find it
            (:func:`ffct.robot.srdf.find_srdf`; none for an MJCF), or ``False`` for none.
        gravity: Keep gravity (default zero gravity: free flight).
        name: Robot name; default the URDF's.

    Returns:
        The robot.

    Raises:
        BaseKindError: Unknown base kind.
        RobotFileError, UrdfError, LinkInertialError: Not a path, a missing,
            unreadable or malformed file (the message names the element), or a
            malformed SRDF.
        MimicJointError: A mimic joint whose leader is not locked.
        MasslessJointError: Moving joints that move no mass.
        PlanarModelError, EndpointError, FrameNotFoundError: See :class:`Robot`.
        JointNotFoundError, ConfigurationError, InvalidMassError: See :class:`Robot`.
    """
    if not isinstance(urdf, (str, os.PathLike)) or not isinstance(os.fspath(urdf), str):
        raise RobotFileError(repr(urdf), "expected the path of a URDF file (a str or "
                             f"os.PathLike), got {type(urdf).__name__}")
    from ffct.robot.discovery import describe_locks, plan_limbs
    from ffct.robot.mjcf import is_mjcf, read_mjcf
    from ffct.robot.recipe import RobotRecipe
    from ffct.robot.srdf import find_srdf, read_srdf

    if base not in BASE_KINDS:
        raise BaseKindError(base, BASE_KINDS)
    values = locked_values(locked_joints)
    keep = [keep_joints] if isinstance(keep_joints, str) else list(keep_joints)
    mjcf = is_mjcf(urdf)
    if mjcf:
        read_mj = read_mjcf(urdf, base)
        full, file_notes = read_mj.model, read_mj.notes
        file_mimics = tuple(m for m in read_mj.mimics if full.existJointName(m.joint)
                            and full.existJointName(m.leader))
    else:
        read = read_urdf(urdf, base)
        full, file_notes, file_mimics = read.model, (), read.description.mimics
    for joint in [*values, *keep]:  # unknown names first: the mimic message would mislead
        if not isinstance(joint, str) or not full.existJointName(joint):
            raise JointNotFoundError(str(joint), full.names[1:], full.name)
    if (srdf is None or srdf is True) and mjcf:
        description = None
    elif srdf is None or srdf is True:
        description = find_srdf(urdf)
    elif srdf is False:
        description = None
    else:
        description = read_srdf(srdf)
    mimics = [(m.joint, m.leader) for m in file_mimics]
    plan = plan_limbs(full, base, mimics=mimics, endpoints=endpoints, locked=values,
                      keep=keep, srdf=description)
    auto = {k: v for k, v in plan.locks.items() if k not in values}
    every = _lock_mimics(file_mimics, {**auto, **values})
    model = lock_joints(full, every)
    for frame, (joint, placement) in plan.frames.items():
        model.addFrame(pin.Frame(frame, model.getJointId(joint), placement,
                                 pin.FrameType.OP_FRAME))
    notes = [*file_notes, *plan.notes, *describe_locks(full, every, plan.reasons)]
    chosen = endpoints if endpoints is not None else list(plan.endpoints or ())
    robot = Robot(model, base, name=name, endpoints=chosen or None, source=str(urdf),
                  gravity=gravity, notes=notes, locked=every,
                  srdf=description.path if description is not None else None)
    robot.recipe = RobotRecipe.of_urdf(urdf, robot, frames=plan.frames)
    return robot


def relock(robot: Robot, locked_joints: str | Iterable[str] | Mapping[str, float] = (),
           endpoints: Mapping[str, str] | Sequence[str] | None = None) -> Robot:
    """``robot`` with more joints locked and/or other endpoints; its recipe follows.

    Args:
        robot: A robot without payloads (attach them afterwards).
        locked_joints: Joints of ``robot`` to lock, as for :func:`lock_joints`.
        endpoints: New endpoints (see :func:`load_robot`); ``None`` keeps the arms'
            endpoints where their frames remain.

    Raises:
        ConfigurationError: A robot with payloads, or a bad lock.
        JointNotFoundError: A joint ``robot`` does not have.
        EndpointError, FrameNotFoundError: Bad endpoints.
    """
    if robot.payloads:
        raise ConfigurationError("locked_joints", f"robot '{robot.name}' has payloads; lock "
                                 "joints and choose endpoints before attaching them")
    values = locked_values(locked_joints)
    model = lock_joints(robot.model, values) if values else robot.model
    names = [n for n in values if n not in robot.locked]
    source = robot.source + (f"; locked: {', '.join(names)}" if names else "")
    out = Robot(model, robot.base, name=robot.name, source=source,
                endpoints=robot.endpoints if endpoints is None else endpoints,
                gravity=robot.gravity, notes=robot.notes, locked={**robot.locked, **values},
                srdf=robot.srdf)
    if robot.recipe is not None:
        out.recipe = robot.recipe.rebuilt(out)
    return out
