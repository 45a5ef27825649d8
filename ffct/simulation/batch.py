"""Many closed-loop runs in one call, on threads: :func:`simulate_many`.

``simulate_many(simulators, q0, v0, settings, threads=2)`` runs ``simulators[i].run(q0[i],
v0[i], settings)`` for every i and stacks the logs (:class:`SimulationBatch`). The runs
the compiled loop can do (:mod:`ffct.simulation.compiled`) go through C++ together,
``threads`` at a time with the GIL released, each thread on its own copies of the
controllers' compiled steps; the others, and the part of a run after a check handed it
to the Python loop, run on Python in order. The logs are the one-by-one calls' (bit for
bit on the compiled loop: the same C++ with the same inputs), including the sensor noise
of a simulator given several times (its generator is drawn from in run order, as by
successive ``run`` calls).

A run that stops (a divergence, a singularity) does not stop the batch: its error is
kept (:attr:`SimulationBatch.errors`) and its rows after the stop are NaN.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ffct.errors import ConfigurationError, FfctError
from ffct.simulation.log import SimulationLog
from ffct.simulation.simulator import SimulationSettings, Simulator

__all__ = ["STACKED", "SimulationBatch", "simulate_many"]

#: The arrays of a log that a batch stacks (N, T, ...).
STACKED = ("q", "v", "tau", "tau_commanded", "position", "rotation", "reference_position",
           "reference_rotation", "body_position", "body_rotation", "momentum", "energy",
           "work")


@dataclass(frozen=True, eq=False)
class SimulationBatch:
    """N runs' logs, stacked along a first axis.

    Attributes:
        t: Control instants [s], (T,) (every run has the same settings).
        arrays: Each of :data:`STACKED` as (N, T, ...), NaN after a run's stop.
        lengths: Rows each run logged, (N,) (T for a run that went to its end).
        logs: Each run's :class:`~ffct.simulation.log.SimulationLog` (a stopped run's:
            the log its error carries).
        errors: What stopped each run (an :class:`~ffct.errors.FfctError`), or None.
    """

    t: np.ndarray
    arrays: dict[str, np.ndarray]
    lengths: np.ndarray
    logs: tuple[SimulationLog | None, ...]
    errors: tuple[FfctError | None, ...]

    def __len__(self) -> int:
        return len(self.lengths)

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)


def _rows(x: object, n: int | None, width: int, what: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 1:
        arr = np.broadcast_to(arr, (n or 1, arr.shape[0]))
    if arr.ndim != 2 or arr.shape[1] != width or (n is not None and arr.shape[0] != n):
        raise ConfigurationError(what, f"expected shape ({width},) or ({n or 'N'}, {width}), "
                                 f"got {arr.shape}")
    return arr


@dataclass
class _Task:
    """One run of the batch and where it stands."""

    index: int
    sim: Simulator
    q0: np.ndarray
    v0: np.ndarray
    run: Any = None  # the Simulator's _Run
    engine: Any = None  # its CompiledRun (a thread's copy)
    started: Any = None
    log: SimulationLog | None = None
    error: FfctError | None = None
    counted: bool = False


def simulate_many(simulators: Simulator | Sequence[Simulator], q0: object,
                  v0: object | None = None, settings: SimulationSettings | None = None, *,
                  threads: int = 1, progress: Callable[[int, int], None] | None = None
                  ) -> SimulationBatch:
    """Run many closed loops and stack their logs (module docstring).

    Args:
        simulators: One simulator per run, or one for every run.
        q0: Initial configurations, (N, nq), or one (nq,) for every run.
        v0: Initial velocities, (N, nv) or (nv,); default zero.
        settings: The timing of every run (default 10 s, 1 kHz physics, 60 Hz control).
        threads: Runs of the compiled loop at once (>= 1).
        progress: ``progress(done, total)`` as runs finish.

    Raises:
        ConfigurationError: Arrays of the wrong shapes, a number of simulators that is
            not the number of runs, ``threads`` < 1, or simulators of different robots'
            sizes.
    """
    from ffct.simulation import compiled

    if not (isinstance(threads, int) and threads >= 1):
        raise ConfigurationError("threads", f"must be an integer >= 1, got {threads!r}")
    settings = settings or SimulationSettings()
    sims = [simulators] if isinstance(simulators, Simulator) else list(simulators)
    if not sims:
        raise ConfigurationError("simulators", "need at least one simulator")
    nq, nv = sims[0].robot.model.nq, sims[0].robot.nv
    if any(s.robot.model.nq != nq or s.robot.nv != nv for s in sims):
        raise ConfigurationError("simulators", "every run must have the same state sizes to be "
                                 "stacked")
    qa = np.asarray(q0, dtype=float)
    n = len(qa) if qa.ndim == 2 else (1 if isinstance(simulators, Simulator) else len(sims))
    if len(sims) not in (1, n):
        raise ConfigurationError("simulators", f"{len(sims)} simulators for {n} runs")
    sims = sims * n if len(sims) == 1 else sims
    qs = _rows(qa, n, nq, "q0")
    vs = _rows(np.zeros(nv) if v0 is None else v0, n, nv, "v0")
    tasks = [_Task(i, sims[i], qs[i], vs[i]) for i in range(n)]
    done = 0

    def finished(task: _Task) -> None:
        nonlocal done
        if task.counted:
            return
        task.counted = True
        done += 1
        if progress is not None:
            progress(done, n)

    def by_python(task: _Task) -> None:
        try:
            task.log = (task.sim._python_loop(task.run, False, None, None) if task.run is not None
                        else task.sim.run(task.q0, task.v0, settings))
        except FfctError as exc:
            task.error, task.log = exc, getattr(exc, "log", None)
        finished(task)

    queue = []
    for task in tasks:
        if task.sim._loop_choice()[0] == "compiled":
            queue.append(task)
        else:
            by_python(task)
    clones: dict[tuple[int, int], Any] = {}
    engines: dict[tuple[int, int], Any] = {}

    def step_for(sim: Simulator, lane: int) -> Any:
        ctrl = compiled._tracker(sim.control).controller
        if lane == 0:
            return ctrl._step.__self__
        key = (id(ctrl), lane)
        if key not in clones:
            from ffct import _native

            clones[key] = _native.step_for(ctrl).model_check
        return clones[key]

    ext = compiled._ext()
    while queue:
        wave, queue = queue[:threads], queue[threads:]
        for lane, task in enumerate(wave):
            try:
                task.run = task.sim._begin(task.q0, task.v0, settings, None)
                key = (id(task.sim), lane)  # a simulator's compiled loop per thread, reused
                if key not in engines:
                    engines[key] = compiled.CompiledRun(task.sim, settings,
                                                        step_for(task.sim, lane))
                task.engine = engines[key]
                task.started = task.engine.start(task.run.q, task.run.v, task.run.guard)
            except FfctError as exc:
                task.error, task.run = exc, None
        live = [t for t in wave if t.error is None]
        events = ext.run_groups([[t.started[0]] for t in live], threads)
        stale: list[_Task] = []
        for task, (event,) in zip(live, events, strict=True):
            if task in stale:
                continue
            log = task.sim._compiled_end(task.run, task.engine, task.started, event)
            if log is not None:
                task.log = log
                finished(task)
                continue
            by_python(task)  # handed over: the rest of the run on Python
            if task.sim.sensor.draws and not task.sim.sensor._exact:
                # the runs of this simulator started after it drew their noise too early
                stale += [t for t in live if t.sim is task.sim and t.index > task.index]
        for task in wave:
            if task.error is not None and task not in stale:
                finished(task)
        queue = sorted(stale, key=lambda t: t.index) + queue
    return _stack(settings, tasks)


def _stack(settings: SimulationSettings, tasks: list[_Task]) -> SimulationBatch:
    """The batch of the runs' logs (NaN-padded to the longest)."""
    n_rows = int(round(settings.duration * settings.control_rate)) + 1
    t = np.arange(n_rows) / settings.control_rate
    logs = [task.log for task in tasks]
    arrays: dict[str, np.ndarray] = {}
    lengths = np.array([0 if log is None else len(log.t) for log in logs])
    template = next((log for log in logs if log is not None and len(log.t)), None)
    for f in STACKED:
        if template is None:
            arrays[f] = np.full((len(tasks), n_rows), np.nan)
            continue
        shape = np.asarray(getattr(template, f)).shape[1:]
        out = np.full((len(tasks), n_rows, *shape), np.nan)
        for i, log in enumerate(logs):
            if log is not None and len(log.t):
                out[i, :len(log.t)] = getattr(log, f)
        arrays[f] = out
    return SimulationBatch(t, arrays, lengths, tuple(logs), tuple(t_.error for t_ in tasks))

