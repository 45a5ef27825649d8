"""The variants the suite times: ffct's controllers, then the baselines.

Each variant has a name (the key in results, ``"<stage>:<name>"``), a short column
heading for the printed tables, a label for the report and a note of what it
computes (written into the results). A new baseline (another library's full-order
controller) is one :class:`BaselineVariant` in :data:`BASELINES`: a factory
``make(robot, tasks)`` returning an object with ``compute``, ``stage`` and ``floor``
(:class:`~ffct.bench.baselines.base.Baseline`), and an ``available()`` check for an
optional dependency. The suite, its tables, its plot and the report's benchmark
section then show it as one more column. A baseline that only has ``compute`` (the
peers: another toolkit's kernels, no ffct-side stage or floor) lists ``stages=("step",)``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

from ffct.bench.baselines import GeneralizedJacobianBaseline, MujocoFullOrderBaseline
from ffct.bench.baselines.base import Baseline
from ffct.bench.baselines.mujoco import available as mujoco_available
from ffct.bench.baselines.peers import peer_available, peer_factory
from ffct.robot import Robot
from ffct.tasks import EndpointTask

__all__ = ["BASELINES", "FFCT_VARIANTS", "PEERS", "SUITE_VARIANTS", "VARIANTS", "VARIANT_NOTES",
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
        make: ``make(robot, tasks) -> Baseline`` (an object with ``compute`` only if
            ``stages`` is ``("step",)``); may raise an :class:`~ffct.errors.FfctError`
            for a robot it cannot model (the suite notes the message).
        available: Whether it can run here (its optional dependency is installed).
        stages: The stages it provides (of ``"step"``, ``"stage"``, ``"floor"``).
        absent: The one-line note shown when ``available()`` is False.
    """

    make: Callable[[Robot, Sequence[EndpointTask]], Baseline]
    available: Callable[[], bool] = _always
    stages: tuple[str, ...] = ("step", "stage", "floor")
    absent: str = ""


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

#: The baselines, in column order: what a user would write instead of ffct (numpy),
#: then the field's toolkits (SPART, Drake's MultibodyPlant, MuJoCo).
BASELINES: tuple[BaselineVariant, ...] = (
    BaselineVariant("generalized-jacobian", "gen-jac", "generalized Jacobian",
                    "baseline, what you would write yourself in numpy (the SpaceDyn/SPART "
                    "formulation): H = crba, c = nonLinearEffects, explicit inv(H_b), J* = J_m "
                    "- J_b H_b^-1 H_bm, numpy task solve, tau = H_m qdd + c_m; same torques as "
                    "full-order",
                    GeneralizedJacobianBaseline),
    BaselineVariant("spartpy", "spartpy", "SPART (spartpy)",
                    "peer on SPART's kernels (spartpy, C backend): kinematics, diff_kinematics, "
                    "velocities, i_i, accelerations; the generalized inertia from SPART's "
                    "MCB/GIM (Python ports: spartpy does not ship them); the generalized "
                    "Jacobian from its matrices; inverse_dynamics for the torques; ffct's state "
                    "converted inside the step; same torques as full-order",
                    peer_factory("spartpy"), peer_available("spartpy"), ("step",),
                    "spartpy is not installed (pip install 'ffct[peers]')"),
    BaselineVariant("drake", "drake", "Drake",
                    "peer on Drake's MultibodyPlant: CalcMassMatrix, CalcBiasTerm, "
                    "CalcJacobianSpatialVelocity, CalcBiasSpatialAcceleration, the generalized "
                    "Jacobian solve in numpy, CalcInverseDynamics; ffct's state converted inside "
                    "the step; same torques as full-order",
                    peer_factory("drake"), peer_available("drake"), ("step",),
                    "drake is not installed (pip install 'ffct[peers]')"),
    BaselineVariant("mujoco", "mujoco", "MuJoCo",
                    "baseline on MuJoCo's kernels: mj_crb/mj_fullM, mj_rne, "
                    "mj_jacSite/mj_jacDot, the augmented system [M_b; J] solved in numpy (KKT "
                    "when redundant), mj_inverse; same torques as full-order",
                    MujocoFullOrderBaseline, mujoco_available,
                    absent="mujoco is not installed (pip install 'ffct[mujoco]')"),
)

#: The baselines that are peer toolkits (:mod:`ffct.peers`, extra ``peers``).
PEERS: tuple[str, ...] = ("spartpy", "drake")

#: Every variant, ffct's first, then the baselines.
VARIANTS: tuple[Variant, ...] = (*FFCT_VARIANTS, *BASELINES)

#: The variants' names, in column order.
SUITE_VARIANTS: tuple[str, ...] = tuple(v.name for v in VARIANTS)

#: What each variant computes (written into the results).
VARIANT_NOTES: Mapping[str, str] = MappingProxyType({v.name: v.note for v in VARIANTS})
