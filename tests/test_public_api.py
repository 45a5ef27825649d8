"""The public API: ``ffct`` exports what a user needs, lazily, and nothing internal."""

import subprocess
import sys

import numpy as np
import pytest

import ffct


def test_all_is_sorted_and_every_name_resolves():
    assert ffct.__all__ == sorted(ffct.__all__)
    for name in ffct.__all__:
        assert getattr(ffct, name) is not None, name
    assert set(ffct.__all__) <= set(dir(ffct))


@pytest.mark.parametrize("name", [
    "load", "load_robot", "Robot", "EndpointTask", "CenterOfMassTask", "RelativePoseTask",
    "BodyTask", "FullOrderController", "SimplifiedController", "FixedBaseController",
    "KnownBodyAccelerationController", "CooperativeFullOrderController",
    "CooperativeSimplifiedController", "ControlResult", "Tracker", "TaskSpacePD", "Circle",
    "HoldPoint", "RigidObject", "CooperativeSystem", "run_scenario", "Simulator",
    "FreeFloatingPlant", "ClosedChainPlant", "FfctError", "SingularConfigurationError",
    "SimulationDivergedError", "FfctWarning"])
def test_the_names_a_user_needs_are_exported(name):
    assert name in ffct.__all__


@pytest.mark.parametrize("name", ["DenseRows", "Equation", "Rows", "TaskState", "BoundTask",
                                  "StateSpace", "kernels"])
def test_internals_are_not_exported(name):
    assert name not in ffct.__all__
    with pytest.raises(AttributeError, match=f"module 'ffct' has no attribute '{name}'"):
        getattr(ffct, name)


def test_import_ffct_does_not_import_pinocchio():
    code = "import sys, ffct; print('pinocchio' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"


def test_top_level_names_are_the_library_objects():
    from ffct.controllers import SimplifiedController
    from ffct.tasks import EndpointTask

    assert ffct.SimplifiedController is SimplifiedController
    assert ffct.EndpointTask is EndpointTask
    robot = ffct.load("planar-two-arm")
    ctrl = ffct.SimplifiedController(robot, [ffct.EndpointTask("left_tip", "xy")])
    res = ctrl.compute(list(ffct.ready_configuration(robot)), [0.0] * robot.nv, (0.1, 0.0))
    assert isinstance(res, ffct.ControlResult) and np.all(np.isfinite(res.tau))
