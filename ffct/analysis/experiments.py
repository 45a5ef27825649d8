"""Closed-loop runs of the endpoint experiment with any controller, model and thrust.

:mod:`ffct.simulation.scenarios` runs the paper's experiments with the controllers
it names. The analyses need more: a controller built on a model perturbed link by
link, a controller that is not one of ffct's (the generalized-Jacobian one), extra
inputs per control step (a known body acceleration, Eq. 13; a commanded momentum
rate, Eqs. 7-8) and a thrust on the plant's body. :func:`run_endpoint` takes the
scenario's plant, references, monitors and start state (so the experiment is the
same one) and replaces the rest.

A controller factory is ``factory(model_robot, tasks) -> controller``: anything with
``compute(q, v, a_des, **kwargs) -> ControlResult``, ``tasks`` and ``task_state``
(:class:`~ffct.feedback.Tracker`'s needs).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ffct.controllers import make_controller
from ffct.controllers.base import ControlResult
from ffct.feedback import Circle, Tracker
from ffct.robot import Robot
from ffct.simulation.imperfections import Imperfections
from ffct.simulation.scenarios import scenario
from ffct.simulation.scenarios.endpoint import load_robot
from ffct.simulation.scenarios.paper import paper_pd, paper_settings
from ffct.simulation.simulator import (
    Metrics,
    Monitor,
    SimulationLog,
    Simulator,
    compute_metrics,
)
from ffct.tasks import EndpointTask

__all__ = ["ControllerFactory", "EndpointExperiment", "EndpointRun", "named_controller",
           "run_endpoint", "trajectory_deviation"]

#: ``factory(model_robot, tasks) -> controller`` (see the module docstring).
ControllerFactory = Callable[[Robot, list[EndpointTask]], object]
#: ``inputs(t, q_measured, v_measured) -> {name: array}``: extra inputs to ``compute``.
StepInputs = Callable[[float, np.ndarray, np.ndarray], Mapping[str, np.ndarray]]
#: ``wrench(t) -> body wrench`` on the plant (body frame; planar (fx, fy, mz)).
BodyWrench = Callable[[float], np.ndarray]


@dataclass(frozen=True)
class named_controller:  # noqa: N801 - used like a function: named_controller("full")
    """A picklable factory for a controller of :data:`ffct.controllers.CONTROLLERS`.

    Attributes:
        name: Controller name (``make_controller``'s).
        options: Its keyword arguments.
    """

    name: str
    options: Mapping[str, object] = field(default_factory=dict)

    def __call__(self, robot: Robot, tasks: list[EndpointTask]) -> object:
        """Build the controller on ``robot``."""
        return make_controller(self.name, robot, tasks, **dict(self.options))


@dataclass(frozen=True, eq=False)
class EndpointRun:
    """One closed-loop run of the endpoint experiment.

    Attributes:
        log: What the simulator recorded.
        settle: Start of the evaluation window [s] (the scenario's settling time).
        label: Free text (controller and model).
        wall_time: Wall time of the run [s].
    """

    log: SimulationLog
    settle: float
    label: str
    wall_time: float = 0.0

    @cached_property
    def metrics(self) -> Metrics:
        """The run's summary after :attr:`settle` (computed on first use)."""
        return compute_metrics(self.log, self.settle, self.wall_time)

    @property
    def moving_label(self) -> str:
        """The monitor of the circling endpoint (the last one)."""
        return self.log.labels[-1]

    def error(self) -> np.ndarray:
        """Position error of the circling endpoint after settling [m], (N, 3)."""
        window = self.log.t >= self.settle - 1e-12
        return self.log.position_error[window, -1]

    def max_error(self) -> float:
        """Largest position error of the circling endpoint on any axis after settling [m]."""
        return float(np.abs(self.error()).max())


class EndpointExperiment:
    """The endpoint experiment (Figs. 5-7) on one robot, built once for many runs.

    The scenario's plant, references, monitors and start state
    (:func:`~ffct.simulation.scenarios.run_scenario`'s), and the robot's endpoint tasks;
    each :meth:`run` closes the loop around a given controller. A study builds one per
    worker and runs all its samples on it (:mod:`ffct.analysis.closed_loop_mc`).

    Args:
        robot: The true robot (catalog name or :class:`Robot`).
        circle_scale: Factor on the circle's radius (same start point, centre and
            plane direction; for arms of another reach).

    Raises:
        ConfigurationError: As :meth:`ffct.simulation.scenarios.Scenario.run`.
    """

    def __init__(self, robot: str | Robot, circle_scale: float = 1.0) -> None:
        self.truth = load_robot(robot)
        self.setup = scenario("endpoint").build(self.truth, "full", Imperfections(), paper_pd())
        # the scenario's own tasks (its plan may fit other kinds than endpoint_tasks, e.g.
        # position tasks for a light body): the references are made for them
        self.tasks = [t.task for t in self.setup.controller.tasks]
        references, monitors = list(self.setup.tracker.references), list(self.setup.monitors)
        if circle_scale != 1.0:
            references[-1] = _scaled_circle(references[-1], circle_scale)  # type: ignore[arg-type]
            monitors[-1] = Monitor(monitors[-1].label, monitors[-1].frame, references[-1])
        self.references, self.monitors = references, monitors

    def controller(self, factory: ControllerFactory, model: Robot | None = None) -> object:
        """``factory`` built on ``model`` (default the true robot) with the endpoint tasks."""
        return factory(model if model is not None else self.truth, self.tasks)

    def run(self, controller: object, *, duration: float = 10.0,
            imperfections: Imperfections | None = None, inputs: StepInputs | None = None,
            body_wrench: BodyWrench | None = None, label: str = "",
            progress: Callable[[float], None] | None = None) -> EndpointRun:
        """One closed-loop run around ``controller`` (see :func:`run_endpoint`)."""
        setup = self.setup
        imp = imperfections or Imperfections()
        tracker = Tracker(controller, self.references, paper_pd())  # type: ignore[arg-type]
        if inputs is None:
            control = tracker.step
        else:
            def control(t: float, q: np.ndarray, v: np.ndarray) -> ControlResult:
                return tracker.step(t, q, v, **inputs(t, q, v))
        wrench = None if body_wrench is None else (lambda t, _result: body_wrench(t))
        sim = Simulator(setup.plant, control, self.monitors, imp, body_wrench=wrench,
                        passive=setup.passive)
        start = time.perf_counter()
        log = sim.run(setup.q0, setup.v0, paper_settings(duration), progress=progress or False,
                      meta={"scenario": "endpoint", "robot": self.truth.name, "label": label})
        return EndpointRun(log, min(setup.settle, duration / 2), label,
                           time.perf_counter() - start)


def run_endpoint(robot: str | Robot, factory: ControllerFactory, *,
                 model: Robot | None = None, duration: float = 10.0,
                 imperfections: Imperfections | None = None,
                 inputs: StepInputs | None = None, body_wrench: BodyWrench | None = None,
                 circle_scale: float = 1.0, label: str = "",
                 progress: Callable[[float], None] | None = None) -> EndpointRun:
    """Simulate the endpoint experiment (Figs. 5-7) on ``robot`` with a chosen controller.

    Args:
        robot: The true robot (catalog name or :class:`Robot`).
        factory: Builds the controller from the model robot and the endpoint tasks.
        model: The controller's model of the robot (default the true one).
        duration: Simulated time [s]; the paper's timing otherwise (1 kHz RK4 physics,
            60 Hz control, Kp = 100, Kv = 22).
        imperfections: Sensing, springs, ... (its ``mass_error`` is ignored: pass
            ``model`` instead).
        inputs: Extra inputs to ``compute`` each control step, from the measured state.
        body_wrench: Thrust on the plant's body, a function of time (body frame).
        circle_scale: Factor on the circle's radius (same start point, centre and
            plane direction; for arms of another reach).
        label: Recorded in the log.
        progress: A callback of the simulated time reached [s].

    Raises:
        ConfigurationError: As :meth:`ffct.simulation.scenarios.Scenario.run`.
    """
    experiment = EndpointExperiment(robot, circle_scale)
    return experiment.run(experiment.controller(factory, model), duration=duration,
                          imperfections=imperfections, inputs=inputs, body_wrench=body_wrench,
                          label=label, progress=progress)


def _scaled_circle(circle: Circle, scale: float) -> Circle:
    """The circle through the same start point, radius x ``scale``, same plane and phase."""
    start = circle(0.0).position
    radial = np.cos(circle.phase) * circle.u + np.sin(circle.phase) * circle.w
    radius = circle.radius * scale
    return Circle(start - radius * radial, radius, circle.period,
                  normal=np.cross(circle.u, circle.w), phase=circle.phase, ramp=circle.ramp,
                  rotation=circle.rotation)


def trajectory_deviation(a: EndpointRun, b: EndpointRun) -> float:
    """Largest difference of two runs' error trajectories, any axis, after settling [m].

    How far one model (or controller) moves the circling endpoint's error from the
    other's, sample by sample: the measure of
    :meth:`ffct.simulation.scenarios.Scenario.compare_model_errors`.
    """
    return float(np.abs(a.error() - b.error()).max())
