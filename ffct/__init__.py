"""ffct: computed-torque control of free-flying robots, full-order and model-simplified.

After Koningstein-style Jacobian augmentation and its model simplification (the
paper in ``shared/paper``): a full-order controller solves momentum-rate rows plus
endpoint rows for all accelerations; a simplified one neglects body acceleration but
keeps body velocity, and solves only the fixed-base arm Jacobian.

The names a user needs are importable from ``ffct`` itself: loading robots
(:func:`load`, :func:`load_robot`) and mounting arms on a bus (:func:`compose`), tasks
(:class:`EndpointTask` and the others), every controller and its :class:`ControlResult`,
feedback (:class:`Tracker`, :class:`TaskSpacePD`, references), grasped objects, the
simulation entry points (:func:`run_scenario`, :class:`Simulator`), and every error and
warning. They are imported on first use, so ``import ffct`` (and ``ffct --help``) stays
light.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ffct.errors import (
    AnalysisError,
    ArmNotFoundError,
    BaseKindError,
    ClosedFormUnavailableError,
    ComposeError,
    ConfigurationError,
    ControlInstabilityError,
    ControllerStopError,
    DynamicSingularityError,
    EndpointError,
    ExecutorError,
    FfctError,
    FfctWarning,
    FrameNotFoundError,
    GraspError,
    InfeasibleError,
    InvalidMassError,
    JointNotFoundError,
    JointSpeedLimitError,
    LinkInertialError,
    LogFileError,
    MasslessJointError,
    MimicJointError,
    MissingExtraError,
    ModelErrorWarning,
    MujocoModelError,
    NativeUnavailableWarning,
    NotAffineError,
    OutputFolderBusyError,
    OutputFolderError,
    PlanarModelError,
    RecipeError,
    RobotFileChangedError,
    RobotFileError,
    SampledLoopWarning,
    SaturationWarning,
    SimulationDivergedError,
    SingularConfigurationError,
    SweepFileError,
    TaskError,
    UnknownRobotError,
    UrdfError,
    UrdfRepairWarning,
)

if TYPE_CHECKING:
    from ffct.catalog import load, names, ready_configuration
    from ffct.controllers import (
        CONTROLLERS,
        Controller,
        ControlResult,
        CooperativeFullOrderController,
        CooperativeResult,
        CooperativeSimplifiedController,
        FixedBaseController,
        FullOrderController,
        KnownBodyAccelerationController,
        Limits,
        Posture,
        SimplifiedController,
        VelocityNeglectingController,
        make_controller,
    )
    from ffct.controllers.start import choose_start
    from ffct.feedback import Circle, HoldPoint, TaskSpacePD, Tracker, Trajectory
    from ffct.objects import CooperativeSystem, Grasp, RigidObject
    from ffct.robot import Arm, Payload, Robot, load_robot
    from ffct.robot.compose import ComposedRobot, compose
    from ffct.simulation.closed_chain import ClosedChainPlant
    from ffct.simulation.imperfections import Imperfections
    from ffct.simulation.plant import FreeFloatingPlant
    from ffct.simulation.scenarios import compare_model_errors, run_scenario
    from ffct.simulation.simulator import SimulationLog, SimulationSettings, Simulator
    from ffct.tasks import (
        BodyTask,
        CenterOfMassTask,
        EndpointTask,
        RelativePoseTask,
        endpoint_tasks,
        fit_endpoint_tasks,
    )

__version__ = "0.1.0"

# Names imported on first use (PEP 562): importing ``ffct`` (and so ``ffct.cli`` for
# ``ffct --help``) does not import Pinocchio; the first ``ffct.load`` does.
_LAZY = {
    "Arm": "ffct.robot",
    "BodyTask": "ffct.tasks",
    "CONTROLLERS": "ffct.controllers",
    "CenterOfMassTask": "ffct.tasks",
    "Circle": "ffct.feedback",
    "ClosedChainPlant": "ffct.simulation.closed_chain",
    "ComposedRobot": "ffct.robot.compose",
    "ControlResult": "ffct.controllers",
    "Controller": "ffct.controllers",
    "CooperativeFullOrderController": "ffct.controllers",
    "CooperativeResult": "ffct.controllers",
    "CooperativeSimplifiedController": "ffct.controllers",
    "CooperativeSystem": "ffct.objects",
    "EndpointTask": "ffct.tasks",
    "FixedBaseController": "ffct.controllers",
    "FreeFloatingPlant": "ffct.simulation.plant",
    "FullOrderController": "ffct.controllers",
    "Grasp": "ffct.objects",
    "HoldPoint": "ffct.feedback",
    "Imperfections": "ffct.simulation.imperfections",
    "KnownBodyAccelerationController": "ffct.controllers",
    "Limits": "ffct.controllers",
    "Payload": "ffct.robot",
    "Posture": "ffct.controllers",
    "RelativePoseTask": "ffct.tasks",
    "RigidObject": "ffct.objects",
    "Robot": "ffct.robot",
    "RobotRecipe": "ffct.robot",
    "SimplifiedController": "ffct.controllers",
    "SimulationLog": "ffct.simulation.simulator",
    "SimulationSettings": "ffct.simulation.simulator",
    "Simulator": "ffct.simulation.simulator",
    "TaskSpacePD": "ffct.feedback",
    "Tracker": "ffct.feedback",
    "Trajectory": "ffct.feedback",
    "VelocityNeglectingController": "ffct.controllers",
    "choose_start": "ffct.controllers.start",
    "compare_model_errors": "ffct.simulation.scenarios",
    "compose": "ffct.robot.compose",
    "endpoint_tasks": "ffct.tasks",
    "fit_endpoint_tasks": "ffct.tasks",
    "load": "ffct.catalog",
    "load_robot": "ffct.robot",
    "make_controller": "ffct.controllers",
    "names": "ffct.catalog",
    "ready_configuration": "ffct.catalog",
    "run_scenario": "ffct.simulation.scenarios",
}

__all__ = [
    "AnalysisError",
    "Arm",
    "ArmNotFoundError",
    "BaseKindError",
    "BodyTask",
    "CONTROLLERS",
    "CenterOfMassTask",
    "Circle",
    "ClosedChainPlant",
    "ClosedFormUnavailableError",
    "ComposeError",
    "ComposedRobot",
    "ConfigurationError",
    "ControlInstabilityError",
    "ControlResult",
    "Controller",
    "ControllerStopError",
    "CooperativeFullOrderController",
    "CooperativeResult",
    "CooperativeSimplifiedController",
    "CooperativeSystem",
    "DynamicSingularityError",
    "EndpointError",
    "EndpointTask",
    "ExecutorError",
    "FfctError",
    "FfctWarning",
    "FixedBaseController",
    "FrameNotFoundError",
    "FreeFloatingPlant",
    "FullOrderController",
    "Grasp",
    "GraspError",
    "HoldPoint",
    "Imperfections",
    "InfeasibleError",
    "InvalidMassError",
    "JointNotFoundError",
    "JointSpeedLimitError",
    "KnownBodyAccelerationController",
    "Limits",
    "LinkInertialError",
    "LogFileError",
    "MasslessJointError",
    "MimicJointError",
    "MissingExtraError",
    "ModelErrorWarning",
    "MujocoModelError",
    "NativeUnavailableWarning",
    "NotAffineError",
    "OutputFolderBusyError",
    "OutputFolderError",
    "Payload",
    "PlanarModelError",
    "Posture",
    "RecipeError",
    "RelativePoseTask",
    "RigidObject",
    "Robot",
    "RobotFileChangedError",
    "RobotFileError",
    "RobotRecipe",
    "SampledLoopWarning",
    "SaturationWarning",
    "SimplifiedController",
    "SimulationDivergedError",
    "SimulationLog",
    "SimulationSettings",
    "Simulator",
    "SingularConfigurationError",
    "SweepFileError",
    "TaskError",
    "TaskSpacePD",
    "Tracker",
    "Trajectory",
    "UnknownRobotError",
    "UrdfError",
    "UrdfRepairWarning",
    "VelocityNeglectingController",
    "choose_start",
    "compare_model_errors",
    "compose",
    "endpoint_tasks",
    "fit_endpoint_tasks",
    "load",
    "load_robot",
    "make_controller",
    "names",
    "ready_configuration",
    "run_scenario",
]


def __getattr__(name: str) -> object:
    if name == "mujoco":  # the MuJoCo adapter, ffct.integrations.mujoco (extra "mujoco")
        value = importlib.import_module("ffct.mujoco")
        globals()[name] = value
        return value
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'ffct' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
