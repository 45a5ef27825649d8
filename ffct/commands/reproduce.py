"""``ffct reproduce``: regenerate the paper's results into a report with figures."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from ffct.cli import command
from ffct.commands._args import add_out_argument, arguments_record, jobs, non_negative_int
from ffct.commands._output import RunOutput, StepProgress
from ffct.commands.bench import DEFAULT_RESULTS
from ffct.errors import ExecutorError


def _configure(p: argparse.ArgumentParser) -> None:
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--fast", action="store_true",
                      help="reduced mode: 13-point sweeps, coarse grids, few samples (seconds)")
    mode.add_argument("--full", action="store_true",
                      help="long mode: the closed-loop Monte Carlo with 1000 samples (3000 "
                           "runs) and the whole safety campaign (use --jobs or --dask)")
    p.add_argument("--seed", type=non_negative_int, default=0, metavar="N",
                   help="seed of every random draw (Monte-Carlo samples, sensing noise, "
                        "camera grid origins); recorded in the report")
    p.add_argument("--jobs", type=jobs, default=1, metavar="N",
                   help="local worker processes for sweeps (Dask workers with --dask local)")
    p.add_argument("--dask", default=None, metavar="ADDRESS",
                   help="run sweeps on a Dask cluster: a scheduler address, or 'local' for a "
                        "LocalCluster with --jobs workers (needs the dask extra)")
    p.add_argument("--section", action="append", default=None, metavar="KEY",
                   help="build only this section (repeatable); see ffct.report")
    p.add_argument("--bench-results", type=Path, default=Path(DEFAULT_RESULTS), metavar="DIR",
                   help="folder of the 'ffct bench --out DIR' results that the benchmark "
                        "section shows (the report says how to make them if absent)")
    add_out_argument(p, "reproduction", "report.md, its figures and CSV tables")


def _dask_client(address: str, jobs: int) -> tuple[Any, Any]:
    try:
        from distributed import Client, LocalCluster  # the dask extra
    except ImportError:
        raise ExecutorError("--dask needs dask.distributed: pip install 'ffct[dask]'") from None
    if address == "local":
        cluster = LocalCluster(n_workers=max(jobs, 1), threads_per_worker=1,
                               dashboard_address=None)
        return Client(cluster), cluster
    return Client(address), None


@command("reproduce", "regenerate the paper's results: report.md, PNG figures and CSV tables",
         _configure)
def _reproduce(args: argparse.Namespace) -> int:
    from ffct.progress import bars
    from ffct.report import generate_report

    t0 = time.perf_counter()
    client = cluster = None
    executor: object = args.jobs
    if args.dask:
        client, cluster = _dask_client(args.dask, args.jobs)
        executor = client
    progress = StepProgress("reproduce", args.quiet)
    try:
        with RunOutput(args.out, "reproduce", arguments_record(args)) as run:
            def log(message: str) -> None:
                progress(message.replace(str(run.dir), str(args.out)))

            result = generate_report(run.dir, fast=args.fast, full=args.full, seed=args.seed,
                                     executor=executor, log=log,
                                     only=args.section, bench_results=args.bench_results,
                                     command=args.explicit_command, bars=bars(args.quiet))
    finally:
        progress.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    words = [c.verdict.word for c in result.claims]
    held, part = words.count("holds"), words.count("holds in part")
    print(f"{run.final(result.path)}: {len(result.sections)} sections, {len(result.files)} "
          f"figures and tables, of {len(result.claims)} claims {held} hold, {part} hold in part "
          f"({time.perf_counter() - t0:.1f} s)")
    return 0
