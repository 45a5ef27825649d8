"""Closed-loop simulation with the lab's imperfections, and plots (the paper's Figs. 5-7).

The paper's endpoint experiment on its Table 1 robot: the left endpoint holds its
start point while the right one follows a 10 cm circle in 5 s. The plant is
integrated at 1 kHz (fourth-order Lie-group Runge-Kutta), the controller runs at
60 Hz with a zero-order hold, and the lab's imperfections are switched on: the body
position seen through a vision system with 4 mm x 10 mm resolution, joint springs
and friction from wiring and tubing, and a controller model whose masses are 1% off.

Every figure and log is written into ``--out`` (default: a new temporary folder).

Run: ``python simulation_with_imperfections.py [--out DIR] [--duration S]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ffct  # noqa: E402
from ffct.simulation.imperfections import combine  # noqa: E402
from ffct.simulation.plots import (  # noqa: E402
    plot_error_comparison,
    plot_snapshots,
    plot_tracking,
)


def main(argv: list[str] | None = None) -> None:
    """Run full-order and simplified control with imperfections; save plots and logs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: a new temporary folder)")
    parser.add_argument("--duration", type=float, default=6.0, help="simulated time [s]")
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="ffct-simulation-"))
    out.mkdir(parents=True, exist_ok=True)

    # Presets by name (the CLI's --imperfections), combined and then adjusted as
    # dataclasses: "paper" = sensing + springs; add a 1% model mass error.
    imperfections = dataclasses.replace(combine("paper"), mass_error=0.01, seed=7)
    print("imperfections:", imperfections.describe())

    runs = {}
    for controller in ("full", "simplified"):
        runs[controller] = ffct.run_scenario("endpoint", robot="planar-two-arm",
                                             controller=controller, duration=args.duration,
                                             imperfections=imperfections)
        m = runs[controller].metrics
        circle = m.position["right endpoint (circle)"]  # per axis: rms, max, peak to peak
        print(f"{controller:>10}: right endpoint peak-to-peak error "
              f"x {1e3 * circle['x'].peak_to_peak:.2f} mm, "
              f"y {1e3 * circle['y'].peak_to_peak:.2f} mm "
              f"({m.real_time_factor:.0f}x real time)")

    # ffct's figures in the paper's style ...
    robot = ffct.load("planar-two-arm")
    files = [
        plot_tracking(runs["full"].log, out / "tracking_full.png"),
        plot_snapshots(runs["simplified"].log, robot, out / "snapshots_simplified.png"),
        plot_error_comparison({"full-order": runs["full"].log,
                               "simplified": runs["simplified"].log},
                              out / "errors_full_vs_simplified.png"),
    ]

    # ... and one of our own from the log's arrays: the applied joint torques.
    log = runs["simplified"].log
    fig, ax = plt.subplots(figsize=(6, 3))
    for j, name in enumerate(robot.joint_names):
        ax.step(log.t, log.tau[:, j], where="post", lw=0.8, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("torque [N m]")
    ax.set_title("simplified controller: torques held between 60 Hz samples")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "torques_simplified.png", dpi=110)
    plt.close(fig)
    files.append(out / "torques_simplified.png")

    # The logs: every array of the run, and a CSV for spreadsheets.
    files.append(log.save_npz(out / "log_simplified.npz"))
    files.append(log.save_csv(out / "log_simplified.csv"))
    for f in files:
        assert f.stat().st_size > 0
    print(f"wrote {len(files)} files into {out}:", ", ".join(f.name for f in files))
    assert np.isfinite(log.q).all()


if __name__ == "__main__":
    main()
