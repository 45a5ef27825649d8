"""Open-loop response of a cooperative controller's object task on a plant, Eqs. (14)-(15).

The cooperative analogue of :func:`ffct.analysis.open_loop.open_loop_error`: the
object's actual acceleration ``a_actual = T a_des + f_NL`` is measured on a plant
(e.g. :class:`ffct.simulation.closed_chain.ClosedChainPlant`), as the paper's
Eq. (17) does for a 6.9 kg object held by both arms.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ffct.controllers.cooperative import (
    CooperativeFullOrderController,
    CooperativeSimplifiedController,
)
from ffct.errors import ConfigurationError, ModelErrorWarning
from ffct.robot import Robot

__all__ = ["ObjectOpenLoop", "object_open_loop", "paper_object_t"]

#: Names of the rows of a 6D object acceleration (linear, then angular; world axes).
_ROW_LABELS = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class ObjectOpenLoop:
    """Open-loop response of the object task on a plant, Eqs. (14)-(15).

    ``a_actual = T a_des + f_NL`` on the controller's object task rows.

    Attributes:
        t: ``T = d a_actual / d a_des`` (m, m), column i the response to a unit
            desired acceleration on row i, ``f_NL`` removed.
        f_nl: The response to ``a_des = 0`` (m,) [m/s^2, rad/s^2].
        labels: Row names ("x", "y", "rz", ...), world axes.
    """

    t: np.ndarray
    f_nl: np.ndarray
    labels: tuple[str, ...]

    def deviation(self) -> float:
        """Largest entry of ``|T - I|``: the loop-gain change and cross coupling."""
        return float(np.abs(self.t - np.eye(self.t.shape[0])).max())


def object_open_loop(controller: CooperativeFullOrderController | CooperativeSimplifiedController,
                     plant: object, q: np.ndarray, v: np.ndarray) -> ObjectOpenLoop:
    """``T`` and ``f_NL`` of a cooperative controller's object task on a plant.

    The controller's torques for ``a_des = 0`` and for each unit ``a_des = e_i``
    are applied to the plant (``plant.forward_dynamics``), and the object's actual
    acceleration is measured there (``plant.object_acceleration``). Both are linear
    in ``a_des``, so the differences are exact.

    Args:
        controller: A cooperative controller (its own model of the system).
        plant: The truth model, e.g. :class:`ffct.simulation.closed_chain.ClosedChainPlant`
            built on a system with the same coordinates.
        q: System configuration (nq,).
        v: System velocity (nv,).

    Raises:
        ConfigurationError: Controller and plant of different sizes.
    """
    if getattr(plant, "nv", None) != controller.nv:
        raise ConfigurationError("plant", f"the plant has nv={getattr(plant, 'nv', None)} but "
                                 f"the controller nv={controller.nv}; build both on systems "
                                 "with the same robot and grasp kinds")
    rows = list(controller.tasks[0].rows)
    m = len(rows)

    def response(a_des: np.ndarray) -> np.ndarray:
        with warnings.catch_warnings():  # the a-priori indicator: T measured here instead
            warnings.simplefilter("ignore", ModelErrorWarning)
            res = controller.compute(q, v, a_des)
        qdd = plant.forward_dynamics(q, v, res.tau)  # type: ignore[attr-defined]
        return plant.object_acceleration(q, v, qdd)[rows]  # type: ignore[attr-defined]

    f_nl = response(np.zeros(m))
    t = np.empty((m, m))
    for i in range(m):
        t[:, i] = response(np.eye(m)[i]) - f_nl
    return ObjectOpenLoop(t, f_nl, tuple(_ROW_LABELS[r] for r in rows))


def paper_object_t(robot: Robot | None = None) -> np.ndarray:
    """The simplified controller's object T of the paper's cooperative set-up, at rest.

    The set-up of :func:`ffct.analysis.paper.paper_cooperative_system` (the 6.9 kg box
    spanning the endpoints, point grasps, ready configuration) on ``robot``, a planar
    two-arm robot (default the catalog's Table 1 robot): the object's x, y, theta
    rows (Eq. 17 is the x, y block).
    """
    from ffct.catalog import load, ready_configuration
    from ffct.objects import CooperativeSystem
    from ffct.simulation.closed_chain import ClosedChainPlant
    from ffct.simulation.scenarios.paper import PAPER_ROBOT, paper_object

    robot = load(PAPER_ROBOT) if robot is None else robot
    q = ready_configuration(robot)
    hands = robot.endpoint_positions(q)
    system = CooperativeSystem.grasping(
        robot, paper_object(float(np.linalg.norm(hands["left"] - hands["right"]))), q)
    return object_open_loop(CooperativeSimplifiedController(system), ClosedChainPlant(system),
                            system.q_grasp, np.zeros(system.nv)).t
