"""ffct: computed-torque control of free-flying robots, full-order and model-simplified.

After Koningstein-style Jacobian augmentation and its model simplification (the
paper in ``shared/paper``): a full-order controller solves momentum-rate rows plus
endpoint rows for all accelerations; a simplified one neglects body acceleration but
keeps body velocity, and solves only the fixed-base arm Jacobian.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ffct.errors import (
    AnalysisError,
    ArmNotFoundError,
    BaseKindError,
    ClosedFormUnavailableError,
    ConfigurationError,
    EndpointError,
    ExecutorError,
    FfctError,
    FfctWarning,
    FrameNotFoundError,
    GraspError,
    InfeasibleError,
    InvalidMassError,
    JointNotFoundError,
    LinkInertialError,
    MasslessJointError,
    MimicJointError,
    NotAffineError,
    PlanarModelError,
    RobotFileError,
    SingularConfigurationError,
    SweepFileError,
    TaskError,
    UnknownRobotError,
    UrdfError,
    UrdfRepairWarning,
)

if TYPE_CHECKING:
    from ffct.catalog import load, names, ready_configuration
    from ffct.robot import Arm, Payload, Robot, load_robot
    from ffct.tasks import BodyTask, CenterOfMassTask, EndpointTask, RelativePoseTask

__version__ = "0.1.0"

# Names imported on first use (PEP 562): importing ``ffct`` (and so ``ffct.cli`` for
# ``ffct --help``) does not import Pinocchio; the first ``ffct.load`` does.
_LAZY = {
    "Arm": "ffct.robot",
    "BodyTask": "ffct.tasks",
    "CenterOfMassTask": "ffct.tasks",
    "EndpointTask": "ffct.tasks",
    "RelativePoseTask": "ffct.tasks",
    "Payload": "ffct.robot",
    "Robot": "ffct.robot",
    "load": "ffct.catalog",
    "load_robot": "ffct.robot",
    "names": "ffct.catalog",
    "ready_configuration": "ffct.catalog",
}

__all__ = [
    "AnalysisError",
    "Arm",
    "ArmNotFoundError",
    "BaseKindError",
    "BodyTask",
    "CenterOfMassTask",
    "ClosedFormUnavailableError",
    "ConfigurationError",
    "EndpointError",
    "EndpointTask",
    "ExecutorError",
    "FfctError",
    "FfctWarning",
    "FrameNotFoundError",
    "GraspError",
    "InfeasibleError",
    "InvalidMassError",
    "JointNotFoundError",
    "LinkInertialError",
    "MasslessJointError",
    "MimicJointError",
    "NotAffineError",
    "Payload",
    "PlanarModelError",
    "RelativePoseTask",
    "Robot",
    "RobotFileError",
    "SingularConfigurationError",
    "SweepFileError",
    "TaskError",
    "UnknownRobotError",
    "UrdfError",
    "UrdfRepairWarning",
    "load",
    "load_robot",
    "names",
    "ready_configuration",
]


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'ffct' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
