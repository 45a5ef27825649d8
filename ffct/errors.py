"""Exceptions raised by ffct.

Every error ffct raises on purpose derives from :class:`FfctError`, so a control
loop can catch one type. Subclasses carry the offending value and, where there is a
finite set of valid alternatives, list them in the message.
"""

from __future__ import annotations

import difflib
import functools
from collections.abc import Iterable


def suggestion(name: object, valid: Iterable[object], n: int = 3) -> str:
    """``"did you mean 'x'? "`` for the valid names closest to ``name``, or ``""``.

    Names are compared without case by ``difflib``'s similarity ratio (at least 0.6,
    and within 0.1 of the best match, at most ``n``); a name that another contains
    (``'panda'`` in ``'panda-spacecraft'``) is suggested too. Meant to precede the
    list of valid names in a message: ``f"...; {hint}kinds are: ..."``.

    Args:
        name: The name that was not found.
        valid: The names that exist.
        n: At most this many suggestions.
    """
    text = str(name).lower()
    scores: dict[str, float] = {}
    for v in dict.fromkeys(str(v) for v in valid):
        low = v.lower()
        ratio = difflib.SequenceMatcher(None, text, low).ratio()
        if len(text) >= 3 and text in low:
            ratio = max(ratio, 0.6)
        if ratio >= 0.6 and v != str(name):
            scores[v] = ratio
    if not scores:
        return ""
    best = max(scores.values())
    close = sorted((v for v, r in scores.items() if r >= best - 0.1),
                   key=lambda v: -scores[v])[:n]
    names = [repr(v) for v in close]
    listed = names[0] if len(names) == 1 else f"{', '.join(names[:-1])} or {names[-1]}"
    return f"did you mean {listed}? "


def _names(valid: Iterable[str], limit: int = 40) -> str:
    names = sorted(dict.fromkeys(str(v) for v in valid))
    shown = ", ".join(repr(n) for n in names[:limit])
    if len(names) > limit:
        shown += f", ... ({len(names) - limit} more)"
    return shown or "(none)"


def _rebuild(cls: type[FfctError], args: tuple, kwargs: dict, state: dict) -> FfctError:
    """Recreate a pickled ffct error from its constructor arguments and attributes."""
    err = cls(*args, **kwargs)
    err.__dict__.update(state)
    return err


class FfctError(Exception):
    """Root of every exception raised by ffct.

    Errors pickle with the arguments they were built from (subclasses have their own
    constructors), so an error raised in a worker process of a sweep or Monte Carlo
    reaches the caller as itself.
    """

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        init = cls.__dict__.get("__init__")
        if init is None:
            return

        @functools.wraps(init)
        def recording_init(self: FfctError, *args: object, **kw: object) -> None:
            self.__dict__.setdefault("_init_args", (args, kw))  # the outermost call's
            init(self, *args, **kw)

        cls.__init__ = recording_init  # type: ignore[method-assign]

    def __reduce__(self) -> tuple:
        args, kwargs = self.__dict__.get("_init_args", (self.args, {}))
        state = {k: v for k, v in self.__dict__.items() if k != "_init_args"}
        return (_rebuild, (type(self), args, kwargs, state))


class RobotFileError(FfctError, OSError):
    """A robot description file is missing, unreadable or malformed."""

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"cannot load robot description '{path}': {reason}")


class UrdfError(RobotFileError):
    """A URDF element that is wrong and cannot be repaired.

    Attributes:
        element: The element, e.g. ``"joint 'j1' <axis>"`` or ``"link 'l1'"``.
    """

    def __init__(self, path: str, element: str, reason: str) -> None:
        self.element = element
        super().__init__(path, f"{element}: {reason}")


