"""Dense linear solves with a scale-free condition number: square LU, least norm, KKT.

The reference linear algebra of ffct's controllers (numpy and LAPACK through
``scipy.linalg.lapack``). Every solve returns its solution and the 1-norm condition
number of the matrix it factored (LAPACK's estimate, :func:`condition_number`).

**Scale-free verdicts.** The matrix factored is the *equilibrated* system, so that
the condition number (and the verdict ``cond > cond_limit``) does not depend on the
units of the rows and columns: scaling every mass by ``k`` multiplies the momentum
rows by ``k``, and scaling every length by ``L`` multiplies rows and columns by
powers of ``L`` (a linear row by ``L`` relative to an angular one, a linear column
by ``1/L`` relative to an angular one). Such a change is ``A -> E_r A E_c`` with
positive diagonal ``E_r``, ``E_c``, and leaves the solution unchanged in physical
terms; the equilibration removes it exactly (to rounding):

1. columns: multiplied by a constant ``column_scale`` that the controller derives
   from the robot (:func:`ffct.controllers.base.column_scale`: a characteristic
   length ``l`` on linear columns, 1 on angular ones), which turns ``E_c`` into a
   row scaling;
2. rows (:func:`equilibrate`): divided by their largest entry (LAPACK ``xGEEQU``'s
   row factors ``r_i = 1 / max_j |a_ij s_j|`` of the column-scaled matrix). A row
   scaling of its input changes ``r`` only, so the equilibrated matrix
   ``diag(r) A diag(s)`` is the same for ``E_r A E_c``.

The symmetric systems keep their symmetry: the least-norm Gram matrix is scaled to
unit diagonal (Jacobi), the KKT matrices as ``S K S`` with ``S`` diagonal (see
:func:`kkt_solve` and :func:`saddle_solve`). Every solution is mapped back to the
original unknowns, so only the numbers judged (and the rounding) change.

Conventions of the returned condition number: ``inf`` for an exactly singular (or,
for Cholesky, not positive definite) matrix, ``nan`` when the matrix is not finite.

- :func:`lu_solve`: ``A x = b`` for square A (LU with partial pivoting), the paper's
  Eqs. (5), (8) and (12).
- :func:`lu_inverse`: the inverse, for many right-hand sides (the structured solve).
- :func:`least_norm`: ``x = A^T (A A^T + lambda^2 I)^-1 r`` for a wide A, the least-norm
  (``lambda = 0``) or damped least-squares solution; its condition number is
  ``sqrt(cond(D (A A^T + lambda^2 I) D))`` with ``D`` the Jacobi scaling.
- :func:`kkt_solve`: the weighted problem with exact rows and soft rows, as one LU of
  its (equilibrated) KKT matrix.
- :func:`saddle_solve`: ``[[G, P], [P^T, 0]]`` with G symmetric (the grasp-wrench KKT).
- :func:`solve_square`, :func:`solve_least_norm`: the same with input checks and the
  condition guard (:func:`check_condition`), for users and tests.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from ffct.errors import ConfigurationError, SingularConfigurationError

#: Default largest accepted (1-norm) condition number of a solved matrix.
COND_LIMIT = 1e8

_getrf, _getrs, _getri, _gecon = lapack.dgetrf, lapack.dgetrs, lapack.dgetri, lapack.dgecon
_potrf, _potrs, _pocon = lapack.dpotrf, lapack.dpotrs, lapack.dpocon
_lange, _geequ = lapack.dlange, lapack.dgeequ
#: Added before dividing by a row's size: an exactly zero row keeps zero entries (and
#: the factorization then reports the matrix singular) instead of a division by zero.
_TINY = 1e-300


def condition_number(matrix: np.ndarray, factor: np.ndarray,
                     pivots: np.ndarray | None = None, norm: float | None = None) -> float:
    """The 1-norm condition number of ``matrix`` from its factorization (an estimate).

    ``|A|_1`` times LAPACK's estimate of ``|A^-1|_1`` (Hager's method as refined by
    Higham, ``xGECON`` for an LU with ``pivots``, ``xPOCON`` for a Cholesky factor
    without): a lower bound of the true value, nearly always within a factor of 3.
    ``norm`` is ``|A|_1`` if the caller has it.
    The one place ffct turns a factorization into a condition number (every solve of
    :mod:`ffct.solve` calls it); the solves pass it their equilibrated matrix (module
    docstring), so that the verdict is scale-free.
    """
    anorm = float(_lange("1", matrix)) if norm is None else norm
    if pivots is None:
        rcond, _ = _pocon(factor, anorm)
    else:
        rcond, _ = _gecon(factor, anorm, norm="1")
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


def equilibrate(a: np.ndarray, column_scale: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray] | None:
    """The equilibrated matrix ``diag(r) a diag(column_scale)`` and its row factors ``r``.

    ``r_i = 1 / max_j |a_ij s_j|`` (LAPACK ``xGEEQU``'s row factors of
    ``a diag(column_scale)``; ``column_scale`` default 1). Scale-free: ``E_r a E_c``
    gives the same matrix when ``column_scale`` absorbs ``E_c`` (up to a common
    factor), since a row scaling of ``a diag(column_scale)`` changes ``r`` only.
    Returns ``None`` when a row or column is exactly zero (the matrix is singular).
    """
    p = a if column_scale is None else a * column_scale
    r, _, _, _, _, info = _geequ(p)
    if info != 0:
        return None
    return p * r[:, None], r


def _no_equilibrium(shape: tuple[int, ...], a: np.ndarray) -> tuple[np.ndarray, float]:
    """The result for a matrix :func:`equilibrate` refused: NaN if not finite, else inf."""
    return _failed(shape, math.inf if np.isfinite(a).all() else math.nan)


def lu_solve(a: np.ndarray, b: np.ndarray,
             column_scale: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Solve ``a x = b`` (a square, b a vector); returns ``(x, cond)``.

    ``cond`` is the 1-norm condition number of the equilibrated matrix
    (:func:`equilibrate`, with ``column_scale``).
    """
    eq = equilibrate(a, column_scale)
    if eq is None:
        return _no_equilibrium(np.shape(b), a)
    scaled, r = eq
    anorm = float(_lange("1", scaled))
    if not math.isfinite(anorm):
        return _failed(np.shape(b), math.nan)
    lu, piv, info = _getrf(scaled)
    if info != 0:
        return _failed(np.shape(b), math.inf)
    y, _ = _getrs(lu, piv, r * b)
    return y if column_scale is None else y * column_scale, condition_number(
        scaled, lu, piv, anorm)


