"""A mass sweep of the open-loop error T (the paper's Fig. 1) on a local Dask cluster.

How good is the simplified controller as the body gets lighter or heavier? The
sweep scales the body's mass and rotational inertia of the Table 1 robot by
log-spaced factors and computes ``T`` (Eq. 14) at each one. Sweeps split their
points into chunks and hand them to an executor: serial, local processes
(``executor=2``), or, as here, a ``dask.distributed`` cluster. The same code runs on
a remote cluster by passing ``Client("tcp://scheduler:8786")`` instead; the results
do not depend on the executor.

Needs the ``dask`` extra (``pip install 'ffct[dask]'``). The CSV and the plot go into
``--out`` (default: a new temporary folder).

Run: ``python dask_mass_sweep.py [--out DIR] [--points N] [--workers W]``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from dask.distributed import Client, LocalCluster

import ffct
from ffct.analysis.plots import plot_sweep
from ffct.analysis.sweeps import OpenLoopSetup, default_factors, mass_sweep
from ffct.executor import SerialExecutor


def main(argv: list[str] | None = None) -> None:
    """Sweep the body mass on a local Dask cluster, check it against a serial run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: a new temporary folder)")
    parser.add_argument("--points", type=int, default=13, help="mass factors, 1e-3..1e3")
    parser.add_argument("--workers", type=int, default=2, help="Dask worker processes")
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="ffct-sweep-"))
    out.mkdir(parents=True, exist_ok=True)

    robot = ffct.load("planar-two-arm")
    # The paper's analysis: the right arm's endpoint (shoulder 45 deg, elbow 90 deg),
    # the left arm held by its own task; simplified controller, exact masses known.
    setup = OpenLoopSetup(robot, tasks=(ffct.EndpointTask("left_tip", "xy"),
                                        ffct.EndpointTask("right_tip", "xy")))
    factors = default_factors(args.points)  # log-spaced, 1e-3 .. 1e3, includes 1

    # One worker thread per process: the work is pure Python + Pinocchio (GIL-bound).
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        print("cluster:", client)
        result = mass_sweep(setup, "body", factors, executor=client,
                            description="body mass and inertia, Table 1 robot")

    serial = mass_sweep(setup, "body", factors, executor=SerialExecutor())
    assert np.array_equal(result.T, serial.T), "executors must not change results"

    right = result.select("right_tip")
    print(f"{'body factor':>12} {'max |T - I|':>12}  (right endpoint)")
    for f, dev in zip(right.factors, right.max_deviation, strict=True):
        print(f"{f:12.3g} {dev:12.2e}")
    band = right.within(0.03)
    print("T within 3% of I for body factors", f"{band[0]:.3g} to {band[1]:.3g}"
          if band else "nowhere")

    csv = result.to_csv(out / "body_sweep.csv")
    png = plot_sweep(right, out / "body_sweep.png",
                     title="T of the right endpoint over the body mass factor")
    print("wrote", csv, "and", png)


if __name__ == "__main__":
    main()
