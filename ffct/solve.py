"""Square, least-norm and QP solves of Jacobian equations, with conditioning guards.

The controllers call the compiled kernels of :mod:`ffct.kernels` directly in their
hot path; this module is the guarded, copying interface to the same algorithms for
users and tests, and the one place that turns a condition estimate into an error.

- :func:`solve_square`: ``A x = b`` by Gaussian elimination with partial pivoting,
  the paper's Eqs. (5), (8) and (12).
- :func:`solve_least_norm`: for a redundant task (fewer rows than columns) or damped
  least squares, ``x = x0 + A^T (A A^T + lambda^2 I)^-1 (b - A x0)``: the solution
  closest to a preferred ``x0`` that meets the task (exactly when ``lambda = 0``).
- :class:`QPSolve`: the same objective with bounds on ``x`` and on linear functions
  of it (torque limits), through proxsuite.
"""

from __future__ import annotations

import math

import numpy as np

from ffct import kernels
from ffct.errors import (
    ConfigurationError,
    FfctError,
    InfeasibleError,
    SingularConfigurationError,
)

#: Default largest accepted (1-norm) condition number of a solved matrix.
COND_LIMIT = 1e8


def check_condition(cond: float, limit: float, what: str) -> None:
    """Raise if a kernel's condition estimate exceeds ``limit``.

    Raises:
        SingularConfigurationError: ``cond > limit`` or the matrix was singular.
        ConfigurationError: The estimate is NaN (an input was not finite).
    """
    if cond <= limit:
        return
    if math.isnan(cond):
        raise ConfigurationError(what, "the matrix or right-hand side is not finite")
    raise SingularConfigurationError(what, cond, limit)


def _as_2d(a: object, what: str) -> np.ndarray:
    arr = np.array(a, dtype=float, order="C")
    if arr.ndim != 2:
        raise ConfigurationError(what, f"expected a matrix, got shape {arr.shape}")
    return arr


def solve_square(a: object, b: object, cond_limit: float = COND_LIMIT,
                 what: str = "matrix") -> np.ndarray:
    """Solve the square system ``a x = b`` (inputs are not modified).

    Raises:
        ConfigurationError: Shapes that do not match, or non-finite entries.
        SingularConfigurationError: Condition number above ``cond_limit``.
    """
    a2 = _as_2d(a, what)
    x = np.array(b, dtype=float).reshape(-1)
    if a2.shape[0] != a2.shape[1] or x.shape[0] != a2.shape[0]:
        raise ConfigurationError(what, f"cannot solve a {a2.shape} system with a right-hand "
                                 f"side of size {x.shape[0]}")
    cond = kernels.solve_square(a2, x, np.empty(a2.shape[0], np.int64))
    check_condition(cond, cond_limit, what)
    return x


def solve_least_norm(a: object, b: object, x0: object | None = None, damping: float = 0.0,
                     cond_limit: float = COND_LIMIT, what: str = "matrix") -> np.ndarray:
    """Least-norm (``damping = 0``) or damped least-squares solution around ``x0``.

    Raises:
        ConfigurationError: More rows than columns, mismatched shapes, non-finite
            entries.
        SingularConfigurationError: Rank-deficient rows (undamped only).
    """
    a2 = _as_2d(a, what)
    m, n = a2.shape
    r = np.array(b, dtype=float).reshape(-1)
    if r.shape[0] != m or m > n:
        raise ConfigurationError(what, f"least-norm solve needs rows <= columns and a "
                                 f"right-hand side per row; got {a2.shape} and {r.shape}")
    x0v = np.zeros(n) if x0 is None else np.array(x0, dtype=float).reshape(n)
    r -= a2 @ x0v
    x = np.empty(n)
    cond = kernels.solve_least_norm(a2, r, float(damping) ** 2, np.empty((m, m)), x)
    if damping == 0.0:
        check_condition(cond, cond_limit, what)
    elif not math.isfinite(cond):
        check_condition(cond, cond_limit, what)
    return x + x0v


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
        return self.qp.results.x.copy()
