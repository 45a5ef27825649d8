"""The paper's experiments as ready-to-run scenarios, planar and 3D.

- ``endpoint`` (Figs. 5-7, :mod:`~ffct.simulation.scenarios.endpoint`): endpoints hold
  their start points, the last one follows a circle; any robot with arms.
- ``cooperative`` (Figs. 8-10, :mod:`~ffct.simulation.scenarios.cooperative`): both
  hands move one grasped object around a circle.

:func:`run_scenario` is the Python API behind ``ffct simulate``;
:func:`compare_model_errors` quantifies the paper's claim (simplification error
below a 1% mass error). The paper's gains, rates and set-ups are in
:mod:`~ffct.simulation.scenarios.paper`.
"""

from ffct.simulation.scenarios.base import (
    ModelErrorComparison,
    RobotSpec,
    RunResult,
    Scenario,
    Setup,
)
from ffct.simulation.scenarios.registry import (
    SCENARIOS,
    compare_model_errors,
    run_scenario,
    scenario,
)

__all__ = [
    "SCENARIOS",
    "ModelErrorComparison",
    "RobotSpec",
    "RunResult",
    "Scenario",
    "Setup",
    "compare_model_errors",
    "run_scenario",
    "scenario",
]
