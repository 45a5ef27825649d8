"""Station keeping and arm control in one call: a full-order controller with thrusters.

Without thrusters a free-flyer's momentum is conserved: when an arm moves, the bus
recoils, and the full-order controller (Eqs. 6-8) plans around that recoil. With
thrusters (``FullOrderController(..., thrusters=True)``) the body is actuated too:
there are no momentum rows, every column of v is solved for, and a ``BodyTask``
says what the bus must do. One call then gives the joint torques *and* the wrench
the thrusters must apply, ``body_wrench_residual`` (RNEA's body rows, body frame,
force then moment).

The robot is ffct's 400 kg bus with two 7-DoF arms. The tasks: hold the bus's pose
(``BodyTask("pose")``, 6 rows), hold the left hand's pose (6 rows) and move the right
hand's position around a circle (3 rows); the 5 columns left over go to the posture
objective. The script

1. checks one step on the free-floating plant: with the joint torques and the
   thrusters' wrench applied, the bus and both hands accelerate exactly as asked
   (measured with Pinocchio's forward kinematics, independently of the controller),
   and without the wrench the bus does not;
2. runs 4 s in closed loop (plant at 1 kHz, controller at 60 Hz), the thrusters
   applying the controller's body wrench, and compares with the same circle drawn
   without thrusters (full-order, momentum conserved, no body task): the bus stays
   put to well under a micrometre and a microradian, where without thrusters it
   recoils by most of a millimetre and turns by milliradians.

Run: ``python station_keeping_with_thrusters.py [--duration S]`` (prints only).
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

import ffct
from ffct.simulation.simulator import Monitor, SimulationSettings


def frame_accelerations(robot: ffct.Robot, frames: list[str], q: np.ndarray, v: np.ndarray,
                        qdd: np.ndarray) -> list[np.ndarray]:
    """Classical accelerations of ``frames``, LOCAL_WORLD_ALIGNED (linear, angular) (6,)."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q, v, qdd)
    return [pin.getFrameClassicalAcceleration(robot.model, data, robot.frame_id(f),
                                              pin.LOCAL_WORLD_ALIGNED).vector for f in frames]


