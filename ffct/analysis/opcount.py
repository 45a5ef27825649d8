"""Exact arithmetic-operation counts for the paper's "Computational Savings" section.

The paper (section "Computational Savings") claims that solving the full-order
augmented Jacobian equation, Eq. (8), costs 1794 operations for a 3D robot with one
7-DoF arm (n = 6 + 7 = 13) and 6132 for two arms (n = 20), against 322 and 644 for
the simplified equation, Eq. (12), solved per arm (n = 7). It also claims that the
robot-body angular-velocity terms add 47 operations to a planar recursive forward
kinematics and inverse dynamics that costs 265 in total.

This module counts instead of quoting:

- :class:`CountingScalar` is a float wrapper that tallies every ``+``, ``-``, ``*``,
  ``/`` (and ``sin``, ``cos``, ``sqrt``) it executes into an :class:`OpTally`.
  Compile-time constants fold for free, and a structural zero or one (a value known
  exactly when the algorithm is derived) makes an operation free, which is how a
  hand-derived algorithm drops terms that multiply a known zero. Negation is free (it
  folds into the neighbouring add or subtract); comparisons and row swaps are free.
- Instrumented dense solvers run on counting scalars and really solve the system:
  Gaussian elimination with back substitution (optionally partial pivoting and
  pivot reciprocals), Doolittle LU, Gauss-Jordan, explicit inverse then multiply,
  and Cholesky. Each has an exact closed-form count, tested equal to the instrument.
- The solves the ffct controllers use: the structured full-order solve (Schur
  complement through the invertible body block of the momentum rows) and the
  block-diagonal simplified solve, composed from the same instrumented kernels.
- :func:`paper_comparison` puts our counts beside the paper's. The convention that
  reproduces 322, 1794 and 644 is twice the multiplications plus divisions of
  Gaussian elimination with back substitution, ``2 (n^3/3 + n^2 - n/3)``; it gives
  6120, not 6132, for n = 20, and no convention tabulated by
  :func:`convention_table` gives 6132 at any n (see :func:`conventions_matching`).
  The same convention gives the planar robot's numbers: 322 (n = 3 + 2 + 2) and 130
  (n = 3 + 2) full order, against 24 (2 x 2) and 12 (2) simplified.
- :func:`planar_dynamics` is a scalar planar recursive forward kinematics plus
  Newton-Euler inverse dynamics for a 3-DoF body carrying revolute arms (the
  paper's laboratory robot, Table 1, by default); :func:`velocity_term_cost`
  counts it with and without the body angular velocity, the paper's 47/265 claim.

Bad arguments raise :class:`ValueError` (this module does not depend on the rest of
ffct); a singular matrix raises :class:`numpy.linalg.LinAlgError`, a ValueError.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "STRUCTURAL_ONE",
    "STRUCTURAL_ZERO",
    "ConventionRow",
    "CountedSolve",
    "CountingScalar",
    "OpCount",
    "OpCountRow",
    "OpTally",
    "PlanarArmParams",
    "PlanarDynamics",
    "PlanarDynamicsCount",
    "PlanarLinkParams",
    "PlanarRobotParams",
    "PlanarState",
    "StructuredSolve",
    "VelocityTermCost",
    "block_diagonal_count",
    "block_diagonal_solve",
    "cholesky_solve",
    "cholesky_solve_count",
    "convention_table",
    "conventions_matching",
    "count_planar_dynamics",
    "format_paper_comparison",
    "gauss_jordan_count",
    "gauss_jordan_solve",
    "gaussian_elimination_count",
    "gaussian_elimination_solve",
    "inverse_multiply_count",
    "inverse_multiply_solve",
    "least_norm_count",
    "least_norm_solve",
    "lu_solve",
    "lu_solve_count",
    "paper_comparison",
    "paper_convention",
    "paper_planar_robot",
    "paper_solve_count",
    "planar_dynamics",
    "random_planar_state",
    "structured_full_order_count",
    "structured_full_order_solve",
    "velocity_term_cost",
]

FORMULATIONS = ("inertial", "body")
"""Valid ``formulation`` values of :func:`planar_dynamics`."""


# --------------------------------------------------------------------------------------
# Counts and the counting scalar
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OpCount:
    """Exact numbers of scalar multiplications, divisions, additions and subtractions.

    Supports ``a + b``, ``a - b`` (a difference of counts, e.g. the cost of a term)
    and scaling by an integer, ``3 * a``.

    Attributes:
        mul: Multiplications.
        div: Divisions.
        add: Additions.
        sub: Subtractions.
    """

    mul: int = 0
    div: int = 0
    add: int = 0
    sub: int = 0

    def __post_init__(self) -> None:
        """Validate the fields."""
        for name in ("mul", "div", "add", "sub"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"OpCount.{name} must be an int, got {value!r}")

    @property
    def total(self) -> int:
        """All four kinds of operation."""
        return self.mul + self.div + self.add + self.sub

    @property
    def mul_div(self) -> int:
        """Multiplications plus divisions (the classical 'multiplicative operations')."""
        return self.mul + self.div

    @property
    def add_sub(self) -> int:
        """Additions plus subtractions."""
        return self.add + self.sub

    def __add__(self, other: object) -> OpCount:
        """Sum of two counts."""
        if not isinstance(other, OpCount):
            return NotImplemented
        return OpCount(
            self.mul + other.mul, self.div + other.div, self.add + other.add, self.sub + other.sub
        )

    def __sub__(self, other: object) -> OpCount:
        """Difference of two counts (may be negative)."""
        if not isinstance(other, OpCount):
            return NotImplemented
        return OpCount(
            self.mul - other.mul, self.div - other.div, self.add - other.add, self.sub - other.sub
        )

    def __mul__(self, factor: object) -> OpCount:
        """Scale by an integer."""
        if isinstance(factor, bool) or not isinstance(factor, int):
            return NotImplemented
        return OpCount(self.mul * factor, self.div * factor, self.add * factor, self.sub * factor)

    __rmul__ = __mul__


def paper_convention(ops: OpCount) -> int:
    """Count ``ops`` the way the paper does: twice the multiplications plus divisions.

    This convention reproduces the paper's 322 (n = 7), 1794 (n = 13) and 644
    (2 x 7) for Gaussian elimination with back substitution (section "Computational
    Savings"). It amounts to pairing every multiply or divide with one add.

    Args:
        ops: An exact operation count.

    Returns:
        ``2 * (ops.mul + ops.div)``.
    """
    return 2 * ops.mul_div


@dataclass(slots=True)
class OpTally:
    """Mutable accumulator that :class:`CountingScalar` operations write into.

    Attributes:
        mul: Multiplications so far.
        div: Divisions so far.
        add: Additions so far.
        sub: Subtractions so far.
        sin: Sine evaluations so far.
        cos: Cosine evaluations so far.
        sqrt: Square roots so far.
    """

    mul: int = 0
    div: int = 0
    add: int = 0
    sub: int = 0
    sin: int = 0
    cos: int = 0
    sqrt: int = 0

    @property
    def ops(self) -> OpCount:
        """Snapshot of the four arithmetic counts."""
        return OpCount(self.mul, self.div, self.add, self.sub)

    def variable(self, value: float) -> CountingScalar:
        """Wrap ``value`` as a run-time variable counted into this tally.

        Args:
            value: The numerical value.

        Returns:
            A counting scalar attached to this tally.
        """
        return CountingScalar(value, self)


class CountingScalar:
    """A float that counts the arithmetic it takes part in.

    A *variable* carries an :class:`OpTally`; every operation that involves a variable
    and is not simplified away adds one to the tally. A *constant* (``exact``) is a
    value known when the algorithm is derived (a model parameter, a structural zero
    or one): operations between constants fold for free, and

    - ``x + 0``, ``x - 0``, ``0 - x`` (negation), ``x * 0``, ``0 / x``, ``x * 1``,
      ``x / 1``, ``x * -1`` cost nothing;
    - ``sin``/``cos``/``sqrt`` of a constant cost nothing.

    Python ``int``/``float`` operands are treated as constants. Dividing by a
    structural zero raises :class:`ZeroDivisionError`.

    Attributes:
        value: The numerical value.
        tally: The tally this variable counts into, ``None`` for a constant.
        exact: Whether the value is a derivation-time constant.
    """

    __slots__ = ("exact", "tally", "value")

    def __init__(self, value: float, tally: OpTally | None = None) -> None:
        """Create a variable (with a tally) or a constant (without one).

        Args:
            value: The numerical value.
            tally: Where this variable's operations are counted; ``None`` makes a
                constant.
        """
        self.value = float(value)
        self.tally = tally
        self.exact = tally is None

    @classmethod
    def constant(cls, value: float) -> CountingScalar:
        """A derivation-time constant (model parameter, structural zero or one).

        Args:
            value: The constant's value.

        Returns:
            A counting scalar with ``exact=True`` and no tally.
        """
        return cls(value, None)

    @property
    def is_zero(self) -> bool:
        """Whether this is a structural (exactly known) zero."""
        return self.exact and self.value == 0.0

    @property
    def is_one(self) -> bool:
        """Whether this is a structural (exactly known) one."""
        return self.exact and self.value == 1.0

    def __repr__(self) -> str:
        """Value and whether it is a constant or a variable."""
        kind = "const" if self.exact else "var"
        return f"CountingScalar({self.value!r}, {kind})"

    def __float__(self) -> float:
        """The numerical value."""
        return self.value

    def __neg__(self) -> CountingScalar:
        """Negation: free (it folds into the neighbouring add or subtract)."""
        return CountingScalar(-self.value, self.tally)

    def __pos__(self) -> CountingScalar:
        """Identity."""
        return self

    def __add__(self, other: object) -> CountingScalar:
        """Sum (counted unless simplified away)."""
        o = _coerce(other)
        return NotImplemented if o is None else _add(self, o)

    def __radd__(self, other: object) -> CountingScalar:
        """Reflected sum."""
        o = _coerce(other)
        return NotImplemented if o is None else _add(o, self)

    def __sub__(self, other: object) -> CountingScalar:
        """Difference (counted unless simplified away)."""
        o = _coerce(other)
        return NotImplemented if o is None else _sub(self, o)

    def __rsub__(self, other: object) -> CountingScalar:
        """Reflected difference."""
        o = _coerce(other)
        return NotImplemented if o is None else _sub(o, self)

    def __mul__(self, other: object) -> CountingScalar:
        """Product (counted unless simplified away)."""
        o = _coerce(other)
        return NotImplemented if o is None else _mul(self, o)

    def __rmul__(self, other: object) -> CountingScalar:
        """Reflected product."""
        o = _coerce(other)
        return NotImplemented if o is None else _mul(o, self)

    def __truediv__(self, other: object) -> CountingScalar:
        """Quotient (counted unless simplified away)."""
        o = _coerce(other)
        return NotImplemented if o is None else _div(self, o)

    def __rtruediv__(self, other: object) -> CountingScalar:
        """Reflected quotient."""
        o = _coerce(other)
        return NotImplemented if o is None else _div(o, self)

    def sin(self) -> CountingScalar:
        """Sine, counted in ``tally.sin`` unless the argument is a constant."""
        return self._unary(math.sin, "sin")

    def cos(self) -> CountingScalar:
        """Cosine, counted in ``tally.cos`` unless the argument is a constant."""
        return self._unary(math.cos, "cos")

    def sqrt(self) -> CountingScalar:
        """Square root, counted in ``tally.sqrt`` unless the argument is a constant."""
        return self._unary(math.sqrt, "sqrt")

    def _unary(self, fn: Callable[[float], float], kind: str) -> CountingScalar:
        if self.tally is None:
            return CountingScalar.constant(fn(self.value))
        setattr(self.tally, kind, getattr(self.tally, kind) + 1)
        return CountingScalar(fn(self.value), self.tally)


STRUCTURAL_ZERO = CountingScalar.constant(0.0)
"""A zero known when the algorithm is derived: operations with it are free."""

STRUCTURAL_ONE = CountingScalar.constant(1.0)
"""A one known when the algorithm is derived: multiplying or dividing by it is free."""


def _coerce(x: object) -> CountingScalar | None:
    if isinstance(x, CountingScalar):
        return x
    if isinstance(x, int | float) and not isinstance(x, bool):
        return CountingScalar.constant(float(x))
    return None


def _tally_of(a: CountingScalar, b: CountingScalar) -> OpTally:
    if a.tally is not None and b.tally is not None and a.tally is not b.tally:
        raise ValueError("cannot combine counting scalars attached to different tallies")
    tally = a.tally if a.tally is not None else b.tally
    assert tally is not None  # callers fold constant-constant operations first
    return tally


def _add(a: CountingScalar, b: CountingScalar) -> CountingScalar:
    if a.is_zero:
        return b
    if b.is_zero:
        return a
    if a.exact and b.exact:
        return CountingScalar.constant(a.value + b.value)
    tally = _tally_of(a, b)
    tally.add += 1
    return CountingScalar(a.value + b.value, tally)


def _sub(a: CountingScalar, b: CountingScalar) -> CountingScalar:
    if b.is_zero:
        return a
    if a.is_zero:
        return -b
    if a.exact and b.exact:
        return CountingScalar.constant(a.value - b.value)
    tally = _tally_of(a, b)
    tally.sub += 1
    return CountingScalar(a.value - b.value, tally)


def _mul(a: CountingScalar, b: CountingScalar) -> CountingScalar:
    if a.is_zero or b.is_zero:
        return STRUCTURAL_ZERO
    if a.exact and b.exact:
        return CountingScalar.constant(a.value * b.value)
    if a.exact and abs(a.value) == 1.0:
        return b if a.value > 0 else -b
    if b.exact and abs(b.value) == 1.0:
        return a if b.value > 0 else -a
    tally = _tally_of(a, b)
    tally.mul += 1
    return CountingScalar(a.value * b.value, tally)


def _div(a: CountingScalar, b: CountingScalar) -> CountingScalar:
    if b.is_zero:
        raise ZeroDivisionError("division by a structural zero")
    if a.is_zero:
        return STRUCTURAL_ZERO
    if a.exact and b.exact:
        return CountingScalar.constant(a.value / b.value)
    if b.is_one:
        return a
    tally = _tally_of(a, b)
    tally.div += 1
    return CountingScalar(a.value / b.value, tally)


Scalar: TypeAlias = "float | CountingScalar"
"""A plain float or a counting scalar; the planar algorithm accepts either."""

_Matrix: TypeAlias = "list[list[CountingScalar]]"


def _sin(x: Scalar) -> Scalar:
    return x.sin() if isinstance(x, CountingScalar) else math.sin(x)


def _cos(x: Scalar) -> Scalar:
    return x.cos() if isinstance(x, CountingScalar) else math.cos(x)


def _value(x: Scalar) -> float:
    return x.value if isinstance(x, CountingScalar) else float(x)


# --------------------------------------------------------------------------------------
# Instrumented dense solvers
# --------------------------------------------------------------------------------------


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


def _wrap(m: NDArray[np.float64], tally: OpTally) -> _Matrix:
    return [[CountingScalar(float(v), tally) for v in row] for row in m]


def _unwrap(m: _Matrix, vector: bool) -> NDArray[np.float64]:
    x = np.array([[c.value for c in row] for row in m], dtype=float)
    return x[:, 0] if vector else x


def _singular(step: int) -> np.linalg.LinAlgError:
    return np.linalg.LinAlgError(f"matrix is singular to working precision (zero pivot {step})")


def _ge(a: _Matrix, b: _Matrix, *, pivoting: bool, reciprocal_pivots: bool) -> _Matrix:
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
    x: _Matrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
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
    x = _ge(
        _wrap(a_arr, tally),
        _wrap(b_arr, tally),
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
    am, bm = _wrap(a_arr, tally), _wrap(b_arr, tally)
    n, k = len(am), len(bm[0])
    lo: _Matrix = [[STRUCTURAL_ZERO] * n for _ in range(n)]
    up: _Matrix = [[STRUCTURAL_ZERO] * n for _ in range(n)]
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
    y: _Matrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
    for i in range(n):  # unit lower triangular: no division
        for j in range(k):
            s = bm[i][j]
            for t in range(i):
                s = s - lo[i][t] * y[t][j]
            y[i][j] = s
    x: _Matrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
    for i in reversed(range(n)):
        for j in range(k):
            s = y[i][j]
            for t in range(i + 1, n):
                s = s - up[i][t] * x[t][j]
            x[i][j] = s / up[i][i]
    return CountedSolve(_unwrap(x, vector), tally.ops)


def _gauss_jordan(a: _Matrix, b: _Matrix) -> _Matrix:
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
    x = _gauss_jordan(_wrap(a_arr, tally), _wrap(b_arr, tally))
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
    eye: _Matrix = [
        [STRUCTURAL_ONE if i == j else STRUCTURAL_ZERO for j in range(n)] for i in range(n)
    ]
    inv = _gauss_jordan(_wrap(a_arr, tally), eye)
    bm = _wrap(b_arr, tally)
    x = [[_dot(inv[i], [bm[j][0] for j in range(n)])] for i in range(n)]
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
    am, bm = _wrap(a_arr, tally), _wrap(b_arr, tally)
    n, k = len(am), len(bm[0])
    lo: _Matrix = [[STRUCTURAL_ZERO] * n for _ in range(n)]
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
    y: _Matrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
    for i in range(n):
        for c in range(k):
            s = bm[i][c]
            for t in range(i):
                s = s - lo[i][t] * y[t][c]
            y[i][c] = s / lo[i][i]
    x: _Matrix = [[STRUCTURAL_ZERO] * k for _ in range(n)]
    for i in reversed(range(n)):
        for c in range(k):
            s = y[i][c]
            for t in range(i + 1, n):
                s = s - lo[t][i] * x[t][c]
            x[i][c] = s / lo[i][i]
    return CountedSolve(_unwrap(x, vector), tally.ops, sqrt=tally.sqrt)


def _dot(u: Sequence[CountingScalar], v: Sequence[CountingScalar]) -> CountingScalar:
    """``sum u_i v_i`` as one product then one add per further term."""
    s = u[0] * v[0]
    for ui, vi in zip(u[1:], v[1:], strict=True):
        s = s + ui * vi
    return s


# --------------------------------------------------------------------------------------
# Closed forms
# --------------------------------------------------------------------------------------


def _check_size(name: str, value: int, minimum: int = 1) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")


def _tri(n: int) -> int:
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
    _check_size("n", n)
    _check_size("n_rhs", n_rhs)
    update = _sq(n) + n_rhs * n * (n - 1)
    if reciprocal_pivots:
        return OpCount(mul=update + _tri(n) + n_rhs * n, div=n, add=0, sub=update)
    return OpCount(mul=update, div=_tri(n) + n_rhs * n, add=0, sub=update)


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
    _check_size("n", n)
    _check_size("n_rhs", n_rhs)
    update = (n - 1) * _tri(n) + n_rhs * n * (n - 1)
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
    _check_size("n", n)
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
    _check_size("n", n)
    _check_size("n_rhs", n_rhs)
    update = (n**3 - n) // 6 + n_rhs * n * (n - 1)
    return OpCount(mul=update, div=_tri(n) + 2 * n * n_rhs, add=0, sub=update)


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
    _check_size("n", n)
    return (2 * n**3 + 6 * n**2 - 2 * n) // 3


# --------------------------------------------------------------------------------------
# The solves the ffct controllers use
# --------------------------------------------------------------------------------------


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
    _check_size("n_body", n_body)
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
    am, bm = _wrap(a_arr, tally), _wrap(b_arr.reshape(-1, 1), tally)
    nb = n_body
    h_b = [row[:nb] for row in am[:nb]]
    rhs = [row[nb:] + bm[i] for i, row in enumerate(am[:nb])]  # [H_bm | h]
    x_body = _ge(h_b, rhs, pivoting=False, reciprocal_pivots=False)  # nb x (n_arm + 1)
    reduced = [
        [
            am[nb + i][nb + j] - _dot(am[nb + i][:nb], [x_body[t][j] for t in range(nb)])
            for j in range(n_arm)
        ]
        for i in range(m)
    ]
    e_star = [
        [bm[nb + i][0] - _dot(am[nb + i][:nb], [x_body[t][n_arm] for t in range(nb)])]
        for i in range(m)
    ]
    if m == n_arm:
        ud_m = [row[0] for row in _ge(reduced, e_star, pivoting=False, reciprocal_pivots=False)]
    else:
        gram: _Matrix = [[STRUCTURAL_ZERO] * m for _ in range(m)]
        for i in range(m):
            for j in range(i, m):
                gram[i][j] = _dot(reduced[i], reduced[j])
                gram[j][i] = gram[i][j]
        y = [row[0] for row in _ge(gram, e_star, pivoting=False, reciprocal_pivots=False)]
        ud_m = [_dot([reduced[i][j] for i in range(m)], y) for j in range(n_arm)]
    ud_b = [x_body[t][n_arm] - _dot(x_body[t][:n_arm], ud_m) for t in range(nb)]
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
    _check_size("n_body", n_body)
    _check_size("n_arm", n_arm)
    _check_size("n_task", n_task)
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

    The operations of :func:`ffct.kernels.solve_least_norm_work` (the simplified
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
    am = _wrap(a_arr, tally)
    y = [tally.variable(float(v)) for v in b_arr]
    g: _Matrix = [[STRUCTURAL_ZERO] * m for _ in range(m)]
    for i in range(m):
        for j in range(i + 1):
            g[i][j] = _dot(am[i], am[j])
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
    x = [_dot([am[i][k] for i in range(m)], y) for k in range(n)]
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
    _check_size("m", m)
    _check_size("n", n)
    if m > n:
        raise ValueError(f"m ({m}) must not exceed n ({n})")
    chol = (m**3 - m) // 6
    return (_dots(m * (m + 1) // 2, n) + _dots(n, m)
            + OpCount(mul=chol + _tri(m) + m * (m - 1) + 2 * m, div=m,
                      sub=chol + m * (m - 1)))


# --------------------------------------------------------------------------------------
# Conventions and the paper comparison
# --------------------------------------------------------------------------------------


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
        _check_size("n", n)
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
    _check_size("n_max", n_max)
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
        "paper prints 6132; 2(n^3/3+n^2-n/3) gives 6120 at n=20, and no standard "
        "convention gives 6132 at any n (likely an arithmetic slip or typo)"
    )
    dense = [
        ("3D, one 7-DoF arm, full order", 13, 1794, ""),
        ("3D, two 7-DoF arms, full order", 20, 6132, note_20),
        ("planar, one 2-link arm, full order", 5, None, ""),
        ("planar, two 2-link arms, full order", 7, None, ""),
    ]
    blocks = [
        ("3D, one 7-DoF arm, simplified", (7,), 322),
        ("3D, two 7-DoF arms, simplified, decoupled", (7, 7), 644),
        ("3D, two 7-DoF arms, simplified, not decoupled", (14,), None),
        ("planar, one 2-link arm, simplified", (2,), None),
        ("planar, two 2-link arms, simplified, decoupled", (2, 2), None),
    ]
    structured = [
        ("3D, one 7-DoF arm, full order, ffct Schur", 6, 7, 1794),
        ("3D, two 7-DoF arms, full order, ffct Schur", 6, 14, 6132),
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


# --------------------------------------------------------------------------------------
# Planar recursive kinematics and inverse dynamics (the paper's 47 / 265 claim)
# --------------------------------------------------------------------------------------

Vec2: TypeAlias = "tuple[Scalar, Scalar]"


@dataclass(frozen=True)
class PlanarLinkParams:
    """One planar link on a revolute joint about z.

    Attributes:
        joint_offset: Joint position in the parent frame (body or previous link) [m].
        com: Centre of mass in the link frame [m].
        mass: Link mass [kg].
        inertia: Moment of inertia about the COM, z axis [kg m^2].
    """

    joint_offset: tuple[float, float]
    com: tuple[float, float]
    mass: float
    inertia: float

    def __post_init__(self) -> None:
        """Validate the fields."""
        if not _value(self.mass) > 0.0 or not _value(self.inertia) > 0.0:
            raise ValueError(
                f"link mass and inertia must be positive, got {self.mass}, {self.inertia}"
            )


@dataclass(frozen=True)
class PlanarArmParams:
    """A serial planar arm mounted on the body.

    Attributes:
        links: Links from the shoulder outwards (at least one).
        endpoint: Endpoint position in the last link frame [m].
    """

    links: tuple[PlanarLinkParams, ...]
    endpoint: tuple[float, float]

    def __post_init__(self) -> None:
        """Validate the fields."""
        if len(self.links) == 0:
            raise ValueError("a planar arm needs at least one link")


@dataclass(frozen=True)
class PlanarRobotParams:
    """A planar free-flying robot: a 3-DoF body (x, y, theta) carrying arms.

    The body's centre of mass is at the body frame origin.

    Attributes:
        base_mass: Body mass [kg].
        base_inertia: Body moment of inertia about its COM [kg m^2].
        arms: The arms (at least one).
    """

    base_mass: float
    base_inertia: float
    arms: tuple[PlanarArmParams, ...]

    def __post_init__(self) -> None:
        """Validate the fields."""
        if not _value(self.base_mass) > 0.0 or not _value(self.base_inertia) > 0.0:
            raise ValueError("base mass and inertia must be positive")
        if len(self.arms) == 0:
            raise ValueError("a planar robot needs at least one arm")

    @property
    def joints_per_arm(self) -> tuple[int, ...]:
        """Number of joints of each arm."""
        return tuple(len(arm.links) for arm in self.arms)


def paper_planar_robot() -> PlanarRobotParams:
    """The paper's laboratory robot, Table 1: 50 kg body, two mirrored 2-link arms.

    Returns:
        Table 1 in SI units (lengths in m, the table's mm divided by 1000).
    """

    def arm(sign: float) -> PlanarArmParams:
        upper = PlanarLinkParams((0.148, sign * 0.148), (0.059, sign * 0.002), 1.92, 0.02)
        lower = PlanarLinkParams((0.305, 0.0), (0.200, 0.0), 0.34, 0.012)
        return PlanarArmParams((upper, lower), (0.295, 0.0))

    return PlanarRobotParams(50.0, 3.2, (arm(1.0), arm(-1.0)))


@dataclass(frozen=True)
class PlanarState:
    """State and accelerations of a planar free-flying robot, world (inertial) frame.

    Attributes:
        body_pose: ``(x [m], y [m], theta [rad])`` of the body frame.
        body_velocity: ``(vx, vy [m/s], omega [rad/s])``: world-frame velocity of the
            body origin and body angular velocity.
        body_acceleration: ``(ax, ay [m/s^2], alpha [rad/s^2])``, classical.
        q: Joint angles per arm [rad].
        qd: Joint rates per arm [rad/s].
        qdd: Joint accelerations per arm [rad/s^2].
    """

    body_pose: tuple[Scalar, Scalar, Scalar]
    body_velocity: tuple[Scalar, Scalar, Scalar]
    body_acceleration: tuple[Scalar, Scalar, Scalar]
    q: tuple[tuple[Scalar, ...], ...]
    qd: tuple[tuple[Scalar, ...], ...]
    qdd: tuple[tuple[Scalar, ...], ...]


@dataclass(frozen=True)
class PlanarDynamics:
    """Outputs of :func:`planar_dynamics`, all in the world frame.

    Attributes:
        endpoint_position: Per arm, endpoint position [m].
        endpoint_velocity: Per arm, endpoint velocity [m/s].
        endpoint_acceleration: Per arm, endpoint classical acceleration [m/s^2]
            (the drift term of Eq. (7) when the accelerations are zero).
        joint_torque: Per arm, joint torques [N m].
        body_force: Force to apply to the body [N].
        body_torque: Torque to apply to the body about its COM [N m]; with the body
            force, the residual the simplified controller reports.
    """

    endpoint_position: tuple[Vec2, ...]
    endpoint_velocity: tuple[Vec2, ...]
    endpoint_acceleration: tuple[Vec2, ...]
    joint_torque: tuple[tuple[Scalar, ...], ...]
    body_force: Vec2
    body_torque: Scalar


@dataclass(frozen=True)
class _Frame:
    c: Scalar
    s: Scalar
    phi: Scalar
    w: Scalar
    alpha: Scalar
    w2: Scalar
    p: Vec2
    v: Vec2
    a: Vec2


@dataclass(frozen=True)
class _LinkKin:
    r_joint: Vec2  # joint position relative to the parent's joint (or body origin)
    p: Vec2  # joint position
    r_com: Vec2  # COM relative to this joint
    a_com: Vec2  # COM acceleration (relative, in the body formulation)
    v_joint: Vec2
    w: Scalar
    alpha: Scalar


@dataclass(frozen=True)
class _Forward:
    arms: list[_ArmKin]
    endpoint_position: list[Vec2]
    endpoint_velocity: list[Vec2]
    endpoint_acceleration: list[Vec2]
    c0: Scalar  # cos(theta), reused by the inward pass
    s0: Scalar
    a_body: Vec2  # body acceleration in the frame the inward pass works in


@dataclass(frozen=True)
class _ArmKin:
    links: tuple[_LinkKin, ...]
    a_com: tuple[Vec2, ...]  # inertial COM accelerations (body frame in "body")
    alpha: tuple[Scalar, ...]  # inertial link angular accelerations


def _rot(c: Scalar, s: Scalar, r: tuple[Scalar, Scalar]) -> Vec2:
    return (c * r[0] - s * r[1], s * r[0] + c * r[1])


def _rot_t(c: Scalar, s: Scalar, r: Vec2) -> Vec2:
    return (c * r[0] + s * r[1], c * r[1] - s * r[0])


def _cross(r: Vec2, f: Vec2) -> Scalar:
    return r[0] * f[1] - r[1] * f[0]


def _point(parent: _Frame, r: Vec2) -> tuple[Vec2, Vec2, Vec2]:
    """Position, velocity and acceleration of a point at offset ``r`` on ``parent``."""
    p = (parent.p[0] + r[0], parent.p[1] + r[1])
    v = (parent.v[0] - parent.w * r[1], parent.v[1] + parent.w * r[0])
    a = _accel(parent.a, parent.alpha, parent.w2, r)
    return p, v, a


def _accel(a0: Vec2, alpha: Scalar, w2: Scalar, r: Vec2) -> Vec2:
    """``a0 + alpha x r - w^2 r`` (planar rigid-body acceleration transfer)."""
    return (a0[0] - alpha * r[1] - w2 * r[0], a0[1] + alpha * r[0] - w2 * r[1])


def _chain(
    base: _Frame,
    arm: PlanarArmParams,
    q: Sequence[Scalar],
    qd: Sequence[Scalar],
    qdd: Sequence[Scalar],
) -> tuple[tuple[_LinkKin, ...], Vec2, Vec2, Vec2]:
    """Outward recursion along one arm from ``base``: links, endpoint p, v, a."""
    parent = base
    links: list[_LinkKin] = []
    for link, qi, qdi, qddi in zip(arm.links, q, qd, qdd, strict=True):
        r = _rot(parent.c, parent.s, link.joint_offset)
        pj, vj, aj = _point(parent, r)
        phi = parent.phi + qi
        c, s = _cos(phi), _sin(phi)
        w = parent.w + qdi
        alpha = parent.alpha + qddi
        w2 = w * w
        rc = _rot(c, s, link.com)
        links.append(_LinkKin(r, pj, rc, _accel(aj, alpha, w2, rc), vj, w, alpha))
        parent = _Frame(c, s, phi, w, alpha, w2, pj, vj, aj)
    re = _rot(parent.c, parent.s, arm.endpoint)
    pe, ve, ae = _point(parent, re)
    return tuple(links), pe, ve, ae


def _is_structural_zero(x: Scalar) -> bool:
    return isinstance(x, CountingScalar) and x.is_zero


def _forward_inertial(robot: PlanarRobotParams, st: PlanarState) -> _Forward:
    x, y, th = st.body_pose
    vx, vy, om = st.body_velocity
    ax, ay, al = st.body_acceleration
    c0, s0 = _cos(th), _sin(th)
    base = _Frame(c0, s0, th, om, al, om * om, (x, y), (vx, vy), (ax, ay))
    arms, pes, ves, aes = [], [], [], []
    for arm, q, qd, qdd in zip(robot.arms, st.q, st.qd, st.qdd, strict=True):
        links, pe, ve, ae = _chain(base, arm, q, qd, qdd)
        arms.append(_ArmKin(links, tuple(k.a_com for k in links), tuple(k.alpha for k in links)))
        pes.append(pe)
        ves.append(ve)
        aes.append(ae)
    return _Forward(arms, pes, ves, aes, c0, s0, (ax, ay))


def _forward_body(robot: PlanarRobotParams, st: PlanarState, zero: Scalar, one: Scalar) -> _Forward:
    """Fixed-base (body-relative) arm kinematics plus the body-motion terms, body frame.

    Inertial acceleration of a point at ``p`` (body frame) with body-relative velocity
    and acceleration ``v_rel``, ``a_rel``: ``a_B + alpha x p - omega^2 p +
    2 omega x v_rel + a_rel``. When omega is a structural zero the relative COM
    velocities are needed by nothing, so they are not computed (dead code).
    """
    x, y, th = st.body_pose
    vx, vy, om = st.body_velocity
    ax, ay, al = st.body_acceleration
    c0, s0 = _cos(th), _sin(th)
    a_body = _rot_t(c0, s0, (ax, ay))
    w2b = om * om
    two_om = om + om
    rel = _Frame(one, zero, zero, zero, zero, zero, (zero, zero), (zero, zero), (zero, zero))

    def inertial(p: Vec2, v_rel: Vec2, a_rel: Vec2) -> Vec2:
        return (
            a_body[0] - al * p[1] - w2b * p[0] - two_om * v_rel[1] + a_rel[0],
            a_body[1] + al * p[0] - w2b * p[1] + two_om * v_rel[0] + a_rel[1],
        )

    arms, pes, ves, aes = [], [], [], []
    for arm, q, qd, qdd in zip(robot.arms, st.q, st.qd, st.qdd, strict=True):
        links, pe, ve, ae = _chain(rel, arm, q, qd, qdd)
        a_com, alpha = [], []
        for k in links:
            pc = (k.p[0] + k.r_com[0], k.p[1] + k.r_com[1])
            if _is_structural_zero(om):
                vc: Vec2 = (zero, zero)
            else:
                vc = (k.v_joint[0] - k.w * k.r_com[1], k.v_joint[1] + k.w * k.r_com[0])
            a_com.append(inertial(pc, vc, k.a_com))
            alpha.append(al + k.alpha)
        arms.append(_ArmKin(links, tuple(a_com), tuple(alpha)))
        ae_body = inertial(pe, ve, ae)
        ve_body = (ve[0] - om * pe[1], ve[1] + om * pe[0])
        pw = _rot(c0, s0, pe)
        vw = _rot(c0, s0, ve_body)
        pes.append((x + pw[0], y + pw[1]))
        ves.append((vx + vw[0], vy + vw[1]))
        aes.append(_rot(c0, s0, ae_body))
    return _Forward(arms, pes, ves, aes, c0, s0, a_body)


def _inverse(
    robot: PlanarRobotParams,
    arms: Sequence[_ArmKin],
    a_body: Vec2,
    alpha_body: Scalar,
    zero: Scalar,
) -> tuple[tuple[tuple[Scalar, ...], ...], Vec2, Scalar]:
    """Backward Newton-Euler pass (zero gravity): joint torques and body wrench."""
    fb: Vec2 = (robot.base_mass * a_body[0], robot.base_mass * a_body[1])
    nb = robot.base_inertia * alpha_body
    taus = []
    for arm, kin in zip(robot.arms, arms, strict=True):
        force: Vec2 = (zero, zero)  # from the child link (none beyond the last)
        moment = zero
        r_child: Vec2 = (zero, zero)
        arm_tau: list[Scalar] = []
        for link, k, a_com, alpha in zip(
            reversed(arm.links),
            reversed(kin.links),
            reversed(kin.a_com),
            reversed(kin.alpha),
            strict=True,
        ):
            f = (link.mass * a_com[0], link.mass * a_com[1])
            moment = link.inertia * alpha + _cross(k.r_com, f) + _cross(r_child, force) + moment
            force = (f[0] + force[0], f[1] + force[1])
            arm_tau.append(moment)
            r_child = k.r_joint
        taus.append(tuple(reversed(arm_tau)))
        fb = (fb[0] + force[0], fb[1] + force[1])
        nb = nb + _cross(r_child, force) + moment
    return tuple(taus), fb, nb


def _validate(robot: PlanarRobotParams, st: PlanarState, formulation: str) -> None:
    if formulation not in FORMULATIONS:
        raise ValueError(
            f"unknown formulation {formulation!r}; valid formulations are: "
            + ", ".join(repr(f) for f in FORMULATIONS)
        )
    for name in ("q", "qd", "qdd"):
        got = tuple(len(v) for v in getattr(st, name))
        if got != robot.joints_per_arm:
            raise ValueError(
                f"state.{name} has {got} joints per arm; the robot has {robot.joints_per_arm}"
            )


def _kit(st: PlanarState) -> tuple[Scalar, Scalar]:
    counting = any(
        isinstance(v, CountingScalar)
        for v in (*st.body_pose, *st.body_velocity, *st.body_acceleration)
    )
    return (STRUCTURAL_ZERO, STRUCTURAL_ONE) if counting else (0.0, 1.0)


def _planar(
    robot: PlanarRobotParams,
    st: PlanarState,
    formulation: str,
    split: Callable[[], None] | None = None,
) -> PlanarDynamics:
    _validate(robot, st, formulation)
    zero, one = _kit(st)
    if formulation == "inertial":
        fwd = _forward_inertial(robot, st)
    else:
        fwd = _forward_body(robot, st, zero, one)
    if split is not None:
        split()
    taus, fb, nb = _inverse(robot, fwd.arms, fwd.a_body, st.body_acceleration[2], zero)
    if formulation == "body":  # the body wrench was accumulated in the body frame
        fb = _rot(fwd.c0, fwd.s0, fb)
    return PlanarDynamics(
        tuple(fwd.endpoint_position),
        tuple(fwd.endpoint_velocity),
        tuple(fwd.endpoint_acceleration),
        taus,
        fb,
        nb,
    )


def planar_dynamics(
    robot: PlanarRobotParams, state: PlanarState, *, formulation: str = "inertial"
) -> PlanarDynamics:
    """Planar recursive forward kinematics and Newton-Euler inverse dynamics.

    The algorithm the paper's 47/265 claim is about ("Computational Savings"): an
    outward pass computes absolute link angles (one sine and cosine each), angular
    rates and accelerations, and the positions, velocities and accelerations of the
    joints, COMs and endpoints; an inward pass accumulates link forces and moments
    into joint torques and the body wrench (zero gravity, no external forces).

    Scalars may be floats or :class:`CountingScalar` (see
    :func:`count_planar_dynamics`). Passing a structural zero as the body angular
    velocity drops every term it multiplies.

    Args:
        robot: The robot's mass properties and geometry.
        state: Body pose, velocity and acceleration (world frame) and joint values.
        formulation: ``"inertial"`` recurses on world-frame quantities from the body;
            ``"body"`` runs the fixed-base arm recursion in the body frame and adds the
            body-motion (centripetal, Coriolis, body acceleration) terms per point.

    Returns:
        Endpoint kinematics, joint torques and body wrench, world frame.

    Raises:
        ValueError: On an unknown formulation or a state that does not fit the robot.
    """
    return _planar(robot, state, formulation)


def random_planar_state(
    robot: PlanarRobotParams, rng: np.random.Generator, *, wrap: Callable[[float], Scalar] = float
) -> PlanarState:
    """Random body pose, velocities, accelerations and joint values.

    Args:
        robot: The robot (for the joint counts).
        rng: Random generator.
        wrap: Applied to every value (e.g. ``tally.variable`` to count).

    Returns:
        A state with components uniform in [-1, 1] (angles in [-pi, pi]).
    """

    def vals(k: int, scale: float = 1.0) -> tuple[Scalar, ...]:
        return tuple(wrap(float(v)) for v in rng.uniform(-scale, scale, k))

    x, y = vals(2)
    (theta,) = vals(1, math.pi)
    joints = robot.joints_per_arm
    q = tuple(vals(k, math.pi) for k in joints)
    vx, vy, omega = vals(3)
    ax, ay, alpha = vals(3)
    qd = tuple(vals(k) for k in joints)
    qdd = tuple(vals(k) for k in joints)
    return PlanarState((x, y, theta), (vx, vy, omega), (ax, ay, alpha), q, qd, qdd)


@dataclass(frozen=True)
class PlanarDynamicsCount:
    """Operations executed by one evaluation of :func:`planar_dynamics`.

    Attributes:
        formulation: ``"inertial"`` or ``"body"``.
        body_angular_velocity: Whether the body angular velocity was a variable
            (``False``: a structural zero).
        parameters_are_constants: Whether masses and lengths were derivation-time
            constants (folded; exact zeros skipped) or run-time variables.
        forward: Arithmetic of the outward (forward kinematics) pass.
        inverse: Arithmetic of the inward (inverse dynamics) pass.
        sin: Sine evaluations.
        cos: Cosine evaluations.
        values: The evaluated outputs (plain floats).
    """

    formulation: str
    body_angular_velocity: bool
    parameters_are_constants: bool
    forward: OpCount
    inverse: OpCount
    sin: int
    cos: int
    values: PlanarDynamics = field(repr=False, compare=False)

    @property
    def ops(self) -> OpCount:
        """Arithmetic of the whole evaluation (trigonometric calls excluded)."""
        return self.forward + self.inverse

    @property
    def trig(self) -> int:
        """Sine plus cosine evaluations."""
        return self.sin + self.cos


def _variable_params(robot: PlanarRobotParams, tally: OpTally) -> PlanarRobotParams:
    """The same robot with every parameter a run-time counting variable.

    The parameter classes are annotated ``float`` for users; here they deliberately
    hold counting scalars, which the algorithm handles like floats.
    """
    var: Callable[[float], float] = tally.variable  # type: ignore[assignment]

    def link(lk: PlanarLinkParams) -> PlanarLinkParams:
        offset = (var(lk.joint_offset[0]), var(lk.joint_offset[1]))
        return PlanarLinkParams(
            offset, (var(lk.com[0]), var(lk.com[1])), var(lk.mass), var(lk.inertia)
        )

    arms = tuple(
        PlanarArmParams(tuple(link(lk) for lk in a.links), (var(a.endpoint[0]), var(a.endpoint[1])))
        for a in robot.arms
    )
    return PlanarRobotParams(var(robot.base_mass), var(robot.base_inertia), arms)


def _to_float(out: PlanarDynamics) -> PlanarDynamics:
    def v2(p: Vec2) -> Vec2:
        return (_value(p[0]), _value(p[1]))

    return PlanarDynamics(
        tuple(v2(p) for p in out.endpoint_position),
        tuple(v2(p) for p in out.endpoint_velocity),
        tuple(v2(p) for p in out.endpoint_acceleration),
        tuple(tuple(_value(t) for t in arm) for arm in out.joint_torque),
        v2(out.body_force),
        _value(out.body_torque),
    )


def count_planar_dynamics(
    robot: PlanarRobotParams | None = None,
    state: PlanarState | None = None,
    *,
    formulation: str = "inertial",
    body_angular_velocity: bool = True,
    parameters_are_constants: bool = True,
) -> PlanarDynamicsCount:
    """Count the operations of one :func:`planar_dynamics` evaluation.

    Every state component becomes a :class:`CountingScalar` variable; with
    ``body_angular_velocity=False`` the body angular velocity is a structural zero
    instead, so the terms it multiplies vanish without cost, as in a hand-derived
    algorithm that assumes a non-rotating body.

    Args:
        robot: The robot; defaults to :func:`paper_planar_robot` (Table 1).
        state: Float state to evaluate at; defaults to a fixed random state. Its body
            angular velocity is ignored when ``body_angular_velocity`` is ``False``.
        formulation: See :func:`planar_dynamics`.
        body_angular_velocity: Include the body angular velocity as a variable.
        parameters_are_constants: Treat masses and lengths as derivation-time
            constants (products of constants fold, exact zeros such as Table 1's zero
            y-offsets are skipped); ``False`` makes them run-time variables.

    Returns:
        Forward and inverse pass counts, trigonometric calls and the output values.

    Raises:
        ValueError: On an unknown formulation or a mismatched state.
    """
    robot = paper_planar_robot() if robot is None else robot
    state = random_planar_state(robot, np.random.default_rng(0)) if state is None else state
    tally = OpTally()

    def var(x: Scalar) -> CountingScalar:
        return tally.variable(_value(x))

    x, y, theta = state.body_pose
    vx, vy, om = state.body_velocity
    ax, ay, alpha = state.body_acceleration
    counted = PlanarState(
        (var(x), var(y), var(theta)),
        (var(vx), var(vy), var(om) if body_angular_velocity else STRUCTURAL_ZERO),
        (var(ax), var(ay), var(alpha)),
        tuple(tuple(var(x) for x in arm) for arm in state.q),
        tuple(tuple(var(x) for x in arm) for arm in state.qd),
        tuple(tuple(var(x) for x in arm) for arm in state.qdd),
    )
    model = robot if parameters_are_constants else _variable_params(robot, tally)
    snapshot: list[OpCount] = []
    out = _planar(model, counted, formulation, split=lambda: snapshot.append(tally.ops))
    forward = snapshot[0]
    return PlanarDynamicsCount(
        formulation,
        body_angular_velocity,
        parameters_are_constants,
        forward,
        tally.ops - forward,
        tally.sin,
        tally.cos,
        _to_float(out),
    )


@dataclass(frozen=True)
class VelocityTermCost:
    """Cost of the body-angular-velocity terms: with minus without (paper: 47 of 265).

    Attributes:
        with_velocity: Count with the body angular velocity a variable.
        without_velocity: Count with it a structural zero.
    """

    with_velocity: PlanarDynamicsCount
    without_velocity: PlanarDynamicsCount

    @property
    def delta(self) -> OpCount:
        """Additional arithmetic due to the body angular velocity."""
        return self.with_velocity.ops - self.without_velocity.ops


def velocity_term_cost(
    robot: PlanarRobotParams | None = None,
    *,
    formulation: str = "inertial",
    parameters_are_constants: bool = True,
) -> VelocityTermCost:
    """Count :func:`planar_dynamics` with and without the body angular velocity.

    The paper ("Computational Savings") reports 47 additional operations out of 265
    for its own (unpublished) planar algorithm on the Table 1 robot.

    Args:
        robot: The robot; defaults to :func:`paper_planar_robot`.
        formulation: See :func:`planar_dynamics`.
        parameters_are_constants: See :func:`count_planar_dynamics`.

    Returns:
        Both counts; ``delta`` is their difference.

    Raises:
        ValueError: On an unknown formulation.
    """
    with_velocity, without_velocity = (
        count_planar_dynamics(
            robot,
            formulation=formulation,
            body_angular_velocity=flag,
            parameters_are_constants=parameters_are_constants,
        )
        for flag in (True, False)
    )
    return VelocityTermCost(with_velocity, without_velocity)