class RobotFileChangedError(RobotFileError):
    """A recorded robot's URDF file that changed since the run, or is gone.

    Raised when a run's robot is rebuilt from its recipe
    (:meth:`ffct.robot.recipe.RobotRecipe.load`) and the file's SHA-256 is not the
    one recorded: the run's configurations may not fit the file any more.

    Attributes:
        recorded: The SHA-256 recorded with the run (hex).
        current: The file's SHA-256 now (hex), ``None`` if the file is gone.
    """

    def __init__(self, path: str, recorded: str, current: str | None) -> None:
        self.recorded = recorded
        self.current = current
        if current is None:
            reason = ("the file the run was recorded with is gone; name the robot to use with "
                      "--robot (robot= in Python)")
        else:
            reason = (f"it changed since the run was recorded (sha256 {recorded[:12]}... then, "
                      f"{current[:12]}... now); to use it anyway, or another robot, name it "
                      "with --robot (robot= in Python)")
        super().__init__(path, reason)


class RecipeError(FfctError, ValueError):
    """A robot recipe (a run's record of its robot) that is malformed or does not replay."""


class UnknownRobotError(FfctError, KeyError):
    """A robot name that is not in the catalog nor in example-robot-data, and not a file.

    Attributes:
        name: The name given.
        valid: The catalog robots (listed in the message).
        others: Other names that load (example-robot-data robots, URDF files near the
            path the name would be): suggested when close, not listed.
    """

    def __init__(self, name: str, valid: Iterable[str], others: Iterable[str] = ()) -> None:
        self.name = name
        self.valid = tuple(valid)
        self.others = tuple(others)
        super().__init__(
            f"robot '{name}' is not a catalog robot, an example-robot-data robot or an "
            "existing URDF file; "
            f"{suggestion(name, self.valid + self.others)}catalog robots are: "
            f"{_names(self.valid)}"
        )

    def __str__(self) -> str:  # KeyError would print the message in quotes
        return str(self.args[0])


class BaseKindError(FfctError, ValueError):
    """An unknown base kind, or a base kind the model does not support."""

    def __init__(self, base: object, valid: Iterable[str], reason: str | None = None) -> None:
        self.base = base
        self.valid = tuple(valid)
        msg = reason or f"unknown base kind {base!r}"
        super().__init__(f"{msg}; valid base kinds are: {_names(self.valid)}")


class PlanarModelError(FfctError, ValueError):
    """A planar base was asked for, but some joints move out of the x-y plane."""

    def __init__(self, joints: Iterable[str]) -> None:
        self.joints = tuple(joints)
        super().__init__(
            "base='planar' needs every joint to act in the x-y plane (revolute about z, "
            f"prismatic along x or y); these joints do not: {', '.join(self.joints)}"
        )


class NameNotFoundError(FfctError, KeyError):
    """A frame, joint or arm name that the robot does not have."""

    kind = "name"

    def __init__(self, name: str, valid: Iterable[str], robot: str = "") -> None:
        self.name = name
        self.valid = tuple(valid)
        where = f" in robot '{robot}'" if robot else ""
        super().__init__(f"{self.kind} '{name}' not found{where}; "
                         f"{suggestion(name, self.valid)}{self.kind}s are: "
                         f"{_names(self.valid)}")

    def __str__(self) -> str:
        return str(self.args[0])


class FrameNotFoundError(NameNotFoundError):
    """A frame name that the model does not have."""

    kind = "frame"


class JointNotFoundError(NameNotFoundError):
    """A joint name that the model does not have."""

    kind = "joint"


class ArmNotFoundError(NameNotFoundError):
    """An arm name that the robot does not have."""

    kind = "arm"


class EndpointError(FfctError, ValueError):
    """Arms or endpoint frames that cannot be determined or are inconsistent."""


class InvalidMassError(FfctError, ValueError):
    """A non-positive mass or scale factor, or an inertia that is not positive definite."""


class LinkInertialError(InvalidMassError):
    """A link's mass properties in a URDF that are missing, unreadable or unphysical.

    Attributes:
        path: The URDF file.
        link: The link's name.
        joint: The joint that moves the link (``"root_joint"`` for the body of a
            floating robot, ``""`` for a link fixed to the world).
    """

    def __init__(self, path: str, link: str, joint: str, reason: str) -> None:
        self.path = path
        self.link = link
        self.joint = joint
        where = f"moved by joint '{joint}'" if joint else "fixed to the world"
        super().__init__(f"'{path}': link '{link}' ({where}): {reason}")


