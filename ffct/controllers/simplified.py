"""The model-simplified controller: body acceleration neglected, body velocity kept.

The paper's Eqs. (9)-(12). Rows are the endpoint rows only, columns the arm columns
only: the Jacobian is the fixed-base arm Jacobian (Eq. 10). The drift ``J-dot v`` and
inverse dynamics use the full state, body velocity included (Eq. 11), and the body
rows of RNEA are a residual to report, never to apply. When tasks of different arms
share no joints, each arm's block is solved on its own (the paper's two 7 x 7
solves instead of one 20 x 20).

Variants, each a few lines on top of :class:`SimplifiedController`:

- :class:`KnownBodyAccelerationController`, Eq. (13): a body acceleration from a
  station-keeping controller enters as a constant, ``J_m qdd_m = a - drift - J_b qdd_b``.
- :class:`VelocityNeglectingController`: the ablation that also drops the body
  velocity from the drift and RNEA, so its error ``f_NL`` can be shown.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct import kernels
from ffct.controllers.base import Controller, DenseRows, Limits, Posture
from ffct.errors import ConfigurationError, TaskError
from ffct.robot import Robot
from ffct.solve import COND_LIMIT
from ffct.tasks import LWA, EndpointTask

# hot-path aliases (a module attribute lookup per call is measurable at this scale)
_joint_jacobians_dot = pin.computeJointJacobiansTimeVariation
_frame_jacobian = pin.getFrameJacobian
_frame_jacobian_dot = pin.getFrameJacobianTimeVariation
_simplified_blocks = kernels.simplified_blocks


@dataclass(frozen=True)
class Block:
    """Tasks that share joints, solved together over their joint columns.

    Attributes:
        tasks: Indices of the tasks in the block.
        desired_rows: Rows of the stacked desired acceleration (int64).
        columns: Columns (v indices) solved for (int64).
    """

    tasks: tuple[int, ...]
    desired_rows: np.ndarray
    columns: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns) of the block's Jacobian."""
        return self.desired_rows.size, self.columns.size

    @property
    def redundant(self) -> bool:
        """Fewer rows than columns: resolved with the posture objective."""
        return self.desired_rows.size < self.columns.size


