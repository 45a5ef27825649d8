"""A fixed-base arm (the paper's Eqs. 1-5): one Jacobian solve, then inverse dynamics.

The paper starts from the classical computed-torque law of a fixed-base arm:

    a     = J qdd + J-dot v                    (Eqs. 1-3: endpoint acceleration)
    qdd   = J^-1 (a_des - J-dot v)             (Eq. 5: one linear solve)
    tau   = M qdd + h                          (Eq. 4: inverse dynamics, pin.rnea)

This script builds that controller for the 7-DoF arm of ffct's spacecraft URDF with
its bus bolted to the ground (``base="fixed"``), the last wrist joint locked so the 6D
pose task is square, recomputes Eqs. (1)-(5) by hand with Pinocchio to show there is nothing
hidden, checks the torques on forward dynamics, and closes the loop around it with
the paper's PD law while the tool draws a circle.

Run: ``python fixed_base_arm.py`` (prints only; writes nothing).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import ffct
from ffct.catalog import urdf_dir
from ffct.simulation.simulator import Monitor

LWA = pin.LOCAL_WORLD_ALIGNED  # world axes at the frame origin: ffct's task frame


def main() -> None:
    """Build the fixed-base controller, check it by hand, and track a circle."""
    # The URDF ships with ffct. base="fixed" welds its root link (the bus) to the
    # world; locking the last wrist joint leaves 6 joints for the 6 task rows.
    robot = ffct.load_robot(urdf_dir() / "spacecraft_7dof.urdf", base="fixed",
                            endpoints={"arm": "arm_tool"}, locked_joints=["arm_joint7"],
                            name="fixed-arm")
    print(robot.summary())

    task = ffct.EndpointTask("arm_tool", "pose")  # 3 linear + 3 angular rows, world axes
    controller = ffct.FixedBaseController(robot, [task])

    # A state away from singularities: shoulder pitched, elbow bent, joints moving.
    q = robot.q_from_angles({"arm_joint2": 45, "arm_joint4": -90, "arm_joint6": 45},
                            degrees=True)
    v = np.linspace(-0.2, 0.3, robot.nv)  # joint rates [rad/s]
    a_des = np.array([0.1, -0.05, 0.2, 0.0, 0.3, -0.1])  # [m/s^2] then [rad/s^2]

    result = controller.compute(q, v, a_des)
    print("tau [N m]         ", np.round(result.tau, 4))

    # Eqs. (1)-(5) by hand. The drift J-dot v is the frame's classical acceleration
    # at zero joint acceleration (no J-dot matrix needed).
    model, data = robot.model, robot.model.createData()
    frame = model.getFrameId("arm_tool")
    pin.computeJointJacobians(model, data, q)
    jac = pin.getFrameJacobian(model, data, frame, LWA)
    pin.forwardKinematics(model, data, q, v, np.zeros(robot.nv))
    drift = pin.getFrameClassicalAcceleration(model, data, frame, LWA).vector
    qdd = np.linalg.solve(jac, a_des - drift)  # Eq. (5)
    tau = pin.rnea(model, data, q, v, qdd)  # Eq. (4): M qdd + h
    print("tau by hand [N m] ", np.round(tau, 4))
    assert np.allclose(tau, result.tau, atol=1e-9), "controller differs from Eqs. (1)-(5)"

    # The torques applied to the (exact) robot give exactly the desired acceleration.
    qdd_plant = pin.aba(model, data, q, v, result.tau)
    pin.forwardKinematics(model, data, q, v, qdd_plant)
    achieved = pin.getFrameClassicalAcceleration(model, data, frame, LWA).vector
    print("achieved a - a_des", f"{np.abs(achieved - a_des).max():.1e}")
    assert np.allclose(achieved, a_des, atol=1e-9)

    # Closed loop: PD in task space (Kp = 100 1/s^2, Kv = 22 1/s), the controller at
    # 100 Hz, the plant integrated at 1 kHz. The tool circles in the world's x-z
    # plane (normal y) with its orientation held.
    q0 = q
    start = controller.task_state(q0, np.zeros(robot.nv))[0]
    circle = ffct.Circle(start.position - [0.05, 0.0, 0.0], radius=0.05, period=2.0,
                         normal=(0.0, 1.0, 0.0), ramp=0.5, rotation=start.rotation)
    tracker = ffct.Tracker(controller, [circle])
    sim = ffct.Simulator(ffct.FreeFloatingPlant(robot), tracker.step,
                         monitors=[Monitor("tool", "arm_tool", circle)])
    log = sim.run(q0, np.zeros(robot.nv),
                  ffct.SimulationSettings(duration=3.0, physics_rate=1000.0,
                                          control_rate=100.0))
    error = np.linalg.norm(log.position_error[:, 0], axis=1)  # [m]
    late = log.t > 1.0  # after the spin-up
    print(f"tracking error after 1 s: max {1e3 * error[late].max():.3f} mm "
          f"(sample-and-hold at 100 Hz is the only error left)")
    assert error[late].max() < 2e-3


if __name__ == "__main__":
    main()