class MasslessJointError(InvalidMassError):
    """Moving joints that move no mass: the forward dynamics would divide by zero.

    Attributes:
        joints: The joints' names.
    """

    def __init__(self, robot: str, joints: Iterable[str]) -> None:
        self.joints = tuple(joints)
        names = ", ".join(f"'{j}'" for j in self.joints)
        super().__init__(
            f"robot '{robot}': joint(s) {names} move no mass (every link they carry has "
            "zero mass, or no inertia about their axes), so the joint-space mass matrix is "
            "singular: forward dynamics (pin.aba) divides by zero and no torque can "
            f"accelerate them; lock them (locked_joints={list(self.joints)!r}) or give "
            "their links mass and inertia")


class MimicJointError(FfctError, ValueError):
    """A mimic joint that ffct cannot honour as the URDF asks.

    Attributes:
        joint: The mimic joint.
        leader: The joint it follows.
    """

    def __init__(self, joint: str, leader: str, reason: str) -> None:
        self.joint = joint
        self.leader = leader
        super().__init__(f"joint '{joint}' mimics joint '{leader}': {reason}")


class ConfigurationError(FfctError, ValueError):
    """A configuration, velocity or acceleration vector of the wrong size or not finite."""

    def __init__(self, what: str, reason: str) -> None:
        self.what = what
        self.reason = reason
        super().__init__(f"{what}: {reason}")


class MissingExtraError(FfctError, ImportError):
    """A feature needs an optional extra that is not installed (the message says which)."""

    def __init__(self, feature: str, package: str, extra: str) -> None:
        self.feature = feature
        self.package = package
        self.extra = extra
        super().__init__(f"{feature} needs the '{package}' package: pip install "
                         f"'ffct[{extra}]'")


class MujocoModelError(FfctError, ValueError):
    """A robot that MuJoCo cannot compile, or whose compiled model is not the robot's."""

    def __init__(self, robot: str, reason: str) -> None:
        self.robot = robot
        self.reason = reason
        super().__init__(f"MuJoCo model of '{robot}': {reason}")


class TaskError(FfctError, ValueError):
    """A task set that cannot be solved as specified (over-determined, unknown kind...)."""


class SingularConfigurationError(FfctError, ArithmeticError):
    """The matrix a controller must solve is (nearly) singular.

    Attributes:
        condition_number: Estimated 1-norm condition number of the matrix.
        limit: The largest condition number the controller accepts.
    """

    def __init__(self, what: str, condition_number: float, limit: float) -> None:
        self.condition_number = condition_number
        self.limit = limit
        super().__init__(
            f"{what} is singular or nearly so (condition number {condition_number:.3g} > "
            f"limit {limit:.3g}); move away from the singular configuration, or construct "
            "the controller with damping > 0 for damped least squares"
        )


class InfeasibleError(FfctError, ArithmeticError):
    """A QP with limits has no solution that meets the task exactly."""


class AnalysisError(FfctError, ValueError):
    """An open-loop analysis, sweep or report that cannot be carried out as asked."""


class NotAffineError(AnalysisError):
    """The desired-to-actual acceleration map is not affine, so T and f_NL do not exist.

    Attributes:
        controller: Name of the controller.
        residual: Mismatch at the check point [m/s^2].
        tolerance: The accepted mismatch [m/s^2].
    """

    def __init__(self, controller: str, residual: float, tolerance: float) -> None:
        self.controller = controller
        self.residual = residual
        self.tolerance = tolerance
        super().__init__(
            f"the {controller} controller's open-loop map is not affine in a_des (mismatch "
            f"{residual:.3g} > {tolerance:.3g} at the check point); T and f_NL (Eq. 14) exist "
            "only for controllers without limits, or with limits that are inactive")


class ClosedFormUnavailableError(AnalysisError):
    """No closed-form T for this controller; the forward-dynamics method still applies."""

    def __init__(self, controller: str, reason: str) -> None:
        self.controller = controller
        self.reason = reason
        super().__init__(f"no closed-form T for the {controller} controller: {reason}")


class SweepFileError(AnalysisError, OSError):
    """A sweep CSV file that is missing or not in the format ffct writes."""

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"cannot read sweep file '{path}': {reason}")


