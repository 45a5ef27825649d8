"""``ffct reproduce``: regenerate the paper's results into a report with figures."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from ffct.cli import command
from ffct.errors import ExecutorError


def _configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="reproduction", metavar="DIR",
                   help="output directory for report.md, figures and tables "
                        "(default: reproduction)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--fast", action="store_true",
                      help="reduced mode: 13-point sweeps, coarse grids, few samples (seconds)")
    mode.add_argument("--full", action="store_true",
                      help="long mode: the closed-loop Monte Carlo with 1000 samples (3000 "
                           "runs) and the whole safety campaign (use --jobs or --dask)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of every random draw (Monte-Carlo samples, sensing noise, "
                        "camera grid origins); recorded in the report (default 0)")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="local worker processes for sweeps (default 1; 0 for every core)")
    p.add_argument("--dask", default=None, metavar="ADDRESS",
                   help="run sweeps on a Dask cluster: a scheduler address, or 'local' for a "
                        "LocalCluster with --jobs workers (needs the dask extra)")
    p.add_argument("--section", action="append", default=None, metavar="KEY",
                   help="build only this section (repeatable); see ffct.report")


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
    from ffct.report import generate_report

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    client = cluster = None
    executor: object = args.jobs
    if args.dask:
        client, cluster = _dask_client(args.dask, args.jobs)
        executor = client
    try:
        result = generate_report(args.out, fast=args.fast, full=args.full, seed=args.seed,
                                 executor=executor, log=log, only=args.section)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    words = [c.verdict.word for c in result.claims]
    held, part = words.count("holds"), words.count("holds in part")
    print(f"{result.path}: {len(result.sections)} sections, {len(result.files)} figures and "
          f"tables, of {len(result.claims)} claims {held} hold, {part} hold in part "
          f"({time.perf_counter() - t0:.1f} s)")
    return 0
