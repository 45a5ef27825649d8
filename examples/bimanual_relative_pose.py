"""Bimanual motion without an object model: one hand's pose held relative to the other.

A ``RelativePoseTask(frame, reference, kind)`` asks for the acceleration of
``frame`` relative to ``reference``, in the reference's axes: the two hands of a
robot carrying a tray, or holding a tool between them, when the object itself is
not modelled (``examples/cooperative_manipulation.py`` models it). A motion of the
whole robot moves both hands alike, so the rows' body columns are zero: only the
joints of the two arms move the task.

The robot is ffct's 400 kg bus with two 7-DoF arms. The tasks: the left hand's pose
follows a 5 cm circle in a vertical plane, orientation held (6 rows), and the right
hand keeps its pose relative to the left hand (6 rows); 14 joints, so 2 columns go
to the posture objective. The script

1. checks one full-order step on the free-floating plant: the plant's accelerations
   are the planned ones, momentum is conserved, and the relative position's second
   derivative (finite differences of the frames' placements along the motion, not
   the controller's rows) is the one asked for;
2. runs 4 s in closed loop (plant at 1 kHz, controller at 60 Hz), full-order and
   simplified, and measures on the plant how far the right hand drifts from its
   pose relative to the left one while the left hand draws its circle.

Run: ``python bimanual_relative_pose.py [--duration S]`` (prints only).
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

import ffct
from ffct.simulation.simulator import Monitor, SimulationSettings


def relative_position(robot: ffct.Robot, q: np.ndarray, frame: str, reference: str
                      ) -> np.ndarray:
    """``frame``'s origin relative to ``reference``'s, in ``reference``'s axes [m]."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    ref = data.oMf[robot.frame_id(reference)]
    return ref.rotation.T @ (data.oMf[robot.frame_id(frame)].translation - ref.translation)


def main(argv: list[str] | None = None) -> None:
    """Check one relative-pose step on the plant, then a bimanual closed loop."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time [s]")
    args = parser.parse_args(argv)
    np.set_printoptions(precision=4, suppress=True)

    robot = ffct.load("spacecraft-dual-7dof")
    relative = ffct.RelativePoseTask("right_tool", "left_tool", "pose")
    tasks = [ffct.EndpointTask("left_tool", "pose"), relative]
    full = ffct.FullOrderController(robot, tasks)
    print(full, "- rows:", ", ".join(full.task_labels))

    # --- 1. one step on the plant, a moving state
    q = ffct.ready_configuration(robot)
    v = np.zeros(robot.nv)
    v[robot.body_v] = [0.0, 0.01, 0.0, 0.02, 0.0, 0.0]  # body frame [m/s, rad/s]
    v[robot.joint_v] = 0.1 * np.sin(1.0 + np.arange(robot.n_joints))
    a_des = np.r_[[0.1, 0.0, 0.05, 0.0, 0.2, 0.0],      # left hand [m/s^2, rad/s^2]
                  [0.0, 0.0, 0.3, 0.0, 0.0, 0.0]]       # right relative to left, left axes
    res = full.compute(q, v, a_des)
    plant = ffct.FreeFloatingPlant(robot)
    qdd = plant.forward_dynamics(q, v, res.tau)          # no body force: free floating
    assert np.allclose(qdd, res.qdd, atol=1e-8)
    print("torques [N m]", res.tau)
    print(f"body wrench residual {np.abs(res.body_wrench_residual).max():.1e} "
          "(momentum conserved)")

    # the relative position along q(t) = q (+) (v t + qdd t^2 / 2): its second
    # derivative at t = 0 must be the relative linear acceleration asked for
    h = 1e-3
    p = [relative_position(robot, pin.integrate(robot.model, q, v * t + 0.5 * qdd * t * t),
                           relative.frame, relative.reference) for t in (-h, 0.0, h)]
    accel = (p[0] - 2.0 * p[1] + p[2]) / h**2
    print("relative linear acceleration: asked", a_des[6:9], "got", accel)
    assert np.allclose(accel, a_des[6:9], atol=1e-4)

    # --- 2. closed loop: the left hand circles, the right one follows it rigidly
    q0, v0 = ffct.ready_configuration(robot), np.zeros(robot.nv)
    settings = SimulationSettings(duration=args.duration, physics_rate=1000.0,
                                  control_rate=60.0)
    for name, cls in (("full-order", ffct.FullOrderController),
                      ("simplified", ffct.SimplifiedController)):
        ctrl = cls(robot, tasks)
        left0, rel0 = ctrl.task_state(q0, v0)
        circle = ffct.Circle(left0.position - [0.0, 0.05, 0.0], radius=0.05, period=2.0,
                             normal=(1.0, 0.0, 0.0), ramp=0.5, rotation=left0.rotation)
        tracker = ffct.Tracker(ctrl, [circle, ffct.HoldPoint(rel0.position, rel0.rotation)])
        sim = ffct.Simulator(plant, tracker.step,
                             monitors=[Monitor("left hand", "left_tool", circle),
                                       Monitor("right hand", "right_tool")])
        log = sim.run(q0, v0, settings)
        # measured on the plant: the right hand's pose in the left hand's axes (the
        # log keeps orientations as rotation vectors, world from frame: exp3 them)
        r_left = np.array([pin.exp3(w) for w in log.rotation[:, 0]])
        r_right = np.array([pin.exp3(w) for w in log.rotation[:, 1]])
        rel_p = np.einsum("kji,kj->ki", r_left, log.position[:, 1] - log.position[:, 0])
        rel_r = np.einsum("kji,kjl->kil", r_left, r_right)  # R_left^T R_right
        p_err = np.linalg.norm(rel_p - rel_p[0], axis=1).max()
        angle = max(np.linalg.norm(pin.log3(rel_r[0].T @ r)) for r in rel_r)
        circle_err = np.linalg.norm(log.position[:, 0] - log.reference_position[:, 0],
                                    axis=1).max()
        body = np.abs(log.body_position - log.body_position[0]).max()
        print(f"{name:>10}: right hand vs left hand moved {1e3 * p_err:.4f} mm, "
              f"turned {1e3 * angle:.4f} mrad; left hand off its circle by "
              f"{1e3 * circle_err:.3f} mm; the bus recoiled {1e3 * body:.2f} mm")
        assert p_err < 1e-3 and angle < 1e-2, (p_err, angle)  # [m], [rad]


if __name__ == "__main__":
    main()
