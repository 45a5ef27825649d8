"""The package's shape: no import runs upward, registries are immutable, rooms are small."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import ffct
from ffct import bench, report
from ffct.analysis import opcount
from ffct.simulation import scenarios
from ffct.simulation.scenarios import cooperative

ROOT = Path(ffct.__file__).parent

#: Packages a layer must not import (the layers above it, and what sits beside analysis).
UPWARD = {
    "lower": ("ffct.analysis", "ffct.report", "ffct.bench", "ffct.peers", "ffct.commands",
              "ffct.cli", "ffct.viz"),
    "analysis": ("ffct.report", "ffct.bench", "ffct.peers", "ffct.commands", "ffct.cli"),
    "bench": ("ffct.report", "ffct.commands", "ffct.cli"),
}


def _modules(*patterns: str) -> list[Path]:
    return sorted({p for pat in patterns for p in ROOT.glob(pat)})


def _imports(path: Path) -> set[str]:
    """Every module ``path`` imports, at any depth (local imports included)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


#: The imports that reach up on purpose, each a documented convenience.
UPWARD_ALLOWED = {
    # Robot.display(q): Pinocchio's RobotWrapper.display, delegated to the live viewer
    "robot/model.py: ffct.viz.live", "robot/model.py: ffct.viz.live.display",
}


@pytest.mark.parametrize(("layer", "patterns"), [
    ("lower", ("controllers/**/*.py", "simulation/**/*.py", "tasks*.py", "tasks/**/*.py",
               "robot*.py", "robot/**/*.py", "objects*.py", "objects/**/*.py", "solve*.py",
               "solve/**/*.py", "kernels.py", "feedback.py", "catalog.py", "spacecraft.py")),
    ("analysis", ("analysis/**/*.py",)),
    ("bench", ("bench/**/*.py",)),
])
def test_no_import_runs_upward(layer, patterns):
    files = _modules(*patterns)
    assert files
    bad = {f"{p.relative_to(ROOT)}: {m}" for p in files for m in _imports(p)
           if m.startswith(UPWARD[layer])} - UPWARD_ALLOWED
    assert not bad, sorted(bad)


def test_my_modules_are_small_rooms():
    files = _modules("report/*.py", "bench/**/*.py", "analysis/**/*.py",
                     "simulation/scenarios/*.py")
    sizes = {str(p.relative_to(ROOT)): len(p.read_text().splitlines()) for p in files}
    assert {k: n for k, n in sizes.items() if n > 500} == {}


def test_registries_are_immutable_and_hold_what_they_name():
    assert isinstance(report.SECTIONS, tuple) and isinstance(bench.BASELINES, tuple)
    assert [s.key for s in report.SECTIONS][:3] == ["summary", "setup", "nominal"]
    assert tuple(scenarios.SCENARIOS) == ("endpoint", "cooperative")
    assert all(scenarios.SCENARIOS[k].name == k for k in scenarios.SCENARIOS)
    from ffct import catalog, controllers

    for registry in (scenarios.SCENARIOS, cooperative.CONTROLLERS, bench.VARIANT_NOTES,
                     catalog.CATALOG, controllers.CONTROLLERS):
        with pytest.raises(TypeError):
            registry["new"] = None  # type: ignore[index]
    assert bench.SUITE_VARIANTS == tuple(v.name for v in bench.VARIANTS)
    assert bench.SUITE_VARIANTS[:3] == ("simplified", "full-augmented", "full-structured")
    assert {b.name for b in bench.BASELINES} == {"generalized-jacobian", "spartpy", "drake",
                                                 "mujoco"}


def test_opcount_package_keeps_its_public_names():
    names = {"STRUCTURAL_ONE", "STRUCTURAL_ZERO", "ConventionRow", "CountedSolve",
             "CountingScalar", "OpCount", "OpCountRow", "OpTally", "PlanarArmParams",
             "PlanarDynamics", "PlanarDynamicsCount", "PlanarLinkParams", "PlanarRobotParams",
             "PlanarState", "StructuredSolve", "VelocityTermCost", "block_diagonal_count",
             "block_diagonal_solve", "cholesky_solve", "cholesky_solve_count",
             "convention_table", "conventions_matching", "count_planar_dynamics",
             "format_paper_comparison", "gauss_jordan_count", "gauss_jordan_solve",
             "gaussian_elimination_count", "gaussian_elimination_solve",
             "inverse_multiply_count", "inverse_multiply_solve", "least_norm_count",
             "least_norm_solve", "lu_solve", "lu_solve_count", "paper_comparison",
             "paper_convention", "paper_planar_robot", "paper_solve_count", "planar_dynamics",
             "random_planar_state", "structured_full_order_count",
             "structured_full_order_solve", "velocity_term_cost"}
    assert names <= set(opcount.__all__)
    assert all(getattr(opcount, n) is not None for n in opcount.__all__)


def test_the_suite_takes_a_chosen_set_of_baselines():
    fns, errors, _ = bench.suite_callables("planar-two-arm", "xy", seed=1,
                                           baselines=("generalized-jacobian",))
    assert set(errors) == {"full-structured", "generalized-jacobian"}
    assert {k.split(":")[1] for k in fns} == {"simplified", "full-augmented",
                                              "full-structured", "generalized-jacobian"}
    assert max(errors.values()) < 1e-9
