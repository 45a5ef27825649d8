"""Regenerate the pictures of the docs page "ffct with MuJoCo and Basilisk".

Run from the checkout: ``MUJOCO_GL=egl .venv/bin/python docs/assets/make_mujoco_assets.py``
(MuJoCo's offscreen renderer needs EGL, Debian's ``libegl1`` and ``libegl-mesa0``, or
``MUJOCO_GL=osmesa`` with ``libosmesa6``). It prints the measured agreements.
"""

from __future__ import annotations

import math
import re
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

import ffct  # noqa: E402
import ffct.mujoco  # noqa: E402
from ffct.simulation.scenarios import run_scenario  # noqa: E402
from ffct.simulation.simulator import SimulationSettings  # noqa: E402
from ffct.viz import render_frames  # noqa: E402

HERE = Path(__file__).resolve().parent
PAGE = HERE.parent / "mujoco-basilisk.md"
SKY = ('<asset><texture name="sky" type="skybox" builtin="gradient" rgb1="1 1 1" '
       'rgb2="0.84 0.87 0.91" width="64" height="64"/></asset>'
       '<visual><global offwidth="960" offheight="720"/><headlight ambient="0.45 0.45 0.45" '
       'diffuse="0.6 0.6 0.6"/></visual>')


def agreement() -> None:
    """The endpoint paths on both plants (dual-arm), and their gap over time (3 robots)."""
    settings = SimulationSettings(2.0, 1000.0, 60.0)
    fig, (paths, gaps) = plt.subplots(1, 2, figsize=(9.6, 3.8), dpi=110)
    for name, color in (("planar-two-arm", "tab:red"), ("spacecraft-dual-7dof", "tab:blue"),
                        ("ur5", "tab:green")):
        runs = {p: run_scenario("endpoint", name, "full", 2.0, settings=settings, plant=p)
                for p in ("pinocchio", "mujoco")}
        a, b = runs["pinocchio"].log, runs["mujoco"].log
        gap = np.max(np.linalg.norm(a.position - b.position, axis=-1), axis=1)
        print(f"{name}: largest endpoint-path gap {gap.max():.2e} m")
        gaps.semilogy(a.t, np.maximum(gap, 1e-17), color=color, label=name)
        if name == "spacecraft-dual-7dof":
            k = a.labels.index("right endpoint (circle)")
            for log, style, label in ((a, "-", "Pinocchio plant"), (b, "--", "MuJoCo plant")):
                paths.plot(log.position[:, k, 1], log.position[:, k, 2], style, label=label,
                           color="tab:blue" if style == "-" else "tab:orange")
            paths.plot(*a.reference_position[:, k, 1:].T, ":", color="grey",
                       label="commanded")
    paths.set(xlabel="y [m]", ylabel="z [m]", title="dual-arm spacecraft, right endpoint")
    paths.set_aspect("equal", adjustable="datalim")
    paths.legend(fontsize=8)
    gaps.axhline(1e-6, color="k", lw=0.8, ls=":")
    gaps.text(0.05, 1.4e-6, "the tests' bound, 1e-6 m", fontsize=8)
    gaps.set(xlabel="t [s]", ylabel="|p_MuJoCo - p_Pinocchio| [m]", ylim=(1e-17, 1e-4),
             title="endpoint paths, MuJoCo vs Pinocchio plant")
    gaps.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(HERE / "mujoco_plant_agreement.png")
    plt.close(fig)


def _camera(lookat: list[float], distance: float, azimuth: float,
            elevation: float) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.lookat[:], cam.distance, cam.azimuth, cam.elevation = lookat, distance, azimuth, \
        elevation
    return cam


def _trail(scene: mujoco.MjvScene, points: np.ndarray, rgba: list[float], size: float) -> None:
    for p in points:
        if scene.ngeom >= scene.maxgeom:
            break
        mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE,
                            [size, 0, 0], p, np.eye(3).ravel(), np.asarray(rgba, np.float32))
        scene.ngeom += 1


