"""The scenarios by name, and the name-based API behind ``ffct simulate``."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType

import numpy as np

from ffct.errors import ConfigurationError, suggestion
from ffct.feedback import TaskSpacePD
from ffct.simulation.imperfections import Imperfections
from ffct.simulation.scenarios.base import ModelErrorComparison, RobotSpec, RunResult, Scenario
from ffct.simulation.scenarios.cooperative import COOPERATIVE
from ffct.simulation.scenarios.endpoint import ENDPOINT
from ffct.simulation.scenarios.paper import PAPER_ROBOT
from ffct.simulation.simulator import SimulationSettings

__all__ = ["SCENARIOS", "compare_model_errors", "run_scenario", "scenario"]

#: Every scenario, by name. A new scenario is one module defining a
#: :class:`~ffct.simulation.scenarios.base.Scenario` and one line here.
SCENARIOS: Mapping[str, Scenario] = MappingProxyType({
    ENDPOINT.name: ENDPOINT,
    COOPERATIVE.name: COOPERATIVE,
})


def scenario(name: str) -> Scenario:
    """The scenario called ``name``.

    Raises:
        ConfigurationError: Unknown name (the message lists the valid ones).
    """
    if name not in SCENARIOS:
        raise ConfigurationError("scenario", f"unknown scenario '{name}'; "
                                 f"{suggestion(name, SCENARIOS)}scenarios are: "
                                 f"{', '.join(SCENARIOS)}")
    return SCENARIOS[name]


def run_scenario(name: str, robot: RobotSpec = PAPER_ROBOT, controller: str = "full",
                 duration: float = 10.0, imperfections: Imperfections | None = None,
                 settings: SimulationSettings | None = None, pd: TaskSpacePD | None = None,
                 progress: bool | Callable[[float], None] = False,
                 body_motion: str | None = None, q0: np.ndarray | None = None,
                 plan: object | None = None, on_singular: str = "stop",
                 plant: str = "pinocchio",
                 observer: Callable[[float, np.ndarray, np.ndarray], None] | None = None
                 ) -> RunResult:
    """Build and run the scenario called ``name`` (see :meth:`Scenario.run`).

    Args:
        name: Scenario name ("endpoint", "cooperative").
        robot: A catalog name; for ``endpoint`` also a URDF path or a
            :class:`~ffct.robot.Robot`.
        controller: A controller name the scenario runs (``endpoint``: those of
            :data:`ffct.controllers.CONTROLLERS`).
        duration: Simulated time [s] (overrides ``settings.duration``).
        imperfections: Imperfections (default none).
        settings: Timing (default 1 kHz physics, 60 Hz control, RK4).
        pd: Feedback gains (default the paper's Kp = 100, Kv = 22).
        progress: Show a progress bar (True), or a callback of the simulated time [s].
        body_motion: The simplified controllers' assumed body motion
            (:data:`ffct.controllers.BODY_MOTIONS`; default "zero", Eq. 9).
        q0: Initial configuration (``nq`` numbers), or ``None`` for the scenario's own
            start (``endpoint``: the catalog's ready configuration; ``cooperative``
            always starts at its grasp and takes none).
        plan: The endpoint scenario's plan (tasks, start, circle:
            :func:`~ffct.simulation.scenarios.sizing.plan_endpoint`), or ``None``.
        on_singular: "stop" or "damp" when the controller's equation becomes singular
            during the run (:mod:`ffct.simulation.watch`).
        plant: "pinocchio" (default) or "mujoco" (:data:`ffct.simulation.plant.PLANTS`).
        observer: Called with ``(t, q, v)`` of the plant at every control instant.

    Raises:
        ConfigurationError: Unknown scenario, robot or controller not supported by it,
            bad settings, a body motion for a controller that assumes none, a bad
            ``q0`` or one given to the cooperative scenario, or an unknown plant.
        SingularConfigurationError: The controller's equation is singular at ``q0``.
        MissingExtraError: The MuJoCo plant without the ``mujoco`` package.
    """
    return scenario(name).run(robot, controller, duration, imperfections, settings, pd,
                              progress, body_motion, q0, plan, on_singular, plant, observer)


def compare_model_errors(name: str = "endpoint", robot: RobotSpec = PAPER_ROBOT,
                         duration: float = 10.0, mass_error: float = 0.01,
                         settings: SimulationSettings | None = None,
                         progress: bool | Callable[[float], None] = False,
                         runs: dict[str, RunResult] | None = None,
                         body_motion: str | None = None,
                         q0: np.ndarray | None = None,
                         plan: object | None = None,
                         plant: str = "pinocchio") -> ModelErrorComparison:
    """The paper's claim on the scenario ``name`` (see :meth:`Scenario.compare_model_errors`).

    Raises:
        ConfigurationError: As :func:`run_scenario`.
    """
    return scenario(name).compare_model_errors(robot, duration, mass_error, settings,
                                               progress, runs, body_motion, q0, plan, plant)
