"""A spacecraft arm in Basilisk: ffct's controllers fly a 7-DoF arm on a free-floating bus.

Basilisk (AVS Lab's astrodynamics framework, ``pip install 'ffct[basilisk]'``)
simulates the catalog's ``spacecraft-7dof`` (a 400 kg bus, one 24 kg 7-DoF arm) as a
MuJoCo multibody, ``MJScene``, integrated by Basilisk's RKF45. The MJCF is MuJoCo's
own import of the robot's URDF (:func:`ffct.integrations.basilisk.scene_mjcf`: a free
joint on the bus, one motor per joint, masses checked against Pinocchio's). The
flight software is one Basilisk module, :class:`ffct.integrations.basilisk.FfctControl`:
at 100 Hz it reads the scene's state message, runs ffct's PD law and controller
(full-order, then simplified) and writes the seven motors' input messages. No thruster
acts: the bus floats, pushed about by the arm.

The tool holds its orientation while its tip follows a circle of radius 0.1 m, period
5 s, in inertial space (the ``endpoint`` scenario of ``ffct simulate``), spun up over
the first second from rest. The tracking error is measured by Basilisk itself (the
tool site's ``stateOutMsg``), printed, and plotted into ``--out``; the full-order
controller must stay under 1 mm.

Run: ``python basilisk_arm_on_spacecraft.py [--out DIR] [--duration S]`` (default: a
new temporary folder, 10 s). Without Basilisk it says so and exits.
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

CONTROL_RATE = 100.0  # [Hz]: Basilisk counts time in integer nanoseconds (60 Hz is not exact)
RADIUS, PERIOD, RAMP = 0.10, 5.0, 1.0  # [m], [s], [s]: the circle, as in `ffct simulate`
LABELS = {"full": "full-order", "simplified": "simplified"}


@dataclass(frozen=True)
class Run:
    """One closed-loop run: Basilisk's measurements at the control instants."""

    controller: str                # "full" or "simplified" (ffct.CONTROLLERS)
    t: np.ndarray                  # [s], (n,)
    position_error: np.ndarray     # |tool - reference| [m], (n,)
    orientation_error: np.ndarray  # angle of R_ref R^T [rad], (n,)
    bus_shift: float               # how far the bus origin moved [m]
    bus_turn: float                # how far the bus turned [rad]
    wall_time: float               # [s] for ExecuteSimulation


def run(controller_name: str, duration: float) -> Run:
    """Fly the arm for ``duration`` seconds in Basilisk under one ffct controller."""
    import pinocchio as pin
    from Basilisk.simulation import mujoco, svIntegrators
    from Basilisk.utilities import RigidBodyKinematics, SimulationBaseClass, macros

    import ffct
    from ffct.integrations.basilisk import FfctControl, scene_mjcf

    robot = ffct.load("spacecraft-7dof")
    q0, v0 = ffct.ready_configuration(robot), np.zeros(robot.nv)  # at rest, bus at the origin
    tasks = [ffct.EndpointTask("arm_tool", "pose")]  # 6 rows on 7 joints: the posture resolves
    controller = ffct.make_controller(controller_name, robot, tasks)
    start = controller.task_state(q0, v0)[0]
    # the y-z plane (normal x), centre one radius below the start: phase pi/2 is the start
    circle = ffct.Circle(start.position - [0.0, 0.0, RADIUS], RADIUS, PERIOD,
                         normal=(1.0, 0.0, 0.0), phase=np.pi / 2, ramp=RAMP,
                         rotation=start.rotation)
    tracker = ffct.Tracker(controller, [circle])  # Kp = 100 1/s^2, Kv = 22 1/s

    sim = SimulationBaseClass.SimBaseClass()
    step = macros.sec2nano(1.0 / CONTROL_RATE)
    sim.CreateNewProcess("spacecraft").addTask(sim.CreateNewTask("control", step))
    mjcf = scene_mjcf(robot)  # MuJoCo's import of the URDF, checked against Pinocchio's model
    scene = mujoco.MJScene(mjcf)
    scene.setIntegrator(svIntegrators.svIntegratorRKF45(scene))
    sim.AddModelToTask("control", scene)
    control = FfctControl(scene, tracker, mjcf)  # after the scene: it reads the state at t_k
    sim.AddModelToTask("control", control)
    tool = scene.getSite("arm_tool").stateOutMsg.recorder()  # a site per endpoint frame
    bus = scene.getBody("body").getOrigin().stateOutMsg.recorder()
    sim.AddModelToTask("control", tool)
    sim.AddModelToTask("control", bus)
    sim.InitializeSimulation()
    control.set_state(q0, v0)  # Pinocchio's (q, v) into the scene, through Basilisk's setters

    sim.ConfigureStopTime(macros.sec2nano(duration))
    t0 = time.perf_counter()
    sim.ExecuteSimulation()
    wall = time.perf_counter() - t0

    log = control.log()
    t = tool.times() * macros.NANO2SEC
    assert np.allclose(t, log.t), "the recorder and the module sample the same instants"
    position = np.asarray(tool.r_BN_N)  # the tool origin, inertial frame [m]
    position_error = np.linalg.norm(position - log.reference[:, 0], axis=1)
    # sigma_BN -> [BN] (inertial to tool axes); its transpose is world_from_tool
    orientation_error = np.array([np.linalg.norm(pin.log3(
        circle(ti).rotation @ RigidBodyKinematics.MRP2C(s))) for ti, s in
        zip(t, np.asarray(tool.sigma_BN), strict=True)])
    bus_r, bus_sigma = np.asarray(bus.r_BN_N), np.asarray(bus.sigma_BN)
    bus_turn = max(4.0 * np.arctan(np.linalg.norm(s)) for s in bus_sigma)  # MRP -> angle
    return Run(controller_name, t, position_error, orientation_error,
               float(np.linalg.norm(bus_r - bus_r[0], axis=1).max()), float(bus_turn), wall)


