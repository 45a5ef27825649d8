"""Timing infrastructure and the per-step controller benchmark.

Timings are taken inside one process, interleaved: every repetition times a batch of
calls of *each* variant in turn, so slow phases of a shared, noisy machine hit all
variants alike, and ratios are formed within a repetition before taking their
median. Results carry the machine and the versions that produced them.

The *floor* of a controller step is the summed time of exactly the Pinocchio calls
the step makes (:func:`pinocchio_floor`): what a compiled implementation would still
pay, against which the Python overhead of ffct is measured.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.controllers import (
    Controller,
    FixedBaseController,
    FullOrderController,
    SimplifiedController,
)
from ffct.tasks import LWA


def machine_info() -> dict[str, object]:
    """What produced a number: CPU, cores, OS, Python and library versions."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions: dict[str, str] = {"python": platform.python_version(), "pin": pin.__version__,
                                "numpy": np.__version__}
    for mod in ("scipy", "numba", "proxsuite", "mujoco"):
        try:
            versions[mod] = __import__(mod).__version__
        except (ImportError, AttributeError):
            continue
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(),
            "versions": versions, "date": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


@dataclass(frozen=True)
class Timing:
    """Per-call time of one variant over repetitions [us].

    Attributes:
        median: Median over repetitions.
        q1: First quartile.
        q3: Third quartile.
        best: Fastest repetition.
        repeats: Number of repetitions.
        number: Calls per repetition.
    """

    median: float
    q1: float
    q3: float
    best: float
    repeats: int
    number: int

    @property
    def spread(self) -> float:
        """Interquartile range relative to the median."""
        return (self.q3 - self.q1) / self.median if self.median else 0.0


def _quartiles(samples: Sequence[float]) -> tuple[float, float, float]:
    if len(samples) < 4:
        s = sorted(samples)
        return s[0], statistics.median(s), s[-1]
    q = statistics.quantiles(samples, n=4)
    return q[0], q[1], q[2]


def time_variants(variants: Mapping[str, Callable[[], object]], repeats: int = 15,
                  target_s: float = 0.01, ratios_to: str | None = None
                  ) -> tuple[dict[str, Timing], dict[str, float]]:
    """Time several callables interleaved.

    Args:
        variants: Name to zero-argument callable.
        repeats: Repetitions (each times every variant once).
        target_s: Approximate duration of one batch [s]; sets calls per batch.
        ratios_to: Variant to divide by; ratios are per repetition, then median.

    Returns:
        Per-variant timings and, if ``ratios_to``, median ratios to it.
    """
    numbers = {}
    for name, fn in variants.items():
        fn()  # warm up (compiles kernels, fills caches)
        t0 = time.perf_counter()
        n = 0
        while time.perf_counter() - t0 < target_s / 10:
            fn()
            n += 1
        numbers[name] = max(1, int(n * 10 * target_s / max(time.perf_counter() - t0, 1e-9)
                                   / 10))
    samples: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(repeats):
        for name, fn in variants.items():
            n = numbers[name]
            t0 = time.perf_counter_ns()
            for _ in range(n):
                fn()
            samples[name].append((time.perf_counter_ns() - t0) / n / 1e3)
    timings = {}
    for name, s in samples.items():
        q1, med, q3 = _quartiles(s)
        timings[name] = Timing(med, q1, q3, min(s), repeats, numbers[name])
    ratios = {}
    if ratios_to is not None:
        base = samples[ratios_to]
        for name, s in samples.items():
            ratios[name] = statistics.median(a / b for a, b in zip(s, base, strict=True))
    return timings, ratios


