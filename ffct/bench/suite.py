"""The benchmark suite: every variant on each case, interleaved, with same-run ratios.

Three stages are timed per variant (:data:`STAGES`): the whole step, the
Jacobian-solve stage alone (from the library's rows to accelerations, see
:mod:`ffct.bench.stages`) and the floor (the library calls of the step); a fourth,
the C++ floor, when ffct's compiled backend provides it. Each case's variants are
timed in one interleaved run, so their ratios are measured in the same conditions;
the torques of every full-order variant (ffct's structured controller, the
baselines, the peer toolkits) are checked against the augmented full-order
controller's.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ffct.bench.cases import SuiteCase, case_robot
from ffct.bench.stages import cpp_floor, full_stage, pinocchio_floor, simplified_stage
from ffct.bench.timing import Timing, interleaved_samples, median_ratio, timing_of
from ffct.bench.timing import progress as print_progress
from ffct.bench.variants import (
    BASELINES,
    FFCT_VARIANTS,
    SUITE_VARIANTS,
    BaselineVariant,
    mujoco_available,
)
from ffct.controllers import FullOrderController, SimplifiedController
from ffct.errors import FfctError
from ffct.tasks import endpoint_tasks

__all__ = ["STAGES", "CaseCallables", "ScalingFit", "SuiteRow", "case_callables",
           "fit_exponents", "run_suite", "solve_takeover", "suite_callables", "suite_row"]

#: Stages timed per variant: the whole step, the Jacobian-solve stage alone (from the
#: library's rows to accelerations), the floor (the library calls of the step, from
#: Python) and the C++ floor (the same calls inside compiled code, when provided).
STAGES = ("step", "stage", "floor", "floor-cpp")


@dataclass(frozen=True)
class SuiteRow:
    """Timings of every variant on one robot, task set and state, measured in one run.

    Attributes:
        robot: Robot name (the case's name, e.g. ``spart-7dof``).
        nv: Generalized speeds n.
        arms: Number of arms k.
        kind: Task kind.
        task_rows: Task rows in all.
        family: Whether the robot belongs to the scaling family.
        timings: ``"<stage>:<variant>"`` to timing [us per call] (stages: "step",
            "stage" = Jacobian-solve stage alone, "floor" = library calls of the step,
            "floor-cpp" = the same inside compiled code).
        ratios: Same keys, median per-repetition ratio to the same stage of the
            simplified controller (step to step, stage to stage, floor to floor).
        floor_ratios: Variant to its step over its own floor (median per repetition).
        torque_error: Variant to max |tau - tau_full-augmented| [N m] (simplified
            omitted: it computes an approximation).
        notes: Variant (or "robot") to a one-line note: why a baseline is absent, how
            the robot was loaded.
        cpp_floor_ratios: Variant to its step over its C++ floor (median per
            repetition), for the variants that have one.
    """

    robot: str
    nv: int
    arms: int
    kind: str
    task_rows: int
    family: bool
    timings: dict[str, Timing] = field(repr=False)
    ratios: dict[str, float] = field(repr=False)
    floor_ratios: dict[str, float]
    torque_error: dict[str, float]
    notes: dict[str, str] = field(default_factory=dict)
    cpp_floor_ratios: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class CaseCallables:
    """Every timed callable of one suite case, on one random state.

    Attributes:
        fns: ``"<stage>:<variant>"`` to a zero-argument callable (or
            :class:`~ffct.bench.timing.SelfTimed`).
        torque_error: Variant to max |tau - tau_full-augmented| [N m].
        notes: Variant (or "robot") to a one-line note (why a baseline is absent).
        nv: Generalized speeds.
        arms: Number of arms.
        task_rows: Task rows in all.
    """

    fns: dict[str, Callable[[], object]]
    torque_error: dict[str, float]
    notes: dict[str, str]
    nv: int
    arms: int
    task_rows: int


def _baselines(mujoco: bool, names: Sequence[str] | None,
               notes: dict[str, str]) -> list[BaselineVariant]:
    chosen = [b for b in BASELINES
              if (names is None or b.name in names) and (mujoco or b.name != "mujoco")]
    for b in chosen:
        if not b.available():
            notes[b.name] = b.absent or f"{b.name} is not available"
    return [b for b in chosen if b.available()]


def case_callables(robot_name: str, kind: str, seed: int = 0, mujoco: bool = True,
                   baselines: Sequence[str] | None = None) -> CaseCallables:
    """Every timed callable of one suite case, on one random state.

    The state is the robot's configuration (:func:`~ffct.bench.cases.case_robot`),
    ``v = 0.3 N(0, 1)`` and desired accelerations ``N(0, 1)``, drawn in that order
    from ``default_rng(seed)`` (as :func:`ffct.peers.suite_state`). A baseline that
    cannot model the robot is left out with a note.

    Args:
        robot_name: Catalog robot, family name or :data:`~ffct.bench.cases.SPART_ROBOT`.
        kind: Task kind of every arm endpoint.
        seed: Seed of the random state and desired accelerations.
        mujoco: Include the MuJoCo baseline (if installed).
        baselines: Names of the baselines to include (default: every available one).
    """
    robot, q, robot_note = case_robot(robot_name)
    notes = {"robot": robot_note} if robot_note else {}
    rng = np.random.default_rng(seed)
    v = 0.3 * rng.standard_normal(robot.nv)
    tasks = endpoint_tasks(robot, kind)
    simplified = SimplifiedController(robot, tasks)
    full = FullOrderController(robot, tasks)
    structured = FullOrderController(robot, tasks, method="structured")
    a = rng.standard_normal(simplified.task_dim)
    ours = {"simplified": simplified, "full-augmented": full, "full-structured": structured}
    stages = {"simplified": simplified_stage, "full-augmented": full_stage,
              "full-structured": full_stage}
    out: dict[str, Callable[[], object]] = {}
    for name, c in ours.items():
        out[f"step:{name}"] = lambda c=c: c.compute(q, v, a)
        out[f"stage:{name}"] = stages[name](c, q, v, a)
        out[f"floor:{name}"] = pinocchio_floor(c, q, v)
        native_floor = cpp_floor(c, q, v)
        if native_floor is not None:
            out[f"floor-cpp:{name}"] = native_floor
    tau = full.compute(q, v, a).tau
    errors = {"full-structured": float(np.abs(structured.compute(q, v, a).tau - tau).max())}
    for spec in _baselines(mujoco, baselines, notes):
        try:
            b = spec.make(robot, tasks)
        except FfctError as exc:  # a robot this baseline cannot model
            notes[spec.name] = str(exc).splitlines()[0]
            continue
        errors[spec.name] = float(np.abs(b.compute(q, v, a).tau - tau).max())
        out[f"step:{spec.name}"] = lambda b=b: b.compute(q, v, a)
        if "stage" in spec.stages:
            out[f"stage:{spec.name}"] = b.stage(q, v, a)
        if "floor" in spec.stages:
            out[f"floor:{spec.name}"] = b.floor(q, v)
    return CaseCallables(out, errors, notes, robot.nv, len(robot.arms), simplified.task_dim)


def suite_callables(robot_name: str, kind: str, seed: int = 0, mujoco: bool = True,
                    baselines: Sequence[str] | None = None
                    ) -> tuple[dict[str, Callable[[], object]], dict[str, float], tuple[int, ...]]:
    """:func:`case_callables` as a tuple: callables, torque errors, (nv, arms, task rows)."""
    c = case_callables(robot_name, kind, seed, mujoco, baselines)
    return c.fns, c.torque_error, (c.nv, c.arms, c.task_rows)


def suite_row(case: SuiteCase, repeats: int = 15, target_s: float = 0.01, seed: int = 0,
              mujoco: bool = True, baselines: Sequence[str] | None = None,
              repetitions: Callable[[int, int], None] | None = None) -> SuiteRow:
    """Time every variant of one case, interleaved, and form the same-run ratios.

    ``repetitions(done, repeats)`` after each repetition.
    """
    c = case_callables(case.robot, case.kind, seed, mujoco, baselines)
    order = [f"{s}:{v}" for s in STAGES for v in SUITE_VARIANTS if f"{s}:{v}" in c.fns]
    samples, numbers = interleaved_samples({k: c.fns[k] for k in order}, repeats, target_s,
                                           repetitions)
    timings = {k: timing_of(s, numbers[k]) for k, s in samples.items()}
    ratios = {}
    for key, s in samples.items():
        base = samples.get(f"{key.split(':')[0]}:simplified")
        if base is not None:
            ratios[key] = median_ratio(s, base)
    floor_ratios = {v: median_ratio(samples[f"step:{v}"], samples[f"floor:{v}"])
                    for v in SUITE_VARIANTS if f"floor:{v}" in samples}
    cpp = {v.name: median_ratio(samples[f"step:{v.name}"], samples[f"floor-cpp:{v.name}"])
           for v in FFCT_VARIANTS if f"floor-cpp:{v.name}" in samples}
    return SuiteRow(case.robot, c.nv, c.arms, case.kind, c.task_rows, case.family, timings,
                    ratios, floor_ratios, c.torque_error, c.notes, cpp)


@dataclass(frozen=True)
class ScalingFit:
    """A power law ``t = c n^p`` fitted (least squares in log-log) to family timings.

    Attributes:
        key: ``"<stage>:<variant>"``.
        exponent: Fitted p.
        n_range: Smallest and largest n used.
    """

    key: str
    exponent: float
    n_range: tuple[int, int]


def fit_exponents(rows: Sequence[SuiteRow], min_n: int = 0) -> list[ScalingFit]:
    """Fit ``t = c n^p`` to the family rows with ``nv >= min_n``, per stage and variant."""
    fam = [r for r in rows if r.family and r.nv >= min_n]
    if len(fam) < 2:
        return []
    fits = []
    for key in fam[0].timings:
        pts = [(r.nv, r.timings[key].median) for r in fam if key in r.timings]
        x = np.log([p[0] for p in pts])
        y = np.log([p[1] for p in pts])
        slope = float(np.polyfit(x, y, 1)[0])
        fits.append(ScalingFit(key, slope, (int(min(p[0] for p in pts)),
                                             int(max(p[0] for p in pts)))))
    return fits


def solve_takeover(rows: Sequence[SuiteRow], variant: str) -> int | None:
    """Smallest family n where ``variant``'s solve stage costs more than its floor.

    That is where the solve (the cubic term) takes over the step from the library
    calls that build the rows and run inverse dynamics; None if it never does.
    """
    for r in sorted((r for r in rows if r.family), key=lambda r: r.nv):
        stage, floor = r.timings.get(f"stage:{variant}"), r.timings.get(f"floor:{variant}")
        if stage is not None and floor is not None and stage.median > floor.median:
            return r.nv
    return None


def run_suite(cases: Sequence[SuiteCase], repeats: int = 15, target_s: float = 0.01,
              mujoco: bool | None = None,
              progress: Callable[[str], None] | None = print_progress,
              baselines: Sequence[str] | None = None,
              repetitions: Callable[[int, int], None] | None = None) -> list[SuiteRow]:
    """Time every case (each case's variants interleaved in one run).

    Args:
        cases: The robots and task kinds.
        repeats: Repetitions per case.
        target_s: Duration of one batch of calls [s].
        mujoco: Include the MuJoCo baseline (default: if installed).
        progress: Called with one line per case (default: stderr).
        baselines: Names of the baselines to include (default: every available one).
        repetitions: ``repetitions(done, repeats)`` within each case, after each
            repetition (a case takes seconds).
    """
    mujoco = mujoco_available() if mujoco is None else mujoco
    rows = []
    t0 = time.perf_counter()
    for i, case in enumerate(cases, 1):
        if progress is not None:
            progress(f"[{i}/{len(cases)}] {case.robot} ({case.kind}) "
                     f"t={time.perf_counter() - t0:.0f}s")
        if repetitions is not None:
            repetitions(0, repeats)
        rows.append(suite_row(case, repeats, target_s, mujoco=mujoco, baselines=baselines,
                              repetitions=repetitions))
    return rows
