"""When is the simplification safe? T and the closed-loop cost over mass ratio and reach.

A campaign over robots x arm-to-body mass ratios x reaches (robots built by
:func:`ffct.analysis.scaling.scale_arms`), each at its catalog ready configuration
with the endpoint scenario's tasks (``xy`` planar, ``pose`` for 7-DoF arms):

- **open loop** (every point): ``max |T - I|`` of the simplified controller over the
  linear rows and columns of every endpoint task (dimensionless: m/s^2 per m/s^2),
  and the first-order closed form :func:`first_order_deviation` beside it;
- **closed loop** (a sub-grid): the endpoint experiment with the full-order (A) and
  simplified (B) controllers, and the full-order one on a model with every mass +1%
  (C): the error ratio ``e_B / e_A`` and the effect ratio ``dev(B, A) / dev(C, A)``.

The 1% line: a uniform 1% model error gives the full-order controller exactly
``T = 1.01 I`` (the closed-loop predictions section), so where ``max |T - I|`` of
the simplification is 0.01 it costs as much as that model error; in closed loop,
where the effect ratio is 1.

First order (derived here). The simplified controller plans ``qdd = [0; P a]``
and applies ``tau = M_mm P a`` at rest. The free body answers ``a_b = -M_bb^-1 M_bm
qdd_m``, the arms then accelerate at ``P a - M_mm^-1 M_mb a_b``, so to first order
in the body's acceleration::

    T - I = -(J_b - J_m M_mm^-1 M_mb) M_bb^-1 M_bm P

the reaction wrench per unit desired acceleration (``M_bm P``, an effective arm mass),
over the body's composite inertia, times how much of a body acceleration reaches the
endpoint through arms driven with fixed torques (``J_b - J_m M_mm^-1 M_mb``: zero for
a point mass on a massless arm). :func:`fit_rule_of_thumb` fits the one-number rule
``max |T - I| ~ c (m_arms / m_body) reach^b`` per robot in the linear regime.

Work is chunked by robot and runs on any :class:`ffct.executor.Executor`.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.analysis.experiments import named_controller, run_endpoint, trajectory_deviation
from ffct.analysis.open_loop import open_loop_error
from ffct.analysis.scaling import scale_arms
from ffct.catalog import load, ready_configuration
from ffct.controllers import SimplifiedController
from ffct.errors import (
    AnalysisError,
    ConfigurationError,
    SimulationDivergedError,
    SingularConfigurationError,
)
from ffct.executor import Progress, as_executor
from ffct.robot import Robot
from ffct.simulation.scenarios.endpoint import endpoint_tasks
from ffct.tasks import LWA

__all__ = ["OPEN_COLUMNS", "CLOSED_COLUMNS", "RuleOfThumb", "SafetyCampaign",
           "first_order_deviation", "fit_rule_of_thumb", "linear_deviation", "safety_campaign"]

#: Per open-loop point: the exact and the first-order ``max |T - I|`` (linear block).
OPEN_COLUMNS = ("deviation", "first_order")
#: Per closed-loop point [m]: errors of A, B, C and the effects of B and C against A.
CLOSED_COLUMNS = ("error_full", "error_simplified", "error_mass_error", "d_simplification",
                  "d_mass_error")
#: Uniform model error of run C.
MASS_ERROR = 0.01


def _linear(labels: Sequence[str]) -> list[int]:
    return [i for i, s in enumerate(labels) if s.split(".")[-1] in ("x", "y", "z")]


def linear_deviation(t: np.ndarray, labels: Sequence[str]) -> float:
    """``max |T - I|`` over the linear (x, y, z) rows and columns of ``T``."""
    idx = _linear(labels)
    return float(np.abs(t[np.ix_(idx, idx)] - np.eye(len(idx))).max())


def first_order_deviation(controller: SimplifiedController, q: np.ndarray) -> float:
    """The first-order ``max |T - I|`` (linear block) at rest (see the module docstring).

    ``P`` is read from the controller's own plan (its ``qdd`` for unit desired
    accelerations); the rest from the mass matrix and the task Jacobians of its model.
    """
    robot = controller.robot
    model, data = robot.model, robot.model.createData()
    nb, m = robot.body_nv, controller.task_dim
    v = np.zeros(robot.nv)
    base = controller.compute(q, v, np.zeros(m)).qdd
    plan = np.column_stack([controller.compute(q, v, e).qdd - base for e in np.eye(m)])[nb:]
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    jac = np.vstack([pin.getFrameJacobian(model, data, t.frame_id, LWA)[t.row_sel]
                     for t in controller.tasks])
    mbb, mbm, mmb, mmm = mass[:nb, :nb], mass[:nb, nb:], mass[nb:, :nb], mass[nb:, nb:]
    transmit = jac[:, :nb] - jac[:, nb:] @ np.linalg.solve(mmm, mmb)
    delta = -transmit @ np.linalg.solve(mbb, mbm @ plan)
    idx = _linear([lbl for t in controller.tasks for lbl in _row_names(t)])
    return float(np.abs(delta[np.ix_(idx, idx)]).max())


def _row_names(task: object) -> list[str]:
    return [f"r.{'xyz'[r]}" if r < 3 else f"r.r{'xyz'[r - 3]}"
            for r in task.rows]  # type: ignore[attr-defined]


def _scaled(robot: Robot, ratio: float, reach: float) -> tuple[Robot, np.ndarray]:
    scaled = scale_arms(robot, ratio, reach)
    return scaled, ready_configuration(scaled)


@dataclass(frozen=True)
class _Chunk:
    robot: str
    points: tuple[tuple[float, float], ...]
    closed_loop: bool
    duration: float


def _run_chunk(item: _Chunk) -> np.ndarray:
    """The open-loop (2) or closed-loop (5) columns of each point of one robot.

    A point whose Jacobian is singular at the ready configuration (or whose closed
    loop diverges) is NaN: the chart leaves it blank.
    """
    robot = load(item.robot)
    out = np.full((len(item.points), len(CLOSED_COLUMNS if item.closed_loop else OPEN_COLUMNS)),
                  np.nan)
    for k, (ratio, reach) in enumerate(item.points):
        try:
            out[k] = _point(robot, ratio, reach, item)
        except (SingularConfigurationError, ConfigurationError, SimulationDivergedError):
            continue
    return out


def _point(robot: Robot, ratio: float, reach: float, item: _Chunk) -> tuple[float, ...]:
    """One point's columns (see :func:`_run_chunk`)."""
    scaled, q = _scaled(robot, ratio, reach)
    if item.closed_loop:
        kw = {"duration": item.duration, "circle_scale": reach}
        a = run_endpoint(scaled, named_controller("full"), **kw)  # type: ignore[arg-type]
        b = run_endpoint(scaled, named_controller("simplified"), **kw)  # type: ignore[arg-type]
        c = run_endpoint(scaled, named_controller("full"), model=scaled.with_scaled_masses(
            body=1 + MASS_ERROR, arms=1 + MASS_ERROR), **kw)  # type: ignore[arg-type]
        return (a.max_error(), b.max_error(), c.max_error(), trajectory_deviation(b, a),
                trajectory_deviation(c, a))
    ctrl = SimplifiedController(scaled, endpoint_tasks(scaled))
    err = open_loop_error(ctrl, None, q, np.zeros(scaled.nv))
    return linear_deviation(err.T, err.labels), first_order_deviation(ctrl, q)