def lu_inverse(a: np.ndarray, column_scale: np.ndarray | None = None
               ) -> tuple[np.ndarray, float]:
    """The inverse of a small square ``a`` and the condition number (as :func:`lu_solve`).

    For many right-hand sides at once: a triangular solve with several columns
    (BLAS-3) can cost a hundred times more than the arithmetic when the BLAS starts
    threads for it, the inverse and a product do not. With ``diag(r) a diag(s) = B``,
    ``a^-1 = diag(s) B^-1 diag(r)``.
    """
    eq = equilibrate(a, column_scale)
    if eq is None:
        return _no_equilibrium(a.shape, a)
    scaled, r = eq
    anorm = float(_lange("1", scaled))
    if not math.isfinite(anorm):
        return _failed(a.shape, math.nan)
    lu, piv, info = _getrf(scaled)
    if info != 0:
        return _failed(a.shape, math.inf)
    cond = condition_number(scaled, lu, piv, anorm)
    inverse, _ = _getri(lu, piv)
    inverse *= r
    if column_scale is not None:
        inverse *= column_scale[:, None]
    return inverse, cond


def least_norm(a: np.ndarray, r: np.ndarray, damping2: float = 0.0) -> tuple[np.ndarray, float]:
    """``x = a^T (a a^T + damping2 I)^-1 r`` for a wide ``a`` (m <= n); ``(x, cond)``.

    ``cond`` is ``sqrt(cond_1(D (a a^T + damping2 I) D))`` with ``D`` the Jacobi
    scaling (unit diagonal), which a scaling of the rows of ``a`` does not change.
    Gram matrix and Cholesky: the algorithm whose operations
    :mod:`ffct.analysis.opcount` counts, plus the ``m`` square roots and ``m^2``
    products of the scaling.
    """
    gram = a @ a.T
    if damping2:
        gram.flat[:: gram.shape[0] + 1] += damping2
    d = (gram.diagonal() + _TINY) ** -0.5  # a zero row stays zero: Cholesky fails
    gram *= np.multiply.outer(d, d)
    gnorm = float(_lange("1", gram))
    if not math.isfinite(gnorm):  # a zero row (singular), or a non-finite entry
        return _no_equilibrium((a.shape[1],), a)
    chol, info = _potrf(gram)
    if info != 0:
        return _failed((a.shape[1],), math.inf)
    z, _ = _potrs(chol, d * r)
    return a.T @ (d * z), math.sqrt(condition_number(gram, chol, None, gnorm))


