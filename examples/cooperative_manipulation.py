"""Cooperative manipulation: two hands move one object, in closed loop on the closed-chain plant.

The paper's second experiment, in 3D: the dual-arm spacecraft holds a 6.9 kg box
with both hands (rigid grasps), and the object's centre goes round a vertical
circle while its orientation is held.

- :class:`~ffct.objects.CooperativeSystem` builds one Pinocchio model of robot +
  object: the object rides on one hand and the loop is closed at the other.
- The cooperative controllers stack the object's task rows and the closure rows
  (the two grasps do not move relative to each other); the full-order one adds the
  momentum-rate rows. The internal force (the squeeze between the hands) is not
  determined by the motion: the controllers set it to ``squeeze=``.
- :class:`~ffct.simulation.ClosedChainPlant` is the truth model: Pinocchio's
  constrained dynamics, with Baumgarte stabilisation keeping the grasp closed.

Run: ``python cooperative_manipulation.py`` (prints only; writes nothing).
"""

from __future__ import annotations

import numpy as np

import ffct
from ffct.simulation.simulator import Monitor


def main() -> None:
    """Grasp a box with both hands and move it around a circle with each controller."""
    np.set_printoptions(precision=3, suppress=True)
    robot = ffct.load("spacecraft-dual-7dof")
    q_robot = ffct.ready_configuration(robot)  # both tools in front of the bus
    hands = robot.endpoint_positions(q_robot)
    span = float(np.linalg.norm(hands["left"] - hands["right"]))  # [m]
    print(f"hands {span:.3f} m apart")

    # A uniform box spanning the hands; edges along its own x, y, z [m]. The object
    # frame is placed midway between the hands, with the body's axes; 3D robots get
    # rigid grasps by default (a full wrench passes through each hand).
    box = ffct.RigidObject.box(6.9, (0.10, span, 0.10), name="box")
    system = ffct.CooperativeSystem.grasping(robot, box, q_robot)
    print(system)

    # One step by hand: accelerate the box 0.1 m/s^2 along x (6D object task: x, y,
    # z, then angular x, y, z, world axes at the object frame).
    q, v = system.q_grasp.copy(), np.zeros(system.nv)
    simple = ffct.CooperativeSimplifiedController(system, squeeze=5.0)  # squeeze [N]
    res = simple.compute(q, v, np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]))
    print("joint torques [N m]   ", res.robot_tau)
    print("hand wrenches on box  ", res.grasp_wrenches[:, :3], "(forces [N], world axes)")
    print(f"squeeze {res.squeeze:.3f} N (setpoint 5 N)")

    # Closed loop: a circle of radius 5 cm in the vertical y-z plane (normal x),
    # period 5 s, spun up over 1 s; the PD law (Kp = 100, Kv = 22) runs at 60 Hz,
    # the plant at 1 kHz.
    plant = ffct.ClosedChainPlant(system)
    settings = ffct.SimulationSettings(duration=4.0, physics_rate=1000.0, control_rate=60.0)
    for name, cls in (("full-order", ffct.CooperativeFullOrderController),
                      ("simplified", ffct.CooperativeSimplifiedController)):
        controller = cls(system)
        start = controller.task_state(q, v)[0]
        circle = ffct.Circle(start.position - [0.0, 0.0, 0.05], radius=0.05, period=5.0,
                             normal=(1.0, 0.0, 0.0), phase=np.pi / 2, ramp=1.0,
                             rotation=start.rotation)  # starts at the top of the circle
        sim = ffct.Simulator(plant, ffct.Tracker(controller, [circle]).step,
                             monitors=[Monitor("box", system.object_frame, circle)])
        log = sim.run(q, v, settings)
        err = np.linalg.norm(log.position_error[:, 0], axis=1)
        closure = max(np.abs(plant.closure_error(qk)).max() for qk in log.q)
        print(f"{name}: box position error max {1e3 * err[log.t > 1.5].max():.4f} mm "
              f"after 1.5 s; grasp closure error max {closure:.1e} m")
        assert err[log.t > 1.5].max() < 1e-3 and closure < 1e-6


if __name__ == "__main__":
    main()
