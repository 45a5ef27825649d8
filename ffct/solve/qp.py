"""The Equation with limits: a proxsuite QP with the same rows, objective and columns.

:class:`EquationQP` solves a controller's :class:`~ffct.solve.equation.Equation` with
joint acceleration bounds and torque bounds ``|M[joints] qdd + h[joints]| <= tau_max``
(the torque rows come from the controller, which owns the Pinocchio calls). The
objective is the Equation's posture objective; hard rows are equalities; task rows
are equalities too, or a weighted objective (``soft_tasks``). :class:`QPSolve` is the
thin proxsuite wrapper underneath.
"""

from __future__ import annotations

import numpy as np

from ffct.errors import FfctError, InfeasibleError
from ffct.solve.equation import Equation
from ffct.tasks.base import Rows


class QPSolve:
    """Dense convex QP through proxsuite.

    ``min 1/2 x^T H x + g^T x`` subject to ``A x = b``, ``l <= C x <= u`` and
    ``lb <= x <= ub``.

    Built once with fixed dimensions and warm-started from the previous solution at
    every call (the options are set before ``init``, as proxsuite 0.8 requires).

    Args:
        n: Number of variables.
        n_eq: Number of equality rows.
        n_in: Number of general inequality rows.
        lb, ub: Variable bounds (n,), may contain +-inf; ``None`` for none.
        what: Name for error messages.
    """

    def __init__(self, n: int, n_eq: int, n_in: int, lb: np.ndarray | None = None,
                 ub: np.ndarray | None = None, what: str = "QP") -> None:
        import proxsuite

        self.n, self.n_eq, self.n_in = n, n_eq, n_in
        self.what = what
        self.box = lb is not None or ub is not None
        big = 1e20
        self.lb = None if lb is None else np.where(np.isfinite(lb), lb, -big)
        self.ub = None if ub is None else np.where(np.isfinite(ub), ub, big)
        if self.box:
            self.lb = np.full(n, -big) if self.lb is None else self.lb
            self.ub = np.full(n, big) if self.ub is None else self.ub
        self.qp = proxsuite.proxqp.dense.QP(n, n_eq, n_in, self.box)
        self.qp.settings.eps_abs = 1e-9
        self.qp.settings.eps_rel = 0.0
        self.qp.settings.max_iter = 10_000
        self.qp.settings.verbose = False
        self.qp.settings.initial_guess = (
            proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT)
        self._initialized = False
        self._solved = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        self._infeasible = proxsuite.proxqp.QPSolverOutput.PROXQP_PRIMAL_INFEASIBLE

    def __call__(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray,
                 c: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
        """Solve and return x.

        Raises:
            InfeasibleError: No x satisfies the constraints.
        """
        big = 1e20
        args = [h, g, a, b, c, np.where(np.isfinite(lower), lower, -big),
                np.where(np.isfinite(upper), upper, big)]
        if self.box:
            args += [self.lb, self.ub]
        if not self._initialized:
            self.qp.init(*args)
            self._initialized = True
        else:
            self.qp.update(*args)
        self.qp.solve()
        info = self.qp.results.info
        if info.status == self._solved:
            return self.qp.results.x.copy()
        if info.status == self._infeasible:
            raise InfeasibleError(
                f"{self.what}: no acceleration meets the tasks within the limits "
                f"(proxsuite status {info.status.name}, primal residual {info.pri_res:.3g});"
                " relax the limits, or use Limits(soft_tasks=True)")
        raise FfctError(f"{self.what}: proxsuite did not converge (status "
                        f"{info.status.name} after {info.iter} iterations, primal residual "
                        f"{info.pri_res:.3g}, dual residual {info.dua_res:.3g}); a smaller "
                        "Limits.task_weight conditions the problem better")


class EquationQP:
    """A controller's Equation as a QP with limits (built once per controller).

    Args:
        accel_bound: Bound on ``|qdd_j|`` per column (nv,), ``inf`` where none (the
            body columns) [rad/s^2 or m/s^2].
        torque_bound: Bound on each torque row (k,) [N m or N].
        soft_tasks: Task rows become an objective of weight ``task_weight``.
        task_weight: Weight of the task error against 1 for the posture objective.
        what: Name for error messages.
    """

    def __init__(self, accel_bound: np.ndarray, torque_bound: np.ndarray, soft_tasks: bool,
                 task_weight: float, what: str) -> None:
        self.accel_bound = np.asarray(accel_bound, dtype=float)
        self.torque_bound = np.asarray(torque_bound, dtype=float)
        self.soft_tasks = bool(soft_tasks)
        self.task_weight = float(task_weight)
        self.what = what
        self._qp: QPSolve | None = None

    def __call__(self, eq: Equation, torque: Rows) -> np.ndarray:
        """Planned accelerations (nv,) within the limits.

        Args:
            eq: The Equation (its blocks are solved together here).
            torque: Torque rows ``tau = torque.jacobian @ qdd + torque.drift`` (k, nv).

        Raises:
            InfeasibleError: The limits make the exact task rows impossible.
        """
        s = eq.structure
        var = np.arange(s.nv)[s.free]
        fixed = eq.fixed
        h, t = eq.hard_rhs, eq.task_rhs
        a_h, a_t, c_all = eq.hard.jacobian, eq.task.jacobian, torque.jacobian
        offset = torque.drift
        if s.fixed is not None:
            given = fixed[s.fixed]
            h = h - a_h[:, s.fixed] @ given
            t = t - a_t[:, s.fixed] @ given
            offset = offset + c_all[:, s.fixed] @ given
        a_h, a_t, c = a_h[:, var], a_t[:, var], c_all[:, var]
        weights = s.weights[var]
        hess = np.diag(np.maximum(weights, 1e-9))  # columns the rows determine: tiny weight
        grad = -weights * eq.x0[var]
        if self.soft_tasks:
            hess = hess + self.task_weight * a_t.T @ a_t
            grad = grad - self.task_weight * a_t.T @ t
            a_eq, b_eq = a_h, h
        else:
            a_eq, b_eq = np.vstack([a_h, a_t]), np.concatenate([h, t])
        bound = self.accel_bound[var]
        if self._qp is None:
            self._qp = QPSolve(var.size, b_eq.size, c.shape[0], -bound, bound, what=self.what)
        x = self._qp(hess, grad, a_eq, b_eq, c, -self.torque_bound - offset,
                     self.torque_bound - offset)
        qdd = fixed.copy()
        qdd[var] = x
        return qdd
