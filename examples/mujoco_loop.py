"""ffct's controllers in your own MuJoCo loop: ffct.mujoco.Controller writes the torques.

You keep your MuJoCo model, data and loop; :class:`ffct.mujoco.Controller` reads
``data.qpos``/``data.qvel`` each control period and writes the joint torques to
``data.qfrc_applied`` (or to motors through ``data.ctrl``). Here the "user's" model
is ffct's dual-arm spacecraft exported to MJCF (:func:`ffct.mujoco.robot_mjcf`), with
a free-floating 1 kg box added to the scene (the adapter leaves other bodies alone).
The left tool holds its pose, the right tool draws a 5 cm circle in inertial space;
MuJoCo steps at 1 kHz with its RK4, the controller runs at 62.5 Hz (every 16 steps),
full-order and simplified, the second through the motors.

Needs the ``mujoco`` extra. Run: ``python mujoco_loop.py`` (prints only; writes nothing).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

import ffct
import ffct.mujoco

STEPS_PER_CONTROL = 16  # 1 kHz physics, 62.5 Hz control
DURATION = 3.0  # [s]
BOX = ('<body name="box" pos="2 0 0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/>'
       '<inertial pos="0 0 0" mass="1" diaginertia="0.0067 0.0067 0.0067"/></body>')
MOTORS = "".join(f'<motor joint="{side}_joint{k}" gear="100"/>' for side in ("left", "right")
                 for k in range(1, 8))


def user_model(robot: ffct.Robot, motors: bool) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The MuJoCo scene a user would have: the robot, a box, maybe motors."""
    xml = ffct.mujoco.robot_mjcf(robot).replace("</worldbody>", BOX + "</worldbody>")
    if motors:
        xml = xml.replace("</mujoco>", f"<actuator>{MOTORS}</actuator></mujoco>")
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    q = ffct.ready_configuration(robot)
    data.qpos[7:21] = q[7:]  # the arms at the ready pose; the body at the origin
    mujoco.mj_forward(model, data)
    return model, data


def run(controller: str, motors: bool) -> float:
    """Run the user's loop; returns the right tool's largest error after 1 s [m]."""
    robot = ffct.load("spacecraft-dual-7dof")
    model, data = user_model(robot, motors)
    tasks = [ffct.EndpointTask("left_tool", "pose"), ffct.EndpointTask("right_tool", "pose")]
    q = ffct.ready_configuration(robot)
    left, right = (robot.frame_placement(q, f) for f in ("left_tool", "right_tool"))
    # the circle in the y-z plane starts at the right tool, centre 5 cm below it
    circle = ffct.Circle(right.translation - [0.0, 0.0, 0.05], 0.05, 4.0, normal=(1, 0, 0),
                         phase=math.pi / 2, ramp=1.0, rotation=right.rotation)
    hold = ffct.HoldPoint(left.translation, rotation=left.rotation)
    control = ffct.mujoco.Controller(model, data, tasks, [hold, circle], robot=robot,
                                     controller=controller,
                                     actuation="ctrl" if motors else "qfrc_applied")
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "right_tool")
    worst = 0.0
    for k in range(int(DURATION * 1000)):
        if k % STEPS_PER_CONTROL == 0:
            control.step()  # reads data.qpos/qvel, writes qfrc_applied or ctrl
        mujoco.mj_step(model, data)
        if data.time > 1.0:  # after the ramp: MuJoCo's own site position
            worst = max(worst, float(np.linalg.norm(data.site_xpos[site]
                                                    - circle(data.time).position)))
    box = data.qpos[21:24]
    assert np.allclose(box, [2.0, 0.0, 0.0]), box  # the box was left alone
    return worst


def main() -> None:
    """Both controllers in the same MuJoCo loop; the full-order one tracks to < 1 mm."""
    full = run("full", motors=False)
    simplified = run("simplified", motors=True)
    print(f"right tool circle, {DURATION:g} s in MuJoCo at 1 kHz, control at "
          f"{1000 / STEPS_PER_CONTROL:g} Hz")
    print(f"  full-order (data.qfrc_applied)      max error {1e3 * full:.3f} mm")
    print(f"  simplified (data.ctrl, gear 100)    max error {1e3 * simplified:.3f} mm")
    assert full < 1e-3, full
    assert simplified > full  # neglecting the body's motion costs accuracy


if __name__ == "__main__":
    main()
