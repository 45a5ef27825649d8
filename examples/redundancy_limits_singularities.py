"""Redundancy, torque limits and singularities: posture, a proxsuite QP, damped least squares.

A 3D position task on a 7-DoF arm leaves 4 joint columns free. ffct resolves them
explicitly, never by truncation:

1. **Posture**: the controller takes the joint acceleration closest to
   ``kp (q_ref - q) - kv v`` that still meets the task exactly (default: damp the
   joint velocities, kv = 2 1/s). The same rule holds in the full-order and the
   simplified controller.
2. **Limits**: with ``limits=Limits(accel=..., torque=...)`` the same rows are solved
   as a QP (proxsuite) with joint acceleration and torque bounds. Tasks stay exact,
   or the QP raises :class:`ffct.InfeasibleError`; ``soft_tasks=True`` trades task
   error for feasibility instead.
3. **Singularities**: a (nearly) singular Jacobian raises
   :class:`ffct.SingularConfigurationError` with its condition number, unless the
   controller is built with ``damping > 0`` (damped least squares).

Run: ``python redundancy_limits_singularities.py`` (prints only; writes nothing).
"""

from __future__ import annotations

import numpy as np

import ffct
from ffct.analysis.open_loop import endpoint_measure


def achieved(controller: ffct.Controller, q: np.ndarray, v: np.ndarray,
             tau: np.ndarray) -> np.ndarray:
    """The task acceleration the free-floating robot gets from ``tau`` (world axes)."""
    qdd = ffct.FreeFloatingPlant(controller.robot).forward_dynamics(q, v, tau)
    return endpoint_measure(controller)(q, v, qdd)  # J qdd + J-dot v, LOCAL_WORLD_ALIGNED


def main() -> None:
    """Posture, limits and damping on the 7-DoF spacecraft arm."""
    np.set_printoptions(precision=3, suppress=True)
    robot = ffct.load("spacecraft-7dof")
    task = [ffct.EndpointTask("arm_tool", "position")]  # 3 rows, 7 joint columns
    q = ffct.ready_configuration(robot)
    v = np.zeros(robot.nv)
    v[robot.joint_v] = 0.2  # every joint turning at 0.2 rad/s
    a_des = np.array([0.0, 0.0, 0.5])  # [m/s^2], world axes

    # 1. Posture: the task is met exactly with either objective; the joints differ.
    q_ref = robot.q_from_angles({"arm_joint2": 30, "arm_joint4": -60}, degrees=True)
    for label, posture in (("damp joint velocities", None),
                           ("pull towards q_ref", ffct.Posture(q_ref, kp=4.0, kv=2.0))):
        ctrl = ffct.FullOrderController(robot, task, posture=posture)
        res = ctrl.compute(q, v, a_des)
        error = np.abs(achieved(ctrl, q, v, res.tau) - a_des).max()
        print(f"posture: {label:22s} joint qdd {res.qdd[robot.joint_v]}, "
              f"task error {error:.1e} m/s^2")
        assert error < 1e-9

    # 2. Torque limits: what does this acceleration cost without limits?
    big = np.array([0.0, 0.0, 4.0])
    free = ffct.FullOrderController(robot, task).compute(q, v, big)
    print(f"\nunlimited: max |tau| = {np.abs(free.tau).max():.2f} N m")
    bound = 0.8 * np.abs(free.tau).max()
    limited = ffct.FullOrderController(robot, task, limits=ffct.Limits(torque=bound))
    res = limited.compute(q, v, big)  # redundancy lets the QP shift effort between joints
    error = np.abs(achieved(limited, q, v, res.tau) - big).max()
    print(f"QP, |tau| <= {bound:.2f}: max |tau| = {np.abs(res.tau).max():.2f} N m, "
          f"task error {error:.1e} m/s^2")
    assert np.abs(res.tau).max() <= bound + 1e-6 and error < 1e-6
    try:
        ffct.FullOrderController(robot, task, limits=ffct.Limits(torque=0.1)).compute(q, v, big)
    except ffct.InfeasibleError as exc:
        print("QP, |tau| <= 0.1 N m, hard task: InfeasibleError:", exc)
    else:
        raise AssertionError("0.1 N m cannot give 4 m/s^2")
    soft = ffct.FullOrderController(robot, task, limits=ffct.Limits(torque=0.1, soft_tasks=True))
    res = soft.compute(q, v, big)
    print(f"QP, |tau| <= 0.1 N m, soft task: max |tau| = {np.abs(res.tau).max():.3f} N m, "
          f"tool gets {achieved(soft, q, v, res.tau)} m/s^2 of {big}")
    assert np.abs(res.tau).max() <= 0.1 + 1e-6

    # 3. Singularity: the arm stretched straight out cannot move its tool along itself.
    straight = robot.q_from_angles({}, degrees=True)  # all joints at zero
    exact = ffct.FullOrderController(robot, task)
    try:
        exact.compute(straight, np.zeros(robot.nv), a_des)
    except ffct.SingularConfigurationError as exc:
        print("\nstraight arm: SingularConfigurationError:", exc)
    else:
        raise AssertionError("the straight arm is singular")
    damped = ffct.FullOrderController(robot, task, damping=0.05)
    res = damped.compute(straight, np.zeros(robot.nv), a_des)
    print(f"damping 0.05: finite torques, max |tau| = {np.abs(res.tau).max():.3f} N m")
    assert np.all(np.isfinite(res.tau))


if __name__ == "__main__":
    main()
