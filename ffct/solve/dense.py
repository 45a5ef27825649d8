"""Dense linear solves with a condition number: square LU, least norm, KKT.

The reference linear algebra of ffct's controllers (numpy and LAPACK through
``scipy.linalg.lapack``). Every solve returns its solution and the 1-norm condition
number of the matrix it factored (LAPACK's estimate), computed by one function,
:func:`condition_number`.

Conventions of the returned condition number: ``inf`` for an exactly singular (or,
for Cholesky, not positive definite) matrix, ``nan`` when the matrix is not finite.

- :func:`lu_solve`: ``A x = b`` for square A (LU with partial pivoting), the paper's
  Eqs. (5), (8) and (12).
- :func:`lu_inverse`: the inverse, for many right-hand sides (the structured solve).
- :func:`least_norm`: ``x = A^T (A A^T + lambda^2 I)^-1 r`` for a wide A, the least-norm
  (``lambda = 0``) or damped least-squares solution; its condition number is
  ``sqrt(cond(A A^T + lambda^2 I))``, which is cond(A) in the 2-norm when undamped.
- :func:`kkt_solve`: the weighted problem with exact rows and soft rows, as one LU of
  its KKT matrix.
- :func:`solve_square`, :func:`solve_least_norm`: the same with input checks and the
  condition guard (:func:`check_condition`), for users and tests.
"""

from __future__ import annotations

import functools
import math
from types import ModuleType

import numpy as np

from ffct.errors import ConfigurationError, SingularConfigurationError

#: Default largest accepted (1-norm) condition number of a solved matrix.
COND_LIMIT = 1e8


@functools.cache
def _lapack() -> ModuleType:
    """The LAPACK wrappers of scipy, imported on first use.

    scipy costs ~0.2 s to import, which a process whose controllers run on the compiled
    step (:mod:`ffct._native`) never pays.
    """
    from scipy.linalg import lapack

    return lapack


def condition_number(matrix: np.ndarray, factor: np.ndarray,
                     pivots: np.ndarray | None = None, norm: float | None = None) -> float:
    """The 1-norm condition number of ``matrix`` from its factorization (an estimate).

    ``|A|_1`` times LAPACK's estimate of ``|A^-1|_1`` (Hager's method as refined by
    Higham, ``xGECON`` for an LU with ``pivots``, ``xPOCON`` for a Cholesky factor
    without): a lower bound of the true value, nearly always within a factor of 3.
    ``norm`` is ``|A|_1`` if the caller has it.
    The one place ffct turns a factorization into a condition number (every solve of
    :mod:`ffct.solve` calls it), so that the verdict can be made scale-free here.
    """
    lapack = _lapack()
    anorm = float(lapack.dlange("1", matrix)) if norm is None else norm
    if pivots is None:
        rcond, _ = lapack.dpocon(factor, anorm)
    else:
        rcond, _ = lapack.dgecon(factor, anorm, norm="1")
    return 1.0 / rcond if rcond > 0.0 else math.inf


def check_condition(cond: float, limit: float, what: str) -> None:
    """Raise if a condition number exceeds ``limit``.

    Raises:
        SingularConfigurationError: ``cond > limit`` or the matrix was singular.
        ConfigurationError: The condition number is NaN (an input was not finite).
    """
    if cond <= limit:
        return
    if math.isnan(cond):
        raise ConfigurationError(what, "the matrix or right-hand side is not finite")
    raise SingularConfigurationError(what, cond, limit)


def worse(a: float, b: float) -> float:
    """The larger of two condition numbers, NaN if either is NaN."""
    return a if (a != a or a > b) else b


def _failed(shape: tuple[int, ...], cond: float) -> tuple[np.ndarray, float]:
    return np.full(shape, np.nan), cond