@dataclass(frozen=True, eq=False)
class SafetyCampaign:
    """The campaign's points and results.

    Attributes:
        robots: Catalog robot names.
        ratios: Arm-to-body mass ratios of the open-loop grid.
        reaches: Reach factors of the open-loop grid.
        open_loop: ``{robot: (len(reaches), len(ratios), 2)}``, :data:`OPEN_COLUMNS`.
        closed_robots: Robots of the closed-loop sub-grid.
        closed_ratios: Its mass ratios.
        closed_reaches: Its reaches.
        closed_loop: ``{robot: (len(closed_reaches), len(closed_ratios), 5)}`` [m],
            :data:`CLOSED_COLUMNS`.
        duration: Simulated time per closed-loop run [s].
    """

    robots: tuple[str, ...]
    ratios: np.ndarray
    reaches: np.ndarray
    open_loop: dict[str, np.ndarray]
    closed_robots: tuple[str, ...]
    closed_ratios: np.ndarray
    closed_reaches: np.ndarray
    closed_loop: dict[str, np.ndarray]
    duration: float

    @property
    def points(self) -> int:
        """Open-loop plus closed-loop points."""
        return (len(self.robots) * self.ratios.size * self.reaches.size
                + len(self.closed_robots) * self.closed_ratios.size * self.closed_reaches.size)

    def deviation(self, robot: str) -> np.ndarray:
        """``max |T - I|`` (reaches, ratios) of one robot."""
        return self.open_loop[robot][..., 0]

    def effect_ratio(self, robot: str) -> np.ndarray:
        """Closed loop: the simplification's effect over the 1% model error's (reaches, ratios)."""
        c = self.closed_loop[robot]
        return c[..., 3] / c[..., 4]

    def error_ratio(self, robot: str) -> np.ndarray:
        """Closed loop: the simplified controller's error over the full-order one's."""
        c = self.closed_loop[robot]
        return c[..., 1] / c[..., 0]

    def to_csv(self, open_path: str | Path, closed_path: str | Path) -> tuple[Path, Path]:
        """Write the open-loop and the closed-loop points, one row each."""
        paths = (Path(open_path), Path(closed_path))
        with paths[0].open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["robot", "mass_ratio", "reach", "max_abs_T_minus_I", "first_order"])
            for r in self.robots:
                for i, s in enumerate(self.reaches):
                    for j, x in enumerate(self.ratios):
                        w.writerow([r, f"{x:.6g}", f"{s:.6g}", *self.open_loop[r][i, j]])
        with paths[1].open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["robot", "mass_ratio", "reach", *(f"{c} [m]" for c in CLOSED_COLUMNS)])
            for r in self.closed_robots:
                for i, s in enumerate(self.closed_reaches):
                    for j, x in enumerate(self.closed_ratios):
                        w.writerow([r, f"{x:.6g}", f"{s:.6g}", *self.closed_loop[r][i, j]])
        return paths


