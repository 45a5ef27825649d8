"""The paper's numbers and set-ups, in one place, and its open-loop case made explicit.

**Where the paper's constants live.** Everything the paper states that ffct uses is
here: the open-loop matrices (Eqs. 16-17), the operation counts of "Computational
Savings" (1794, 6132, 322, 644; 47 of 265), the peak-to-peak errors of Figs. 7 and
10, and, re-exported from :mod:`ffct.simulation.scenarios.paper`, the closed-loop
set-up: the robot, the PD gains (Kp = 100, Kv = 22), the 60 Hz control rate, the
circles of Figs. 5 and 8, the 6.9 kg object and the vision sensor's 4 mm x 10 mm
resolution. The layering forbids the simulation layer to import analysis, and the
scenarios need the experiment set-up, so that part is defined one layer down, in the
scenarios package, and only named here. The layers below the scenarios (the feedback
law, the simulator, the imperfection presets) have defaults of their own; nothing
relies on them being the paper's: the scenarios and the report pass these values
explicitly. Code above the simulation layer imports the paper from here.

**The open-loop case.** The paper reports ``T`` for "the manipulator(s) with 45-deg
shoulder angle and 90-deg elbow angle and reference robot parameters as in Table 1"
(Eq. 16, Fig. 1) and over payload masses "with respect to that of the nominal
payload" (Fig. 2). It does not say which arm ``T`` belongs to, the sign of the
angles, what the other arm does, or what the nominal payload is. :class:`Convention`
names each choice; :func:`paper_case` builds the analysis for one. The defaults:

- ``arm="right"``: the paper's endpoint experiment reports right-endpoint errors
  (Fig. 7), and the right arm gives the signs of Eq. (16)'s off-diagonal terms.
- ``shoulder_deg=45, elbow_deg=90`` with the catalog's sign convention
  (:data:`ffct.catalog.PLANAR_READY_DEG`): the upper arm points 45 deg outward
  from the body's forward axis, the forearm folds 90 deg back toward the midline,
  so both tips are in front of the body. Negative values flip a joint.
- ``other_arm="task"``: the other endpoint is held inertially fixed by its own
  endpoint task (``a_des = 0``), as in the paper's experiment (Fig. 5).
  Alternatives: ``"posture"`` (no task; the controller holds its joints),
  ``"passive"`` (no torque), ``"locked"`` (joints rigidly locked: part of the body).
- ``payload="none"`` for Eq. (16) and Fig. 1. For Fig. 2 the nominal payload is a
  point mass of 6.9 kg (the paper's only payload mass, its cooperative object) at
  the moved endpoint (``"tip"``); alternatives ``"split"`` (half at each endpoint),
  ``"other"`` (at the other endpoint), ``"disc"`` (a uniform disc of radius
  ``payload_radius`` centred on the moved endpoint: a rigid object with rotational
  inertia, which a wristless arm must turn with its forearm).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import partial
from types import MappingProxyType

import numpy as np

from ffct.analysis.open_loop import OpenLoopError
from ffct.analysis.sweeps import OpenLoopSetup
from ffct.catalog import load
from ffct.errors import AnalysisError
from ffct.robot import Robot, lock_joints
from ffct.simulation.passive import PassiveJointsPlant
from ffct.simulation.scenarios.paper import (
    CIRCLE_RAMP,
    ENDPOINT_CIRCLE_PERIOD,
    ENDPOINT_CIRCLE_RADIUS,
    OBJECT_CIRCLE_PERIOD,
    OBJECT_CIRCLE_RADIUS,
    PAPER_CONTROL_RATE,
    PAPER_KP,
    PAPER_KV,
    PAPER_OBJECT_MASS,
    PAPER_PHYSICS_RATE,
    PAPER_ROBOT,
    PAPER_VISION_RESOLUTION,
    paper_cooperative_system,
    paper_imperfections,
    paper_pd,
    paper_settings,
)
from ffct.tasks import EndpointTask

__all__ = [
    "ARMS",
    "CIRCLE_RAMP",
    "ENDPOINT_CIRCLE_PERIOD",
    "ENDPOINT_CIRCLE_RADIUS",
    "OBJECT_CIRCLE_PERIOD",
    "OBJECT_CIRCLE_RADIUS",
    "OTHER_ARM",
    "PAPER_CONTROL_RATE",
    "PAPER_COOPERATIVE_PAYLOAD",
    "PAPER_DYNAMICS_OPS",
    "PAPER_FIG10_PEAK_TO_PEAK",
    "PAPER_FIG7_PEAK_TO_PEAK",
    "PAPER_KP",
    "PAPER_KV",
    "PAPER_OBJECT_MASS",
    "PAPER_OPS_FULL_ONE_ARM",
    "PAPER_OPS_FULL_TWO_ARMS",
    "PAPER_OPS_SIMPLIFIED_ONE_ARM",
    "PAPER_OPS_SIMPLIFIED_TWO_ARMS",
    "PAPER_PHYSICS_RATE",
    "PAPER_ROBOT",
    "PAPER_T_COOPERATIVE",
    "PAPER_T_ENDPOINT",
    "PAPER_VELOCITY_TERM_OPS",
    "PAPER_VISION_RESOLUTION",
    "PAYLOADS",
    "Convention",
    "PaperCase",
    "paper_case",
    "paper_cooperative_system",
    "paper_imperfections",
    "paper_pd",
    "paper_settings",
]

#: Eq. (16): T for the Table 1 robot, endpoint control, nominal masses.
PAPER_T_ENDPOINT = np.array([[1.004, 0.008], [0.003, 1.000]])
#: Eq. (17): T for cooperative manipulation of the 6.9 kg object.
PAPER_T_COOPERATIVE = np.array([[1.0005, 0.0054], [0.0015, 1.0007]])
#: The paper's cooperatively manipulated payload [kg] (the nominal payload of Fig. 2 here).
PAPER_COOPERATIVE_PAYLOAD = PAPER_OBJECT_MASS

#: "Computational Savings": operations of the full-order solve, Eq. (8), for a 3D robot
#: with one 7-DoF arm (n = 13) and with two (n = 20).
PAPER_OPS_FULL_ONE_ARM = 1794
PAPER_OPS_FULL_TWO_ARMS = 6132
#: ... and of the simplified solve, Eq. (12), per 7-DoF arm (n = 7) and for two arms.
PAPER_OPS_SIMPLIFIED_ONE_ARM = 322
PAPER_OPS_SIMPLIFIED_TWO_ARMS = 644
#: The body angular velocity terms' operations, of a planar kinematics and inverse
#: dynamics that costs this many in all.
PAPER_VELOCITY_TERM_OPS = 47
PAPER_DYNAMICS_OPS = 265

#: Fig. 7: peak-to-peak endpoint error with the lab's imperfections, about [m].
PAPER_FIG7_PEAK_TO_PEAK = 0.005
#: Fig. 10: peak-to-peak object error in x and y (the vision sensor's artefact) [m].
PAPER_FIG10_PEAK_TO_PEAK = (0.004, 0.010)

ARMS = ("right", "left")
#: What the other arm does, by name (:attr:`Convention.other_arm`).
OTHER_ARM: Mapping[str, str] = MappingProxyType({
    "task": "held inertially fixed by its own endpoint task (a_des = 0)",
    "posture": "no task; the controller holds its joints (planned joint acceleration 0)",
    "passive": "no task and no torque (limp)",
    "locked": "joints rigidly locked at the mirrored pose (part of the body)",
})
#: Payload models, by name (:attr:`Convention.payload`).
PAYLOADS: Mapping[str, str] = MappingProxyType({
    "none": "no payload",
    "tip": "point mass at the moved endpoint",
    "split": "half the mass as a point mass at each endpoint",
    "other": "point mass at the other endpoint",
    "disc": "uniform disc centred on the moved endpoint (rotational inertia m r^2 / 2)",
})


@dataclass(frozen=True)
class Convention:
    """One reading of the paper's open-loop case (see the module docstring).

    Attributes:
        arm: The arm whose ``T`` is reported ("right" or "left").
        shoulder_deg: Shoulder angle [deg], positive outward from the body's +x axis.
        elbow_deg: Elbow angle [deg], positive folding the forearm toward the midline.
        other_arm: What the other arm does (:data:`OTHER_ARM`).
        payload: Payload model (:data:`PAYLOADS`).
        payload_mass: Payload mass [kg].
        payload_radius: Disc radius for ``payload="disc"`` [m].
    """

    arm: str = "right"
    shoulder_deg: float = 45.0
    elbow_deg: float = 90.0
    other_arm: str = "task"
    payload: str = "none"
    payload_mass: float = PAPER_COOPERATIVE_PAYLOAD
    payload_radius: float = 0.15

    def __post_init__(self) -> None:
        """Validate the choices."""
        for name, value, valid in (("arm", self.arm, ARMS), ("other_arm", self.other_arm,
                                                           OTHER_ARM),
                                   ("payload", self.payload, PAYLOADS)):
            if value not in valid:
                raise AnalysisError(f"convention {name}={value!r}; valid: {', '.join(valid)}")
        if not (self.payload_mass > 0 and self.payload_radius > 0):
            raise AnalysisError("payload_mass and payload_radius must be positive")

    @property
    def other(self) -> str:
        """The other arm's name."""
        return "left" if self.arm == "right" else "right"

    def with_(self, **changes: object) -> Convention:
        """A copy with some fields changed."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def describe(self) -> str:
        """One line for reports."""
        pay = ("no payload" if self.payload == "none"
               else f"{self.payload_mass:g} kg {PAYLOADS[self.payload]}")
        return (f"{self.arm} arm, shoulder {self.shoulder_deg:+g} deg, elbow "
                f"{self.elbow_deg:+g} deg, other arm {self.other_arm}, {pay}")


def _joint_angles(arm: str, shoulder_deg: float, elbow_deg: float) -> dict[str, float]:
    """Joint angles [deg] of one arm in Pinocchio's sign (joints turn about +z)."""
    outward = 1.0 if arm == "left" else -1.0  # +z turns the left arm away from the midline
    return {f"{arm}_shoulder": outward * shoulder_deg, f"{arm}_elbow": -outward * elbow_deg}


