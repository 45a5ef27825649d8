"""Adapters where users already work (optional extras, imported on first use).

- :mod:`ffct.integrations.mujoco` (``ffct.mujoco``): ffct's controllers in a user's own
  MuJoCo loop (extra ``mujoco``).
- :mod:`ffct.integrations.basilisk`: a Basilisk module (``SysModel``) that flies a
  robot in Basilisk's MuJoCo scene (``MJScene``) with ffct's controllers (extra
  ``basilisk``).
"""
