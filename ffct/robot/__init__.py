"""Robot models: loading URDF files, the :class:`Robot` wrapper, payloads and checks.

Modules, from the file to the robot:

- :mod:`ffct.robot.urdf`: reading a URDF file (checks, repairs, Pinocchio model);
- :mod:`ffct.robot.mjcf`: reading an MJCF file (MuJoCo's format) with Pinocchio;
- :mod:`ffct.robot.loading`: :func:`load_robot`, :func:`build_model`,
  :func:`lock_joints`, mimic joints;
- :mod:`ffct.robot.model`: :class:`Robot`; :mod:`ffct.robot.arms`: :class:`Arm`;
- :mod:`ffct.robot.payloads`: :class:`Payload` and mass scaling;
- :mod:`ffct.robot.recipe`: :class:`RobotRecipe`, how to build a robot again (runs
  record it);
- :mod:`ffct.robot.inertia`: mass-property checks, massless joints;
- :mod:`ffct.robot.state`: :class:`StateSpace` (``nq``, ``nv``, ``check_q``,
  ``check_v``), shared with the cooperative system and the closed-chain plant.
"""

from ffct.robot.arms import Arm
from ffct.robot.inertia import check_inertia, massless_joints
from ffct.robot.loading import build_locked_model, build_model, load_robot, lock_joints, relock
from ffct.robot.model import Robot
from ffct.robot.payloads import Payload
from ffct.robot.recipe import RobotRecipe
from ffct.robot.state import UNIT_NORM_TOL, StateSpace
from ffct.robot.urdf import Mimic, UrdfDescription, describe_urdf
from ffct.robot.validation import BASE_KINDS, BODY_NQ, BODY_NV

__all__ = [
    "BASE_KINDS",
    "BODY_NQ",
    "BODY_NV",
    "UNIT_NORM_TOL",
    "Arm",
    "Mimic",
    "Payload",
    "Robot",
    "RobotRecipe",
    "StateSpace",
    "UrdfDescription",
    "build_locked_model",
    "build_model",
    "check_inertia",
    "describe_urdf",
    "load_robot",
    "lock_joints",
    "massless_joints",
    "relock",
]