def _row_factors(a: np.ndarray) -> np.ndarray:
    """``1 / max_j |a_ij|`` per row (a zero row: a huge factor, and stays zero)."""
    if not a.shape[0]:
        return np.ones(0)
    return 1.0 / (np.abs(a).max(axis=1) + _TINY)


def kkt_solve(weights: np.ndarray, x0: np.ndarray, hard: np.ndarray, hard_rhs: np.ndarray,
              task: np.ndarray, task_rhs: np.ndarray, damping2: float,
              column_scale: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Minimize ``sum w (x - x0)^2 + |task x - t|^2 / damping2`` subject to ``hard x = h``.

    With ``damping2 = 0`` the task rows are exact too. One LU of the KKT matrix::

        [ diag(w)  hard^T  task^T       ] [ x  ]   [ w x0 ]
        [ hard     0       0            ] [ mu ] = [ h    ]
        [ task     0       -damping2 I  ] [ nu ]   [ t    ]

    equilibrated symmetrically as ``S K S``, ``S = diag(s / sqrt(g), sqrt(g) r)``:
    ``s`` the column scale, ``g`` the largest ``w s^2`` (an objective scaled by a
    constant has the same minimizer) and ``r`` the row factors (``1 / max |row|``) of
    the rows times ``diag(s)``; so a scaling of the rows, or of the columns that
    ``column_scale`` absorbs, leaves the factored matrix unchanged.

    Returns ``(x, cond)``, the condition number of the equilibrated KKT matrix. Zero
    weights are allowed where the rows determine x (the body columns under momentum
    rows).
    """
    n, nh, m = x0.shape[0], hard.shape[0], task.shape[0]
    size = n + nh + m
    s = np.ones(n) if column_scale is None else column_scale
    rows = np.vstack([hard, task]) * s if nh else task * s
    r = _row_factors(rows)  # non-finite entries: the KKT matrix is, and _lu_plain says so
    ws = weights * s * s
    g = float(ws.max()) if n else 1.0
    g = g if g > 0.0 else 1.0
    sx, sr = s / math.sqrt(g), r * math.sqrt(g)
    scaled = rows * r[:, None]
    kkt = np.zeros((size, size))
    kkt.flat[: n * size: size + 1] = ws / g
    kkt[n:, :n] = scaled
    kkt[:n, n:] = scaled.T
    if damping2:
        kkt.flat[(n + nh) * (size + 1):: size + 1] = -damping2 * sr[nh:] ** 2
    rhs = np.concatenate([sx * (weights * x0), sr * np.concatenate([hard_rhs, task_rhs])])
    sol, cond = _lu_plain(kkt, rhs)
    return sx * sol[:n], cond


def saddle_solve(g: np.ndarray, p: np.ndarray, f: np.ndarray,
                 h: np.ndarray) -> tuple[np.ndarray, float]:
    """Solve ``[[g, p], [p^T, 0]] [x; y] = [f; h]`` (g symmetric); ``([x; y], cond)``.

    Equilibrated symmetrically, ``S K S`` with ``S = diag(d, e)``: ``d`` the Jacobi
    scaling of ``g`` (``1 / sqrt(g_ii)``), ``e = 1 / max |col|`` of ``diag(d) p``; a
    diagonal change of the units of ``x`` or ``y`` leaves the factored matrix
    unchanged. The condition number is that of ``S K S``.
    """
    n, k = g.shape[0], p.shape[1]
    d = (g.diagonal() + _TINY) ** -0.5
    pd = p * d[:, None]
    e = _row_factors(pd.T)
    kkt = np.zeros((n + k, n + k))
    kkt[:n, :n] = g * np.multiply.outer(d, d)
    kkt[:n, n:] = pd * e
    kkt[n:, :n] = kkt[:n, n:].T
    sol, cond = _lu_plain(kkt, np.concatenate([d * f, e * h]))
    return sol * np.concatenate([d, e]), cond


def _lu_plain(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """LU solve of an already equilibrated matrix; ``(x, cond_1(a))``."""
    anorm = float(_lange("1", a))
    if not math.isfinite(anorm):
        return _failed(np.shape(b), math.nan)
    lu, piv, info = _getrf(a)
    if info != 0:
        return _failed(np.shape(b), math.inf)
    x, _ = _getrs(lu, piv, b)
    return x, condition_number(a, lu, piv, anorm)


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
