"""What a scenario is, how one runs, and the paper's claim measured on it.

A :class:`Scenario` builds a :class:`Setup` (plant, controller, tracker, monitors,
initial state) for a robot and a controller name; :meth:`Scenario.run` simulates it
and :meth:`Scenario.compare_model_errors` runs it three times to quantify the
paper's claim (the simplification's error below a 1% mass error's). The scenarios
by name are in :data:`ffct.simulation.scenarios.SCENARIOS`.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ffct.controllers import BODY_MOTIONS, DEFAULT_BODY_MOTION, Controller
from ffct.errors import ConfigurationError
from ffct.feedback import TaskSpacePD, Tracker
from ffct.robot import Robot
from ffct.simulation.imperfections import Imperfections
from ffct.simulation.plant import Plant, check_plant_kind, plant_of_kind
from ffct.simulation.scenarios.paper import paper_pd, paper_settings
from ffct.simulation.simulator import (
    Metrics,
    Monitor,
    SimulationLog,
    SimulationSettings,
    Simulator,
    compute_metrics,
)

__all__ = ["ModelErrorComparison", "RobotSpec", "RunResult", "Scenario", "Setup", "robot_label"]

#: A robot as a scenario accepts it: a catalog name, a URDF path or a :class:`Robot`.
RobotSpec = str | os.PathLike[str] | Robot


def robot_label(robot: RobotSpec) -> str:
    """The name a run records for ``robot``: the catalog name or path given, or its name."""
    return robot.name if isinstance(robot, Robot) else str(robot)


def _recipe(robot: RobotSpec, setup: Setup) -> dict[str, object] | None:
    """The recipe of the robot a run is recorded on (a log's ``robot_recipe``).

    The plant's robot's, else (a cooperative run's assembly of robot and object, which
    the scenario rebuilds from the robot) the robot's as given or loaded by name.
    """
    from ffct import catalog

    recipe = getattr(getattr(setup.plant, "robot", None), "recipe", None)
    if recipe is None:
        recipe = robot.recipe if isinstance(robot, Robot) else catalog.load(robot).recipe
    return None if recipe is None else recipe.to_dict()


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
        passive: Velocity indices of unactuated joints (a grasp's free pin).
    """

    plant: Plant
    controller: Controller
    tracker: Tracker
    monitors: tuple[Monitor, ...]
    q0: np.ndarray
    v0: np.ndarray
    settle: float
    passive: tuple[int, ...] = ()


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
        runs: The runs, as ``"full"``, ``"simplified"`` and ``"full-mass-error"``.
    """

    full_error: float
    simplified_error: float
    simplification_effect: float
    mass_error_effect: float
    mass_error: float
    holds: bool
    runs: dict[str, RunResult] = field(repr=False, default_factory=dict)


#: ``build(robot, controller_name, imperfections, pd, options=None, q0=None, plan=None)
#: -> Setup``; ``options`` are keyword arguments of the controller (``body_motion``),
#: ``q0`` the initial configuration (``None``: the scenario's own start), ``plan`` what
#: the scenario decided for the robot beforehand (the endpoint scenario's
#: :class:`~ffct.simulation.scenarios.sizing.EndpointPlan`; ``None``: decide now).
Builder = Callable[..., Setup]


@dataclass(frozen=True)
class Scenario:
    """A named experiment.

    Attributes:
        name: Its name in :data:`~ffct.simulation.scenarios.SCENARIOS`.
        description: One line.
        robots: Catalog robots it is defined for, or ``None`` for any robot (a
            catalog name, a URDF path or a :class:`~ffct.robot.Robot`).
        controllers: The controller names it runs.
        build: ``build(robot, controller_name, imperfections, pd, options, q0) -> Setup``.
        body_motion_controllers: The controller names that take ``body_motion``
            (the simplified ones, :mod:`ffct.controllers.body_motion`).
        fixed_start: Where the scenario always starts (e.g. ``"grasp configuration"``),
            so that it takes no ``q0``; ``None``: it starts at any ``q0``.
    """

    name: str
    description: str
    robots: tuple[str, ...] | None
    controllers: tuple[str, ...]
    build: Builder = field(repr=False)
    body_motion_controllers: tuple[str, ...] = ()
    fixed_start: str | None = None

    def check_start(self, q0: object | None, what: str = "q0") -> None:
        """Refuse an initial configuration if the scenario always starts at the same one.

        Args:
            q0: The initial configuration asked for (only whether it is ``None`` matters).
            what: Its name, for the message (``"--q"`` on the command line).

        Raises:
            ConfigurationError: ``q0`` given to a scenario with a :attr:`fixed_start`.
        """
        if q0 is not None and self.fixed_start is not None:
            raise ConfigurationError(what, f"the {self.name} scenario starts at its "
                                     f"{self.fixed_start}; {what} applies to the endpoint "
                                     "scenario")

    def check(self, robot: RobotSpec, controller: str) -> None:
        """Validate a robot and a controller name for this scenario.

        Raises:
            ConfigurationError: A robot it is not defined for, or a controller it does
                not run (the messages list the valid ones).
        """
        if self.robots is not None and not (isinstance(robot, str) and robot in self.robots):
            hint = " (pass its catalog name)" if isinstance(robot, Robot) else ""
            raise ConfigurationError("robot", f"scenario '{self.name}' is defined for "
                                     f"{', '.join(self.robots)}, not "
                                     f"'{robot_label(robot)}'{hint}")
        if controller not in self.controllers:
            raise ConfigurationError("controller", f"unknown controller '{controller}': the "
                                     f"{self.name} scenario runs "
                                     f"{', '.join(self.controllers)}")

    def controller_options(self, controller: str,
                           body_motion: str | None = None) -> dict[str, object]:
        """The controller's keyword arguments for a run: ``body_motion`` where it applies.

        Raises:
            ConfigurationError: An unknown body motion, or one given for a controller
                that does not assume one (the messages list the valid choices).
        """
        if body_motion is None:
            return {}
        if body_motion not in BODY_MOTIONS:
            raise ConfigurationError("body_motion", f"unknown body motion '{body_motion}'; "
                                     f"choose one of: {', '.join(BODY_MOTIONS)}")
        if controller not in self.body_motion_controllers:
            raise ConfigurationError(
                "body_motion", f"the '{controller}' controller assumes no body motion (it "
                "solves for the body's acceleration or is given it); body_motion applies to "
                f"the {self.name} scenario's {', '.join(self.body_motion_controllers)} "
                "controller(s)")
        return {"body_motion": body_motion}

    def run(self, robot: RobotSpec, controller: str = "full", duration: float = 10.0,
            imperfections: Imperfections | None = None,
            settings: SimulationSettings | None = None, pd: TaskSpacePD | None = None,
            progress: bool | Callable[[float], None] = False,
            body_motion: str | None = None, q0: np.ndarray | None = None,
            plan: object | None = None, on_singular: str = "stop", plant: str = "pinocchio",
            observer: Callable[[float, np.ndarray, np.ndarray], None] | None = None
            ) -> RunResult:
        """Build and simulate the scenario.

        Args:
            robot: The robot (see :attr:`robots`).
            controller: One of :attr:`controllers`.
            duration: Simulated time [s] (overrides ``settings.duration``).
            imperfections: Imperfections (default none).
            settings: Timing (default the paper's: 1 kHz physics, 60 Hz control, RK4).
            pd: Feedback gains (default the paper's Kp = 100, Kv = 22).
            progress: Show a progress bar (True), or a callback of the simulated time [s].
            body_motion: The simplified controllers' assumed body motion
                (:data:`ffct.controllers.BODY_MOTIONS`; default "zero", Eq. 9).
            q0: Initial configuration (``nq`` of the controller's robot; the body at
                rest there), or ``None`` for the scenario's own start (``endpoint``: the
                catalog's ready configuration). The references start from it.
            plan: What the scenario decided for this robot beforehand (the
                endpoint scenario's plan: tasks, start, circle), shared by the runs
                of a comparison; ``None``: decided now.
            on_singular: "stop" (a :class:`~ffct.errors.DynamicSingularityError`) or
                "damp" (damped least squares) when the controller's equation becomes
                singular during the run (:mod:`ffct.simulation.watch`).
            plant: The truth model: "pinocchio" (the scenario's own) or "mujoco" (its
                MuJoCo counterpart, :mod:`ffct.simulation.mujoco_plant`).
            observer: Called with ``(t, q, v)`` of the plant at every control instant.

        Raises:
            ConfigurationError: A robot or controller the scenario does not take, bad
                settings, a body motion for a controller that assumes none, a ``q0`` of
                the wrong size, not finite, or with a non-unit quaternion, one given to
                a scenario with a :attr:`fixed_start`, or an unknown plant.
            SingularConfigurationError: The controller's equation is singular at ``q0``
                (raised at the first control step).
            MissingExtraError: The MuJoCo plant without the ``mujoco`` package.
        """
        check_plant_kind(plant)
        self.check(robot, controller)
        self.check_start(q0)
        options = self.controller_options(controller, body_motion)
        imp = imperfections or Imperfections()
        base = settings or paper_settings()
        settings = replace(base, duration=duration)
        setup = (self.build(robot, controller, imp, pd or paper_pd(), options, q0) if plan is None
                 else self.build(robot, controller, imp, pd or paper_pd(), options, q0, plan))
        if plant != "pinocchio":
            setup = replace(setup, plant=plant_of_kind(setup.plant, plant))
        sim = Simulator(setup.plant, setup.tracker.step, setup.monitors, imp,
                        passive=setup.passive, on_singular=on_singular)
        label = robot_label(robot)
        meta = {"scenario": self.name, "robot": label, "controller": controller,
                "label": f"{self.name}/{label}/{controller}",
                "q0": [float(x) for x in setup.q0]}
        if controller in self.body_motion_controllers:
            meta["body_motion"] = body_motion or DEFAULT_BODY_MOTION
        log = sim.run(setup.q0, setup.v0, settings, progress=progress, meta=meta,
                      observer=observer)
        log = replace(log, robot_recipe=_recipe(robot, setup))
        settle = min(setup.settle, duration / 2)
        return RunResult(log, compute_metrics(log, settle, float(log.meta["wall_time"])),
                         controller, setup)

    def compare_model_errors(self, robot: RobotSpec, duration: float = 10.0,
                             mass_error: float = 0.01,
                             settings: SimulationSettings | None = None,
                             progress: bool | Callable[[float], None] = False,
                             runs: dict[str, RunResult] | None = None,
                             body_motion: str | None = None,
                             q0: np.ndarray | None = None,
                             plan: object | None = None,
                             plant: str = "pinocchio") -> ModelErrorComparison:
        """Run full-order, simplified and mass-perturbed full-order, and compare.

        The simplification's effect is measured as the deviation between the two
        controllers' error trajectories (what neglecting body acceleration changes),
        against the deviation a ``mass_error`` in the model causes.

        Args:
            robot: The robot.
            duration: Simulated time [s].
            mass_error: Relative error of the perturbed model's masses and inertias.
            settings: Timing.
            progress: Show progress bars (True), or a callback of the simulated time [s].
            runs: Already simulated exact runs ``{"full": ..., "simplified": ...}`` to
                reuse.
            body_motion: The simplified controller's assumed body motion (default
                "zero", Eq. 9).
            q0: Initial configuration of every run (see :meth:`run`); ``runs`` given
                must have started there.
            plan: What every run uses (see :meth:`run`).
            plant: The truth model of every run (see :meth:`run`).
        """
        runs = dict(runs or {})
        for controller in ("full", "simplified"):
            if controller not in runs:
                runs[controller] = self.run(
                    robot, controller, duration, settings=settings, progress=progress,
                    body_motion=body_motion if controller == "simplified" else None, q0=q0,
                    plan=plan, plant=plant)
        runs["full-mass-error"] = self.run(robot, "full", duration,
                                           Imperfections(mass_error=mass_error),
                                           settings=settings, progress=progress, q0=q0,
                                           plan=plan, plant=plant)
        window = runs["full"].log.t >= runs["full"].metrics.settle

        def deviation(a: str, b: str) -> float:
            ea = runs[a].log.position_error[window]
            eb = runs[b].log.position_error[window]
            return float(np.nanmax(np.abs(ea - eb)))

        simp = deviation("simplified", "full")
        mass = deviation("full-mass-error", "full")
        return ModelErrorComparison(runs["full"].metrics.worst(),
                                    runs["simplified"].metrics.worst(), simp, mass,
                                    mass_error, simp < mass, runs)
