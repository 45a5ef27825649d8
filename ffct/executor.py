"""Executors: run independent work items serially, on local processes, or on a Dask cluster.

Sweeps and Monte-Carlo studies split their work into picklable items (chunks of
sweep points) and hand them to an :class:`Executor`, which returns the results in
item order. Three implementations share the one method :meth:`Executor.map`:

- :class:`SerialExecutor`: in this process (the default; no start-up cost).
- :class:`ProcessExecutor`: ``concurrent.futures`` processes on the local cores
  (the CLI's ``--jobs N``).
- :class:`DaskExecutor`: a ``dask.distributed`` client, local or remote, for studies
  larger than one machine (install the ``dask`` extra: ``pip install ffct[dask]``).

:func:`as_executor` turns what a user passes (``None``, a number of jobs, a Dask
``Client``, a ``concurrent.futures.Executor`` or an :class:`Executor`) into an
executor, so analysis functions take one ``executor=`` argument.

Work functions must be importable module-level functions (processes and Dask
workers import them by name), and items and results must pickle. What every item needs
(a robot a user built) goes in ``map(..., shared=x)``: ``fn(item, x)`` is called, and ``x``
is sent to each worker once (a process pool's initializer, Dask's ``client.scatter``
with ``broadcast=True``) instead of with every item.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from ffct.errors import ExecutorError

__all__ = [
    "DaskExecutor",
    "Executor",
    "FuturesExecutor",
    "ProcessExecutor",
    "Progress",
    "SerialExecutor",
    "as_executor",
    "chunk",
    "chunk_progress",
]

ItemT = TypeVar("ItemT")
ResultT = TypeVar("ResultT")
#: ``progress(done, total)``, called as items complete.
Progress = Callable[[int, int], None]


class Executor(ABC):
    """Maps a function over independent items and returns the results in item order."""

    #: Short description for progress messages and reports.
    name: str = "executor"

    @property
    @abstractmethod
    def workers(self) -> int:
        """Number of items that can run at once."""

    @abstractmethod
    def map(self, fn: Callable[..., ResultT], items: Sequence[ItemT],
            progress: Progress | None = None, *, shared: object = None) -> list[ResultT]:
        """``[fn(item) for item in items]`` (``fn(item, shared)`` with ``shared``), in parallel.

        Args:
            fn: A module-level function (picklable by reference).
            items: Picklable work items.
            progress: Called with ``(done, total)`` as items complete.
            shared: What every item needs, sent to each worker once (None: nothing).
        """

    def __repr__(self) -> str:
        return f"{type(self).__name__}(workers={self.workers})"


class SerialExecutor(Executor):
    """Runs every item in this process, in order."""

    name = "serial"

    @property
    def workers(self) -> int:
        """One."""
        return 1

    def map(self, fn: Callable[..., ResultT], items: Sequence[ItemT],
            progress: Progress | None = None, *, shared: object = None) -> list[ResultT]:
        """Apply ``fn`` to each item in turn."""
        out = []
        for i, item in enumerate(items):
            out.append(fn(item) if shared is None else fn(item, shared))
            if progress is not None:
                progress(i + 1, len(items))
        return out


def _collect(futures: list[Any], wait: Callable[[list[Any]], Any], result: Callable[[Any], Any],
             progress: Progress | None) -> list[Any]:
    """Results of ``futures`` in submission order, reporting progress as they complete."""
    index = {id(f): i for i, f in enumerate(futures)}
    out: list[Any] = [None] * len(futures)
    for done, fut in enumerate(wait(futures), 1):
        out[index[id(fut)]] = result(fut)
        if progress is not None:
            progress(done, len(futures))
    return out


class FuturesExecutor(Executor):
    """Wraps an existing ``concurrent.futures.Executor`` (the caller owns and shuts it down).

    Args:
        pool: A thread or process pool.
        workers: Its number of workers (for chunking); default ``os.cpu_count()``.
    """

    name = "futures"

    def __init__(self, pool: cf.Executor, workers: int | None = None) -> None:
        self.pool = pool
        self._workers = int(workers or getattr(pool, "_max_workers", None) or os.cpu_count() or 1)

    @property
    def workers(self) -> int:
        """The pool's number of workers."""
        return self._workers

    def map(self, fn: Callable[..., ResultT], items: Sequence[ItemT],
            progress: Progress | None = None, *, shared: object = None) -> list[ResultT]:
        """Submit every item to the pool; results in item order.

        ``shared`` goes with each item (the pool is the caller's: no initializer).
        """
        args = () if shared is None else (shared,)
        futures = [self.pool.submit(fn, item, *args) for item in items]
        return _collect(futures, cf.as_completed, lambda f: f.result(), progress)


