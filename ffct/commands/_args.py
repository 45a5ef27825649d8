"""Argument types and the robot arguments shared by the ``ffct`` subcommands.

Each type converts one command-line value and rejects a bad one with a one-line
``argparse`` error (exit code 2) before the command computes anything. Nothing here
imports the library at module level (``ffct --help`` stays light).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ffct.cli import UsageError

if TYPE_CHECKING:
    import numpy as np

    from ffct.robot import Robot


def positive_float(text: str) -> float:
    """A finite number > 0 (durations [s], rates [Hz], factors)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be finite and > 0, got {text}")
    return value


def finite_float(text: str) -> float:
    """A finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return value


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def non_negative_int(text: str) -> int:
    """An integer >= 0 (seeds)."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1 (repetitions, points)."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text}")
    return value


#: Most local worker processes per core (each imports Pinocchio: about 100 MB).
JOBS_PER_CORE = 4


def jobs(text: str) -> int:
    """Worker processes: an integer from 1 to :data:`JOBS_PER_CORE` per core."""
    value = _integer(text)
    cores = os.cpu_count() or 1
    if value < 1:
        raise argparse.ArgumentTypeError(
            f"must be an integer >= 1 (this machine has {cores} cores), got {text}")
    if value > JOBS_PER_CORE * cores:
        raise argparse.ArgumentTypeError(
            f"must be at most {JOBS_PER_CORE * cores} ({JOBS_PER_CORE} per core; this machine "
            f"has {cores} cores, and each worker needs about 100 MB), got {text}")
    return value


def output_dir(text: str) -> Path:
    """An output folder that exists or can be created, and can be written.

    Refused: an empty name (it would mean the current folder), a NUL character, a
    name component longer than the file system allows (``NAME_MAX``, usually 255
    bytes) or a path longer than ``PATH_MAX``, an existing file, a symbolic link to
    nothing, a file on the way. Writability is checked by creating an unnamed
    temporary file in the folder, or in its nearest existing parent, so a read-only
    folder or file system is found before any work is done.
    """
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is an empty name; name a folder (it is "
                                         "created if needed), e.g. --out results, or "
                                         "--out . for the current folder")
    if "\0" in text:
        raise argparse.ArgumentTypeError(f"{text!r} contains a NUL character")
    path = Path(text).expanduser()
    _check_name_lengths(text, path)
    try:
        return _writable_folder(text, path)
    except OSError as exc:  # ELOOP, EACCES on the way...
        raise argparse.ArgumentTypeError(f"'{text}' cannot be used: {exc.strerror or exc}") \
            from None


def _writable_folder(text: str, path: Path) -> Path:
    if path.is_symlink() and not path.exists():
        raise argparse.ArgumentTypeError(f"'{text}' is a symbolic link to "
                                         f"'{os.readlink(path)}', which does not exist")
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"'{text}' is an existing file, not a folder; "
                                         "name a folder (it is created if needed)")
    probe = path.absolute()
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise argparse.ArgumentTypeError(f"'{text}' cannot be created: '{probe}' is a file")
    try:  # an unnamed file (O_TMPFILE on Linux): a kill leaves nothing behind
        with tempfile.TemporaryFile(prefix=".ffct-probe-", dir=probe):
            pass
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"'{text}' is not writable ({exc.strerror or exc} in '{probe}')") from None
    return path