def safety_campaign(robots: Sequence[str], ratios: Sequence[float], reaches: Sequence[float],
                    *, closed_robots: Sequence[str] = (), closed_ratios: Sequence[float] = (),
                    closed_reaches: Sequence[float] = (), duration: float = 5.0,
                    executor: object = None, progress: Progress | None = None,
                    chunk_size: int = 16) -> SafetyCampaign:
    """Run the campaign (see the module docstring).

    Args:
        robots: Catalog names (free-floating robots with arms).
        ratios: Arm-to-body mass ratios.
        reaches: Reach factors.
        closed_robots: Robots of the closed-loop sub-grid.
        closed_ratios: Its mass ratios.
        closed_reaches: Its reaches.
        duration: Simulated time per closed-loop run [s].
        executor: Anything :func:`ffct.executor.as_executor` accepts.
        progress: ``progress(done_items, total_items)``.
        chunk_size: Open-loop points per work item (closed-loop items hold one point).

    Raises:
        AnalysisError: An empty grid, or a non-positive ratio or reach.
    """
    grid = [np.asarray(x, float) for x in (ratios, reaches, closed_ratios, closed_reaches)]
    if not (robots and grid[0].size and grid[1].size) or any(
            np.any(g <= 0) for g in grid):
        raise AnalysisError("the campaign needs robots and positive mass ratios and reaches")
    items: list[_Chunk] = []
    keys: list[tuple[str, bool, int]] = []
    for closed, rs, xs, ss, size in ((False, robots, grid[0], grid[1], chunk_size),
                                     (True, closed_robots, grid[2], grid[3], 1)):
        for r in rs:
            pts = [(float(x), float(s)) for s in ss for x in xs]
            for i in range(0, len(pts), size):
                items.append(_Chunk(r, tuple(pts[i:i + size]), closed, float(duration)))
                keys.append((r, closed, len(pts)))
    parts = as_executor(executor).map(_run_chunk, items, progress)
    opened: dict[str, list[np.ndarray]] = {}
    closed_parts: dict[str, list[np.ndarray]] = {}
    for (r, closed, _), part in zip(keys, parts, strict=True):
        (closed_parts if closed else opened).setdefault(r, []).append(part)
    open_loop = {r: np.concatenate(v).reshape(grid[1].size, grid[0].size, -1)
                 for r, v in opened.items()}
    closed_loop = {r: np.concatenate(v).reshape(grid[3].size, grid[2].size, -1)
                   for r, v in closed_parts.items()}
    return SafetyCampaign(tuple(robots), grid[0], grid[1], open_loop, tuple(closed_robots),
                          grid[2], grid[3], closed_loop, float(duration))


