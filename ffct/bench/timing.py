"""Timing inside one process, interleaved, and what produced a number.

Every repetition times a batch of calls of *each* variant in turn, so slow phases
of a shared, noisy machine hit all variants alike, and ratios are formed within a
repetition before taking their median. Results carry the machine and the versions
that produced them (:func:`machine_info`, :func:`write_json`).
"""

from __future__ import annotations

import json
import os
import platform
import re
import statistics
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

__all__ = ["SelfTimed", "Timing", "interleaved_samples", "machine_info", "median_ratio",
           "progress", "time_variants", "timing_of", "write_json"]

#: Distributions whose version the results record, when installed (read from their
#: metadata: nothing is imported).
RECORDED_DISTRIBUTIONS = ("scipy", "numba", "proxsuite", "mujoco", "spartpy", "drake")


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
    for dist in RECORDED_DISTRIBUTIONS:
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    threads = {k: os.environ[k] for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                          "MKL_NUM_THREADS") if k in os.environ}
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(),
            "versions": versions, "threads": threads,
            "date": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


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


def timing_of(samples: Sequence[float], number: int) -> Timing:
    """The :class:`Timing` of per-call samples [us] taken ``number`` calls at a time."""
    q1, med, q3 = _quartiles(samples)
    return Timing(med, q1, q3, min(samples), len(samples), number)


def median_ratio(a: Sequence[float], b: Sequence[float]) -> float:
    """Median over repetitions of ``a[i] / b[i]`` (ratios formed within a repetition)."""
    return statistics.median(x / y for x, y in zip(a, b, strict=True))


@dataclass(frozen=True)
class SelfTimed:
    """A variant that times itself inside compiled code (no Python between its calls).

    Attributes:
        run: ``run(n)`` makes ``n`` calls and returns the time per call [s].
    """

    run: Callable[[int], float]

    def __call__(self) -> float:
        """One call; returns its time [s]."""
        return self.run(1)


def _batch(fn: Callable[[], object]) -> Callable[[int], float]:
    """``batch(n)``: time ``n`` calls of ``fn``, return us per call."""
    if isinstance(fn, SelfTimed):
        return lambda n: fn.run(n) * 1e6

    def batch(n: int) -> float:
        t0 = time.perf_counter_ns()
        for _ in range(n):
            fn()
        return (time.perf_counter_ns() - t0) / n / 1e3

    return batch


def interleaved_samples(variants: Mapping[str, Callable[[], object]], repeats: int = 15,
                        target_s: float = 0.01,
                        progress: Callable[[int, int], None] | None = None,
                        ) -> tuple[dict[str, list[float]], dict[str, int]]:
    """Per-call times [us] of each variant, one sample per repetition, interleaved.

    Each repetition times a batch of calls of every variant in turn (batch sizes set
    once so that a batch lasts about ``target_s``), so noise hits all variants alike.
    A :class:`SelfTimed` variant times its own batch (inside compiled code).
    ``progress(done, repeats)`` after each repetition.

    Returns:
        Samples per variant and the calls per batch of each.
    """
    batches = {name: _batch(fn) for name, fn in variants.items()}
    numbers = {}
    for name, batch in batches.items():
        batch(1)  # warm up (compiles kernels, fills caches)
        n, spent = 1, batch(1) * 1e-6
        while spent < target_s / 10:
            n *= 2
            spent = batch(n) * n * 1e-6
        numbers[name] = max(1, int(n * target_s / max(spent, 1e-9)))
    samples: dict[str, list[float]] = {k: [] for k in variants}
    for r in range(repeats):
        for name, batch in batches.items():
            samples[name].append(batch(numbers[name]))
        if progress is not None:
            progress(r + 1, repeats)
    return samples, numbers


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
    samples, numbers = interleaved_samples(variants, repeats, target_s)
    timings = {name: timing_of(s, numbers[name]) for name, s in samples.items()}
    ratios = {}
    if ratios_to is not None:
        base = samples[ratios_to]
        ratios = {name: median_ratio(s, base) for name, s in samples.items()}
    return timings, ratios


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


def replace_marked_block(path: str | os.PathLike[str], begin: str, end: str,
                         body: str) -> None:
    """Replace what lies between the lines ``begin`` and ``end`` of a docs page by ``body``.

    Raises:
        SystemExit: The page lacks the markers (a benchmark script's error).
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
    if not pattern.search(text):
        raise SystemExit(f"{path}: no '{begin}' ... '{end}' markers")
    block = f"{begin}\n\n{body}\n\n{end}"
    path.write_text(pattern.sub(lambda _: block, text), encoding="utf-8")


def progress(msg: str) -> None:
    """Print one progress line to stderr."""
    print(msg, file=sys.stderr, flush=True)
