"""``ffct.mujoco``: ffct's controllers in your own MuJoCo loop.

The names of :mod:`ffct.integrations.mujoco`; building a :class:`Controller` needs the
optional extra ``mujoco`` (``pip install 'ffct[mujoco]'``).
"""

from ffct.integrations.mujoco import ACTUATIONS, Controller, robot_mjcf

__all__ = ["ACTUATIONS", "Controller", "robot_mjcf"]
