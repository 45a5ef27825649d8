"""Controllers a user might write instead of ffct's, for the benchmarks.

- :class:`GeneralizedJacobianBaseline`: the explicit generalized-Jacobian approach
  of SpaceDyn and SPART, in numpy.
- :class:`MujocoFullOrderBaseline` (optional extra ``mujoco``): the paper's augmented
  system on MuJoCo's kernels.

Both compute what :class:`~ffct.controllers.FullOrderController` computes, so their
torques are checked against ffct's. The suite's list of them is
:data:`ffct.bench.variants.BASELINES`.
"""

from ffct.bench.baselines.base import Baseline, BaselineResult
from ffct.bench.baselines.generalized_jacobian import GeneralizedJacobianBaseline
from ffct.bench.baselines.mujoco import (
    MujocoFullOrderBaseline,
    MujocoUnavailableError,
    mujoco_model,
    mujoco_state,
)

__all__ = [
    "Baseline",
    "BaselineResult",
    "GeneralizedJacobianBaseline",
    "MujocoFullOrderBaseline",
    "MujocoUnavailableError",
    "mujoco_model",
    "mujoco_state",
]
