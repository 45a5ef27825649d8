"""Mass sweeps of the open-loop error ``T`` (the paper's Figs. 1 and 2), for any robot.

A sweep scales one group of masses of a robot by log-spaced factors (default
1e-3 .. 1e3, 61 points), optionally at each configuration of a grid, and computes
``T`` and ``f_NL`` (Eq. 14, :mod:`ffct.analysis.open_loop`) at every point::

    setup = OpenLoopSetup(robot, tasks, q)          # what is analysed, and where
    result = mass_sweep(setup, "body", executor=2)  # 61 points on 2 processes
    result.to_csv("fig1.csv"); result.select("right_tip").within(0.03)

Parameters (:data:`PARAMETERS`): ``body`` scales the body's mass and rotational
inertia together (the paper's "base mass (and inertia)", Fig. 1); ``body-mass`` and
``body-inertia`` scale one of them; ``payload`` scales every attached payload (Fig.
2); ``arms`` scales every arm link. By default the controller knows the scaled
masses (the only error is its model simplification, as in the paper);
``controller_knows_masses=False`` keeps the controller on the nominal robot, which
turns the sweep into a mass-uncertainty study.

Work is split into chunks of points and run through an :class:`ffct.executor.Executor`
(serial, local processes, or a Dask cluster); results do not depend on the executor.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import product
from types import MappingProxyType

import numpy as np

from ffct.analysis.open_loop import OpenLoopError, closed_form_error, open_loop_error
from ffct.analysis.sweep_result import SweepResult
from ffct.controllers import make_controller
from ffct.errors import (
    AnalysisError,
    ConfigurationError,
    InvalidMassError,
    SingularConfigurationError,
)
from ffct.executor import Progress, as_executor, chunk, chunk_progress
from ffct.robot import Robot
from ffct.robot.inertia import make_inertia
from ffct.simulation.plant import FreeFloatingPlant, Plant
from ffct.tasks import EndpointTask, endpoint_tasks

__all__ = [
    "PARAMETERS",
    "OpenLoopSetup",
    "SweepResult",
    "configuration_grid",
    "default_factors",
    "mass_sweep",
    "scaled_robot",
]

#: Mass groups a sweep can scale, with what each factor multiplies.
PARAMETERS: Mapping[str, str] = MappingProxyType({
    "body": "body mass and rotational inertia (the paper's Fig. 1)",
    "body-mass": "body mass only (rotational inertia about its centre of mass kept)",
    "body-inertia": "body rotational inertia only (mass kept)",
    "payload": "mass and inertia of every payload (the paper's Fig. 2)",
    "arms": "mass and inertia of every arm link",
})

METHODS = ("forward-dynamics", "closed-form")


def default_factors(points: int = 61, low: float = 1e-3, high: float = 1e3) -> np.ndarray:
    """Log-spaced factors from ``low`` to ``high``; an odd count over 1e-3..1e3 includes 1.

    Raises:
        AnalysisError: Fewer than 2 points or a non-positive or inverted range.
    """
    if points < 2 or not (0 < low < high):
        raise AnalysisError(f"a sweep needs >= 2 points over 0 < low < high, got {points} "
                            f"points over [{low}, {high}]")
    return np.logspace(math.log10(low), math.log10(high), int(points))


def _scale_body_joint(robot: Robot, mass: float, inertia: float) -> Robot:
    """The robot with its body joint's mass and rotational inertia scaled separately.

    Anything rigidly attached to the body (a payload on a body frame) scales with
    it; payload bookkeeping is dropped (the payload inertias stay in the model).
    """
    model = robot.model.copy()
    body = model.inertias[robot.body_joint_id]
    model.inertias[robot.body_joint_id] = make_inertia(body.mass * mass, body.lever,
                                                       body.inertia * inertia)
    return Robot(model, robot.base, name=robot.name, endpoints=robot.endpoints,
                 source=robot.source, gravity=robot.gravity)


def scaled_robot(robot: Robot, parameter: str, factor: float) -> Robot:
    """The robot with the mass group ``parameter`` scaled by ``factor``.

    Raises:
        AnalysisError: Unknown parameter, or ``payload`` on a robot without payloads.
        InvalidMassError: A non-positive factor, or a body factor on a fixed base.
    """
    if parameter not in PARAMETERS:
        raise AnalysisError(f"unknown sweep parameter {parameter!r}; parameters are: "
                            f"{', '.join(PARAMETERS)}")
    if not (math.isfinite(factor) and factor > 0):
        raise InvalidMassError(f"mass factor must be positive and finite, got {factor!r}")
    if parameter == "payload":
        if not robot.payloads:
            raise AnalysisError(f"robot '{robot.name}' has no payload to scale; attach one "
                                "with robot.with_payload(frame, mass)")
        return robot.with_scaled_masses(payload=factor)
    if parameter == "arms":
        return robot.with_scaled_masses(arms=factor)
    if robot.base == "fixed":
        raise InvalidMassError(f"robot '{robot.name}' has a fixed base: no body mass to scale")
    if parameter == "body":
        return robot.with_scaled_masses(body=factor)
    if parameter == "body-mass":
        return _scale_body_joint(robot, factor, 1.0)
    return _scale_body_joint(robot, 1.0, factor)


@dataclass(frozen=True, eq=False)
class OpenLoopSetup:
    """What an open-loop analysis evaluates: robot, tasks, controller and state.

    Attributes:
        robot: The nominal robot (sweeps scale copies of it).
        tasks: Endpoint tasks; default one per arm (:func:`ffct.tasks.endpoint_tasks`).
        q: Configuration (nq,); default the catalog's ready configuration.
        v: Velocity (nv,); default zero (then ``f_NL = 0`` without gravity).
        controller: Controller name (:data:`ffct.controllers.CONTROLLERS`).
        options: Keyword arguments of the controller.
        plant: Builds the truth model from the true robot (picklable; default
            :class:`~ffct.simulation.plant.FreeFloatingPlant`).
        controller_knows_masses: The controller models the true (scaled) robot;
            ``False``: it keeps the nominal robot.
        method: ``"forward-dynamics"`` (generic) or ``"closed-form"``.
    """

    robot: Robot
    tasks: tuple[EndpointTask, ...] = ()
    q: np.ndarray | None = None
    v: np.ndarray | None = None
    controller: str = "simplified"
    options: Mapping[str, object] = field(default_factory=dict)
    plant: Callable[[Robot], Plant] = FreeFloatingPlant
    controller_knows_masses: bool = True
    method: str = "forward-dynamics"

    def __post_init__(self) -> None:
        """Fill the defaults and validate (tasks bind, state sizes, method)."""
        from ffct.catalog import ready_configuration

        if self.method not in METHODS:
            raise AnalysisError(f"unknown method {self.method!r}; methods are: "
                                f"{', '.join(METHODS)}")
        tasks = tuple(self.tasks) or tuple(endpoint_tasks(self.robot))
        object.__setattr__(self, "tasks", tasks)
        q = ready_configuration(self.robot) if self.q is None else self.robot.check_q(self.q)
        v = np.zeros(self.robot.nv) if self.v is None else self.robot.check_v(self.v)
        object.__setattr__(self, "q", np.array(q))
        object.__setattr__(self, "v", np.array(v))
        object.__setattr__(self, "options", dict(self.options))
        make_controller(self.controller, self.robot, list(tasks), **self.options)

    def error(self, truth: Robot | None = None, q: np.ndarray | None = None,
              v: np.ndarray | None = None) -> OpenLoopError:
        """``T`` and ``f_NL`` with the plant on ``truth`` (default: the nominal robot).

        Raises:
            SingularConfigurationError: The controller's Jacobian is singular at ``q``.
        """
        truth = self.robot if truth is None else truth
        model = truth if self.controller_knows_masses else self.robot
        ctrl = make_controller(self.controller, model, list(self.tasks), **self.options)
        q = self.q if q is None else q
        v = self.v if v is None else v
        if self.method == "closed-form":
            return closed_form_error(ctrl, truth, q, v)
        return open_loop_error(ctrl, self.plant(truth), q, v)

    @property
    def labels(self) -> tuple[str, ...]:
        """Row labels of T (``frame.axis``)."""
        ctrl = make_controller(self.controller, self.robot, list(self.tasks), **self.options)
        from ffct.analysis.open_loop import row_labels

        return row_labels(ctrl.tasks)


def configuration_grid(robot: Robot, axes: Mapping[str, Sequence[float]], *,
                       mirror: Mapping[str, str] | None = None, degrees: bool = True,
                       q0: np.ndarray | None = None) -> tuple[np.ndarray, tuple[str, ...]]:
    """Configurations on the Cartesian product of named joint angles.

    Args:
        robot: The robot.
        axes: ``{joint: angles}``; the grid is their product, in order.
        mirror: ``{joint: source}``: ``joint`` takes minus the angle of ``source``
            (the mirror-image arm of a symmetric robot).
        degrees: Angles are in degrees.
        q0: Configuration for every other joint (default: the catalog's ready one).

    Returns:
        ``(configurations (k, nq), labels)``, labels like ``right_shoulder=-45,...``.

    Raises:
        JointNotFoundError: An unknown joint.
        ConfigurationError: A mirror source that is not an axis.
    """
    from ffct.catalog import ready_configuration

    base = ready_configuration(robot) if q0 is None else robot.check_q(q0)
    names = list(axes)
    mirror = dict(mirror or {})
    for joint, source in mirror.items():
        if source not in axes:
            raise ConfigurationError("mirror", f"'{joint}' mirrors '{source}', which is not a "
                                     f"grid axis; axes are: {', '.join(names)}")
    qs, labels = [], []
    for values in product(*(list(axes[n]) for n in names)):
        angles = dict(zip(names, values, strict=True))
        angles.update({j: -angles[s] for j, s in mirror.items()})
        qs.append(robot.q_from_angles(angles, degrees=degrees, q0=base))
        labels.append(",".join(f"{n}={v:g}" for n, v in zip(names, values, strict=True)))
    return np.array(qs), tuple(labels)


# ------------------------------------------------------------------------ running
@dataclass(frozen=True, eq=False)
class _Chunk:
    """A picklable work item: points (factor, configuration index) of one sweep."""

    setup: OpenLoopSetup
    parameter: str
    points: tuple[tuple[float, int], ...]
    configurations: np.ndarray


def _run_chunk(item: _Chunk) -> tuple[np.ndarray, np.ndarray]:
    """``T`` (p, m, m) and ``f_NL`` (p, m) of a chunk; NaN at singular configurations."""
    m = sum(t.bind(item.setup.robot).dim for t in item.setup.tasks)
    t_out = np.full((len(item.points), m, m), np.nan)
    f_out = np.full((len(item.points), m), np.nan)
    truth, last = None, None
    for k, (factor, ci) in enumerate(item.points):
        if factor != last:  # points are ordered by factor: one robot per factor
            truth = (item.setup.robot if item.parameter == "configuration"
                     else scaled_robot(item.setup.robot, item.parameter, factor))
            last = factor
        try:
            err = item.setup.error(truth, q=item.configurations[ci])
        except SingularConfigurationError:
            continue
        t_out[k], f_out[k] = err.T, err.f_nl
    return t_out, f_out


def mass_sweep(
    setup: OpenLoopSetup,
    parameter: str = "body",
    factors: Sequence[float] | np.ndarray | None = None,
    *,
    configurations: Sequence[np.ndarray] | np.ndarray | None = None,
    config_labels: Sequence[str] | None = None,
    executor: object = None,
    progress: Progress | None = None,
    description: str = "",
) -> SweepResult:
    """``T`` and ``f_NL`` over mass factors, at one configuration or over several.

    Args:
        setup: Robot, tasks, controller and state (its ``q`` unless
            ``configurations`` are given).
        parameter: Mass group to scale (:data:`PARAMETERS`), or ``"configuration"``
            for a configuration grid at the nominal masses (``factors`` ignored).
        factors: Mass factors; default :func:`default_factors` (61 points, 1e-3..1e3).
        configurations: Configurations (k, nq); default ``[setup.q]``.
        config_labels: Their labels.
        executor: Anything :func:`ffct.executor.as_executor` accepts (``None``:
            serial; an int: local processes; a Dask client).
        progress: ``progress(done_points, total_points)``, as points complete.
        description: Free text kept with the result (conventions).

    Returns:
        One row per (factor, configuration), factor-major.

    Raises:
        AnalysisError: Unknown parameter, bad factors, or no payload to scale.
    """
    if parameter != "configuration":
        scaled_robot(setup.robot, parameter, 1.0)  # validate before starting workers
    facs = (np.array([1.0]) if parameter == "configuration"
            else default_factors() if factors is None else np.asarray(factors, dtype=float))
    if facs.ndim != 1 or not facs.size or not np.all(np.isfinite(facs) & (facs > 0)):
        raise AnalysisError("factors must be a non-empty list of positive numbers")
    qs = np.array([setup.q]) if configurations is None else np.array(
        [setup.robot.check_q(q, "configurations[i]") for q in configurations])
    if config_labels is None:
        config_labels = ("nominal",) if configurations is None else tuple(
            f"q{i}" for i in range(len(qs)))
    if len(config_labels) != len(qs):
        raise AnalysisError(f"{len(config_labels)} labels for {len(qs)} configurations")
    points = [(float(f), c) for f in facs for c in range(len(qs))]
    ex = as_executor(executor)
    chunks = [_Chunk(setup, parameter, tuple(p), qs) for p in chunk(points, ex)]
    parts = ex.map(_run_chunk, chunks, chunk_progress(progress, [c.points for c in chunks]))
    t_all = np.concatenate([p[0] for p in parts])
    f_all = np.concatenate([p[1] for p in parts])
    return SweepResult(parameter, np.array([p[0] for p in points]),
                       np.array([p[1] for p in points]), t_all, f_all, setup.labels, qs,
                       tuple(config_labels), setup.robot.name, setup.controller, 1.0,
                       description)