class ComposeError(FfctError, ValueError):
    """A compose specification (``ffct compose``, :func:`ffct.compose`) that cannot be built.

    Attributes:
        where: What is wrong, e.g. ``"bus.mass"``, ``"arm 2 ('kinova').xyz"`` or the
            specification file.
        reason: Why, with the valid alternatives where there is a finite set.
    """

    def __init__(self, where: str, reason: str) -> None:
        self.where = where
        self.reason = reason
        super().__init__(f"{where}: {reason}")


class ExecutorError(FfctError, ValueError):
    """An executor specification that cannot be used (bad jobs, missing Dask)."""


class GraspError(FfctError, ValueError):
    """A grasp that cannot be built or does not hold.

    Bad grasp frames or kinds, grasp points too close together, or a configuration
    in which the hands are not where the grasp places them.
    """


class SimulationDivergedError(FfctError, ArithmeticError):
    """A closed-loop run stopped because it diverged.

    Attributes:
        time: Simulated time at which the divergence was detected [s].
        quantity: What diverged, e.g. "position error of 'right endpoint (circle)'".
        value: Its value at ``time`` (in the quantity's unit; NaN if non-finite).
        reason: Which criterion fired, in words.
        log: The run up to ``time`` (a :class:`~ffct.simulation.simulator.SimulationLog`),
            for plotting what went wrong; ``None`` if not available.
    """

    def __init__(self, time: float, quantity: str, value: float, reason: str,
                 log: object | None = None) -> None:
        self.time = time
        self.quantity = quantity
        self.value = value
        self.reason = reason
        self.log = log
        super().__init__(
            f"the simulation diverged at t = {time:.3f} s: the {quantity} {reason}; the "
            "closed loop is unstable or the integration is: lower the gains or raise the "
            "control rate (the PD loop needs a control rate well above its bandwidth), "
            "check the torque limits and the controller's model, or raise the physics rate")


class OutputFolderError(FfctError, OSError):
    """An output folder that ffct cannot write a run into as it stands.

    Attributes:
        path: The folder.
        reason: What is wrong, and what to do.
    """

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"output folder '{path}': {reason}")

    def __str__(self) -> str:  # OSError would format a one-argument error as is: keep it so
        return str(self.args[0])


class OutputFolderBusyError(OutputFolderError):
    """Another ffct run holds the output folder (its lock file is locked).

    Attributes:
        holder: Who holds it, as the lock file says (``"pid 1234, ffct simulate"``).
    """

    def __init__(self, path: str, holder: str) -> None:
        self.holder = holder
        super().__init__(path, f"in use by another ffct run ({holder}); wait until it "
                               "finishes, or choose another --out")


class LogFileError(FfctError, ValueError):
    """A file that is not a simulation log written by ffct (or is damaged).

    Attributes:
        path: The file.
        reason: What is wrong with it.
    """

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"'{path}' is not a simulation log written by ffct simulate: "
                         f"{reason}")


class ControllerStopError(SimulationDivergedError):
    """A run stopped because its controller was driving it to a blow-up.

    Raised by :mod:`ffct.simulation.watch`; the subclasses say how, each names the
    controller and a fix.

    Attributes:
        controller: The controller's name.
        joint_speeds: The fastest joints' speeds then, ``{joint: rad/s or m/s}``.
        fix: What to change, in words.
    """

    def _stopped(self, message: str, time: float, controller: str,
                 joint_speeds: dict[str, float], fix: str, quantity: str, value: float,
                 reason: str, log: object | None) -> None:
        self.controller = controller
        self.joint_speeds = dict(joint_speeds)
        self.fix = fix
        FfctError.__init__(self, f"{message}; fastest joints {_speeds(joint_speeds)}; {fix}")
        self.time, self.quantity, self.value, self.reason, self.log = (time, quantity, value,
                                                                       reason, log)


