"""The model-simplified controller: body acceleration neglected, body velocity kept.

The paper's Eqs. (9)-(12). Rows are the task rows only, columns the joint columns
only: for endpoint tasks the Jacobian is the fixed-base arm Jacobian (Eq. 10). The
body columns are fixed at the assumed body acceleration
(:meth:`SimplifiedController._body_acceleration`, zero: Eq. 9); the drifts (Eq. 11)
and inverse dynamics use the full state, body velocity included, and the body rows
of RNEA are a residual to report, never to apply. The choice is made in
:meth:`~ffct.controllers.base.Controller.equation` (``solves_body = False``). When
tasks of different arms share no joints, each arm's block is solved on its own (the
paper's two 7 x 7 solves instead of one 20 x 20).

Variants, each a few lines on top of :class:`SimplifiedController`:

- :class:`KnownBodyAccelerationController`, Eq. (13): a body acceleration from a
  station-keeping controller enters as a constant, ``J_m qdd_m = a - drift - J_b qdd_b``.
- :class:`VelocityNeglectingController`: the ablation that also drops the body
  velocity from the drift and RNEA, so its error ``f_NL`` can be shown.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ffct.controllers.base import Controller, Limits, Posture
from ffct.errors import TaskError
from ffct.robot import Robot
from ffct.solve import COND_LIMIT
from ffct.tasks import Task


def decompose(task_columns: Sequence[Sequence[int]], task_slices: Sequence[slice],
              what: str, split: bool = True) -> list[tuple[list[int], list[int]]]:
    """Group tasks that share columns (connected components): ``(task rows, columns)``.

    Raises:
        TaskError: A task that no joint can move, or an over-determined block.
    """
    groups: list[set[int]] = []
    for i, cols in enumerate(task_columns):
        if not cols:
            raise TaskError(f"{what}: task {i} is not moved by any joint column")
        merged, keep = {i}, []
        for g in groups:
            if not split or any(set(cols) & set(task_columns[k]) for k in g):
                merged |= g
            else:
                keep.append(g)
        groups = [*keep, merged]
    blocks = []
    for g in sorted(groups, key=min):
        tasks = sorted(g)
        rows = [r for k in tasks for r in range(task_slices[k].start, task_slices[k].stop)]
        cols = sorted({c for k in tasks for c in task_columns[k]})
        if len(rows) > len(cols):
            raise TaskError(f"{what} for tasks {tasks}: over-determined, {len(rows)} "
                            f"task rows for {len(cols)} joint columns; remove task rows (e.g. "
                            "kind 'position' instead of 'pose') or add joints")
        blocks.append((rows, cols))
    return blocks


class SimplifiedController(Controller):
    """Simplified CT controller, Eqs. (9)-(12): assumed body acceleration, full state.

    Its rows and columns: :meth:`~ffct.controllers.base.Controller.equation` with no
    momentum rows and the body columns fixed at :meth:`_body_acceleration`.

    Args:
        robot: The controller's robot model.
        tasks: Tasks (:mod:`ffct.tasks`).
        split_arms: Solve independent arms separately (default True, as the paper).
        damping, posture, cond_limit, limits, backend: See
            :class:`~ffct.controllers.base.Controller`.

    ``compute(..., body_accel=...)`` takes a known body acceleration for one step
    (Eq. 13) instead of the assumed one.
    """

    name = "simplified"
    matrix_name = "arm Jacobian"
    inputs = ("body_accel",)
    solves_body = False

    def __init__(self, robot: Robot, tasks: Sequence[Task] | Task, *,
                 split_arms: bool = True, damping: float = 0.0, posture: Posture | None = None,
                 cond_limit: float = COND_LIMIT, limits: Limits | None = None,
                 backend: str = "auto") -> None:
        self.split_arms = bool(split_arms)
        super().__init__(robot, tasks, damping=damping, posture=posture, cond_limit=cond_limit,
                         limits=limits, backend=backend)
        self.blocks = self.structure.blocks

    def _check_tasks(self) -> None:
        pass  # the blocks check themselves (decompose)

    def _blocks(self, free: Sequence[int]) -> list[tuple[Sequence[int], Sequence[int],
                                                         Sequence[int]]]:
        if self.n_hard:  # closure rows couple every joint column: one block
            return [(range(self.n_hard), range(self.task_dim), free)]
        parts = decompose([t.columns for t in self.tasks], self.task_slices,
                          "simplified Jacobian", self.split_arms)
        return [((), rows, cols) for rows, cols in parts]

    def _body_acceleration(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The assumed body block of qdd: zero, the paper's Eq. (9)."""
        return self._zero[: self.nb]


class KnownBodyAccelerationController(SimplifiedController):
    """The simplified controller with a known body acceleration, Eq. (13).

    The body acceleration (from a station-keeping or manoeuvring controller) is
    treated as a constant, independent of the arms: it enters the right-hand side
    through the body columns of the task Jacobian, and RNEA.

    Args:
        robot: The controller's robot model.
        tasks: Tasks.
        body_accel: Default body acceleration (body_nv,), Pinocchio's body block of
            ``qdd`` (body-frame spatial acceleration for a free-flyer); override per
            step with ``compute(..., body_accel=...)``.
        **kwargs: See :class:`SimplifiedController`.
    """

    name = "known-body-accel"

    def __init__(self, robot: Robot, tasks: Sequence[Task] | Task,
                 body_accel: np.ndarray | None = None, **kwargs: object) -> None:
        super().__init__(robot, tasks, **kwargs)  # type: ignore[arg-type]
        self.body_accel = np.zeros(self.nb) if body_accel is None else \
            self._checked_body_accel(body_accel).copy()

    def _body_acceleration(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The known body acceleration (Eq. 13)."""
        return self.body_accel

    def _native_extra(self, inputs: dict) -> np.ndarray:
        accel = inputs.get("body_accel")
        return self.body_accel if accel is None else self._checked_body_accel(accel)


class VelocityNeglectingController(SimplifiedController):
    """Ablation: the simplified controller that also neglects body velocity.

    Drift and RNEA see the body at rest. Its endpoint error ``f_NL`` (Eq. 14) does
    not vanish as the body grows heavy, and grows with the body's angular velocity:
    the paper's reason to keep body velocity ("cheap and vital").
    """

    name = "no-body-velocity"
    neglects_body_velocity = True
