"""The variants the suite times: ffct's controllers, then the baselines.

Each variant has a name (the key in results, ``"<stage>:<name>"``), a short column
heading for the printed tables, a label for the report and a note of what it
computes (written into the results). A new baseline (another library's full-order
controller) is one :class:`BaselineVariant` in :data:`BASELINES`: a factory
``make(robot, tasks)`` returning an object with ``compute``, ``stage`` and ``floor``
(:class:`~ffct.bench.baselines.base.Baseline`), and an ``available()`` check for an
optional dependency. The suite, its tables, its plot and the report's benchmark
section then show it as one more column.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

from ffct.bench.baselines import GeneralizedJacobianBaseline, MujocoFullOrderBaseline
from ffct.bench.baselines.base import Baseline
from ffct.bench.baselines.mujoco import available as mujoco_available
from ffct.robot import Robot
from ffct.tasks import EndpointTask

__all__ = ["BASELINES", "FFCT_VARIANTS", "SUITE_VARIANTS", "VARIANTS", "VARIANT_NOTES",
           "BaselineVariant", "Variant", "mujoco_available"]


@dataclass(frozen=True)
class Variant:
    """One timed controller.

    Attributes:
        name: Key in the results.
        short: Column heading of the printed tables.
        label: Column heading of the report.
        note: What it computes.
    """

    name: str
    short: str
    label: str
    note: str


def _always() -> bool:
    return True


@dataclass(frozen=True)
class BaselineVariant(Variant):
    """A baseline: a controller from outside ffct that computes the full-order torques.

    Attributes:
        make: ``make(robot, tasks) -> Baseline``.
        available: Whether it can run here (its optional dependency is installed).
    """

    make: Callable[[Robot, Sequence[EndpointTask]], Baseline]
    available: Callable[[], bool] = _always


#: ffct's controllers, in column order.
FFCT_VARIANTS: tuple[Variant, ...] = (
    Variant("simplified", "simplified", "simplified",
            "ffct SimplifiedController, Eqs. (9)-(12): body acceleration taken as zero, body "
            "velocity kept; one solve per arm block (square LU, or least norm around the "
            "posture for a redundant task)"),
    Variant("full-augmented", "full-aug", "full (augmented)",
            "ffct FullOrderController(method='augmented'), Eq. (8): momentum-rate rows on the "
            "task rows, one LU of the whole system (KKT when redundant)"),
    Variant("full-structured", "full-str", "full (structured)",
            "ffct FullOrderController(method='structured'): the body columns eliminated "
            "through the momentum rows' 6 x 6 body block, then the generalized-Jacobian "
            "system in the joint columns; same answer"),
)

#: The baselines, in column order.
BASELINES: tuple[BaselineVariant, ...] = (
    BaselineVariant("generalized-jacobian", "gen-jac", "generalized Jacobian",
                    "baseline, SpaceDyn/SPART style in numpy: H = crba, c = nonLinearEffects, "
                    "explicit inv(H_b), J* = J_m - J_b H_b^-1 H_bm, numpy task solve, tau = "
                    "H_m qdd + c_m; same torques as full-order",
                    GeneralizedJacobianBaseline),
    BaselineVariant("mujoco", "mujoco", "MuJoCo",
                    "baseline on MuJoCo's kernels: mj_crb/mj_fullM, mj_rne, "
                    "mj_jacSite/mj_jacDot, the augmented system [M_b; J] solved in numpy (KKT "
                    "when redundant), mj_inverse; same torques as full-order",
                    MujocoFullOrderBaseline, mujoco_available),
)

#: Every variant, ffct's first, then the baselines.
VARIANTS: tuple[Variant, ...] = (*FFCT_VARIANTS, *BASELINES)

#: The variants' names, in column order.
SUITE_VARIANTS: tuple[str, ...] = tuple(v.name for v in VARIANTS)

#: What each variant computes (written into the results).
VARIANT_NOTES: Mapping[str, str] = MappingProxyType({v.name: v.note for v in VARIANTS})
