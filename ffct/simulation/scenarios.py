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
    passive: tuple[int, ...] = ()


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
    except ModuleNotFoundError as exc:  # only if that module itself is missing
        if exc.name != "ffct.simulation.cooperative_scenario":
            raise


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
    sim = Simulator(setup.plant, setup.tracker.step, setup.monitors, imp,
                    passive=setup.passive)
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


@dataclass(frozen=True)
class PaperExperiment:
    """The runs behind one of the paper's closed-loop experiments in the report.

    Attributes:
        comparison: Exact full-order, exact simplified and +1% mass full-order runs.
        noisy: Full-order and simplified runs with the paper's imperfections.
    """

    comparison: ModelErrorComparison
    noisy: dict[str, RunResult]

    @property
    def named(self) -> dict[str, RunResult]:
        """The five runs under the names the report's tables use."""
        runs = self.comparison.runs
        return {"full-order, exact model": runs["full"],
                "simplified, exact model": runs["simplified"],
                "full-order, +1% masses": runs["full-mass-error"],
                "full-order, sensing + springs": self.noisy["full"],
                "simplified, sensing + springs": self.noisy["simplified"]}

    def figures(self, ctx: object, snapshots: str, tracking: str, errors: str) -> list[object]:
        """Figs. 5/8 (snapshots), 6/9 (tracking) and 7/10 (errors) into the report."""
        from ffct.simulation import plots

        exact = self.comparison.runs["simplified"]
        return [plots.plot_snapshots(exact.log, exact.setup.plant.robot,
                                     ctx.path(snapshots)),  # type: ignore[attr-defined]
                plots.plot_tracking(self.noisy["simplified"].log,
                                    ctx.path(tracking)),  # type: ignore[attr-defined]
                plots.plot_error_comparison({"full-order": self.noisy["full"].log,
                                             "simplified": self.noisy["simplified"].log},
                                            ctx.path(errors))]  # type: ignore[attr-defined]


def paper_experiment(name: str, robot: str, duration: float) -> PaperExperiment:
    """Run a scenario exactly, with a 1% mass error, and with the paper's imperfections."""
    from ffct.simulation.imperfections import combine

    noisy = {c: run_scenario(name, robot, c, duration, combine("paper"))
             for c in ("full", "simplified")}
    return PaperExperiment(compare_model_errors(name, robot, duration), noisy)