@dataclass(frozen=True)
class RuleOfThumb:
    """``max |T - I| ~ c (m_arms / m_body) reach^b``, fitted on one robot's points.

    Attributes:
        robot: The robot.
        c: Coefficient.
        b: Reach exponent.
        points: Points fitted (those with ``max |T - I| <= linear_limit``).
        max_factor: Largest ``max(pred / actual, actual / pred)`` over them.
        median_factor: Its median.
        all_max_factor: The largest factor over every point (the non-linear regime too).
    """

    robot: str
    c: float
    b: float
    points: int
    max_factor: float
    median_factor: float
    all_max_factor: float

    def predict(self, ratio: np.ndarray | float, reach: np.ndarray | float) -> np.ndarray:
        """The rule's ``max |T - I|``."""
        return self.c * np.asarray(ratio, float) * np.asarray(reach, float) ** self.b

    def safe_ratio(self, reach: float = 1.0, level: float = 0.01) -> float:
        """The mass ratio where the rule reaches ``level`` (the 1% model-error line)."""
        return level / (self.c * reach ** self.b)


def fit_rule_of_thumb(campaign: SafetyCampaign, robot: str,
                      linear_limit: float = 0.05) -> RuleOfThumb:
    """Least squares on ``log dev - log ratio = log c + b log reach`` (the linear regime).

    Raises:
        AnalysisError: Fewer than 3 points in the linear regime.
    """
    dev = campaign.deviation(robot)
    ratio, reach = np.meshgrid(campaign.ratios, campaign.reaches)
    ok = np.isfinite(dev) & (dev > 0) & (dev <= linear_limit)
    if ok.sum() < 3:
        raise AnalysisError(f"{robot}: only {int(ok.sum())} points with max |T - I| <= "
                            f"{linear_limit}; widen the grid toward small mass ratios")
    a = np.column_stack([np.ones(ok.sum()), np.log(reach[ok])])
    coef, *_ = np.linalg.lstsq(a, np.log(dev[ok]) - np.log(ratio[ok]), rcond=None)
    rule = RuleOfThumb(robot, math.exp(coef[0]), float(coef[1]), int(ok.sum()), 0.0, 0.0, 0.0)
    pred = rule.predict(ratio, reach)
    factor = np.maximum(pred / dev, dev / pred)
    fin = np.isfinite(factor)
    return RuleOfThumb(robot, rule.c, rule.b, rule.points, float(factor[ok].max()),
                       float(np.median(factor[ok])), float(factor[fin].max()))
