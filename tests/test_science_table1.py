"""Table 1 as numbers: the rebuilt robot, the inertia readings, the printed-precision band."""

from __future__ import annotations

import numpy as np
import pytest

from ffct.analysis.open_loop import closed_form_error
from ffct.analysis.paper import paper_case
from ffct.analysis.table1 import (
    TABLE1,
    com_inertia_from_joint,
    inertia_about_joint,
    printed_precision_band,
    table1_robot,
)
from ffct.catalog import load
from ffct.controllers import SimplifiedController
from ffct.errors import AnalysisError, InvalidMassError


def test_table1_robot_is_the_catalog_robot():
    ours, catalog = table1_robot(), load("planar-two-arm")
    for j in range(catalog.model.njoints):
        assert ours.model.inertias[j] == catalog.model.inertias[j]
        assert ours.model.jointPlacements[j] == catalog.model.jointPlacements[j]
    for f in catalog.model.frames:
        g = ours.model.frames[ours.model.getFrameId(f.name)]
        assert np.allclose(g.placement.translation, f.placement.translation)
    assert len(TABLE1) == 30 and abs(ours.total_mass - 54.52) < 1e-12


def test_overrides_move_one_number():
    robot = table1_robot({"right lower mass": 0.5, "left endpoint x": 0.3})
    assert robot.model.inertias[robot.model.getJointId("right_elbow")].mass == 0.5
    assert robot.model.inertias[robot.model.getJointId("left_elbow")].mass == 0.34
    tip = robot.model.frames[robot.model.getFrameId("left_tip")].placement.translation
    assert tip[0] == 0.3
    with pytest.raises(AnalysisError, match="not in Table 1: \\['arm mass'\\]; its parameters "
                                            "are: base mass, base inertia"):
        table1_robot({"arm mass": 1.0})
    with pytest.raises(InvalidMassError, match="right upper arm: mass and inertia must be "
                                               "positive"):
        table1_robot({"right upper inertia": 0.0})


def test_inertia_about_the_joint():
    # upper arm: 0.02 - 1.92 (0.059^2 + 0.002^2) = 0.013309 kg m^2 about the centre of mass
    assert com_inertia_from_joint(0.02, 1.92, (0.059, 0.002)) == pytest.approx(0.0133088, abs=1e-7)
    # lower arm: 0.012 - 0.34 x 0.2^2 = -0.0016 < 0: impossible
    with pytest.raises(InvalidMassError, match="the lower arm: 0.012 kg m\\^2 about the joint is "
                                               "impossible, the mass alone gives 0.0136 kg m\\^2"):
        com_inertia_from_joint(0.012, 0.34, (0.2, 0.0), "the lower arm")
    with pytest.raises(InvalidMassError, match="the left lower arm"):
        inertia_about_joint(("upper", "lower"))
    with pytest.raises(AnalysisError, match="unknown links \\['forearm'\\]"):
        inertia_about_joint(("forearm",))
    robot = inertia_about_joint()
    upper = robot.model.inertias[robot.model.getJointId("right_shoulder")]
    assert upper.inertia[2, 2] == pytest.approx(0.0133088, abs=1e-7)
    t = paper_case(robot=robot).error().T
    np.testing.assert_allclose(t, [[1.0034, 0.0057], [0.0045, 1.0049]], atol=1e-4)


def test_printed_precision_band_agrees_with_the_closed_form():
    """The band from forward dynamics and from the closed form of T: two computations."""

    def fd(robot):
        return paper_case(robot=robot).error().T

    def closed(robot):
        case = paper_case(robot=robot)
        ctrl = SimplifiedController(robot, list(case.setup.tasks))
        return closed_form_error(ctrl, robot, case.setup.q, case.setup.v).block(case.frame).T

    entries = [e for e in TABLE1 if e.name in ("right upper inertia", "base mass",
                                               "right mount y")]
    band = printed_precision_band(fd, entries)
    np.testing.assert_allclose(band, printed_precision_band(closed, entries), atol=1e-12)
    # by hand: the upper-arm inertia alone moves T by (T(0.025) - T(0.02))
    alone = np.abs(fd(table1_robot({"right upper inertia": 0.025})) - fd(table1_robot()))
    assert np.all(band >= alone - 1e-15) and alone.max() > 1e-3
