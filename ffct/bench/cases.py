"""The robots and task kinds the suite times."""

from __future__ import annotations

import importlib.util
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ffct import catalog
from ffct.errors import UrdfRepairWarning
from ffct.robot import Robot, load_robot
from ffct.spacecraft import family_name

__all__ = ["NAMED_CASES", "QUICK_CASES", "SPART_ROBOT", "SuiteCase", "available_cases",
           "case_robot", "family_cases"]

#: Case name of SPART's bundled robot (spartpy's ``floating_7dof_manipulator.urdf``,
#: arm endpoint ``Link_EE``): a suite case when the ``peers`` extra is installed.
SPART_ROBOT = "spart-7dof"


@dataclass(frozen=True)
class SuiteCase:
    """One robot and task kind of the suite.

    Attributes:
        robot: Catalog name, a ``spacecraft-<k>x7dof`` family name, or
            :data:`SPART_ROBOT`.
        kind: Task kind of every arm endpoint ("xy", "position", "pose").
        family: Whether the case belongs to the scaling family.
    """

    robot: str
    kind: str
    family: bool = False


#: Named robots of the suite (full mode), then the scaling family with pose tasks.
NAMED_CASES = (SuiteCase("planar-two-arm", "xy"), SuiteCase("spacecraft-7dof", "position"),
               SuiteCase("spacecraft-7dof", "pose"), SuiteCase("spacecraft-dual-7dof", "position"),
               SuiteCase("spacecraft-dual-7dof", "pose"), SuiteCase(SPART_ROBOT, "position"))
#: The cases of ``ffct bench --quick`` (with the family for k = 1, 2, 3).
QUICK_CASES = (SuiteCase("planar-two-arm", "xy"), SuiteCase("spacecraft-dual-7dof", "pose"),
               SuiteCase(SPART_ROBOT, "position"))


def family_cases(arms: Sequence[int], kind: str = "pose") -> tuple[SuiteCase, ...]:
    """Scaling-family cases ``spacecraft-<k>x7dof`` for each k in ``arms``."""
    return tuple(SuiteCase(family_name(k), kind, family=True) for k in arms)


def available_cases(cases: Sequence[SuiteCase]
                    ) -> tuple[tuple[SuiteCase, ...], dict[str, str]]:
    """The cases that can run here, and the one-line reason for each robot left out.

    Only :data:`SPART_ROBOT` can be missing (its URDF ships with spartpy).
    """
    if importlib.util.find_spec("SPARTpy") is not None:
        return tuple(cases), {}
    kept = tuple(c for c in cases if c.robot != SPART_ROBOT)
    skipped = {SPART_ROBOT: "spartpy is not installed (pip install 'ffct[peers]'): SPART's "
               "bundled robot ships with it"} if len(kept) < len(cases) else {}
    return kept, skipped


def case_robot(name: str) -> tuple[Robot, np.ndarray, str]:
    """The robot of a case, its configuration and a note on how it was loaded.

    Catalog and family robots take their ready configuration. SPART's robot takes the
    joint angles of SPART's example (:data:`ffct.peers.timing.SPART_EXAMPLE_DEG`,
    repeated along the arm) and its URDF repairs are summarized in the note instead
    of printed one warning per joint.

    Raises:
        PeerUnavailableError: :data:`SPART_ROBOT` without spartpy.
        UnknownRobotError: Any other name that is not a catalog or family robot.
    """
    if name != SPART_ROBOT:
        robot = catalog.load(name)
        return robot, catalog.ready_configuration(robot), ""
    from ffct.peers import spart_urdf
    from ffct.peers.timing import SPART_EXAMPLE_DEG

    path = spart_urdf()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UrdfRepairWarning)
        robot = load_robot(path, endpoints={"arm": "Link_EE"})
    repairs = [str(w.message).removeprefix(f"{path}: ") for w in caught
               if issubclass(w.category, UrdfRepairWarning)]
    angles = {j: SPART_EXAMPLE_DEG[i % len(SPART_EXAMPLE_DEG)]
              for i, j in enumerate(robot.arms[0].joint_names)}
    note = (f"SPART's bundled robot ({path.parent.parent.name}/urdf/{path.name}), endpoint "
            f"Link_EE, joints at SPART's example angles {SPART_EXAMPLE_DEG} deg; "
            f"{len(repairs)} URDF repairs at load"
            + (f" (e.g. {repairs[0]})" if repairs else ""))
    return robot, robot.q_from_angles(angles, degrees=True), note
