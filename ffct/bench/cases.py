"""The robots and task kinds the suite times."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ffct.spacecraft import family_name

__all__ = ["NAMED_CASES", "QUICK_CASES", "SuiteCase", "family_cases"]


@dataclass(frozen=True)
class SuiteCase:
    """One robot and task kind of the suite.

    Attributes:
        robot: Catalog name (or a ``spacecraft-<k>x7dof`` family name).
        kind: Task kind of every arm endpoint ("xy", "position", "pose").
        family: Whether the case belongs to the scaling family.
    """

    robot: str
    kind: str
    family: bool = False


#: Named robots of the suite (full mode), then the scaling family with pose tasks.
NAMED_CASES = (SuiteCase("planar-two-arm", "xy"), SuiteCase("spacecraft-7dof", "position"),
               SuiteCase("spacecraft-7dof", "pose"), SuiteCase("spacecraft-dual-7dof", "position"),
               SuiteCase("spacecraft-dual-7dof", "pose"))
#: The cases of ``ffct bench --quick`` (with the family for k = 1, 2, 3).
QUICK_CASES = (SuiteCase("planar-two-arm", "xy"), SuiteCase("spacecraft-dual-7dof", "pose"))


def family_cases(arms: Sequence[int], kind: str = "pose") -> tuple[SuiteCase, ...]:
    """Scaling-family cases ``spacecraft-<k>x7dof`` for each k in ``arms``."""
    return tuple(SuiteCase(family_name(k), kind, family=True) for k in arms)
