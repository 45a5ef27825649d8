"""Progress bars of long phases: tqdm on a terminal, nothing elsewhere or when quiet.

Long computations (a sweep's points, a Monte-Carlo study's samples, a simulation's
steps, a video's frames, a report section's work) take a ``progress`` callback and
never draw by themselves; whoever runs them (the ``ffct`` commands, a report, a
user's script) makes the bar:

    from ffct.progress import bar, counter

    with bar(61, "body sweep", unit="point") as b:
        res = mass_sweep(setup, "body", progress=counter(b))

A bar draws on stderr only when stderr is a terminal and ``quiet`` is off (the
commands' ``--quiet``), at most every :data:`MININTERVAL` seconds; a pseudo-terminal
that reports no width (``script``, some CI runners) gets 80 columns instead of tqdm's
empty line.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import IO, Any

from ffct.executor import Progress

__all__ = ["MININTERVAL", "Bars", "bar", "bars", "counter", "enabled", "time_progress"]

#: Seconds between two redraws of a bar.
MININTERVAL = 0.1

#: ``bars(total, desc, unit)``: a bar factory bound to a ``quiet`` choice (see :func:`bars`).
Bars = Callable[[float, str, str], Any]


def enabled(quiet: bool = False, stream: IO[str] | None = None) -> bool:
    """Whether bars draw: not ``quiet`` and ``stream`` (default stderr) is a terminal."""
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return not quiet and bool(isatty and isatty())


def _columns(stream: IO[str]) -> int | None:
    """80 when ``stream`` is a terminal that reports zero columns, else None (tqdm's own)."""
    try:
        return 80 if os.get_terminal_size(stream.fileno()).columns == 0 else None
    except (AttributeError, OSError, ValueError):
        return None


def bar(total: float, desc: str, *, unit: str = "it", quiet: bool = False,
        stream: IO[str] | None = None) -> Any:
    """A tqdm bar on ``stream`` (default stderr), disabled unless :func:`enabled`.

    Args:
        total: What a full bar counts (items, points, frames, simulated seconds).
        desc: Label in front of the bar.
        unit: Unit of ``total`` (``"point"``, ``"frame"``, ``"s"``).
        quiet: Draw nothing.
        stream: Where to draw (default stderr).

    Returns:
        The ``tqdm`` bar (a context manager; leaves no line behind when closed).
    """
    from tqdm import tqdm

    stream = sys.stderr if stream is None else stream
    on = enabled(quiet, stream)
    ncols = _columns(stream) if on else None
    # a count of seconds (simulated time) as 2.4/10.0 s, not 2.4166666666666665/10.0
    fmt = (None if float(total).is_integer() and unit != "s" else
           "{l_bar}{bar}| {n:.1f}/{total:.1f} " + unit + " [{elapsed}<{remaining}, {rate_fmt}]")
    return tqdm(total=total, desc=desc, unit=unit, file=stream, leave=False, disable=not on,
                mininterval=MININTERVAL, ncols=ncols, dynamic_ncols=on and ncols is None,
                bar_format=fmt)


def bars(quiet: bool = False, stream: IO[str] | None = None) -> Bars:
    """A bar factory ``(total, desc, unit) -> bar`` with ``quiet`` and ``stream`` bound."""
    def make(total: float, desc: str, unit: str = "it") -> Any:
        return bar(total, desc, unit=unit, quiet=quiet, stream=stream)
    return make


def counter(b: Any) -> Progress:
    """A ``progress(done, total)`` callback that moves ``b`` to ``done`` of ``total``.

    A count below the bar's starts it again (the next of several phases of one kind).
    """
    def progress(done: int, total: int) -> None:
        if done < b.n:
            b.reset(total=total)
        if b.total != total:
            b.total = total
            b.refresh()
        if done > b.n:
            b.update(done - b.n)
    return progress


def time_progress(b: Any) -> Callable[[float], None]:
    """A callback of the simulated time reached [s] that moves ``b`` by it.

    One bar can count several runs in turn (``b.total`` their summed durations): a
    time below the last one starts the next run.
    """
    state = {"done": 0.0, "last": 0.0}  # the finished runs' time, the current run's

    def progress(t: float) -> None:
        if t < state["last"]:
            state["done"] += state["last"]
        state["last"] = float(t)
        reached = state["done"] + state["last"]
        if b.total:
            reached = min(reached, float(b.total))
        if reached > b.n:
            b.update(reached - b.n)
    return progress
