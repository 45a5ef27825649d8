"""ffct: computed-torque control of free-flying robots, full-order and model-simplified.

After Koningstein-style Jacobian augmentation and its model simplification (the
paper in ``shared/paper``): a full-order controller solves momentum-rate rows plus
endpoint rows for all accelerations; a simplified one neglects body acceleration but
keeps body velocity, and solves only the fixed-base arm Jacobian.
"""

from ffct import _native as _native  # the compiled step, or one warning line without it
from ffct.catalog import load, names, ready_configuration
from ffct.errors import (
    AnalysisError,
    ArmNotFoundError,
    BaseKindError,
    ClosedFormUnavailableError,
    ConfigurationError,
    EndpointError,
    ExecutorError,
    FfctError,
    FrameNotFoundError,
    GraspError,
    InfeasibleError,
    InvalidMassError,
    JointNotFoundError,
    NotAffineError,
    PlanarModelError,
    RobotFileError,
    SingularConfigurationError,
    SweepFileError,
    TaskError,
    UnknownRobotError,
)
from ffct.robot import Arm, Payload, Robot, load_robot

__version__ = "0.1.0"

__all__ = [
    "AnalysisError",
    "Arm",
    "ArmNotFoundError",
    "BaseKindError",
    "ClosedFormUnavailableError",
    "ConfigurationError",
    "EndpointError",
    "ExecutorError",
    "FfctError",
    "FrameNotFoundError",
    "GraspError",
    "InfeasibleError",
    "InvalidMassError",
    "JointNotFoundError",
    "NotAffineError",
    "Payload",
    "PlanarModelError",
    "Robot",
    "RobotFileError",
    "SingularConfigurationError",
    "SweepFileError",
    "TaskError",
    "UnknownRobotError",
    "load",
    "load_robot",
    "names",
    "ready_configuration",
]
