"""The solves the ffct controllers use, instrumented and in closed form.

The structured full-order solve (Schur complement through the invertible body block
of the momentum rows), the block-diagonal simplified solve and the least-norm solve
of a redundant arm block, composed from the instrumented kernels of
:mod:`~ffct.analysis.opcount.solvers`.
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
from ffct.analysis.opcount.formulas import check_size, gaussian_elimination_count, triangular_number
from ffct.analysis.opcount.solvers import (
    CountedSolve,
    dot_product,
    eliminate,
    gaussian_elimination_solve,
    wrap_matrix,
)

__all__ = ["StructuredSolve", "block_diagonal_count", "block_diagonal_solve", "least_norm_count",
           "least_norm_solve", "structured_full_order_count", "structured_full_order_solve"]


@dataclass(frozen=True)
class StructuredSolve:
    """Result of :func:`structured_full_order_solve`.

    Attributes:
        x: All accelerations, body first then arm, shape ``(n_body + n_arm,)``.
        ops: The executed operation counts.
    """

    x: NDArray[np.float64]
    ops: OpCount


def structured_full_order_solve(a: ArrayLike, b: ArrayLike, n_body: int) -> StructuredSolve:
    """Solve the full-order system of Eq. (8) through its invertible body block.

    The system, with the ``n_body`` momentum rows first and the body columns first::

        [H_b  H_bm] [ud_b]   [h]
        [J_b  J_m ] [ud_m] = [e]

    is solved by the Schur complement (block elimination of the body columns):

    1. Gaussian elimination of ``H_b`` (``n_body x n_body``) applied to the
       ``n_arm + 1`` right-hand sides ``[H_bm | h]``, giving ``X = H_b^-1 [H_bm | h]``;
    2. ``J* = J_m - J_b X_m`` and ``e* = e - J_b X_h`` (dot products);
    3. the reduced ``m x n_arm`` system ``J* ud_m = e*``: Gaussian elimination when
       square, otherwise the least-norm solution ``J*^T (J* J*^T)^-1 e*`` (Gram
       matrix formed on one triangle, solved by Gaussian elimination);
    4. ``ud_b = X_h - X_m ud_m``.

    Counts equal :func:`structured_full_order_count`.

    Args:
        a: ``(n_body + m) x (n_body + n_arm)`` matrix, ``1 <= m <= n_arm``.
        b: Right-hand side, shape ``(n_body + m,)``.
        n_body: Number of body accelerations (6 in 3D, 3 planar), >= 1.

    Returns:
        All accelerations and the executed counts.

    Raises:
        ValueError: If the shapes or ``n_body`` are inconsistent.
        numpy.linalg.LinAlgError: If a pivot is exactly zero.
    """
    check_size("n_body", n_body)
    a_arr = np.asarray(a, dtype=float)
    b_arr = np.asarray(b, dtype=float)
    if a_arr.ndim != 2 or b_arr.shape != (a_arr.shape[0],):
        raise ValueError(
            f"need a 2D matrix and a matching vector, got shapes {a_arr.shape}, {b_arr.shape}"
        )
    m, n_arm = a_arr.shape[0] - n_body, a_arr.shape[1] - n_body
    if n_arm < 1 or not 1 <= m <= n_arm:
        raise ValueError(
            f"need 1 <= task rows <= arm columns; got {m} task rows and {n_arm} arm columns "
            f"for a {a_arr.shape} matrix with n_body={n_body}"
        )
    tally = OpTally()
    am, bm = wrap_matrix(a_arr, tally), wrap_matrix(b_arr.reshape(-1, 1), tally)
    nb = n_body
    h_b = [row[:nb] for row in am[:nb]]
    rhs = [row[nb:] + bm[i] for i, row in enumerate(am[:nb])]  # [H_bm | h]
    x_body = eliminate(h_b, rhs, pivoting=False, reciprocal_pivots=False)  # nb x (n_arm + 1)
    reduced = [
        [
            am[nb + i][nb + j] - dot_product(am[nb + i][:nb], [x_body[t][j] for t in range(nb)])
            for j in range(n_arm)
        ]
        for i in range(m)
    ]
    e_star = [
        [bm[nb + i][0] - dot_product(am[nb + i][:nb], [x_body[t][n_arm] for t in range(nb)])]
        for i in range(m)
    ]
    if m == n_arm:
        ud_m = [row[0] for row in eliminate(reduced, e_star, pivoting=False,
                                            reciprocal_pivots=False)]
    else:
        gram: CountingMatrix = [[STRUCTURAL_ZERO] * m for _ in range(m)]
        for i in range(m):
            for j in range(i, m):
                gram[i][j] = dot_product(reduced[i], reduced[j])
                gram[j][i] = gram[i][j]
        y = [row[0] for row in eliminate(gram, e_star, pivoting=False, reciprocal_pivots=False)]
        ud_m = [dot_product([reduced[i][j] for i in range(m)], y) for j in range(n_arm)]
    ud_b = [x_body[t][n_arm] - dot_product(x_body[t][:n_arm], ud_m) for t in range(nb)]
    x = np.array([c.value for c in ud_b + ud_m], dtype=float)
    return StructuredSolve(x, tally.ops)


def _dots(count: int, length: int) -> OpCount:
    """``count`` dot products of ``length`` terms each."""
    return OpCount(mul=count * length, add=count * (length - 1))


def structured_full_order_count(n_body: int, n_arm: int, n_task: int) -> OpCount:
    """Exact counts of :func:`structured_full_order_solve`.

    With ``nb = n_body``, ``na = n_arm``, ``m = n_task``::

        GE(nb, na + 1 rhs)                          factor H_b, X = H_b^-1 [H_bm | h]
        + m (na + 1) x (dot of nb, one subtract)   J*, e*
        + GE(na) if m == na, else
          Gram m (m + 1) / 2 dots of na + GE(m) + na dots of m
        + nb x (dot of na, one subtract)           ud_b = X_h - X_m ud_m

    Args:
        n_body: Body accelerations (6 in 3D, 3 planar), >= 1.
        n_arm: Arm accelerations, >= 1.
        n_task: Task rows, ``1 <= n_task <= n_arm``.

    Returns:
        The exact count.

    Raises:
        ValueError: If a size is not a positive integer or ``n_task > n_arm``.
    """
    check_size("n_body", n_body)
    check_size("n_arm", n_arm)
    check_size("n_task", n_task)
    if n_task > n_arm:
        raise ValueError(f"n_task ({n_task}) must not exceed n_arm ({n_arm})")
    nb, na, m = n_body, n_arm, n_task
    ops = gaussian_elimination_count(nb, na + 1)
    ops = ops + _dots(m * (na + 1), nb) + OpCount(sub=m * (na + 1))
    if m == na:
        ops = ops + gaussian_elimination_count(na)
    else:
        ops = ops + _dots(m * (m + 1) // 2, na) + gaussian_elimination_count(m) + _dots(na, m)
    return ops + _dots(nb, na) + OpCount(sub=nb)


def block_diagonal_solve(blocks: Sequence[tuple[ArrayLike, ArrayLike]]) -> CountedSolve:
    """Solve decoupled per-arm systems, the simplified controller's Eq. (12) per arm.

    Args:
        blocks: One ``(A_i, b_i)`` pair per arm, each solved by
            :func:`gaussian_elimination_solve`.

    Returns:
        The concatenated solution and the summed counts
        (:func:`block_diagonal_count`).

    Raises:
        ValueError: If ``blocks`` is empty or a block is malformed.
    """
    if len(blocks) == 0:
        raise ValueError("block_diagonal_solve needs at least one block")
    solves = [gaussian_elimination_solve(a, b) for a, b in blocks]
    return CountedSolve(
        np.concatenate([s.x for s in solves]), sum((s.ops for s in solves), OpCount())
    )


def block_diagonal_count(sizes: Sequence[int]) -> OpCount:
    """Exact counts of :func:`block_diagonal_solve`: the sum of per-block eliminations.

    Args:
        sizes: Size of each square block, each >= 1.

    Returns:
        ``sum(gaussian_elimination_count(n) for n in sizes)``.

    Raises:
        ValueError: If ``sizes`` is empty or holds a non-positive size.
    """
    if len(sizes) == 0:
        raise ValueError("block_diagonal_count needs at least one block size")
    return sum((gaussian_elimination_count(n) for n in sizes), OpCount())


def least_norm_solve(a: ArrayLike, b: ArrayLike) -> CountedSolve:
    """Least-norm solution ``x = A^T (A A^T)^-1 b`` of a wide system, as ffct's kernel does it.

    The operations of :func:`ffct.solve.dense.least_norm` (the simplified
    controller's arm blocks with fewer task rows than joints): the Gram matrix on one
    triangle (``m (m + 1) / 2`` dot products of ``n`` terms), Cholesky with one
    reciprocal square root per column (the factor keeps reciprocal diagonals, so
    the triangular solves multiply), forward and back substitution, then
    ``x = A^T y``. The kernel's condition number is not counted.

    Args:
        a: ``m x n`` matrix with ``1 <= m <= n`` and full row rank.
        b: Right-hand side, shape ``(m,)``.

    Returns:
        The solution, the executed counts (:func:`least_norm_count`) and ``m``
        square roots.

    Raises:
        ValueError: If the shapes are wrong.
        numpy.linalg.LinAlgError: If ``A A^T`` is not positive definite.
    """
    a_arr = np.asarray(a, dtype=float)
    b_arr = np.asarray(b, dtype=float)
    if a_arr.ndim != 2 or not 1 <= a_arr.shape[0] <= a_arr.shape[1] or b_arr.shape != (
            a_arr.shape[0],):
        raise ValueError(f"need a wide m x n matrix (m <= n) and b of shape (m,), got "
                         f"{a_arr.shape} and {b_arr.shape}")
    m, n = a_arr.shape
    tally = OpTally()
    am = wrap_matrix(a_arr, tally)
    y = [tally.variable(float(v)) for v in b_arr]
    g: CountingMatrix = [[STRUCTURAL_ZERO] * m for _ in range(m)]
    for i in range(m):
        for j in range(i + 1):
            g[i][j] = dot_product(am[i], am[j])
    inv: list[CountingScalar] = []
    for j in range(m):  # Cholesky, lower triangle, reciprocal diagonal
        d = g[j][j]
        for k in range(j):
            d = d - g[j][k] * g[j][k]
        if d.value <= 0.0:
            raise np.linalg.LinAlgError(f"A A^T is not positive definite (pivot {j})")
        inv.append(STRUCTURAL_ONE / d.sqrt())
        for i in range(j + 1, m):
            t = g[i][j]
            for k in range(j):
                t = t - g[i][k] * g[j][k]
            g[i][j] = t * inv[j]
    for i in range(m):  # L z = b
        t = y[i]
        for k in range(i):
            t = t - g[i][k] * y[k]
        y[i] = t * inv[i]
    for i in reversed(range(m)):  # L^T w = z
        t = y[i]
        for k in range(i + 1, m):
            t = t - g[k][i] * y[k]
        y[i] = t * inv[i]
    x = [dot_product([am[i][k] for i in range(m)], y) for k in range(n)]
    return CountedSolve(np.array([c.value for c in x]), tally.ops, sqrt=tally.sqrt)


def least_norm_count(m: int, n: int) -> OpCount:
    """Exact counts of :func:`least_norm_solve` (plus ``m`` square roots).

    Gram ``m (m + 1) / 2`` dots of ``n``; Cholesky ``(m^3 - m) / 6`` multiplies and
    subtracts, ``m (m - 1) / 2`` multiplies by a reciprocal and ``m`` divisions;
    two substitutions ``m (m - 1)`` multiplies and subtracts and ``2 m`` multiplies;
    ``A^T y`` ``n`` dots of ``m``.

    Args:
        m: Rows, >= 1.
        n: Columns, >= m.

    Returns:
        The exact count.

    Raises:
        ValueError: If ``m`` or ``n`` is not a positive integer, or ``m > n``.
    """
    check_size("m", m)
    check_size("n", n)
    if m > n:
        raise ValueError(f"m ({m}) must not exceed n ({n})")
    chol = (m**3 - m) // 6
    return (_dots(m * (m + 1) // 2, n) + _dots(n, m)
            + OpCount(mul=chol + triangular_number(m) + m * (m - 1) + 2 * m, div=m,
                      sub=chol + m * (m - 1)))
