"""The closed-loop Monte Carlo (per-link 1% mass errors) on a local Dask cluster.

Does neglecting the body's acceleration cost less than a 1% mass error? Each sample
draws a mass and an inertia factor per link and a sensing-noise seed, and runs the
endpoint experiment three times on the compiled loop (full order, simplified, full order
on the perturbed model). The samples are drawn up front from one seed and split into
chunks; a worker builds its robot and controllers once and runs all its chunks, so the
table does not depend on where they ran: this script checks it, bit for bit, against a
serial run of the first samples. On a cluster of several machines pass
``Client("tcp://scheduler:8786")`` instead of the local one: the robot is loaded by its
catalog name on each worker (pass a ``Robot`` instead and it is sent to each worker once,
``client.scatter``).

Needs the ``dask`` and ``plot`` extras (``pip install 'ffct[dask,plot]'``). The CSV and
the distributions' plot go into ``--out`` (default: a new temporary folder).

Run: ``python dask_monte_carlo.py [--samples N] [--workers W] [--out DIR] [--summary FILE]``
(``--summary``: the run's wall time, rate and result as JSON, what ``docs/studies.md``
quotes).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from dask.distributed import Client, LocalCluster

from ffct.analysis.charts import plot_monte_carlo_distributions
from ffct.analysis.closed_loop_mc import closed_loop_monte_carlo, run_samples
from ffct.progress import bar, counter


def main(argv: list[str] | None = None) -> None:
    """Run the Monte Carlo on a local cluster, check its first rows against a serial run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=12, help="samples (three runs each)")
    parser.add_argument("--workers", type=int, default=2, help="Dask worker processes")
    parser.add_argument("--check", type=int, default=4,
                        help="first samples recomputed serially and compared")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: a new temporary folder)")
    parser.add_argument("--summary", type=Path, default=None,
                        help="also write the run's summary (wall time, rate, result) as JSON")
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="ffct-mc-"))
    out.mkdir(parents=True, exist_ok=True)

    # one thread per worker process: each thread keeps its own controllers
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        print("cluster:", client)
        load = os.getloadavg()[0]
        start = time.perf_counter()
        # samples done and the projected finish, on stderr when it is a terminal
        with bar(args.samples, "closed-loop Monte Carlo", unit="sample") as b:
            mc = closed_loop_monte_carlo("planar-two-arm", args.samples, seed=0,
                                         executor=client, progress=counter(b),
                                         chunk_size=max(1, args.samples // 40))
        wall = time.perf_counter() - start
    print(f"{len(mc)} samples ({3 * len(mc)} runs of {mc.duration:g} s) in {wall:.1f} s on "
          f"{args.workers} workers, {len(mc) / wall:.1f} samples/s (load average {load:.1f})")

    check = min(args.check, args.samples)  # rows recomputed here from their factors and seeds
    serial = run_samples("planar-two-arm", mc.mass_factors[:check], mc.inertia_factors[:check],
                         mc.seeds[:check], duration=mc.duration, noise=mc.noise)
    assert np.array_equal(mc.table[:check], serial), "the cluster must not change results"
    print(f"the first {check} rows equal the serial computation's, bit for bit")
    print(f"simplification smaller than the mass error in {mc.simplification_smaller} of "
          f"{len(mc)} samples")
    csv = mc.to_csv(out / "closed_loop_monte_carlo.csv")
    png = plot_monte_carlo_distributions(out / "closed_loop_monte_carlo.png", mc)
    print("wrote", csv, "and", png)
    if args.summary is not None:
        args.summary.write_text(json.dumps({
            "date": time.strftime("%Y-%m-%d"), "samples": len(mc), "runs": 3 * len(mc),
            "duration_s": mc.duration, "workers": args.workers, "wall_s": wall,
            "samples_per_s": len(mc) / wall, "load_average": load,
            "load_average_after": os.getloadavg()[0],
            "cpu_count": os.cpu_count(), "checked_rows": check,
            "simplification_smaller": mc.simplification_smaller}, indent=2) + "\n")
        print("wrote", args.summary)


if __name__ == "__main__":
    main()