@dataclass(frozen=True, eq=False)
class PaperCase:
    """The open-loop analysis of one convention.

    Attributes:
        convention: The convention.
        setup: Robot, tasks, controller and state for :mod:`ffct.analysis.sweeps`.
        frame: The moved endpoint frame (whose 2 x 2 block of T is the paper's T).
    """

    convention: Convention
    setup: OpenLoopSetup
    frame: str

    def error(self, truth: Robot | None = None) -> OpenLoopError:
        """``T`` and ``f_NL`` of the moved endpoint (2 x 2), nominal or on ``truth``."""
        return self.setup.error(truth).block(self.frame)


def _payload_robot(robot: Robot, conv: Convention, moved: str, other: str) -> Robot:
    m = conv.payload_mass
    if conv.payload == "tip":
        return robot.with_payload(moved, m)
    if conv.payload == "other":
        return robot.with_payload(other, m)
    if conv.payload == "split":
        return robot.with_payload(moved, m / 2, name="payload_moved").with_payload(
            other, m / 2, name="payload_other")
    if conv.payload == "disc":
        i_z = m * conv.payload_radius ** 2 / 2.0
        return robot.with_payload(moved, m, inertia=np.diag([i_z / 2, i_z / 2, i_z]))
    return robot


def paper_case(convention: Convention | None = None, robot: Robot | None = None,
               controller: str = "simplified", v: np.ndarray | None = None) -> PaperCase:
    """The paper's open-loop case for the Table 1 robot under a convention.

    Args:
        convention: The reading of the paper (default: :class:`Convention`'s defaults).
        robot: The planar two-arm robot (default: the catalog's ``planar-two-arm``).
        controller: Controller name (default the simplified one).
        v: Velocity (default zero); for ``other_arm="locked"`` the locked robot's.

    Raises:
        AnalysisError: A bad convention.
    """
    conv = convention or Convention()
    base = robot if robot is not None else load(PAPER_ROBOT)
    moved, other = f"{conv.arm}_tip", f"{conv.other}_tip"
    angles = {**_joint_angles(conv.arm, conv.shoulder_deg, conv.elbow_deg),
              **_joint_angles(conv.other, conv.shoulder_deg, conv.elbow_deg)}
    loaded = _payload_robot(base, conv, moved, other)
    plant = None
    if conv.other_arm == "locked":
        locked = {j: math.radians(a) for j, a in angles.items() if j.startswith(conv.other)}
        reduced = Robot(lock_joints(base.model, locked), base.base,
                        name=f"{base.name} ({conv.other} arm locked)",
                        endpoints={conv.arm: moved}, source=base.source)
        # the locked arm's frames stay (on the body), so every payload model applies
        loaded = _payload_robot(reduced, conv, moved, other)
        tasks: tuple[EndpointTask, ...] = (EndpointTask(moved, "xy"),)
        q = loaded.q_from_angles({j: a for j, a in angles.items() if j.startswith(conv.arm)},
                                 degrees=True)
    else:
        q = loaded.q_from_angles(angles, degrees=True)
        if conv.other_arm == "task":
            tasks = tuple(EndpointTask(f"{a.name}_tip", "xy") for a in loaded.arms)
        else:
            tasks = (EndpointTask(moved, "xy"),)
        if conv.other_arm == "passive":
            plant = partial(PassiveJointsPlant,
                            joints=(f"{conv.other}_shoulder", f"{conv.other}_elbow"))
    kwargs = {} if plant is None else {"plant": plant}
    setup = OpenLoopSetup(loaded, tasks, q, v, controller=controller, **kwargs)
    return PaperCase(conv, setup, moved)
