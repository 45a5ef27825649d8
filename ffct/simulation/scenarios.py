"""The paper's experiments as ready-to-run scenarios, planar and 3D.

``endpoint`` (Figs. 5-7): one endpoint holds an inertially fixed point while the other
follows a circle in inertial space. Both start at rest at the catalog's ready
configuration; the moving endpoint's circle passes through its start point, and its
angular rate ramps up smoothly over the first second so the robot is never asked for
a velocity step.

- ``planar-two-arm``: ``xy`` tasks; the right endpoint circles counter-clockwise,
  radius 0.10 m, period 5 s (0.126 m/s), in the table plane, centre 0.10 m towards
  the body from its start; the left endpoint holds.
- ``spacecraft-dual-7dof``: ``pose`` tasks (position and orientation held); the
  right tool circles, radius 0.10 m, period 5 s, in the vertical y-z plane in front
  of the bus, centre 0.10 m towards the left tool; the left tool holds its pose.

PD gains Kp = 100 1/s^2, Kv = 22 1/s at 60 Hz control, 1 kHz physics (the paper).

``cooperative`` (Figs. 8-10) needs the cooperative controllers and the closed-chain
plant of :mod:`ffct.controllers.cooperative`; it is registered when that module is
importable.

:func:`run_scenario` is the Python API behind ``ffct simulate``;
:func:`compare_model_errors` quantifies the paper's claim (simplification error
below a 1% mass error).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ffct import catalog
from ffct.controllers import CONTROLLERS, Controller, make_controller
from ffct.errors import ConfigurationError
from ffct.feedback import Circle, HoldPoint, Reference, TaskSpacePD, Tracker
from ffct.robot import Robot
from ffct.simulation.imperfections import Imperfections
from ffct.simulation.plant import FreeFloatingPlant, Plant
from ffct.simulation.simulator import (
    Metrics,
    Monitor,
    SimulationLog,
    SimulationSettings,
    Simulator,
    compute_metrics,
)
from ffct.tasks import EndpointTask

#: Circle radius [m] and period [s] of the endpoint scenario, and its spin-up [s].
CIRCLE_RADIUS = 0.10
CIRCLE_PERIOD = 5.0
CIRCLE_RAMP = 1.0


@dataclass(frozen=True)
class Setup:
    """A scenario instantiated for one robot and controller.

    Attributes:
        plant: Truth model.
        controller: The CT controller (on the possibly perturbed model).
        tracker: PD + references around the controller.
        monitors: Frames logged and evaluated.
        q0: Initial configuration.
        v0: Initial velocity.
        settle: Start of the evaluation window [s] (after the transient).
    """

    plant: Plant
    controller: Controller
    tracker: Tracker
    monitors: tuple[Monitor, ...]
    q0: np.ndarray
    v0: np.ndarray
    settle: float


@dataclass(frozen=True)
class Scenario:
    """A named experiment.

    Attributes:
        name: "endpoint" or "cooperative".
        description: One line.
        robots: Catalog robots it is defined for.
        build: ``build(robot, controller_name, imperfections, pd) -> Setup``.
    """

    name: str
    description: str
    robots: tuple[str, ...]
    build: Callable[[str, str, Imperfections, TaskSpacePD], Setup] = field(repr=False)


def _endpoint_tasks(robot: Robot) -> tuple[list[EndpointTask], bool]:
    planar = robot.base == "planar"
    kind = "xy" if planar else "pose"
    if len(robot.arms) < 2:
        raise ConfigurationError("robot", f"the endpoint scenario needs two arms; "
                                 f"'{robot.name}' has {len(robot.arms)}")
    return [EndpointTask(a.endpoint, kind) for a in robot.arms[:2]], planar


def _build_endpoint(robot_name: str, controller_name: str, imp: Imperfections,
                    pd: TaskSpacePD) -> Setup:
    truth = catalog.load(robot_name)
    model_robot = imp.controller_robot(truth)
    tasks, planar = _endpoint_tasks(truth)
    controller = make_controller(controller_name, model_robot, tasks)
    q0 = catalog.ready_configuration(truth)
    v0 = np.zeros(truth.nv)
    states = controller.task_state(q0, v0)
    hold, moving = states[0], states[1]
    normal = (0.0, 0.0, 1.0) if planar else (1.0, 0.0, 0.0)
    # the circle passes through the start point, its centre one radius towards the body
    # (planar) or towards the other arm (3D), well inside the workspace
    towards = np.array([-1.0, 0.0, 0.0]) if planar else \
        -np.sign(moving.position[1] - hold.position[1]) * np.array([0.0, 1.0, 0.0])
    rot_hold = None if planar else hold.rotation
    rot_moving = None if planar else moving.rotation
    probe = Circle(np.zeros(3), 1.0, 1.0, normal=normal)
    phase = math.atan2(-towards @ probe.w, -towards @ probe.u)
    circle = Circle(moving.position + CIRCLE_RADIUS * towards, CIRCLE_RADIUS, CIRCLE_PERIOD,
                    normal=normal, phase=phase, ramp=CIRCLE_RAMP, rotation=rot_moving)
    refs: list[Reference] = [HoldPoint(hold.position, rotation=rot_hold), circle]
    names = [a.name for a in truth.arms[:2]]
    monitors = (Monitor(f"{names[0]} endpoint (held)", tasks[0].frame, refs[0]),
                Monitor(f"{names[1]} endpoint (circle)", tasks[1].frame, refs[1]))
    return Setup(FreeFloatingPlant(truth), controller, Tracker(controller, refs, pd), monitors,
                 q0, v0, settle=CIRCLE_RAMP + 1.0)


SCENARIOS: dict[str, Scenario] = {
    "endpoint": Scenario("endpoint", "one endpoint holds a point, the other follows a circle "
                         "(Figs. 5-7)", ("planar-two-arm", "spacecraft-dual-7dof"),
                         _build_endpoint),
}


def register(scenario: Scenario) -> None:
    """Add a scenario (the cooperative module registers ``cooperative``)."""
    SCENARIOS[scenario.name] = scenario


def _load_optional() -> None:
    try:  # the cooperative scenario lives with the cooperative controllers
        import ffct.simulation.cooperative_scenario  # noqa: F401
    except ImportError:
        pass


def scenario(name: str) -> Scenario:
    """The scenario called ``name``.

    Raises:
        ConfigurationError: Unknown name (the message lists the valid ones).
    """
    _load_optional()
    if name not in SCENARIOS:
        raise ConfigurationError("scenario", f"unknown scenario '{name}'; scenarios are: "
                                 f"{', '.join(SCENARIOS)}")
    return SCENARIOS[name]


@dataclass(frozen=True)
class RunResult:
    """A simulated run and its metrics.

    Attributes:
        log: The recorded run.
        metrics: Its summary.
        controller: Controller name.
        setup: What was simulated.
    """

    log: SimulationLog
    metrics: Metrics
    controller: str
    setup: Setup = field(repr=False)


def run_scenario(name: str, robot: str = "planar-two-arm", controller: str = "full",
                 duration: float = 10.0, imperfections: Imperfections | None = None,
                 settings: SimulationSettings | None = None, pd: TaskSpacePD | None = None,
                 progress: bool = False) -> RunResult:
    """Build and run a scenario.

    Args:
        name: Scenario name ("endpoint", "cooperative").
        robot: Catalog robot.
        controller: A controller name of :data:`ffct.controllers.CONTROLLERS` or
            "full-structured".
        duration: Simulated time [s] (overrides ``settings.duration``).
        imperfections: Imperfections (default none).
        settings: Timing (default 1 kHz physics, 60 Hz control, RK4).
        pd: Feedback gains (default the paper's Kp = 100, Kv = 22).
        progress: Show a progress bar.

    Raises:
        ConfigurationError: Unknown scenario, robot not supported by it, bad settings.
    """
    sc = scenario(name)
    if robot not in sc.robots:
        raise ConfigurationError("robot", f"scenario '{name}' is defined for "
                                 f"{', '.join(sc.robots)}, not '{robot}'")
    if controller not in CONTROLLERS and controller != "full-structured":
        raise ConfigurationError("controller", f"unknown controller '{controller}'; "
                                 f"controllers are: {', '.join([*CONTROLLERS, 'full-structured'])}")
    imp = imperfections or Imperfections()
    base = settings or SimulationSettings()
    settings = SimulationSettings(duration, base.physics_rate, base.control_rate,
                                  base.integrator)
    setup = sc.build(robot, controller, imp, pd or TaskSpacePD())
    sim = Simulator(setup.plant, setup.tracker.step, setup.monitors, imp)
    meta = {"scenario": name, "robot": robot, "controller": controller,
            "label": f"{name}/{robot}/{controller}"}
    log = sim.run(setup.q0, setup.v0, settings, progress=progress, meta=meta)
    settle = min(setup.settle, duration / 2)
    return RunResult(log, compute_metrics(log, settle, float(log.meta["wall_time"])),
                     controller, setup)


@dataclass(frozen=True)
class ModelErrorComparison:
    """The paper's claim, quantified on one scenario.

    All values are the largest position deviation over the monitored frames and axes
    after the transient [m].

    Attributes:
        full_error: Tracking error of the exact full-order controller.
        simplified_error: Tracking error of the exact simplified controller.
        simplification_effect: How far the simplified controller's error trajectory
            is from the full-order one's (the cost of neglecting body acceleration).
        mass_error_effect: How far a full-order controller with every mass and
            inertia off by ``mass_error`` is from the exact one.
        mass_error: The relative mass error used (0.01).
        holds: ``simplification_effect < mass_error_effect``.
    """

    full_error: float
    simplified_error: float
    simplification_effect: float
    mass_error_effect: float
    mass_error: float
    holds: bool
    runs: dict[str, RunResult] = field(repr=False, default_factory=dict)


def compare_model_errors(name: str = "endpoint", robot: str = "planar-two-arm",
                         duration: float = 10.0, mass_error: float = 0.01,
                         settings: SimulationSettings | None = None,
                         progress: bool = False,
                         runs: dict[str, RunResult] | None = None) -> ModelErrorComparison:
    """Run full-order, simplified and mass-perturbed full-order, and compare.

    The simplification's effect is measured as the deviation between the two
    controllers' error trajectories (what neglecting body acceleration changes),
    against the deviation a ``mass_error`` in the model causes.

    Args:
        name: Scenario.
        robot: Catalog robot.
        duration: Simulated time [s].
        mass_error: Relative error of the perturbed model's masses and inertias.
        settings: Timing.
        progress: Show progress bars.
        runs: Already simulated exact runs ``{"full": ..., "simplified": ...}`` to reuse.
    """
    runs = dict(runs or {})
    for controller in ("full", "simplified"):
        if controller not in runs:
            runs[controller] = run_scenario(name, robot, controller, duration,
                                            settings=settings, progress=progress)
    runs["full-mass-error"] = run_scenario(name, robot, "full", duration,
                                           Imperfections(mass_error=mass_error),
                                           settings=settings, progress=progress)
    settle = runs["full"].metrics.settle
    window = runs["full"].log.t >= settle

    def deviation(a: str, b: str) -> float:
        ea = runs[a].log.position_error[window]
        eb = runs[b].log.position_error[window]
        return float(np.nanmax(np.abs(ea - eb)))

    simp = deviation("simplified", "full")
    mass = deviation("full-mass-error", "full")
    return ModelErrorComparison(runs["full"].metrics.worst(), runs["simplified"].metrics.worst(),
                                simp, mass, mass_error, simp < mass, runs)