def pinocchio_floor(controller: Controller, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """A callable making exactly the Pinocchio calls of ``controller.compute`` (no QP).

    Raises:
        TypeError: A controller class this function does not know.
    """
    model, data = controller.model, controller.model.createData()
    frames = [t.frame_id for t in controller.tasks]
    qdd = np.zeros(controller.nv)
    jac, jac_dot = pin.getFrameJacobian, pin.getFrameJacobianTimeVariation
    if isinstance(controller, FullOrderController):
        first = pin.computeCentroidalMapTimeVariation
    elif isinstance(controller, SimplifiedController | FixedBaseController):
        first = pin.computeJointJacobiansTimeVariation
    else:
        raise TypeError(f"no floor for {type(controller).__name__}")

    def floor() -> None:
        first(model, data, q, v)
        for f in frames:
            jac(model, data, f, LWA)
            jac_dot(model, data, f, LWA)
        pin.rnea(model, data, q, v, qdd)

    return floor


@dataclass(frozen=True)
class StepRow:
    """One robot and task set in the per-step benchmark.

    Attributes:
        robot: Catalog name.
        nv: Number of generalized speeds.
        tasks: Task labels.
        timings: Variant name to timing [us per call].
        ratios: Variant name to median ratio against the simplified step.
        floor_ratio: Simplified step over its Pinocchio-call floor.
    """

    robot: str
    nv: int
    tasks: tuple[str, ...]
    timings: dict[str, Timing] = field(repr=False)
    ratios: dict[str, float]
    floor_ratio: float


def step_benchmark(robot_name: str, kind: str | None = None, repeats: int = 15,
                   target_s: float = 0.01, seed: int = 0) -> StepRow:
    """Time ``compute`` per step: simplified, full-order (both solves) and floors."""
    from ffct import catalog
    from ffct.tasks import endpoint_tasks

    robot = catalog.load(robot_name)
    rng = np.random.default_rng(seed)
    q = catalog.ready_configuration(robot)
    v = 0.3 * rng.standard_normal(robot.nv)
    tasks = endpoint_tasks(robot, kind)
    simplified = SimplifiedController(robot, tasks)
    full = FullOrderController(robot, tasks)
    structured = FullOrderController(robot, tasks, method="structured")
    a = rng.standard_normal(simplified.task_dim)
    variants = {
        "simplified": lambda: simplified.compute(q, v, a),
        "full-augmented": lambda: full.compute(q, v, a),
        "full-structured": lambda: structured.compute(q, v, a),
        "floor-simplified": pinocchio_floor(simplified, q, v),
        "floor-full": pinocchio_floor(full, q, v),
    }
    timings, ratios = time_variants(variants, repeats, target_s, ratios_to="simplified")
    floor_ratio = 1.0 / ratios["floor-simplified"]
    return StepRow(robot_name, robot.nv, simplified.task_labels, timings, ratios, floor_ratio)


def write_json(path: str | os.PathLike[str], payload: dict[str, object]) -> Path:
    """Write a benchmark result with the machine information; returns the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)

    def default(o: object) -> object:
        if hasattr(o, "__dataclass_fields__"):
            return asdict(o)  # type: ignore[arg-type]
        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
        raise TypeError(type(o).__name__)

    out.write_text(json.dumps({"machine": machine_info(), **payload}, indent=2,
                              default=default) + "\n")
    return out


def format_step_table(rows: Sequence[StepRow]) -> str:
    """A readable table of per-step timings [us] and ratios to the simplified step."""
    head = (f"{'robot':22s} {'nv':>3s} {'tasks':28s} {'simplified':>10s} {'floor':>7s} "
            f"{'x floor':>7s} {'full-aug':>9s} {'ratio':>6s} {'full-str':>9s} {'ratio':>6s}")
    lines = [head, "-" * len(head)]
    for r in rows:
        t = r.timings
        lines.append(
            f"{r.robot:22s} {r.nv:3d} {','.join(r.tasks)[:28]:28s} "
            f"{t['simplified'].median:10.2f} {t['floor-simplified'].median:7.2f} "
            f"{r.floor_ratio:7.2f} {t['full-augmented'].median:9.2f} "
            f"{r.ratios['full-augmented']:6.2f} {t['full-structured'].median:9.2f} "
            f"{r.ratios['full-structured']:6.2f}")
    return "\n".join(lines)


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)