class DynamicSingularityError(ControllerStopError):
    """A run stopped because its controller's equation was becoming singular.

    A dynamic singularity of the free-floating system (or a kinematic one of an
    arm): the motion asked for needs joint and body rates that grow without bound.
    Raised before the state overflows, with what the controller saw.

    Attributes:
        tasks: The controller's tasks' labels ("tool0[pose]").
        condition_number: The equation's condition number when the run stopped.
        start_condition: The same at the start of the run.
    """

    def __init__(self, time: float, controller: str, tasks: Iterable[str],
                 condition_number: float, start_condition: float,
                 joint_speeds: dict[str, float], fix: str, log: object | None = None) -> None:
        self.tasks = tuple(tasks)
        self.condition_number = condition_number
        self.start_condition = start_condition
        self._stopped(f"the {controller} controller reached a dynamic singularity at t = "
                      f"{time:.3f} s tracking {', '.join(self.tasks)}: the condition number of "
                      f"its equation rose to {condition_number:.3g} ({start_condition:.3g} at "
                      "the start)", time, controller, joint_speeds, fix, "condition number",
                      condition_number, f"rose to {condition_number:.3g}", log)


class ControlInstabilityError(ControllerStopError):
    """A run stopped because its controller drove the robot unstably.

    The energy or the tracking error grew, or the motion ran away, while the
    controller's equation stayed well conditioned: the controller's model is too far
    from the robot (a simplified controller on a light body), or the sampling is too
    slow for the motion.

    Attributes:
        what: What was seen (energy or error growth, a runaway).
    """

    def __init__(self, time: float, controller: str, what: str,
                 joint_speeds: dict[str, float], fix: str, log: object | None = None) -> None:
        self.what = what
        self._stopped(f"the {controller} controller lost stability at t = {time:.3f} s: {what}",
                      time, controller, joint_speeds, fix, what,
                      max(joint_speeds.values(), default=float("nan")), what, log)


class JointSpeedLimitError(ControllerStopError):
    """A run stopped because a joint moved faster than its URDF velocity limit.

    The motion asked for needs joint rates the robot does not have (a demand too
    large or too fast, or a configuration near a singularity), or the controller
    drives the joints away from the motion asked for.

    Attributes:
        joint: The joint furthest over its limit.
        speed: Its speed [rad/s or m/s].
        limit: Its velocity limit (the URDF's, or ffct's default where it gives none).
        condition_number: The controller equation's condition number then.
        start_condition: The same at the start of the run.
    """

    def __init__(self, time: float, controller: str, joint: str, speed: float, limit: float,
                 unit: str, condition_number: float, start_condition: float,
                 joint_speeds: dict[str, float], fix: str, log: object | None = None,
                 source: str = "URDF") -> None:
        self.joint, self.speed, self.limit = joint, speed, limit
        self.condition_number = condition_number
        self.start_condition = start_condition
        self._stopped(f"at t = {time:.3f} s the {controller} controller drives joint {joint} "
                      f"at {speed:.3g} {unit}, above its velocity limit {limit:.3g} {unit} "
                      f"({source}); condition number {condition_number:.3g} "
                      f"({start_condition:.3g} at the start)", time, controller,
                      joint_speeds, fix, f"speed of joint {joint}", speed,
                      f"exceeds its velocity limit {limit:.3g} {unit}", log)


def _speeds(speeds: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.3g}" for k, v in speeds.items()) or "(none)"


class FfctWarning(UserWarning):
    """Root of every warning ffct issues (filter them with this category)."""


class UrdfRepairWarning(FfctWarning):
    """A defect in a URDF file that ffct repaired while loading it (the file is unchanged)."""


class SaturationWarning(FfctWarning):
    """Actuators saturated in a large fraction of a run's control samples."""


class SampledLoopWarning(FfctWarning):
    """The feedback gains make the sampled loop unstable at the chosen control rate."""


class ModelErrorWarning(FfctWarning):
    """A simplified controller's model is far from the robot it controls.

    Issued once per controller, when its a-priori indicator
    (:class:`~ffct.controllers.simplified.ArmInertiaRatio`) first exceeds the
    threshold: the body is too light for its accelerations to be neglected.
    """


class NativeUnavailableWarning(FfctWarning, RuntimeWarning):
    """The compiled step is not available; every controller uses the numpy/scipy path.

    Issued once per process, by the first controller built (``ffct._native``), with the
    reason: no C++ compiler when the package was built, a pin whose minor version
    differs from the one it was built against, or ``FFCT_NATIVE=0``.
    """
