"""Full-order vs simplified control of a free-flyer: torques, the body residual, T on the plant.

The robot is ffct's 400 kg spacecraft bus with two 7-DoF arms (n = 6 + 14 = 20),
each hand given a 6D pose task (12 rows for 14 joints: the two redundant columns go
to a posture objective, the same way in both controllers).

- The **full-order** controller (Eqs. 6-8) stacks the system momentum-rate rows on
  the task rows and solves for all 20 accelerations: applied to the free-floating
  plant, its torques give exactly the desired hand accelerations and leave the
  momentum unchanged.
- The **simplified** controller (Eqs. 9-12) takes the body acceleration as zero and
  solves only each arm's own Jacobian (two independent blocks), keeping body
  velocity in the nonlinear terms. RNEA's body rows, ``body_wrench_residual``, are
  the wrench the body would need to really stay unaccelerated; nobody applies it,
  so the body recoils and the hands miss their targets by a little.

The open-loop map ``a_actual = T a_des + f_NL`` (Eq. 14) measures that "little" on
the plant: the full-order T is the identity, the simplified one is close to it, and
the paper's question is whether it is closer than a 1% error in the masses.

Run: ``python full_order_vs_simplified.py`` (prints only; writes nothing).
"""

from __future__ import annotations

import numpy as np

import ffct
from ffct.analysis.open_loop import open_loop_error


def main() -> None:
    """Compare the two controllers' torques and open-loop maps on the dual-arm robot."""
    np.set_printoptions(precision=4, suppress=True, linewidth=100)
    robot = ffct.load("spacecraft-dual-7dof")
    tasks = [ffct.EndpointTask("left_tool", "pose"), ffct.EndpointTask("right_tool", "pose")]
    full = ffct.FullOrderController(robot, tasks)  # method="structured" gives the same torques
    simple = ffct.SimplifiedController(robot, tasks)

    # A moving state: the bus drifts at 2 cm/s and turns at 0.05 rad/s (body frame,
    # Pinocchio's convention for a free-flyer's v), the arms move.
    q = ffct.ready_configuration(robot)
    v = np.zeros(robot.nv)
    v[robot.body_v] = [0.02, 0.0, 0.0, 0.0, 0.0, 0.05]  # [m/s, rad/s], body frame
    v[robot.joint_v] = 0.1 * np.sin(np.arange(robot.n_joints))  # [rad/s]
    a_des = np.tile([0.05, 0.0, 0.1, 0.0, 0.0, 0.2], 2)  # per hand [m/s^2, rad/s^2]

    r_full = full.compute(q, v, a_des)
    r_simple = simple.compute(q, v, a_des)
    print("full-order tau [N m]", r_full.tau)
    print("simplified tau [N m]", r_simple.tau)
    print("body wrench residual, full-order [N, N m]", r_full.body_wrench_residual)
    print("body wrench residual, simplified [N, N m]", r_simple.body_wrench_residual)

    # Apply each controller's torques to the plant (the exact robot, no body force)
    # and measure the open-loop map T, f_NL column by column (m + 2 plant calls).
    plant = ffct.FreeFloatingPlant(robot)
    linear = np.tile([True] * 3 + [False] * 3, 2)  # position rows of both hands
    for name, ctrl in (("full-order", full), ("simplified", simple)):
        err = open_loop_error(ctrl, plant, q, v)
        dev = np.abs(err.deviation)
        print(f"\n{name}: |a_actual - a_des| = "
              f"{np.abs(err.predict(a_des) - a_des).max():.2e} (m/s^2, rad/s^2)")
        print(f"  |T - I| max: position rows {dev[linear].max():.2e}, "
              f"orientation rows {dev[~linear].max():.2e}; |f_NL| max "
              f"{np.abs(err.f_nl).max():.2e}")
    assert open_loop_error(full, plant, q, v).max_deviation < 1e-8  # exact

    # The paper's yardstick: the full-order controller on a model whose masses and
    # inertias are all 1% too large, acting on the true robot.
    heavy = ffct.FullOrderController(robot.with_scaled_masses(body=1.01, arms=1.01), tasks)
    dev_mass = open_loop_error(heavy, plant, q, v).max_deviation
    dev_simple = open_loop_error(simple, plant, q, v).max_deviation
    print(f"\n|T - I|: simplified {dev_simple:.2e}, full-order with +1% masses {dev_mass:.2e}")
    print("=> the simplification costs", "less" if dev_simple < dev_mass else "more",
          "than a 1% mass error at this state")

    # The right hand's 6 x 6 block of T (simplified). The largest error is T[ry, z]:
    # pushing the hand up pitches the bus (the reaction the model neglects), and the
    # hand turns with it; T[z, z] < 1 is the same recoil seen in the position row.
    print("\nT, right hand (simplified), rows and columns x, y, z, rx, ry, rz:")
    print(open_loop_error(simple, plant, q, v).block("right_tool").T)


if __name__ == "__main__":
    main()