def main(argv: list[str] | None = None) -> None:
    """Check one thruster step on the plant, then station keeping in closed loop."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time [s]")
    args = parser.parse_args(argv)
    np.set_printoptions(precision=4, suppress=True)

    robot = ffct.load("spacecraft-dual-7dof")
    body = robot.model.names[robot.body_joint_id]  # the bus's frame ("root_joint")
    tasks = [ffct.BodyTask("pose"),                     # the bus: linear, then angular
             ffct.EndpointTask("left_tool", "pose"),
             ffct.EndpointTask("right_tool", "position")]
    ctrl = ffct.FullOrderController(robot, tasks, thrusters=True)
    print(ctrl, f"- {ctrl.task_dim} task rows, {robot.nv} columns")

    # --- 1. one step on the plant, a moving state
    q = ffct.ready_configuration(robot)
    v = np.zeros(robot.nv)
    v[robot.body_v] = [0.01, 0.0, 0.0, 0.0, 0.02, 0.0]  # body frame [m/s, rad/s]
    v[robot.joint_v] = 0.1 * np.cos(np.arange(robot.n_joints))
    a_des = np.r_[np.zeros(6),                       # the bus: no acceleration at all
                  [0.0, 0.1, 0.0, 0.0, 0.0, 0.3],    # left hand [m/s^2, rad/s^2]
                  [0.2, 0.0, -0.1]]                  # right hand [m/s^2]
    res = ctrl.compute(q, v, a_des)
    wrench = res.body_wrench_residual                # what the thrusters must apply
    print("joint torques [N m]", res.tau)
    print("thrusters' wrench, body frame [N, N m]", wrench)

    plant = ffct.FreeFloatingPlant(robot)
    qdd = plant.forward_dynamics(q, v, res.tau, body_wrench=wrench)
    a_body, a_left, a_right = frame_accelerations(robot, [body, "left_tool", "right_tool"],
                                                  q, v, qdd)
    achieved = np.r_[a_body, a_left, a_right[:3]]
    print(f"with the thrusters: |achieved - desired| = {np.abs(achieved - a_des).max():.1e}")
    assert np.allclose(achieved, a_des, atol=1e-8)
    drifting = plant.forward_dynamics(q, v, res.tau)  # the same torques, thrusters off
    a_body_off = frame_accelerations(robot, [body], q, v, drifting)[0]
    print(f"without them the bus accelerates by {np.abs(a_body_off).max():.2e} "
          "(m/s^2, rad/s^2)")
    assert np.abs(a_body_off).max() > 1e-3

    # --- 2. closed loop: hold the bus and the left hand, circle the right hand
    q0, v0 = ffct.ready_configuration(robot), np.zeros(robot.nv)
    body0, left0, right0 = ctrl.task_state(q0, v0)
    circle = ffct.Circle(right0.position - [0.0, 0.05, 0.0], radius=0.05, period=2.0,
                         normal=(1.0, 0.0, 0.0), ramp=0.5)  # vertical plane, 5 cm
    settings = SimulationSettings(duration=args.duration, physics_rate=1000.0,
                                  control_rate=60.0)
    tracker = ffct.Tracker(ctrl, [ffct.HoldPoint(body0.position, body0.rotation),
                                  ffct.HoldPoint(left0.position, left0.rotation), circle])
    thrust = []  # the thrusters apply what the controller asks, at every control sample

    def thrusters(t: float, result: ffct.ControlResult) -> np.ndarray:
        thrust.append(result.body_wrench_residual.copy())
        return result.body_wrench_residual

    sim = ffct.Simulator(plant, tracker.step,
                         monitors=[Monitor("bus", body, ffct.HoldPoint(body0.position)),
                                   Monitor("right hand", "right_tool", circle)],
                         body_wrench=thrusters)
    kept = sim.run(q0, v0, settings)

    # the same right-hand circle without thrusters: momentum conserved, the bus recoils
    free = ffct.FullOrderController(robot, tasks[1:])
    free_tracker = ffct.Tracker(free, [ffct.HoldPoint(left0.position, left0.rotation),
                                       circle])
    free_sim = ffct.Simulator(plant, free_tracker.step,
                              monitors=[Monitor("bus", body), Monitor("right hand",
                                                                      "right_tool", circle)])
    drift = free_sim.run(q0, v0, settings)

    moved = {}
    for name, log in (("with thrusters", kept), ("without", drift)):
        # the log keeps the body's orientation as a rotation vector (world from body)
        turn = max(np.linalg.norm(pin.log3(pin.exp3(log.body_rotation[0]).T @ pin.exp3(w)))
                   for w in log.body_rotation)
        shift = np.linalg.norm(log.body_position - log.body_position[0], axis=1).max()
        hand = np.linalg.norm(log.position[:, 1] - log.reference_position[:, 1], axis=1).max()
        moved[name] = (shift, turn)
        print(f"{name:>15}: the bus moved {1e6 * shift:8.3f} um and turned "
              f"{1e6 * turn:8.3f} urad at most; the right hand was off its circle by "
              f"{1e3 * hand:.3f} mm at most")
    thrust = np.array(thrust)
    print(f"largest thruster force {np.abs(thrust[:, :3]).max():.2f} N, moment "
          f"{np.abs(thrust[:, 3:]).max():.2f} N m")
    (shift_kept, turn_kept), (shift_free, turn_free) = moved.values()
    assert shift_kept < 1e-6 and turn_kept < 1e-6, moved  # [m], [rad]
    assert shift_free > 1e-4 and turn_free > 1e-4, moved


if __name__ == "__main__":
    main()