def _check_name_lengths(text: str, path: Path) -> None:
    """Each component of ``path`` within ``NAME_MAX`` bytes, the whole within ``PATH_MAX``.

    Checked on the text, before anything is looked up (a lookup of a too-long name
    fails with ``ENAMETOOLONG``); the limits are those of the current folder's file
    system.
    """
    try:
        name_max = os.pathconf(".", "PC_NAME_MAX")
        path_max = os.pathconf(".", "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    try:
        os.fsencode(text)
    except UnicodeError:
        raise argparse.ArgumentTypeError(f"{text!r} cannot be encoded as a file name "
                                         f"({sys.getfilesystemencoding()})") from None
    for part in path.parts:
        size = len(os.fsencode(part))
        if size > name_max:
            shown = part if len(part) <= 24 else f"{part[:12]}...{part[-8:]}"
            raise argparse.ArgumentTypeError(
                f"'{shown}' in '{text[:40]}{'...' if len(text) > 40 else ''}' is {size} bytes "
                f"long; the file system allows names of at most {name_max} bytes")
    # the longest path a run writes: a staging folder and a file name inside
    size = len(os.fsencode(str(path.absolute()))) + 64
    if size > path_max:
        raise argparse.ArgumentTypeError(f"'{text[:40]}...' is too long: the files written "
                                         f"there would have paths over {path_max} bytes")


def add_out_argument(p: argparse.ArgumentParser, default: str, what: str) -> None:
    """``--out DIR`` (checked by :func:`output_dir`) and ``--quiet``."""
    p.add_argument("--out", type=output_dir, default=default, metavar="DIR",
                   help=f"output folder for {what}; a rerun replaces every file of the "
                        "previous run there (other files are kept)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (bars are drawn on stderr when it is a terminal)")
    p.set_defaults(claims_out=True)  # ffct.cli.main locks --out for the whole run


# ---------------------------------------------------------------------- robots
def add_body_motion_argument(p: argparse.ArgumentParser) -> None:
    """``--body-motion``: what the simplified controllers assume the body does."""
    from ffct.controllers import BODY_MOTIONS, DEFAULT_BODY_MOTION

    p.add_argument("--body-motion", default=None, choices=list(BODY_MOTIONS),
                   help="the simplified controllers' assumed body acceleration: zero = the "
                        "body frame does not accelerate in inertial space (the paper's Eq. "
                        "9), free-drift = the body's own torque-free motion, constant-twist "
                        f"= qdd_b = 0 in body axes (an ablation) (default: "
                        f"{DEFAULT_BODY_MOTION})")


class _RobotAction(argparse.Action):
    """Stores the robot of ``--robot`` or of a positional argument: one dest, both agree.

    With ``many`` (``ffct info``), every robot named either way is collected.
    """

    def __init__(self, *args: Any, many: bool = False, **kwargs: Any) -> None:
        self.many = many
        super().__init__(*args, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        names = [] if values is None else values if isinstance(values, list) else [values]
        if not names:
            return
        current = getattr(namespace, self.dest, None)
        if self.many:
            setattr(namespace, self.dest, [*(current or []), *names])
            return
        if current is not None and current != self.default and current != names[0]:
            raise argparse.ArgumentError(self, f"two robots given, '{current}' and "
                                         f"'{names[0]}'; name one (ROBOT or --robot ROBOT)")
        setattr(namespace, self.dest, names[0])


def add_robot_arguments(p: argparse.ArgumentParser, nargs: str | None = None,
                        default: str | None = None, many: bool = False,
                        purpose: str = "") -> None:
    """Arguments that select a robot: ``--robot``, base kind, endpoints, locked joints.

    Args:
        p: The subcommand's parser.
        nargs: ``nargs`` ("?" or "*") of a positional robot argument that also names
            the robot (``ffct sweep ROBOT``, as ``ffct sweep --robot ROBOT``); ``None``:
            ``--robot`` only.
        default: Default robot.
        many: Several robots (``--robot`` repeatable; ``args.robot`` is a list).
        purpose: What the robot is for, appended to ``--robot``'s help.
    """
    from ffct import catalog

    robots = (f"catalog robot ({', '.join(catalog.names())}, or spacecraft-<k>x7dof) or a "
              "URDF path")
    value = [] if many else default
    p.add_argument("--robot", dest="robot", default=value, metavar="ROBOT", many=many,
                   action=_RobotAction,
                   help=robots + (", repeatable" if many else "") + (f", {purpose}"
                                                                      if purpose else ""))
    if nargs is not None:
        p.add_argument("robot", nargs=nargs, default=value, metavar="ROBOT", many=many,
                       action=_RobotAction, help=f"the same as --robot ROBOT: {robots}")
    p.add_argument("--base", default=None, choices=["free-flyer", "planar", "fixed"],
                   help="base kind of a URDF path (default: free-flyer; catalog robots "
                        "know theirs)")
    p.add_argument("--endpoint", action="append", default=None, metavar="[ARM=]FRAME",
                   help="endpoint frame of an arm, repeatable (default: the catalog's "
                        "endpoints, or one per joint chain of a URDF)")
    p.add_argument("--lock", action="append", default=[], metavar="JOINT",
                   help="joint to lock at zero, repeatable")
    p.add_argument("--keep-joint", action="append", default=[], metavar="JOINT",
                   help="joint a URDF's loader must not lock automatically (grippers, "
                        "heads and wheels are locked, each listed in a note), repeatable")


def _endpoints(specs: Sequence[str] | None) -> dict[str, str] | list[str] | None:
    if not specs:
        return None
    pairs = [s.split("=", 1) if "=" in s else (None, s) for s in specs]
    if all(k for k, _ in pairs):
        return dict(pairs)  # type: ignore[arg-type]
    if any(k for k, _ in pairs):
        raise UsageError(f"--endpoint: name every arm (ARM=FRAME) or none, got {list(specs)}")
    return [f for _, f in pairs]


def robot_from_args(name: str | None, args: argparse.Namespace) -> Robot:
    """Load the robot that :func:`add_robot_arguments` describes.

    A catalog robot keeps its name (so its ready configuration applies) with the
    requested joints locked and endpoints replaced. The robot carries its recipe
    (:class:`~ffct.robot.recipe.RobotRecipe`), which runs record.

    Raises:
        UsageError: No robot named, or ``--base`` given for a catalog robot.
        UnknownRobotError: Neither a catalog robot nor an existing file (the message
            suggests the closest catalog names).
        JointNotFoundError, FrameNotFoundError, RobotFileError: From loading.
    """
    from ffct import catalog, spacecraft
    from ffct.robot import relock

    if not name:
        raise UsageError("no robot named; give one with --robot ROBOT (a catalog robot: "
                         f"{', '.join(catalog.names())}; or a URDF path)")
    endpoints = _endpoints(args.endpoint)
    locks = list(dict.fromkeys(args.lock))
    if name in catalog.CATALOG or spacecraft.parse_family_name(name) is not None:
        robot = catalog.load(name)
        if args.base is not None and args.base != robot.base:
            raise UsageError(f"--base {args.base}: '{name}' is a catalog robot with a "
                             f"{robot.base} base (--base applies to URDF paths)")
        if not locks and endpoints is None:
            return robot
        return relock(robot, locks, endpoints)
    keep = list(dict.fromkeys(getattr(args, "keep_joint", []) or []))
    srdf = getattr(args, "srdf", None)
    return catalog.load(name, base=args.base or "free-flyer", endpoints=endpoints,
                        locked_joints=locks, keep_joints=keep,
                        **({"srdf": srdf} if srdf else {}))


def replay_robot(args: argparse.Namespace,
                 recorded: Mapping[str, object] | None) -> Robot | None:
    """The robot ``--robot`` names to replay a recorded run on, or ``None``: the recorded one.

    ``--robot`` alone loads that robot with the run's recorded base, locked joints,
    endpoints and payloads (another copy or version of the run's file); with
    ``--base``, ``--lock`` or ``--endpoint`` those arguments alone describe it.

    Raises:
        UsageError: ``--base``, ``--lock`` or ``--endpoint`` without ``--robot``.
        RecipeError: A recorded recipe that is malformed.
        FfctError: From loading the robot.
    """
    from ffct.robot import RobotRecipe

    shaped = args.base is not None or args.lock or args.endpoint
    if args.robot is None:
        if shaped:
            raise UsageError("--base, --lock and --endpoint describe the robot of --robot; "
                             "without --robot the run's recorded robot is used as it was")
        return None
    if recorded is None or shaped:
        return robot_from_args(args.robot, args)
    return RobotRecipe.from_dict(recorded).with_source(args.robot).load()


def parse_vector(text: str, what: str) -> np.ndarray:
    """Numbers separated by commas or spaces, as a float array.

    Raises:
        UsageError: Something that is not a finite number.
    """
    import numpy as np

    parts = text.replace(",", " ").split()
    try:
        values = np.array([float(x) for x in parts])
    except ValueError:
        raise UsageError(f"{what} expects numbers separated by commas, got {text!r}") from None
    if not parts or not np.all(np.isfinite(values)):
        raise UsageError(f"{what} expects finite numbers separated by commas, got {text!r}")
    return values


def parse_angles(text: str, what: str) -> dict[str, float]:
    """``name=deg,name=deg`` as ``{name: degrees}``.

    Raises:
        UsageError: A malformed pair or a value that is not a finite number.
    """
    angles = {}
    for part in filter(None, (s.strip() for s in text.split(","))):
        joint, sep, value = part.partition("=")
        try:
            degrees = float(value)
        except ValueError:
            degrees = math.nan
        if not sep or not joint.strip() or not math.isfinite(degrees):
            raise UsageError(f"{what} expects JOINT=DEGREES pairs separated by commas, got "
                             f"{part!r}")
        angles[joint.strip()] = degrees
    if not angles:
        raise UsageError(f"{what} expects JOINT=DEGREES pairs separated by commas, got "
                         f"{text!r}")
    return angles


def configuration_from_args(robot: Robot, q: str | None, angles: str | None) -> np.ndarray:
    """The configuration of ``--q`` (a full vector) or else ``--angles`` (from the ready one).

    Raises:
        UsageError: Malformed values.
        ConfigurationError, JointNotFoundError: A vector of the wrong size or with a
            non-unit body orientation; an unknown joint.
    """
    if q is not None:
        return check_within_limits(robot, robot.check_q(parse_vector(q, "--q"), "--q"), "--q")
    ready = default_configuration(robot)
    if angles is None:
        return ready
    named = parse_angles(angles, "--angles")
    return check_within_limits(robot, robot.q_from_angles(named, degrees=True, q0=ready),
                               "--angles", named)


#: Largest magnitude accepted where the robot sets no limit: a continuous or unlimited
#: revolute joint's angle [deg] (ten turns; beyond, it is a unit slip, and the angle's
#: sine and cosine lose every digit), an unlimited prismatic joint's or the body's
#: position [m].
UNLIMITED_ANGLE_DEG = 3600.0
UNLIMITED_TRAVEL_M = 1e6
#: How far past a limit a start may lie [rad or m]: URDFs round their limits
#: (``3.14159265`` for pi), and 180 deg on a +-pi joint is within them.
LIMIT_TOLERANCE = 1e-5


def check_within_limits(robot: Robot, q: np.ndarray, flag: str,
                        angles: dict[str, float] | None = None) -> np.ndarray:
    """Refuse a start outside the joint limits of the robot's model (its URDF's).

    A 1-DoF joint with finite limits must lie within them (give or take
    :data:`LIMIT_TOLERANCE`); where there are none (a
    continuous joint, a limit of +-1.8e308 as Pinocchio stores "no limit"), angles
    up to :data:`UNLIMITED_ANGLE_DEG` and positions up to :data:`UNLIMITED_TRAVEL_M`
    are accepted (a continuous joint's angle is then used modulo a turn), the body's
    position too.

    Args:
        robot: The robot.
        q: The configuration.
        flag: The option it came from (for messages).
        angles: ``--angles`` as given (degrees): only these joints are checked (the
            others keep the ready configuration's values).

    Raises:
        ConfigurationError: Naming the joint, its value and its limits.
    """
    import numpy as np

    from ffct.errors import ConfigurationError

    m = robot.model
    for j in range(1, m.njoints):
        name = m.names[j]
        if angles is not None and name not in angles:
            continue
        i, nq = m.idx_qs[j], m.nqs[j]
        if j == robot.body_joint_id:
            position = q[i:i + (2 if robot.base == "planar" else 3)]
            if np.max(np.abs(position), initial=0.0) > UNLIMITED_TRAVEL_M:
                raise ConfigurationError(flag, f"the body position {position.tolist()} m is "
                                         f"more than {UNLIMITED_TRAVEL_M:g} m from the origin")
            continue
        prismatic = m.joints[j].shortname().removeprefix("JointModel").startswith("P")
        if nq == 2 and m.nvs[j] == 1:  # continuous: (cos, sin)
            given = None if angles is None else angles[name]
            if given is not None and abs(given) > UNLIMITED_ANGLE_DEG:
                raise ConfigurationError(flag, f"joint '{name}' (continuous) at {given:g} deg: "
                                         f"more than {UNLIMITED_ANGLE_DEG:g} deg (ten turns); "
                                         "give the angle in degrees, within a turn")
            continue
        if nq != 1:
            continue
        lo, hi, value = float(m.lowerPositionLimit[i]), float(m.upperPositionLimit[i]), float(q[i])
        unit, scale = ("m", 1.0) if prismatic else ("deg", 180.0 / math.pi)
        limited = -1e300 < lo <= hi < 1e300
        if limited:
            if not lo - LIMIT_TOLERANCE <= value <= hi + LIMIT_TOLERANCE:
                raise ConfigurationError(
                    flag, f"joint '{name}' at {value * scale:.6g} {unit} is outside its limits "
                    f"[{lo * scale:.6g}, {hi * scale:.6g}] {unit} (from the robot's URDF); "
                    "choose a value within them")
        elif abs(value) > (UNLIMITED_TRAVEL_M if prismatic else math.radians(UNLIMITED_ANGLE_DEG)):
            bound = UNLIMITED_TRAVEL_M if prismatic else UNLIMITED_ANGLE_DEG
            raise ConfigurationError(flag, f"joint '{name}' (no limits) at {value * scale:.6g} "
                                     f"{unit}: more than {bound:g} {unit}")
    return q


def default_configuration(robot: Robot) -> np.ndarray:
    """A robot's configuration when none is given.

    The catalog's ready one, else a well-conditioned start
    (:func:`ffct.simulation.scenarios.sizing.default_start`).
    """
    from ffct.catalog import has_ready_configuration, ready_configuration

    if has_ready_configuration(robot):
        return ready_configuration(robot)
    from ffct.simulation.scenarios.sizing import default_start

    return default_start(robot).q


def describe_configuration(robot: Robot, q: np.ndarray) -> str:
    """The joint angles of ``q`` as ``--angles`` would take them (degrees)."""
    m = robot.model
    parts = []
    for j in range(1, m.njoints):
        if j == robot.body_joint_id or m.nqs[j] != 1:
            continue
        value = float(q[m.idx_qs[j]])
        prismatic = m.joints[j].shortname().removeprefix("JointModel").startswith("P")
        parts.append(f"{m.names[j]}={value:.6g}" if prismatic else
                     f"{m.names[j]}={math.degrees(value):.4g}")
    return ",".join(parts) or "(no joints)"


def arguments_record(args: argparse.Namespace) -> dict[str, object]:
    """Every argument of a run (and its command line), for metrics files and reports."""
    record: dict[str, object] = {"command_line": getattr(args, "command_line", None),
                                 "explicit_command": getattr(args, "explicit_command", None)}
    for key, value in sorted(vars(args).items()):
        if key in ("handler", "parser", "command_line", "explicit_command", "claims_out"):
            continue
        record[key] = str(value) if isinstance(value, Path) else value
    return record
