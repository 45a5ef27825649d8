"""Instrumented dense solvers: they run on counting scalars and really solve the system.

Gaussian elimination with back substitution (optionally partial pivoting and pivot
reciprocals), Doolittle LU, Gauss-Jordan, explicit inverse then multiply, and
Cholesky. Each has an exact closed-form count in :mod:`~ffct.analysis.opcount.formulas`,
tested equal to the instrument.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ffct.analysis.opcount.counter import (
    STRUCTURAL_ONE,
    STRUCTURAL_ZERO,
    CountingMatrix,
    CountingScalar,
    OpCount,
    OpTally,
)

__all__ = ["CountedSolve", "cholesky_solve", "gauss_jordan_solve", "gaussian_elimination_solve",
           "inverse_multiply_solve", "lu_solve"]


@dataclass(frozen=True)
class CountedSolve:
    """Solution of an instrumented solve and the arithmetic it executed.

    Attributes:
        x: The solution, shape ``(n,)`` or ``(n, k)`` like the right-hand side.
        ops: Multiplications, divisions, additions and subtractions executed.
        sqrt: Square roots executed (Cholesky only).
    """

    x: NDArray[np.float64]
    ops: OpCount
    sqrt: int = 0


def _as_system(a: ArrayLike, b: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], bool]:
    a_arr = np.asarray(a, dtype=float)
    b_arr = np.asarray(b, dtype=float)
    if a_arr.ndim != 2 or a_arr.shape[0] != a_arr.shape[1] or a_arr.shape[0] < 1:
        raise ValueError(f"A must be a non-empty square matrix, got shape {a_arr.shape}")
    vector = b_arr.ndim == 1
    b2 = b_arr.reshape(-1, 1) if vector else b_arr
    if b2.ndim != 2 or b2.shape[0] != a_arr.shape[0] or b2.shape[1] < 1:
        raise ValueError(
            f"b must have shape ({a_arr.shape[0]},) or ({a_arr.shape[0]}, k), got {b_arr.shape}"
        )
    return a_arr, b2, vector


def wrap_matrix(m: NDArray[np.float64], tally: OpTally) -> CountingMatrix:
    return [[CountingScalar(float(v), tally) for v in row] for row in m]


def _unwrap(m: CountingMatrix, vector: bool) -> NDArray[np.float64]:
    x = np.array([[c.value for c in row] for row in m], dtype=float)
    return x[:, 0] if vector else x


def _singular(step: int) -> np.linalg.LinAlgError:
    return np.linalg.LinAlgError(f"matrix is singular to working precision (zero pivot {step})")


def eliminate(a: CountingMatrix, b: CountingMatrix, *, pivoting: bool,
              reciprocal_pivots: bool) -> CountingMatrix:
    """Gaussian elimination with back substitution on counting scalars (in place)."""
    n, k = len(a), len(b[0])
    inv: list[CountingScalar] = []
    for c in range(n):
        if pivoting:  # comparisons and row swaps are not arithmetic: not counted
            p = max(range(c, n), key=lambda r: abs(a[r][c].value))
            a[c], a[p] = a[p], a[c]
            b[c], b[p] = b[p], b[c]
        pivot = a[c][c]
        if pivot.value == 0.0:
            raise _singular(c)
        if reciprocal_pivots:
            inv.append(STRUCTURAL_ONE / pivot)
        for r in range(c + 1, n):
            factor = a[r][c] * inv[c] if reciprocal_pivots else a[r][c] / pivot
            row_r, row_c = a[r], a[c]
            for j in range(c + 1, n):
                row_r[j] = row_r[j] - factor * row_c[j]
            rhs_r, rhs_c = b[r], b[c]
            for j in range(k):
                rhs_r[j] = rhs_r[j] - factor * rhs_c[j]
    x: CountingMatrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
    for r in reversed(range(n)):
        for j in range(k):
            s = b[r][j]
            for c in range(r + 1, n):
                s = s - a[r][c] * x[c][j]
            x[r][j] = s * inv[r] if reciprocal_pivots else s / a[r][r]
    return x


def gaussian_elimination_solve(
    a: ArrayLike, b: ArrayLike, *, pivoting: bool = False, reciprocal_pivots: bool = False
) -> CountedSolve:
    """Solve ``A x = b`` by Gaussian elimination and back substitution, counting operations.

    Forward elimination computes each multiplier as ``a_rc / a_cc`` (one division) and
    updates the trailing row and the right-hand sides with one multiply and one
    subtract per entry; back substitution computes
    ``x_r = (b_r - sum_c a_rc x_c) / a_rr`` by repeated subtraction. The counts equal
    :func:`gaussian_elimination_count`.

    Args:
        a: Dense ``n x n`` matrix.
        b: Right-hand side(s), shape ``(n,)`` or ``(n, k)``.
        pivoting: Partial (row) pivoting; it changes no arithmetic count.
        reciprocal_pivots: Compute ``1 / a_cc`` once per pivot and multiply by it
            instead of dividing (``n`` divisions in all).

    Returns:
        The solution and the executed operation counts.

    Raises:
        ValueError: If the shapes are wrong.
        numpy.linalg.LinAlgError: If a pivot is exactly zero.
    """
    a_arr, b_arr, vector = _as_system(a, b)
    tally = OpTally()
    x = eliminate(
        wrap_matrix(a_arr, tally),
        wrap_matrix(b_arr, tally),
        pivoting=pivoting,
        reciprocal_pivots=reciprocal_pivots,
    )
    return CountedSolve(_unwrap(x, vector), tally.ops)


def lu_solve(a: ArrayLike, b: ArrayLike) -> CountedSolve:
    """Solve ``A x = b`` by Doolittle LU (no pivoting), forward and back substitution.

    Args:
        a: Dense ``n x n`` matrix with nonzero leading principal minors.
        b: Right-hand side(s), shape ``(n,)`` or ``(n, k)``.

    Returns:
        The solution and the executed operation counts (:func:`lu_solve_count`).

    Raises:
        ValueError: If the shapes are wrong.
        numpy.linalg.LinAlgError: If a pivot ``U_ii`` is exactly zero.
    """
    a_arr, b_arr, vector = _as_system(a, b)
    tally = OpTally()
    am, bm = wrap_matrix(a_arr, tally), wrap_matrix(b_arr, tally)
    n, k = len(am), len(bm[0])
    lo: CountingMatrix = [[STRUCTURAL_ZERO] * n for _ in range(n)]
    up: CountingMatrix = [[STRUCTURAL_ZERO] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            s = am[i][j]
            for t in range(i):
                s = s - lo[i][t] * up[t][j]
            up[i][j] = s
        if up[i][i].value == 0.0:
            raise _singular(i)
        for j in range(i + 1, n):
            s = am[j][i]
            for t in range(i):
                s = s - lo[j][t] * up[t][i]
            lo[j][i] = s / up[i][i]
    y: CountingMatrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
    for i in range(n):  # unit lower triangular: no division
        for j in range(k):
            s = bm[i][j]
            for t in range(i):
                s = s - lo[i][t] * y[t][j]
            y[i][j] = s
    x: CountingMatrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
    for i in reversed(range(n)):
        for j in range(k):
            s = y[i][j]
            for t in range(i + 1, n):
                s = s - up[i][t] * x[t][j]
            x[i][j] = s / up[i][i]
    return CountedSolve(_unwrap(x, vector), tally.ops)


def _gauss_jordan(a: CountingMatrix, b: CountingMatrix) -> CountingMatrix:
    n, k = len(a), len(b[0])
    for c in range(n):
        pivot = a[c][c]
        if pivot.value == 0.0:
            raise _singular(c)
        for r in range(n):
            if r == c:
                continue
            factor = a[r][c] / pivot
            row_r, row_c = a[r], a[c]
            for j in range(c + 1, n):
                row_r[j] = row_r[j] - factor * row_c[j]
            rhs_r, rhs_c = b[r], b[c]
            for j in range(k):
                rhs_r[j] = rhs_r[j] - factor * rhs_c[j]
    return [[b[r][j] / a[r][r] for j in range(k)] for r in range(n)]


def gauss_jordan_solve(a: ArrayLike, b: ArrayLike) -> CountedSolve:
    """Solve ``A x = b`` by Gauss-Jordan elimination (no pivoting), counting operations.

    Args:
        a: Dense ``n x n`` matrix with nonzero leading principal minors.
        b: Right-hand side(s), shape ``(n,)`` or ``(n, k)``.

    Returns:
        The solution and the executed counts (:func:`gauss_jordan_count`).

    Raises:
        ValueError: If the shapes are wrong.
        numpy.linalg.LinAlgError: If a pivot is exactly zero.
    """
    a_arr, b_arr, vector = _as_system(a, b)
    tally = OpTally()
    x = _gauss_jordan(wrap_matrix(a_arr, tally), wrap_matrix(b_arr, tally))
    return CountedSolve(_unwrap(x, vector), tally.ops)


def inverse_multiply_solve(a: ArrayLike, b: ArrayLike) -> CountedSolve:
    """Solve ``A x = b`` as ``x = inv(A) b``: Gauss-Jordan on ``[A | I]``, then multiply.

    The identity is made of structural zeros and ones, so the inversion costs the
    classical ``n^3`` multiplications and divisions (:func:`inverse_multiply_count`).

    Args:
        a: Dense ``n x n`` matrix with nonzero leading principal minors.
        b: Right-hand side, shape ``(n,)``.

    Returns:
        The solution and the executed counts.

    Raises:
        ValueError: If the shapes are wrong.
        numpy.linalg.LinAlgError: If a pivot is exactly zero.
    """
    a_arr, b_arr, vector = _as_system(a, b)
    if not vector:
        raise ValueError("inverse_multiply_solve takes a single right-hand side of shape (n,)")
    n = a_arr.shape[0]
    tally = OpTally()
    eye: CountingMatrix = [
        [STRUCTURAL_ONE if i == j else STRUCTURAL_ZERO for j in range(n)] for i in range(n)
    ]
    inv = _gauss_jordan(wrap_matrix(a_arr, tally), eye)
    bm = wrap_matrix(b_arr, tally)
    x = [[dot_product(inv[i], [bm[j][0] for j in range(n)])] for i in range(n)]
    return CountedSolve(_unwrap(x, vector), tally.ops)


def cholesky_solve(a: ArrayLike, b: ArrayLike) -> CountedSolve:
    """Solve a symmetric positive-definite ``A x = b`` by Cholesky ``A = L L^T``.

    Only the lower triangle of ``a`` is read.

    Args:
        a: Symmetric positive-definite ``n x n`` matrix.
        b: Right-hand side(s), shape ``(n,)`` or ``(n, k)``.

    Returns:
        The solution, the executed counts (:func:`cholesky_solve_count`) and the
        ``n`` square roots.

    Raises:
        ValueError: If the shapes are wrong.
        numpy.linalg.LinAlgError: If ``a`` is not positive definite.
    """
    a_arr, b_arr, vector = _as_system(a, b)
    tally = OpTally()
    am, bm = wrap_matrix(a_arr, tally), wrap_matrix(b_arr, tally)
    n, k = len(am), len(bm[0])
    lo: CountingMatrix = [[STRUCTURAL_ZERO] * n for _ in range(n)]
    for j in range(n):
        s = am[j][j]
        for t in range(j):
            s = s - lo[j][t] * lo[j][t]
        if s.value <= 0.0:
            raise np.linalg.LinAlgError(f"matrix is not positive definite (pivot {j})")
        lo[j][j] = s.sqrt()
        for i in range(j + 1, n):
            s = am[i][j]
            for t in range(j):
                s = s - lo[i][t] * lo[j][t]
            lo[i][j] = s / lo[j][j]
    y: CountingMatrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
    for i in range(n):
        for c in range(k):
            s = bm[i][c]
            for t in range(i):
                s = s - lo[i][t] * y[t][c]
            y[i][c] = s / lo[i][i]
    x: CountingMatrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
    for i in reversed(range(n)):
        for c in range(k):
            s = y[i][c]
            for t in range(i + 1, n):
                s = s - lo[t][i] * x[t][c]
            x[i][c] = s / lo[i][i]
    return CountedSolve(_unwrap(x, vector), tally.ops, sqrt=tally.sqrt)


def dot_product(u: Sequence[CountingScalar], v: Sequence[CountingScalar]) -> CountingScalar:
    """``sum u_i v_i`` as one product then one add per further term."""
    s = u[0] * v[0]
    for ui, vi in zip(u[1:], v[1:], strict=True):
        s = s + ui * vi
    return s
