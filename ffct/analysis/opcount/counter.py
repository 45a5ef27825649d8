"""Exact operation counts, and a float that counts the arithmetic it takes part in.

:class:`CountingScalar` tallies every ``+``, ``-``, ``*``, ``/`` (and ``sin``,
``cos``, ``sqrt``) it executes into an :class:`OpTally`. Compile-time constants fold
for free, and a structural zero or one (a value known exactly when the algorithm is
derived) makes an operation free, which is how a hand-derived algorithm drops terms
that multiply a known zero. Negation is free (it folds into the neighbouring add or
subtract); comparisons and row swaps are free. :func:`paper_convention` counts the
way the paper does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeAlias

__all__ = ["CountingScalar", "OpCount", "OpTally", "STRUCTURAL_ONE", "STRUCTURAL_ZERO",
           "paper_convention"]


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

CountingMatrix: TypeAlias = "list[list[CountingScalar]]"


def scalar_sin(x: Scalar) -> Scalar:
    return x.sin() if isinstance(x, CountingScalar) else math.sin(x)


def scalar_cos(x: Scalar) -> Scalar:
    return x.cos() if isinstance(x, CountingScalar) else math.cos(x)


def scalar_value(x: Scalar) -> float:
    return x.value if isinstance(x, CountingScalar) else float(x)