def mjcf_robot() -> None:
    """The docs' MJCF arm, rendered by MuJoCo at the start of its circle."""
    arm = re.search(r'ARM = """(.*?)"""', PAGE.read_text(), re.DOTALL).group(1)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "arm.xml"
        path.write_text(arm)
        robot = ffct.load_robot(path)
        start = robot.q_from_angles({"shoulder": -30, "elbow": 70, "wrist": 30}, degrees=True)
        run = run_scenario("endpoint", robot, "full", 5.0, q0=start, plant="mujoco")
    model = mujoco.MjModel.from_xml_string(arm.replace("<worldbody>", SKY + "<worldbody>"))
    data = mujoco.MjData(model)
    plant = run.setup.plant
    q = run.log.q[-1]
    plant.state.to_mujoco(q, np.zeros(run.log.v.shape[1]), (data.qpos, data.qvel))
    mujoco.mj_forward(model, data)
    renderer = mujoco.Renderer(model, 480, 640)
    renderer.update_scene(data, _camera([0.45, 0.0, 0.0], 2.0, 65, -20))
    k = 0
    _trail(renderer.scene, run.log.position[::3, k], [0.95, 0.5, 0.05, 1], 0.008)
    _trail(renderer.scene, run.log.reference_position[::6, k], [0.3, 0.3, 0.3, 1], 0.004)
    Image.fromarray(renderer.render()).save(HERE / "mjcf_robot.png", optimize=True)
    print(f"MJCF arm: tracking error {1e3 * run.metrics.worst():.3f} mm")


def mujoco_loop() -> None:
    """The scene of examples/mujoco_loop.py after its run, the right tool's path traced."""
    robot = ffct.load("spacecraft-dual-7dof")
    box = ('<body name="box" pos="1.6 -1.1 0.2"><freejoint/><geom type="box" '
           'size="0.15 0.15 0.15" rgba="0.55 0.55 0.5 1"/><inertial pos="0 0 0" mass="1" '
           'diaginertia="0.015 0.015 0.015"/></body>')
    xml = ffct.mujoco.robot_mjcf(robot).replace("<worldbody>", SKY + "<worldbody>")
    model = mujoco.MjModel.from_xml_string(xml.replace("</worldbody>", box + "</worldbody>"))
    data = mujoco.MjData(model)
    q = ffct.ready_configuration(robot)
    data.qpos[7:21] = q[7:]
    mujoco.mj_forward(model, data)
    left, right = (robot.frame_placement(q, f) for f in ("left_tool", "right_tool"))
    circle = ffct.Circle(right.translation - [0, 0, 0.05], 0.05, 4.0, normal=(1, 0, 0),
                         phase=math.pi / 2, ramp=1.0, rotation=right.rotation)
    tasks = [ffct.EndpointTask("left_tool", "pose"), ffct.EndpointTask("right_tool", "pose")]
    control = ffct.mujoco.Controller(model, data, tasks,
                                     [ffct.HoldPoint(left.translation, left.rotation), circle],
                                     robot=robot)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "right_tool")
    path = []
    for k in range(3000):
        if k % 16 == 0:
            control.step()
        mujoco.mj_step(model, data)
        if k % 10 == 0:
            path.append(data.site_xpos[site].copy())
    renderer = mujoco.Renderer(model, 480, 640)
    renderer.update_scene(data, _camera([1.0, -0.2, 0.0], 3.0, -135, -15))
    _trail(renderer.scene, np.array(path), [0.95, 0.5, 0.05, 1], 0.012)
    Image.fromarray(renderer.render()).save(HERE / "mujoco_loop.png", optimize=True)


def live_viewer() -> None:
    """The run the docs stream to the live viewer, at t = 3 s, drawn by ffct's renderer."""
    from ffct.viz.live import LiveViewer

    viewer = LiveViewer(ffct.load("planar-two-arm"), mode="html")
    run = run_scenario("endpoint", "planar-two-arm", "full", 4.0,
                       observer=viewer.observer("full"))
    images = list(render_frames(run.log, fps=1.0, size_px=520,
                                title=f"endpoint / planar-two-arm / full, streamed live "
                                      f"({viewer.frames} frames)"))
    Image.fromarray(images[3]).save(HERE / "live_viewer.png", optimize=True)


def main() -> None:
    """Write the four pictures."""
    agreement()
    mjcf_robot()
    mujoco_loop()
    live_viewer()
    for name in ("mujoco_plant_agreement", "mjcf_robot", "mujoco_loop", "live_viewer"):
        print(HERE / f"{name}.png")


if __name__ == "__main__":
    if len(sys.argv) > 1:  # one picture: agreement, mjcf_robot, mujoco_loop, live_viewer
        globals()[sys.argv[1]]()
    else:
        main()