def lu_solve(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """Solve ``a x = b`` (a square, b a vector); returns ``(x, cond_1(a))``."""
    lapack = _lapack()
    anorm = float(lapack.dlange("1", a))
    if not math.isfinite(anorm):
        return _failed(np.shape(b), math.nan)
    lu, piv, info = lapack.dgetrf(a)
    if info != 0:
        return _failed(np.shape(b), math.inf)
    x, _ = lapack.dgetrs(lu, piv, b)
    return x, condition_number(a, lu, piv, anorm)


def lu_inverse(a: np.ndarray) -> tuple[np.ndarray, float]:
    """The inverse of a small square ``a`` and ``cond_1(a)``.

    For many right-hand sides at once: a triangular solve with several columns
    (BLAS-3) can cost a hundred times more than the arithmetic when the BLAS starts
    threads for it, the inverse and a product do not.
    """
    lapack = _lapack()
    anorm = float(lapack.dlange("1", a))
    if not math.isfinite(anorm):
        return _failed(a.shape, math.nan)
    lu, piv, info = lapack.dgetrf(a)
    if info != 0:
        return _failed(a.shape, math.inf)
    cond = condition_number(a, lu, piv, anorm)
    inverse, _ = lapack.dgetri(lu, piv)
    return inverse, cond


def least_norm(a: np.ndarray, r: np.ndarray, damping2: float = 0.0) -> tuple[np.ndarray, float]:
    """``x = a^T (a a^T + damping2 I)^-1 r`` for a wide ``a`` (m <= n); ``(x, cond)``.

    ``cond`` is ``sqrt(cond_1(a a^T + damping2 I))``. Gram matrix and Cholesky: the
    algorithm whose operations :mod:`ffct.analysis.opcount` counts.
    """
    gram = a @ a.T
    if damping2:
        gram.flat[:: gram.shape[0] + 1] += damping2
    lapack = _lapack()
    gnorm = float(lapack.dlange("1", gram))
    if not math.isfinite(gnorm):
        return _failed((a.shape[1],), math.nan)
    chol, info = lapack.dpotrf(gram)
    if info != 0:
        return _failed((a.shape[1],), math.inf)
    z, _ = lapack.dpotrs(chol, r)
    return a.T @ z, math.sqrt(condition_number(gram, chol, None, gnorm))


def kkt_solve(weights: np.ndarray, x0: np.ndarray, hard: np.ndarray, hard_rhs: np.ndarray,
              task: np.ndarray, task_rhs: np.ndarray, damping2: float) -> tuple[np.ndarray,
                                                                               float]:
    """Minimize ``sum w (x - x0)^2 + |task x - t|^2 / damping2`` subject to ``hard x = h``.

    With ``damping2 = 0`` the task rows are exact too. One LU of the KKT matrix::

        [ diag(w)  hard^T  task^T       ] [ x  ]   [ w x0 ]
        [ hard     0       0            ] [ mu ] = [ h    ]
        [ task     0       -damping2 I  ] [ nu ]   [ t    ]

    Returns ``(x, cond_1(KKT matrix))``. Zero weights are allowed where the rows
    determine x (the body columns under momentum rows).
    """
    n, nh, m = x0.shape[0], hard.shape[0], task.shape[0]
    size = n + nh + m
    kkt = np.zeros((size, size))
    kkt.flat[: n * size: size + 1] = weights
    kkt[n: n + nh, :n] = hard
    kkt[:n, n: n + nh] = hard.T
    kkt[n + nh:, :n] = task
    kkt[:n, n + nh:] = task.T
    if damping2:
        kkt.flat[(n + nh) * (size + 1):: size + 1] = -damping2
    rhs = np.concatenate([weights * x0, hard_rhs, task_rhs])
    sol, cond = lu_solve(kkt, rhs)
    return sol[:n], cond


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
    rhs = np.array(b, dtype=float).reshape(-1)
    if a2.shape[0] != a2.shape[1] or rhs.shape[0] != a2.shape[0]:
        raise ConfigurationError(what, f"cannot solve a {a2.shape} system with a right-hand "
                                 f"side of size {rhs.shape[0]}")
    x, cond = lu_solve(a2, rhs)
    if not np.all(np.isfinite(x)):
        cond = math.nan if math.isfinite(cond) else cond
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
    y, cond = least_norm(a2, r - a2 @ x0v, float(damping) ** 2)
    x = y + x0v
    if not np.all(np.isfinite(x)):
        cond = math.nan if math.isfinite(cond) else cond
    if damping == 0.0 or not math.isfinite(cond):
        check_condition(cond, cond_limit, what)
    return x