def decompose(task_columns: Sequence[Sequence[int]], task_slices: Sequence[slice],
              what: str, split: bool = True) -> tuple[Block, ...]:
    """Group tasks that share columns (connected components) into blocks.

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
        tasks = tuple(sorted(g))
        rows = [r for k in tasks for r in range(task_slices[k].start, task_slices[k].stop)]
        cols = sorted({c for k in tasks for c in task_columns[k]})
        if len(rows) > len(cols):
            raise TaskError(f"{what} for tasks {list(tasks)}: over-determined, {len(rows)} "
                            f"task rows for {len(cols)} joint columns; remove task rows (e.g. "
                            "kind 'position' instead of 'pose') or add joints")
        blocks.append(Block(tasks, np.asarray(rows, np.int64), np.asarray(cols, np.int64)))
    return tuple(blocks)


class SimplifiedController(Controller):
    """Simplified CT controller, Eqs. (9)-(12): zero body acceleration, full state.

    Args:
        robot: The controller's robot model.
        tasks: Endpoint tasks.
        split_arms: Solve independent arms separately (default True, as the paper).
        damping, posture, cond_limit, limits: See
            :class:`~ffct.controllers.base.Controller`.
    """

    name = "simplified"
    matrix_name = "arm Jacobian"
    _neglect_body_velocity = False

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask, *,
                 split_arms: bool = True, damping: float = 0.0, posture: Posture | None = None,
                 cond_limit: float = COND_LIMIT, limits: Limits | None = None) -> None:
        super().__init__(robot, tasks, damping=damping, posture=posture, cond_limit=cond_limit,
                         limits=limits)
        self.blocks = decompose([t.columns for t in self.tasks], self.task_slices,
                                "simplified Jacobian", split_arms)
        used = sorted({c for t in self.tasks for c in t.columns})
        self._unused = np.setdiff1d(np.arange(self.nb, self.nv), used)
        self._has_unused = bool(self._unused.size)
        self._rows = [np.asarray(t.rows, np.int64) for t in self.tasks]
        self._frames = tuple(self.tasks[b.tasks[0]].frame_id if len(b.tasks) == 1 else -1
                             for b in self.blocks)
        self._index = kernels.steps_index([
            kernels.block_index(self._rows[b.tasks[0]] if len(b.tasks) == 1
                                else np.arange(b.desired_rows.size), b.desired_rows, b.columns)
            for b in self.blocks])
        # per block: (frame id, or -1 for tasks stacked in Python; start in index; block)
        self._plan = [(f, int(self._index[1 + i]), b)
                      for i, (f, b) in enumerate(zip(self._frames, self.blocks, strict=True))]
        # single-frame blocks, two per compiled call: (frame a, start a, frame b, start b),
        # start b = -1 when the count is odd; blocks of tasks that share joints: stacked
        single = [(f, s) for f, s, _ in self._plan if f >= 0]
        self._pairs = [(*single[i], *(single[i + 1] if i + 1 < len(single) else (-1, -1)))
                       for i in range(0, len(single), 2)]
        self._stacked = [(s, b) for f, s, b in self._plan if f < 0]
        work = max(kernels.simplified_work_size(*b.shape) for b in self.blocks)
        self._state = kernels.simplified_state(self.nb, self.nv, self.damping2, self._kp,
                                               self._kv, work)
        xref = 5 + self.nb
        self._xref = self._state[xref: xref + self.nv]  # the base writes the posture error
        self._body_accel_buffer = self._state[5: 5 + self.nb]
        self._v_model = np.zeros(self.nv)
        self._known_body_accel = False  # mirrors state[3], to skip a numpy write per step

    def _model_velocity(self, v: np.ndarray) -> np.ndarray:
        if not self._neglect_body_velocity:
            return v
        v_model = self._v_model  # the ablation: the body is taken at rest
        v_model[self.nb:] = v[self.nb:]
        return v_model

    def _body_accel(self, body_accel: np.ndarray | None) -> np.ndarray:
        if body_accel is None:
            return np.zeros(self.nb)
        ba = np.asarray(body_accel, dtype=float)
        if ba.shape != (self.nb,):
            raise ConfigurationError("body_accel", f"expected shape ({self.nb},), got "
                                     f"{ba.shape}")
        return ba

    def _accelerations(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                       body_accel: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray,
                                                                      float]:
        model, data, state, index = self.model, self.data, self._state, self._index
        v_model = self._model_velocity(v) if self._neglect_body_velocity else v
        # Eq. (11): Jacobians and J-dot at the full state, body velocity included
        _joint_jacobians_dot(model, data, q, v_model)
        qdd = np.zeros(self.nv)
        if body_accel is not None:  # Eq. (13): a known body acceleration, constant for the arms
            self._body_accel_buffer[:] = qdd[: self.nb] = self._body_accel(body_accel)
            state[3] = 1.0
        elif self._known_body_accel:  # Eq. (9): zero body acceleration (state[3] = 0)
            state[3] = 0.0
        self._known_body_accel = body_accel is not None
        if self._has_unused:  # joints no task moves follow the posture objective
            u = self._unused
            qdd[u] = self._kp * self._xref[u] - self._kv * v[u]
        cond = 0.0
        for fid_a, start_a, fid_b, start_b in self._pairs:
            jac_a = _frame_jacobian(model, data, fid_a, LWA)
            djac_a = _frame_jacobian_dot(model, data, fid_a, LWA)
            if start_b < 0:
                jac_b, djac_b = jac_a, djac_a  # no second block
            else:
                jac_b = _frame_jacobian(model, data, fid_b, LWA)
                djac_b = _frame_jacobian_dot(model, data, fid_b, LWA)
            # Eq. (12) per arm: qdd_arm = J^-1 (a_des - J*-dot u), J over the arm's columns
            c = _simplified_blocks(jac_a, djac_a, jac_b, djac_b, v_model, desired, index,
                                   start_a, start_b, state, qdd)
            if c != c or c > cond:
                cond = c
        for start, block in self._stacked:  # tasks that share joints, stacked in Python
            jac, djac = self._stack(block)
            c = _simplified_blocks(jac, djac, jac, djac, v_model, desired, index, start, -1,
                                   state, qdd)
            if c != c or c > cond:
                cond = c
        return qdd, v_model, cond

    def _stack(self, block: Block) -> tuple[np.ndarray, np.ndarray]:
        """Jacobian and J-dot rows of a block whose tasks share joints."""
        m, d = self.model, self.data
        fids = [self.tasks[k].frame_id for k in block.tasks]
        rows = [self._rows[k] for k in block.tasks]
        jac = np.vstack([pin.getFrameJacobian(m, d, f, LWA)[r] for f, r in zip(fids, rows,
                                                                                strict=True)])
        djac = np.vstack([pin.getFrameJacobianTimeVariation(m, d, f, LWA)[r]
                          for f, r in zip(fids, rows, strict=True)])
        return jac, djac

    def _dense_rows(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                    body_accel: np.ndarray | None = None) -> DenseRows:
        v_model = self._model_velocity(v)
        body_accel = self._body_accel(body_accel)
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, v_model)
        jac, rhs = self._task_rows_dense(v_model, desired)
        fixed = np.zeros(self.nv)
        fixed[: body_accel.size] = body_accel
        empty = (np.zeros((0, self.nv)), np.zeros(0))
        return DenseRows(empty, (jac, rhs), np.arange(self.nb, self.nv), fixed, v_model.copy())


class KnownBodyAccelerationController(SimplifiedController):
    """The simplified controller with a known body acceleration, Eq. (13).

    The body acceleration (from a station-keeping or manoeuvring controller) is
    treated as a constant, independent of the arms: it enters the right-hand side
    through the body columns of the endpoint Jacobian, and RNEA.

    Args:
        robot: The controller's robot model.
        tasks: Endpoint tasks.
        body_accel: Default body acceleration (body_nv,), Pinocchio's body block of
            ``qdd`` (body-frame spatial acceleration for a free-flyer); override per
            step with ``compute(..., body_accel=...)``.
        **kwargs: See :class:`SimplifiedController`.
    """

    name = "known-body-accel"

    def __init__(self, robot: Robot, tasks: Sequence[EndpointTask] | EndpointTask,
                 body_accel: np.ndarray | None = None, **kwargs: object) -> None:
        super().__init__(robot, tasks, **kwargs)  # type: ignore[arg-type]
        self.body_accel = np.zeros(self.nb) if body_accel is None else \
            self._body_accel(body_accel).copy()

    def _accelerations(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                       body_accel: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray,
                                                                      float]:
        return super()._accelerations(
            q, v, desired, self.body_accel if body_accel is None else body_accel)

    def _dense_rows(self, q: np.ndarray, v: np.ndarray, desired: np.ndarray,
                    body_accel: np.ndarray | None = None) -> DenseRows:
        return super()._dense_rows(
            q, v, desired, self.body_accel if body_accel is None else body_accel)


class VelocityNeglectingController(SimplifiedController):
    """Ablation: the simplified controller that also neglects body velocity.

    Drift and RNEA see the body at rest. Its endpoint error ``f_NL`` (Eq. 14) does
    not vanish as the body grows heavy, and grows with the body's angular velocity:
    the paper's reason to keep body velocity ("cheap and vital").
    """

    name = "no-body-velocity"
    _neglect_body_velocity = True
