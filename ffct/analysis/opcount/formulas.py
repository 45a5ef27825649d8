"""Closed-form operation counts of the dense solvers, exact for every size."""

from __future__ import annotations

from ffct.analysis.opcount.counter import OpCount

__all__ = ["cholesky_solve_count", "gauss_jordan_count", "gaussian_elimination_count",
           "inverse_multiply_count", "lu_solve_count", "paper_solve_count"]


def check_size(name: str, value: int, minimum: int = 1) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")


def triangular_number(n: int) -> int:
    """``0 + 1 + ... + (n - 1) = n (n - 1) / 2``."""
    return n * (n - 1) // 2


def _sq(n: int) -> int:
    """``0^2 + 1^2 + ... + (n - 1)^2 = (n - 1) n (2n - 1) / 6``."""
    return (n - 1) * n * (2 * n - 1) // 6


def gaussian_elimination_count(
    n: int, n_rhs: int = 1, *, reciprocal_pivots: bool = False
) -> OpCount:
    """Exact counts of :func:`gaussian_elimination_solve` (forward elimination + back sub).

    Without reciprocals, for ``k = n_rhs``::

        div = n (n - 1) / 2 + k n
        mul = sub = (n - 1) n (2n - 1) / 6 + k n (n - 1)
        add = 0

    so for one right-hand side ``mul + div = n^3/3 + n^2 - n/3``, the classical
    count, and ``2 (mul + div)`` is the paper's convention. With reciprocals,
    ``div = n`` and ``mul`` grows by ``n (n - 1) / 2 + k n``.

    Args:
        n: Matrix size, >= 1.
        n_rhs: Number of right-hand sides, >= 1.
        reciprocal_pivots: Count the reciprocal-pivot variant.

    Returns:
        The exact count.

    Raises:
        ValueError: If ``n`` or ``n_rhs`` is not a positive integer.
    """
    check_size("n", n)
    check_size("n_rhs", n_rhs)
    update = _sq(n) + n_rhs * n * (n - 1)
    if reciprocal_pivots:
        return OpCount(mul=update + triangular_number(n) + n_rhs * n, div=n, add=0, sub=update)
    return OpCount(mul=update, div=triangular_number(n) + n_rhs * n, add=0, sub=update)


def lu_solve_count(n: int, n_rhs: int = 1) -> OpCount:
    """Exact counts of :func:`lu_solve`; the same operations as Gaussian elimination.

    Args:
        n: Matrix size, >= 1.
        n_rhs: Number of right-hand sides, >= 1.

    Returns:
        The exact count, equal to ``gaussian_elimination_count(n, n_rhs)``.

    Raises:
        ValueError: If ``n`` or ``n_rhs`` is not a positive integer.
    """
    return gaussian_elimination_count(n, n_rhs)


def gauss_jordan_count(n: int, n_rhs: int = 1) -> OpCount:
    """Exact counts of :func:`gauss_jordan_solve`.

    ``div = n (n - 1) + k n``, ``mul = sub = (n - 1) n (n - 1) / 2 + k n (n - 1)``;
    for one right-hand side ``mul + div = n^3/2 + n^2 - n/2``.

    Args:
        n: Matrix size, >= 1.
        n_rhs: Number of right-hand sides, >= 1.

    Returns:
        The exact count.

    Raises:
        ValueError: If ``n`` or ``n_rhs`` is not a positive integer.
    """
    check_size("n", n)
    check_size("n_rhs", n_rhs)
    update = (n - 1) * triangular_number(n) + n_rhs * n * (n - 1)
    return OpCount(mul=update, div=n * (n - 1) + n_rhs * n, add=0, sub=update)


def inverse_multiply_count(n: int) -> OpCount:
    """Exact counts of :func:`inverse_multiply_solve` (invert, then ``inv(A) b``).

    Inversion: ``mul = sub = n (n - 1)^2``, ``div = 2n^2 - n`` (``n^3`` multiplicative
    operations); the product adds ``n^2`` multiplications and ``n (n - 1)`` additions.

    Args:
        n: Matrix size, >= 1.

    Returns:
        The exact count.

    Raises:
        ValueError: If ``n`` is not a positive integer.
    """
    check_size("n", n)
    return OpCount(
        mul=n * (n - 1) ** 2 + n * n, div=2 * n * n - n, add=n * (n - 1), sub=n * (n - 1) ** 2
    )


def cholesky_solve_count(n: int, n_rhs: int = 1) -> OpCount:
    """Exact arithmetic counts of :func:`cholesky_solve` (plus ``n`` square roots).

    Factor: ``mul = sub = (n^3 - n) / 6``, ``div = n (n - 1) / 2``; each right-hand
    side adds ``n (n - 1)`` multiplications and subtractions and ``2n`` divisions.

    Args:
        n: Matrix size, >= 1.
        n_rhs: Number of right-hand sides, >= 1.

    Returns:
        The exact count of multiplications, divisions, additions and subtractions.

    Raises:
        ValueError: If ``n`` or ``n_rhs`` is not a positive integer.
    """
    check_size("n", n)
    check_size("n_rhs", n_rhs)
    update = (n**3 - n) // 6 + n_rhs * n * (n - 1)
    return OpCount(mul=update, div=triangular_number(n) + 2 * n * n_rhs, add=0, sub=update)


def paper_solve_count(n: int) -> int:
    """The paper's count for solving a dense ``n x n`` system: ``2 (n^3/3 + n^2 - n/3)``.

    Equal to ``paper_convention(gaussian_elimination_count(n))``; gives 322 (n = 7)
    and 1794 (n = 13) as in the paper, and 6120 (n = 20) where the paper prints 6132.

    Args:
        n: Matrix size, >= 1.

    Returns:
        ``(2 n^3 + 6 n^2 - 2 n) / 3``, an integer.

    Raises:
        ValueError: If ``n`` is not a positive integer.
    """
    check_size("n", n)
    return (2 * n**3 + 6 * n**2 - 2 * n) // 3
