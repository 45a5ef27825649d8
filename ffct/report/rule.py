"""The verdict rule: a verdict, the numbers it follows from, and each class's formula.

A :class:`Verdict` is one of three words (:data:`VERDICTS`) with its reason and the
numbers it was reached from; :func:`judge` is the one function that decides the word
from those numbers, by the formula of the verdict's class (:data:`RULES`, which the
report prints and docs/reproduction.md repeats). A verdict whose word does not
follow from its numbers is refused when it is built. The functions that make
verdicts from a section's results are in :mod:`ffct.report.verdicts`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ffct.errors import AnalysisError

__all__ = ["ABOUT_FACTOR", "DIFFERS", "FLAT_RELATIVE", "HOLDS", "IN_PART", "LIMIT_SLOPE",
           "ORDER_RATIO", "PART_RELATIVE", "ROUNDOFF", "RULES", "SAMPLES_DIFFER",
           "SAMPLES_HOLD", "SCORES", "VERDICTS", "Verdict", "ZERO_RELATIVE", "Z95", "judge"]

HOLDS = "holds"
IN_PART = "holds in part"
DIFFERS = "differs"
#: The three verdicts, strongest first.
VERDICTS = (HOLDS, IN_PART, DIFFERS)
#: The score of each verdict in a compound claim's ``ours`` (rule ``parts``).
SCORES: Mapping[str, float] = MappingProxyType({HOLDS: 1.0, IN_PART: 0.5, DIFFERS: 0.0})

#: "Zero" relative to the ablation: the precision the open-loop analysis certifies
#: (its affinity tolerance, :func:`ffct.analysis.open_loop.open_loop_error`).
ZERO_RELATIVE = 1e-8
#: Absolute round-off floor of a "zero" acceleration [m/s^2] (or a dimensionless T
#: entry): double-precision dynamics of O(1) quantities agree to ~1e-15.
ROUNDOFF = 1e-12
#: A quantity claimed to vanish that is reduced to at most this share of the
#: ablation's holds in part (most of it does cancel).
PART_RELATIVE = 0.1
#: Shares of random samples at or above which a statement holds, at or below which it
#: differs.
SAMPLES_HOLD, SAMPLES_DIFFER = 0.95, 0.05
#: The standard normal quantile of a two-sided 95% interval (Wilson score interval).
Z95 = 1.959963984540054
#: "About X": within this factor of X.
ABOUT_FACTOR = 2.0
#: "An order of magnitude": a ratio that rounds to 10 or more on a log scale.
ORDER_RATIO = math.sqrt(10.0)
#: A limit "tends to zero" when the log-log slope over the last decade is at most this.
LIMIT_SLOPE = -0.5
#: A change smaller than this share of the curve's largest value is no decrease (flat).
FLAT_RELATIVE = 1e-3

#: Each rule's formula: from a record's numbers to its verdict (the report prints
#: these; docs/reproduction.md repeats them). "Entry by entry" rules: each entry of
#: ``ours`` is checked; the claim holds when every entry passes, differs when none
#: does, holds in part otherwise; a missing entry (NaN, JSON null) does not pass.
RULES: Mapping[str, str] = MappingProxyType({
    "values": "a number or matrix the paper prints, entry by entry: an entry passes when "
              "|ours - paper_value| <= tolerance, the tolerance being half a unit of the "
              "paper's last printed digit plus a model band (for the Table 1 robot: the "
              "change of that entry when every number of Table 1 moves by half a unit of "
              "its own last digit, one at a time, changes added)",
    "bound": "a bound (\"within 1%\"), entry by entry: an entry passes when ours <= "
             "tolerance (the limit)",
    "range": "a bound over a range of a parameter, entry by entry over the sampled "
             "parameter values x inside the claimed range paper_value = [low, high]: a "
             "point passes when ours <= tolerance",
    "zero": f"a quantity claimed to be zero: holds when |ours| <= tolerance[0] = max("
            f"{ZERO_RELATIVE:g} x reference, {ROUNDOFF:g}) (the analysis' precision relative "
            f"to the ablation's magnitude, or round-off), holds in part when |ours| <= "
            f"tolerance[1] = {PART_RELATIVE:g} x reference, differs otherwise",
    "count": "an integer (operation counts), entry by entry: an entry passes when "
             "|ours - paper_value| <= tolerance (= 0)",
    "samples": f"a statement tested on n random samples, true in `successes`: ours = "
               f"estimate = successes / n; holds when ours >= tolerance[0] = "
               f"{SAMPLES_HOLD:g}, differs when ours <= tolerance[1] = {SAMPLES_DIFFER:g}, in "
               f"part between; ci95 is the Wilson score interval of the share (z = {Z95})",
    "less": "one quantity below another, entry by entry: an entry passes when ours < "
            "tolerance (the other quantity)",
    "above": "one quantity above another, entry by entry: an entry passes when ours > "
             "tolerance (the other quantity)",
    "about": f"a magnitude given in words (\"about 5 mm\"), entry by entry: an entry passes "
             f"when paper_value / tolerance <= ours <= paper_value x tolerance (tolerance = "
             f"{ABOUT_FACTOR:g})",
    "alike": "results called indistinguishable, entry by entry: ours is the difference "
             "|a - b| of the two results, and an entry passes when ours < tolerance (the "
             "resolution that could have told them apart)",
    "order": f"\"an order of magnitude\", entry by entry: a ratio passes when ours >= "
             f"tolerance = {ORDER_RATIO:.6g} (10 on a log scale)",
    "limit": f"a limit (\"tends to zero\"): ours are |y| at increasing x (the last decade, "
             f"or two points), each floored at {ROUNDOFF:g} x ours[0]; the curve decreases "
             "when every ours[i+1] <= ours[i] and ours[-1] < ours[0]; s is the "
             "least-squares slope of log10(ours) against log10(x); holds when it decreases "
             f"and s <= tolerance (= {LIMIT_SLOPE:g}), in part when it decreases with s > "
             "tolerance, differs otherwise",
    "decrease": f"a quantity claimed to decrease as a parameter grows: ours are its values "
                f"at increasing x; holds when ours[-1] < ours[0] - tolerance x max(|ours|) "
                f"(tolerance = {FLAT_RELATIVE:g}: a flat curve does not decrease), differs "
                "otherwise",
    "parts": "a claim of several parts, each a record judged by its own rule: ours lists "
             "the parts' scores (holds 1, in part 0.5, differs 0); holds when every part "
             "holds, differs when every part differs, in part otherwise",
})

_Number = float | int
_Numbers = _Number | tuple[_Number, ...] | None


def _clean(x: object) -> _Numbers:
    """A number or a flat tuple of numbers as Python floats (ints kept)."""
    if x is None:
        return None
    a = np.asarray(x)
    if a.ndim == 0:
        v = a.item()
        return v if isinstance(v, int) and not isinstance(v, bool) else float(v)
    return tuple(v if isinstance(v, int) and not isinstance(v, bool) else float(v)
                 for v in (a.ravel().tolist()))


@dataclass(frozen=True)
class Verdict:
    """A verdict, the numbers it was reached from and the reason.

    Attributes:
        word: One of :data:`VERDICTS`; must follow from the numbers by :func:`judge`.
        reason: Why, with the numbers and the tolerance.
        rule: The tolerance class (a key of :data:`RULES`).
        paper_value: The paper's number(s), or ``None`` where it gives none.
        ours: Our number(s) (for rule ``parts`` the parts' scores).
        tolerance: The tolerance (one per entry or one for all; for ``bound`` the limit).
        units: Units of ``ours``, and what it is.
        x: Parameter values of ``ours`` (rules ``range``, ``limit``, ``decrease``).
        reference: What ``ours`` is compared with, where the tolerance derives from it
            (rule ``zero``: the ablation's magnitude).
        n: Number of samples (rule ``samples``).
        successes: Samples where the statement is true (rule ``samples``).
        ci95: Wilson 95% interval of the share (rule ``samples``).
        parts: Named part verdicts (rule ``parts``).
    """

    word: str
    reason: str
    rule: str
    paper_value: _Numbers = None
    ours: _Numbers = None
    tolerance: _Numbers = None
    units: str = ""
    x: tuple[float, ...] | None = None
    reference: float | None = None
    n: int | None = None
    successes: int | None = None
    ci95: tuple[float, float] | None = None
    parts: tuple[tuple[str, Verdict], ...] = ()

    def __post_init__(self) -> None:
        """Validate the word and the rule, and that the word follows from the numbers."""
        if self.word not in VERDICTS:
            raise AnalysisError(f"verdict {self.word!r}; verdicts are: {', '.join(VERDICTS)}")
        if self.rule not in RULES:
            raise AnalysisError(f"verdict rule {self.rule!r}; rules are: {', '.join(RULES)}")
        derived = judge(self)
        if derived != self.word:
            raise AnalysisError(f"verdict {self.word!r} does not follow from its numbers by "
                                f"rule {self.rule!r}, which gives {derived!r}")

    def __str__(self) -> str:
        return self.word

    @property
    def holds(self) -> bool:
        """Whether the claim holds fully."""
        return self.word == HOLDS

    @property
    def estimate(self) -> float | None:
        """The share of samples where the statement is true (rule ``samples``)."""
        return None if self.n is None else float(self.ours)  # type: ignore[arg-type]


def _entries(x: _Numbers) -> np.ndarray:
    return np.atleast_1d(np.asarray(x if x is not None else np.nan, dtype=float)).ravel()


def _of(ok: np.ndarray) -> str:
    n, total = int(np.sum(ok)), int(np.size(ok))
    return HOLDS if n == total else DIFFERS if n == 0 else IN_PART


def _passes(v: Verdict) -> np.ndarray:
    """Entry-by-entry pass of the comparison rules (NaN never passes)."""
    o = _entries(v.ours)
    t = np.broadcast_to(_entries(v.tolerance), o.shape)
    if v.rule in ("values", "count"):
        p = np.broadcast_to(_entries(v.paper_value), o.shape)
        return np.abs(o - p) <= t
    if v.rule in ("bound", "range"):
        return o <= t
    if v.rule in ("less", "alike"):
        return o < t
    if v.rule == "above":
        return o > t
    if v.rule == "order":
        return o >= t
    if v.rule == "about":
        p = np.broadcast_to(_entries(v.paper_value), o.shape)
        return (o >= p / t) & (o <= p * t)
    raise AnalysisError(f"rule {v.rule!r} is not judged entry by entry")


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of log10(y) against log10(x)."""
    lx, ly = np.log10(x), np.log10(y)
    dx = lx - lx.mean()
    return float(np.sum(dx * (ly - ly.mean())) / np.sum(dx * dx))


def _limit_word(x: np.ndarray, ours: np.ndarray, tol: float) -> tuple[str, float]:
    """Word and log-log slope of a ``limit`` curve."""
    y = np.abs(np.asarray(ours, dtype=float))
    y = np.maximum(y, ROUNDOFF * y[0])
    slope = _slope(np.asarray(x, dtype=float), y)
    decreasing = bool(np.all(np.diff(y) <= 0) and y[-1] < y[0])
    return (HOLDS if decreasing and slope <= tol else IN_PART if decreasing else DIFFERS), slope


def judge(v: Verdict) -> str:
    """The word that a verdict's numbers give by its rule (the formulas of :data:`RULES`).

    Raises:
        AnalysisError: The numbers a rule needs are missing.
    """
    if v.rule == "parts":
        if not v.parts:
            raise AnalysisError("a 'parts' verdict needs at least one part")
        words = [p.word for _, p in v.parts]
        if tuple(SCORES[w] for w in words) != tuple(_entries(v.ours).tolist()):
            raise AnalysisError("a 'parts' verdict's ours must be its parts' scores")
        return HOLDS if all(w == HOLDS for w in words) else DIFFERS if all(
            w == DIFFERS for w in words) else IN_PART
    if v.ours is None or v.tolerance is None:
        raise AnalysisError(f"a {v.rule!r} verdict needs ours and a tolerance")
    if v.rule == "zero":
        a, (hold, part) = abs(float(v.ours)), _entries(v.tolerance)  # type: ignore[arg-type]
        return HOLDS if a <= hold else IN_PART if a <= part else DIFFERS
    if v.rule == "samples":
        est, (hold, differ) = float(v.ours), _entries(v.tolerance)  # type: ignore[arg-type]
        return HOLDS if est >= hold else DIFFERS if est <= differ else IN_PART
    if v.rule == "limit":
        if v.x is None:
            raise AnalysisError("a 'limit' verdict needs x")
        return _limit_word(np.asarray(v.x), _entries(v.ours),
                           float(v.tolerance))[0]  # type: ignore[arg-type]
    if v.rule == "decrease":
        y = _entries(v.ours)
        tol = float(v.tolerance)  # type: ignore[arg-type]
        return HOLDS if y[-1] < y[0] - tol * float(np.max(np.abs(y))) else DIFFERS
    return _of(_passes(v))
