"""A robot nobody here wrote: example-robot-data's UR5 on a spacecraft bus, with payloads.

Any URDF loads with :func:`ffct.load_robot`; here the UR5 that example-robot-data
installs (the ``example-robot-data`` package, a dependency of ffct). With
``base="free-flyer"`` its root link becomes the floating body; on its own that body
is the UR5's 4 kg base plate, far too light for the simplified controller, whose
model assumes the body does not move. Mounting the arm on a 400 kg bus (its mass
added to the body in the Pinocchio model) makes the simplification good again;
payloads in the gripper (:meth:`ffct.Robot.with_payload`) change it, as in the
paper's Fig. 2, while the full-order controller stays exact throughout.

Run: ``python ur5_on_a_spacecraft.py`` (prints only; writes nothing).
"""

from __future__ import annotations

import os

import numpy as np
import pinocchio as pin
from example_robot_data.robots_loader import UR5Loader, getModelPath

import ffct
from ffct.analysis.open_loop import open_loop_error
from ffct.robot import build_model


def ur5_urdf() -> str:
    """Path of the UR5 URDF installed by example-robot-data (no meshes are loaded)."""
    relative = os.path.join(UR5Loader.path, UR5Loader.urdf_subpath, UR5Loader.urdf_filename)
    return os.path.join(getModelPath(relative), relative)


def main() -> None:
    """Load the UR5 as a free-flyer, mount it on a bus, and compare T with payloads."""
    arm = ffct.load_robot(ur5_urdf(), base="free-flyer", endpoints={"arm": "tool0"},
                          name="ur5-free-flyer")
    print(arm.summary(), "\n")

    # The bus: a uniform 400 kg box, 1.2 x 1.2 x 1.0 m, its centre 0.5 m under the
    # arm's base link (the arm stands on its top face). build_model gives the checked
    # Pinocchio model of the URDF; joint 1 is the free-flyer (the body), and adding
    # the box's inertia there makes the bus part of the body. Robot() validates it.
    model = build_model(ur5_urdf(), base="free-flyer")
    bus = pin.Inertia.FromBox(400.0, 1.2, 1.2, 1.0)
    model.inertias[1] = model.inertias[1] + pin.SE3(np.eye(3), np.array([0, 0, -0.5])).act(bus)
    spacecraft = ffct.Robot(model, "free-flyer", endpoints={"arm": "tool0"},
                            name="ur5-spacecraft", source="example-robot-data ur5 + 400 kg bus")

    # A well-conditioned pose: shoulder lifted, elbow bent, wrist down.
    q = arm.q_from_angles({"shoulder_lift_joint": -60, "elbow_joint": 90,
                           "wrist_1_joint": -120, "wrist_2_joint": -90}, degrees=True)
    v = np.zeros(arm.nv)  # at rest: f_NL = 0, T is all there is
    tasks = [ffct.EndpointTask("tool0", "pose")]  # 6 rows, 6 joints: square

    print(f"{'robot':38s} {'body [kg]':>10s} {'|T - I| simplified':>19s} "
          f"{'|T - I| full-order':>19s}")
    cases = [("UR5 on its own base plate", arm), ("UR5 on the 400 kg bus", spacecraft)]
    for payload in (2.0, 5.0, 10.0):
        # a point mass 5 cm beyond the tool flange, in the tool frame
        cases.append((f"  ... holding {payload:g} kg", spacecraft.with_payload(
            "tool0", mass=payload, com=(0.0, 0.0, 0.05))))
    for label, robot in cases:
        plant = ffct.FreeFloatingPlant(robot)  # the truth: the same robot, free-floating
        simple = open_loop_error(ffct.SimplifiedController(robot, tasks), plant, q, v)
        full = open_loop_error(ffct.FullOrderController(robot, tasks), plant, q, v)
        print(f"{label:38s} {robot.body_mass:10.1f} {simple.max_deviation:19.4f} "
              f"{full.max_deviation:19.1e}")
        assert full.max_deviation < 1e-8  # the full-order controller is exact

    # Robots are immutable: with_payload and with_scaled_masses return new ones.
    loaded = spacecraft.with_payload("tool0", mass=5.0, name="tool")
    doubled = loaded.with_scaled_masses(payload=2.0)  # what the paper's Fig. 2 sweeps
    print("\npayloads:", [(p.name, p.frame, p.mass) for p in loaded.payloads],
          "-> scaled x 2:", [p.mass for p in doubled.payloads])
    print(f"total mass {loaded.total_mass:.2f} kg -> {doubled.total_mass:.2f} kg "
          f"(the original kept: {spacecraft.total_mass:.2f} kg)")


if __name__ == "__main__":
    main()