def plot(runs: list[Run], path: Path) -> None:
    """Tracking error of each controller over time."""
    import matplotlib.pyplot as plt

    fig, (ax_p, ax_r) = plt.subplots(2, 1, figsize=(7.0, 5.0), sharex=True)
    for r in runs:
        ax_p.plot(r.t, 1e3 * r.position_error, label=LABELS[r.controller])
        ax_r.plot(r.t, 1e3 * r.orientation_error, label=LABELS[r.controller])
    ax_p.set_ylabel("tool position error [mm]")
    ax_r.set_ylabel("tool orientation error [mrad]")
    ax_r.set_xlabel("time [s]")
    ax_p.set_title("spacecraft-7dof in Basilisk (MJScene, RKF45), ffct control at "
                   f"{CONTROL_RATE:g} Hz", fontsize=10)
    for ax in (ax_p, ax_r):
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    """Run both controllers, print the tracking errors and plot them into ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: a new temporary folder)")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    args = parser.parse_args(argv)
    if importlib.util.find_spec("Basilisk") is None:
        print("skipped: Basilisk is not installed (pip install 'ffct[basilisk]')")
        return
    from importlib.metadata import version

    print(f"Basilisk {version('bsk')}, MJScene with RKF45, ffct control at {CONTROL_RATE:g} Hz, "
          f"{args.duration:g} s")
    print(f"{'controller':12s} {'max [mm]':>9s} {'rms [mm]':>9s} {'max [mrad]':>11s} "
          f"{'bus moved [mm]':>15s} {'bus turned [deg]':>17s} {'run [s]':>8s}")
    runs = [run(name, args.duration) for name in ("full", "simplified")]
    for r in runs:
        print(f"{LABELS[r.controller]:12s} {1e3 * r.position_error.max():9.4f} "
              f"{1e3 * np.sqrt(np.mean(r.position_error**2)):9.4f} "
              f"{1e3 * r.orientation_error.max():11.4f} {1e3 * r.bus_shift:15.2f} "
              f"{np.degrees(r.bus_turn):17.3f} {r.wall_time:8.2f}")
    full = runs[0]
    assert full.position_error.max() < 1e-3, "the full-order controller tracks within 1 mm"

    if importlib.util.find_spec("matplotlib") is None:
        print("no figure: matplotlib is not installed (pip install 'ffct[plot]')")
        return
    out = args.out or Path(tempfile.mkdtemp(prefix="ffct-basilisk-"))
    out.mkdir(parents=True, exist_ok=True)
    plot(runs, out / "tracking_error.png")
    print(f"wrote {out / 'tracking_error.png'}")


if __name__ == "__main__":
    main()