def report_section(ctx: object) -> object:
    """The closed-loop simulation section of ``ffct reproduce`` (Figs. 5-7).

    Runs the endpoint experiment on the Table 1 robot with exact models, with a 1%
    mass error, and with the paper's imperfections (sensing and springs), and in full
    mode the 3D analogue and the control-rate study; writes Figs. 5-7 and records the
    paper's closed-loop claims. The cooperative experiment (Figs. 8-10) adds its
    rows when its scenario is registered.
    """
    from ffct.report import SectionOutput, fmt, table
    from ffct.simulation import plots
    from ffct.simulation.imperfections import combine

    duration = 4.0 if ctx.fast else 10.0  # type: ignore[attr-defined]
    robot = "planar-two-arm"
    ctx.log(f"  simulating the endpoint experiment ({duration:g} s runs)")  # type: ignore
    exp = paper_experiment("endpoint", robot, duration)
    cmp, noisy, paper_imp = exp.comparison, exp.noisy, combine("paper")
    moving = "right endpoint (circle)"
    files = exp.figures(ctx, "fig5_endpoint_snapshots.png", "fig6_endpoint_tracking.png",
                        "fig7_endpoint_errors.png")
    files.append(plots.plot_error_comparison(
        {"full-order": cmp.runs["full"].log, "simplified": cmp.runs["simplified"].log},
        ctx.path("fig7_endpoint_errors_exact.png")))  # type: ignore[attr-defined]
    rows = []
    for name, run in exp.named.items():
        axes = run.metrics.position[moving]
        rows.append([name, *(fmt(1e3 * axes[a].max, 4) for a in "xy"),
                     *(fmt(1e3 * axes[a].peak_to_peak, 4) for a in "xy")])
    p2p = {c: [noisy[c].metrics.position[moving][a].peak_to_peak for a in "xy"]
           for c in noisy}
    alike = max(abs(p2p["full"][i] - p2p["simplified"][i]) / max(p2p["full"][i], 1e-12)
                for i in range(2))
    ctx.claim("simplified closed-loop error below a 1% mass error's (abstract, "  # type: ignore
              "conclusions)", "less than 1% mass uncertainty",
              f"{fmt(1e3 * cmp.simplification_effect, 4)} mm vs "
              f"{fmt(1e3 * cmp.mass_error_effect, 4)} mm",
              "holds" if cmp.holds else "does not hold")
    ctx.claim("full-order and simplified indistinguishable, errors ~5 mm p-p from springs "  # type: ignore
              "and sensing (Fig. 7)", "about 5 mm peak to peak, identical",
              f"p-p x {fmt(1e3 * p2p['full'][0], 3)} / {fmt(1e3 * p2p['simplified'][0], 3)} mm,"
              f" y {fmt(1e3 * p2p['full'][1], 3)} / {fmt(1e3 * p2p['simplified'][1], 3)} mm",
              "holds" if alike < 0.05 and 1e-3 < max(p2p["full"]) < 2e-2 else "differs")
    text = [
        "The endpoint experiment (Figs. 5-7) on the Table 1 robot: the left endpoint holds "
        f"its start point, the right one follows a circle of radius {CIRCLE_RADIUS:g} m and "
        f"period {CIRCLE_PERIOD:g} s in inertial space (spun up over {CIRCLE_RAMP:g} s); PD "
        "Kp = 100, Kv = 22 at 60 Hz with a zero-order hold; the plant is Pinocchio's forward "
        "dynamics integrated by a 4th-order Lie-group Runge-Kutta method at 1 kHz. "
        f"Runs of {duration:g} s; errors after {fmt(cmp.runs['full'].metrics.settle, 2)} s, "
        "of the circling endpoint [mm]:",
        "",
        table(["run", "max x", "max y", "p-p x", "p-p y"], rows),
        "",
        f"- **The paper's claim, quantified.** Neglecting body acceleration moves the error "
        f"trajectory by at most {fmt(1e3 * cmp.simplification_effect, 4)} mm; a model whose "
        f"masses are all 1% too large moves it by {fmt(1e3 * cmp.mass_error_effect, 4)} mm. "
        f"The simplification is {'smaller' if cmp.holds else 'NOT smaller'}, as the paper "
        "says.",
        "- **With the paper's imperfections** (body position sensed on a 4 mm x 10 mm grid, "
        f"joint springs {paper_imp.spring:g} N m/rad and friction), both controllers show "
        f"millimetre errors, peak to peak {fmt(1e3 * p2p['full'][0], 3)} mm (x) and "
        f"{fmt(1e3 * p2p['full'][1], 3)} mm (y) for the full-order controller and "
        f"{fmt(1e3 * p2p['simplified'][0], 3)} / {fmt(1e3 * p2p['simplified'][1], 3)} mm for "
        "the simplified one (the paper: about 5 mm, indistinguishable). Our spring and "
        "sensing magnitudes are plausible guesses, not the lab's, so only the order of "
        "magnitude and the sameness compare.",
        "- Figures: `fig5_endpoint_snapshots.png` (the robot from above), "
        "`fig6_endpoint_tracking.png` (commanded dotted, actual solid, body path), "
        "`fig7_endpoint_errors.png` (errors side by side, with imperfections) and "
        "`fig7_endpoint_errors_exact.png` (exact models).",
    ]
    if not ctx.fast:  # type: ignore[attr-defined]
        ctx.log("  control-rate study and the 3D analogue")  # type: ignore[attr-defined]
        rates = []
        for rate in (60.0, 240.0, 1000.0):
            s = SimulationSettings(duration, 1000.0, rate)
            rates.append([f"{rate:g} Hz", *(fmt(1e3 * run_scenario(
                "endpoint", robot, c, duration, settings=s).metrics.worst(), 4)
                for c in ("full", "simplified"))])
        dual = compare_model_errors("endpoint", "spacecraft-dual-7dof", duration)
        text += [
            "",
            "The exact full-order error is the zero-order hold's: it falls in proportion to "
            "the hold period, while the simplified controller keeps a floor, the cost of "
            "neglecting body acceleration (largest error of any monitored frame [mm]):",
            "",
            table(["control rate", "full-order", "simplified"], rates),
            "",
            "3D analogue, `spacecraft-dual-7dof` (6D pose tasks, circle in a vertical "
            f"plane): full-order {fmt(1e3 * dual.full_error, 4)} mm, simplified "
            f"{fmt(1e3 * dual.simplified_error, 4)} mm; simplification effect "
            f"{fmt(1e3 * dual.simplification_effect, 4)} mm against "
            f"{fmt(1e3 * dual.mass_error_effect, 4)} mm for a 1% mass error "
            f"({'holds' if dual.holds else 'does not hold'}).",
        ]
        ctx.claim("simplification below a 1% mass error, 3D two-arm robot (our "  # type: ignore
                  "extension)", "(not in the paper)",
                  f"{fmt(1e3 * dual.simplification_effect, 4)} mm vs "
                  f"{fmt(1e3 * dual.mass_error_effect, 4)} mm",
                  "holds" if dual.holds else "does not hold")
    _load_optional()
    if "cooperative" in SCENARIOS:
        from ffct.simulation.cooperative_scenario import report_text

        more, more_files = report_text(ctx, duration)
        text += ["", *more]
        files += more_files
    return SectionOutput("\n".join(text), tuple(files))
