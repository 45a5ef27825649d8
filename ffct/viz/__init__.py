"""Pictures of robots and runs: offline HTML scenes, GIF and MP4, the controller diagram.

- :func:`view_html`, :func:`animation_html`: self-contained HTML pages on
  Pinocchio's ``MeshcatVisualizer`` (play/pause, time scrubbing, speed), no server
  and no network needed to view them (:mod:`ffct.viz.html`).
- :func:`animate`: GIF (Pillow) or MP4 (imageio-ffmpeg) drawn with matplotlib: the
  paper's top view for planar robots, a stick figure with the body frame in 3D.
- :func:`robot_geometry`: the visual geometry pictures draw (URDF visuals, meshes
  of example-robot-data robots, stick-figure fallback with a warning).
- :func:`plot_block_diagram`: the paper's Fig. 3, the compromised closed loop.

HTML needs the ``viz`` extra (meshcat), MP4 imageio-ffmpeg (also in ``viz``), GIF
and the diagram only matplotlib (``plot``).
"""

from ffct.viz.diagram import plot_block_diagram
from ffct.viz.geometry import (
    ObjectShape,
    RobotGeometry,
    VizWarning,
    equivalent_box,
    robot_geometry,
)
from ffct.viz.runs import animation_html, frame_indices, log_meta, log_robot, view_html
from ffct.viz.video import animate, render_frames

__all__ = [
    "ObjectShape",
    "RobotGeometry",
    "VizWarning",
    "animate",
    "animation_html",
    "equivalent_box",
    "frame_indices",
    "log_meta",
    "log_robot",
    "plot_block_diagram",
    "render_frames",
    "robot_geometry",
    "view_html",
]
