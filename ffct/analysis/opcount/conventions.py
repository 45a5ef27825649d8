"""Counting conventions, and our counts beside the paper's ("Computational Savings").

The convention that reproduces the paper's 322, 1794 and 644 is twice the
multiplications plus divisions of Gaussian elimination with back substitution,
``2 (n^3/3 + n^2 - n/3)``; it gives 6120, not 6132, for n = 20, and no convention
tabulated by :func:`convention_table` gives 6132 at any n (see
:func:`conventions_matching`). The paper's numbers are those of
:mod:`ffct.analysis.paper`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

from ffct.analysis.opcount.counter import OpCount, paper_convention
from ffct.analysis.opcount.formulas import (
    check_size,
    cholesky_solve_count,
    gauss_jordan_count,
    gaussian_elimination_count,
    inverse_multiply_count,
    lu_solve_count,
)
from ffct.analysis.opcount.solvers import gaussian_elimination_solve
from ffct.analysis.opcount.structured import block_diagonal_solve, structured_full_order_solve
from ffct.analysis.paper import (
    PAPER_OPS_FULL_ONE_ARM,
    PAPER_OPS_FULL_TWO_ARMS,
    PAPER_OPS_SIMPLIFIED_ONE_ARM,
    PAPER_OPS_SIMPLIFIED_TWO_ARMS,
)

__all__ = ["ConventionRow", "OpCountRow", "convention_table", "conventions_matching",
           "format_paper_comparison", "paper_comparison"]


@dataclass(frozen=True)
class ConventionRow:
    """One counting convention evaluated at one matrix size.

    Attributes:
        convention: Short name of the convention.
        formula: The polynomial in ``n``.
        n: Matrix size.
        value: The polynomial at ``n`` (non-integral for the leading-term rows).
        counted: The same quantity from the exact operation count (whose closed form
            the tests check against the instrumented solver), ``None`` for the
            leading-term rows.
    """

    convention: str
    formula: str
    n: int
    value: Fraction
    counted: int | None


_Poly: TypeAlias = "tuple[Fraction, Fraction, Fraction]"


def _poly(a3: str, a2: str, a1: str) -> _Poly:
    return (Fraction(a3), Fraction(a2), Fraction(a1))


def _poly_text(c: _Poly) -> str:
    terms = []
    for coef, power in zip(c, ("n^3", "n^2", "n"), strict=True):
        if coef == 0:
            continue
        sign = "-" if coef < 0 else "+"
        mag = abs(coef)
        num = "" if mag.numerator == 1 else str(mag.numerator)
        den = "" if mag.denominator == 1 else f"/{mag.denominator}"
        terms.append(f"{sign} {num}{power}{den}")
    text = " ".join(terms)
    return text[2:] if text.startswith("+ ") else text


def _ge_recip(n: int) -> OpCount:
    return gaussian_elimination_count(n, reciprocal_pivots=True)


def _conventions() -> list[tuple[str, _Poly, Callable[[int], int] | None]]:
    ge, gj, inv, ch = (
        gaussian_elimination_count,
        gauss_jordan_count,
        inverse_multiply_count,
        cholesky_solve_count,
    )
    return [
        ("GE+BS mul+div", _poly("1/3", "1", "-1/3"), lambda n: ge(n).mul_div),
        ("GE+BS add+sub", _poly("1/3", "1/2", "-5/6"), lambda n: ge(n).add_sub),
        (
            "GE+BS all ops (= LAPACK getrf+getrs flops)",
            _poly("2/3", "3/2", "-7/6"),
            lambda n: ge(n).total,
        ),
        ("paper: 2 x GE+BS mul+div", _poly("2/3", "2", "-2/3"), lambda n: paper_convention(ge(n))),
        (
            "GE+BS reciprocal pivots, mul+div",
            _poly("1/3", "1", "2/3"),
            lambda n: _ge_recip(n).mul_div,
        ),
        (
            "GE+BS reciprocal pivots, all ops",
            _poly("2/3", "3/2", "-1/6"),
            lambda n: _ge_recip(n).total,
        ),
        (
            "2 x GE+BS reciprocal pivots, mul+div",
            _poly("2/3", "2", "4/3"),
            lambda n: paper_convention(_ge_recip(n)),
        ),
        (
            "LU+fwd+back mul+div (= GE+BS)",
            _poly("1/3", "1", "-1/3"),
            lambda n: lu_solve_count(n).mul_div,
        ),
        ("Gauss-Jordan mul+div", _poly("1/2", "1", "-1/2"), lambda n: gj(n).mul_div),
        ("Gauss-Jordan all ops", _poly("1", "1", "-1"), lambda n: gj(n).total),
        ("2 x Gauss-Jordan mul+div", _poly("1", "2", "-1"), lambda n: paper_convention(gj(n))),
        ("inverse then multiply, mul+div", _poly("1", "1", "0"), lambda n: inv(n).mul_div),
        ("inverse then multiply, all ops", _poly("2", "0", "0"), lambda n: inv(n).total),
        (
            "2 x inverse then multiply, mul+div",
            _poly("2", "2", "0"),
            lambda n: paper_convention(inv(n)),
        ),
        ("Cholesky mul+div", _poly("1/6", "3/2", "1/3"), lambda n: ch(n).mul_div),
        ("Cholesky all ops + sqrt", _poly("1/3", "5/2", "1/6"), lambda n: ch(n).total + n),
        ("2 x Cholesky mul+div", _poly("1/3", "3", "2/3"), lambda n: paper_convention(ch(n))),
        ("leading term n^3/3", _poly("1/3", "0", "0"), None),
        ("leading term 2n^3/3", _poly("2/3", "0", "0"), None),
        ("leading term n^3", _poly("1", "0", "0"), None),
    ]


def _eval_poly(c: _Poly, n: int) -> Fraction:
    return c[0] * n**3 + c[1] * n**2 + c[2] * n


def convention_table(ns: Sequence[int] = (2, 3, 5, 7, 13, 14, 20)) -> list[ConventionRow]:
    """Evaluate every standard counting convention at each size in ``ns``.

    Every row with an exact count comes from a closed form that the tests check
    against an instrumented solver.

    Args:
        ns: Matrix sizes, each >= 1.

    Returns:
        One row per (convention, n), conventions in a fixed order, then by ``n``.

    Raises:
        ValueError: If a size is not a positive integer.
    """
    for n in ns:
        check_size("n", n)
    return [
        ConventionRow(name, _poly_text(poly), n, _eval_poly(poly, n), None if fn is None else fn(n))
        for name, poly, fn in _conventions()
        for n in ns
    ]


def conventions_matching(value: int, n_max: int = 60) -> list[ConventionRow]:
    """Every (convention, n <= n_max) of :func:`convention_table` that equals ``value``.

    Used to ask whether the paper's 6132 is any standard count at any size: it is not
    (the result is empty), whereas 322 and 1794 are found at n = 7 and 13. There is
    also a reason it cannot be: every dense-solve count is a cubic ``p(n)`` with no
    constant term and coefficients in sixths, so ``6 p(20)`` is a multiple of 20,
    but ``6 * 6132 = 36792`` is not.

    Args:
        value: The operation count to look for.
        n_max: Largest matrix size to try, >= 1.

    Returns:
        The matching rows (possibly empty).

    Raises:
        ValueError: If ``n_max`` is not a positive integer.
    """
    check_size("n_max", n_max)
    return [row for row in convention_table(range(1, n_max + 1)) if row.value == value]


@dataclass(frozen=True)
class OpCountRow:
    """One case of the paper's "Computational Savings" comparison.

    Attributes:
        case: Short name of the case.
        n: Number of unknowns of the system.
        solves: The solve(s) counted.
        paper_convention: Our count in the paper's convention, ``2 (mul + div)``.
        ops: Our exact split into multiplications, divisions, additions, subtractions.
        paper: The paper's number, or ``None`` if the paper gives none.
        matches: Whether ``paper_convention == paper`` (``None`` without a paper value).
        note: Remarks (e.g. why a number is not reproduced).
    """

    case: str
    n: int
    solves: str
    paper_convention: int
    ops: OpCount
    paper: int | None
    matches: bool | None
    note: str = ""


def _random_system(rng: np.random.Generator, rows: int, cols: int) -> NDArray[np.float64]:
    """Random matrix, diagonally dominant on its leading square block (no zero pivots)."""
    a = rng.standard_normal((rows, cols))
    k = min(rows, cols)
    a[:k, :k] += (cols + 1) * np.eye(k)
    return a


def _measured_dense(rng: np.random.Generator, n: int) -> OpCount:
    return gaussian_elimination_solve(_random_system(rng, n, n), rng.standard_normal(n)).ops


def _measured_blocks(rng: np.random.Generator, sizes: Sequence[int]) -> OpCount:
    blocks = [(_random_system(rng, n, n), rng.standard_normal(n)) for n in sizes]
    return block_diagonal_solve(blocks).ops


def _measured_structured(rng: np.random.Generator, nb: int, na: int, m: int) -> OpCount:
    a = _random_system(rng, nb + m, nb + na)
    return structured_full_order_solve(a, rng.standard_normal(nb + m), nb).ops


def paper_comparison(seed: int = 0) -> list[OpCountRow]:
    """Our measured counts beside the paper's numbers ("Computational Savings").

    Every count is measured by running an instrumented solver on a random,
    well-conditioned system (counts do not depend on the values); the tests check each
    against its closed form. The paper's convention is :func:`paper_convention`.

    Args:
        seed: Seed of the random systems.

    Returns:
        Rows for the 3D one- and two-arm robots and the planar laboratory robot,
        dense full-order and per-arm simplified solves as the paper counts them,
        then the structured full-order solve ffct uses.
    """
    rng = np.random.default_rng(seed)
    note_20 = (
        f"paper prints {PAPER_OPS_FULL_TWO_ARMS}; 2(n^3/3+n^2-n/3) gives 6120 at n=20, and no "
        f"standard convention gives {PAPER_OPS_FULL_TWO_ARMS} at any n (likely an arithmetic "
        "slip or typo)"
    )
    dense = [
        ("3D, one 7-DoF arm, full order", 13, PAPER_OPS_FULL_ONE_ARM, ""),
        ("3D, two 7-DoF arms, full order", 20, PAPER_OPS_FULL_TWO_ARMS, note_20),
        ("planar, one 2-link arm, full order", 5, None, ""),
        ("planar, two 2-link arms, full order", 7, None, ""),
    ]
    blocks = [
        ("3D, one 7-DoF arm, simplified", (7,), PAPER_OPS_SIMPLIFIED_ONE_ARM),
        ("3D, two 7-DoF arms, simplified, decoupled", (7, 7), PAPER_OPS_SIMPLIFIED_TWO_ARMS),
        ("3D, two 7-DoF arms, simplified, not decoupled", (14,), None),
        ("planar, one 2-link arm, simplified", (2,), None),
        ("planar, two 2-link arms, simplified, decoupled", (2, 2), None),
    ]
    structured = [
        ("3D, one 7-DoF arm, full order, ffct Schur", 6, 7, PAPER_OPS_FULL_ONE_ARM),
        ("3D, two 7-DoF arms, full order, ffct Schur", 6, 14, PAPER_OPS_FULL_TWO_ARMS),
        ("planar, one 2-link arm, full order, ffct Schur", 3, 2, None),
        ("planar, two 2-link arms, full order, ffct Schur", 3, 4, None),
    ]
    rows: list[OpCountRow] = []

    def add(case: str, n: int, solves: str, ops: OpCount, paper: int | None, note: str) -> None:
        ours = paper_convention(ops)
        matches = None if paper is None else ours == paper
        rows.append(OpCountRow(case, n, solves, ours, ops, paper, matches, note))

    for case, n, paper, note in dense:
        add(case, n, f"dense {n}x{n} GE+BS", _measured_dense(rng, n), paper, note)
    for case, sizes, paper in blocks:
        solves = " + ".join(f"{s}x{s}" for s in sizes) + " GE+BS"
        add(case, sum(sizes), solves, _measured_blocks(rng, sizes), paper, "")
    for case, nb, na, paper in structured:
        solves = f"GE of {nb}x{nb} body block on {na + 1} rhs + Schur + {na}x{na} GE+BS"
        note = (
            "paper's value is for the dense solve; block elimination through the body "
            "block is GE reordered: the same mul and div, the same add+sub"
        )
        add(case, nb + na, solves, _measured_structured(rng, nb, na, na), paper, note)
    return rows


def format_paper_comparison(rows: Sequence[OpCountRow] | None = None) -> str:
    """Render :func:`paper_comparison` rows as a fixed-width text table.

    Args:
        rows: Rows to render; ``None`` computes :func:`paper_comparison`.

    Returns:
        The table, one line per row after a header.
    """
    rows = paper_comparison() if rows is None else rows
    head = (
        f"{'case':<48} {'n':>3} {'ours':>6} {'paper':>6} {'match':>5} "
        f"{'mul':>5} {'div':>4} {'add':>4} {'sub':>5}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        paper = "-" if r.paper is None else str(r.paper)
        match = "-" if r.matches is None else ("yes" if r.matches else "NO")
        lines.append(
            f"{r.case:<48} {r.n:>3} {r.paper_convention:>6} {paper:>6} {match:>5} "
            f"{r.ops.mul:>5} {r.ops.div:>4} {r.ops.add:>4} {r.ops.sub:>5}"
        )
    return "\n".join(lines)