class ProcessExecutor(Executor):
    """Local worker processes (``concurrent.futures.ProcessPoolExecutor``), one pool per map.

    Args:
        jobs: Number of processes, at least 1; ``0`` or ``None`` for every core.

    Raises:
        ExecutorError: A negative number of jobs.
    """

    name = "processes"

    def __init__(self, jobs: int | None = None) -> None:
        if jobs is not None and (not isinstance(jobs, int) or jobs < 0):
            raise ExecutorError(f"jobs must be a non-negative integer (0 for every core), "
                                f"got {jobs!r}")
        self.jobs = jobs or os.cpu_count() or 1

    @property
    def workers(self) -> int:
        """The number of processes."""
        return self.jobs

    def map(self, fn: Callable[..., ResultT], items: Sequence[ItemT],
            progress: Progress | None = None, *, shared: object = None) -> list[ResultT]:
        """Run the items on a fresh pool of ``min(jobs, len(items))`` processes.

        ``shared`` reaches each process once, through the pool's initializer.
        """
        if len(items) <= 1 or self.jobs == 1:
            return SerialExecutor().map(fn, items, progress, shared=shared)
        init = {} if shared is None else {"initializer": _install, "initargs": (shared,)}
        with cf.ProcessPoolExecutor(max_workers=min(self.jobs, len(items)), **init) as pool:
            if shared is None:
                return FuturesExecutor(pool, self.jobs).map(fn, items, progress)
            return FuturesExecutor(pool, self.jobs).map(_with_installed, [(fn, i) for i in items],
                                                        progress)


#: What a process pool's initializer installed (:meth:`ProcessExecutor.map`'s ``shared``).
_INSTALLED: list[object] = []


def _install(shared: object) -> None:
    _INSTALLED[:] = [shared]


def _with_installed(call: tuple[Callable[..., Any], Any]) -> Any:
    fn, item = call
    return fn(item, _INSTALLED[0])


class DaskExecutor(Executor):
    """A ``dask.distributed`` client: items become tasks on its cluster.

    Args:
        client: A ``distributed.Client`` (e.g. ``Client(LocalCluster(...))`` or
            ``Client("tcp://scheduler:8786")``); the caller owns and closes it.

    Raises:
        ExecutorError: ``client`` is not a Dask distributed client.
    """

    name = "dask"

    def __init__(self, client: Any) -> None:
        if not _is_dask_client(client):
            raise ExecutorError(f"expected a dask.distributed Client, got "
                                f"{type(client).__name__}")
        self.client = client

    @property
    def workers(self) -> int:
        """Total worker threads of the cluster (at least 1)."""
        info = self.client.scheduler_info()
        return max(1, sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values()))

    def map(self, fn: Callable[..., ResultT], items: Sequence[ItemT],
            progress: Progress | None = None, *, shared: object = None) -> list[ResultT]:
        """Submit one task per item (``pure=False``: every item runs), gather in order.

        ``shared`` is scattered once to every worker (``client.scatter(shared,
        broadcast=True)``) and each task gets the worker's copy.
        """
        from distributed import as_completed

        if shared is None:
            futures = self.client.map(fn, list(items), pure=False)
        else:
            data = self.client.scatter(shared, broadcast=True, hash=False)
            futures = self.client.map(fn, list(items), [data] * len(items), pure=False)
        return _collect(futures, as_completed, lambda f: f.result(), progress)


def _is_dask_client(obj: object) -> bool:
    cls = type(obj)
    return cls.__name__ == "Client" and cls.__module__.split(".")[0] == "distributed"


def as_executor(spec: object = None) -> Executor:
    """An executor from what a caller passes.

    Args:
        spec: ``None`` or ``1`` (serial), an int ``N > 1`` (N local processes; ``0``
            for every core), an :class:`Executor`, a ``dask.distributed.Client``, or a
            ``concurrent.futures.Executor``.

    Raises:
        ExecutorError: Anything else (the message lists what is accepted).
    """
    if spec is None:
        return SerialExecutor()
    if isinstance(spec, Executor):
        return spec
    if isinstance(spec, bool):
        raise ExecutorError("executor: expected a number of jobs, not a bool")
    if isinstance(spec, int):
        if spec < 0:
            raise ExecutorError(f"jobs must be >= 0 (0 for every core), got {spec}")
        return SerialExecutor() if spec == 1 else ProcessExecutor(spec)
    if _is_dask_client(spec):
        return DaskExecutor(spec)
    if isinstance(spec, cf.Executor):
        return FuturesExecutor(spec)
    raise ExecutorError(
        f"cannot run work on {type(spec).__name__}; pass None (serial), a number of jobs, "
        "an ffct.executor.Executor, a dask.distributed.Client or a "
        "concurrent.futures.Executor")


def chunk(items: Sequence[ItemT], executor: Executor, per_worker: int = 4) -> list[list[ItemT]]:
    """Split ``items`` into about ``per_worker`` contiguous chunks per worker.

    Fewer, larger items amortize the per-item cost of processes and Dask tasks
    (pickling the robot, building controllers) while keeping the load balanced. A
    single worker has no such cost: there every item is its own chunk, so that
    progress moves item by item.
    """
    n = len(items)
    if not n:
        return []
    k = n if executor.workers <= 1 else max(1, min(n, executor.workers * per_worker))
    size = -(-n // k)
    return [list(items[i:i + size]) for i in range(0, n, size)]


def chunk_progress(progress: Progress | None, chunks: Sequence[Sequence[Any]],
                   ) -> Progress | None:
    """A per-chunk callback for :meth:`Executor.map` that reports items to ``progress``.

    ``progress(done_items, total_items)``: with chunks completing in any order, the
    ``k`` smallest chunks' items (never more than what is done), and every item once
    all are done.
    """
    if progress is None:
        return None
    sizes = sorted(len(c) for c in chunks)
    done_items = [0]
    for s in sizes:
        done_items.append(done_items[-1] + s)
    total = done_items[-1]

    def report(done: int, _total: int) -> None:
        progress(done_items[min(done, len(sizes))], total)
    return report
