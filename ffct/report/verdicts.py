"""The report's one verdict rule: every claim is judged by a function of this module.

A verdict is one of three words, with the reason it was reached:

- **holds**: our number satisfies the claim within the tolerance of its class;
- **holds in part**: it does on a strict, non-empty part (some entries of a matrix,
  a sub-range of a range, between 5% and 95% of random samples, some parts of a
  compound claim), or a quantity claimed to be zero is reduced but not zero;
- **differs**: it does not.

Tolerance classes, one function each (:data:`RULES` states them in words, for the
report's header):

- :func:`values`: a number or matrix the paper prints. Each entry agrees if
  ``|ours - paper| <= half a unit of the paper's last printed digit + band``, the
  band being what the model's own uncertainty allows (for the Table 1 robot, what
  Table 1's rounding can move each entry,
  :func:`ffct.analysis.table1.printed_precision_band`).
- :func:`bound`: a bound at one point ("within 1%").
- :func:`over_range`: a bound claimed over a range of a parameter.
- :func:`is_zero`: a quantity claimed to vanish, against the size of what it
  would be without the claimed cause (an ablation) and an absolute round-off floor.
- :func:`count`: an integer (operation counts): equal or not.
- :func:`fraction`: a statement tested on random samples.
- :func:`less`: one quantity below another.
- :func:`about`: a magnitude the paper gives in words ("about 5 mm").
- :func:`alike`: two results the paper calls indistinguishable.
- :func:`order_of_magnitude`: a saving "of an order of magnitude".
- :func:`tends_to_zero`: a limit.
- :func:`share`: a statement over named parts (every entry decreases).
- :func:`combine`: a compound claim.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ffct.errors import AnalysisError

__all__ = [
    "DIFFERS",
    "HOLDS",
    "IN_PART",
    "RULES",
    "VERDICTS",
    "Verdict",
    "about",
    "alike",
    "bound",
    "combine",
    "count",
    "falls_with",
    "fraction",
    "is_zero",
    "less",
    "order_of_magnitude",
    "over_range",
    "share",
    "tends_to_zero",
    "values",
]

HOLDS = "holds"
IN_PART = "holds in part"
DIFFERS = "differs"
#: The three verdicts, strongest first.
VERDICTS = (HOLDS, IN_PART, DIFFERS)

#: "Zero" relative to the ablation: the precision the open-loop analysis certifies
#: (its affinity tolerance, :func:`ffct.analysis.open_loop.open_loop_error`).
ZERO_RELATIVE = 1e-8
#: Absolute round-off floor of a "zero" acceleration [m/s^2] (or a dimensionless T
#: entry): double-precision dynamics of O(1) quantities agree to ~1e-15.
ROUNDOFF = 1e-12
#: A quantity claimed to vanish that is reduced below this share of the ablation's
#: holds in part (most of it does cancel).
PART_RELATIVE = 0.1
#: Shares of random samples at or above which a statement holds, at or below which it
#: differs.
SAMPLES_HOLD, SAMPLES_DIFFER = 0.95, 0.05
#: "About X": within this factor of X.
ABOUT_FACTOR = 2.0
#: "An order of magnitude": a ratio that rounds to 10 or more on a log scale.
ORDER_RATIO = math.sqrt(10.0)
#: A limit "tends to zero" when the log-log slope over the last decade is at most this.
LIMIT_SLOPE = -0.5

#: The rule of each tolerance class, in words, for the report's header.
RULES: Mapping[str, str] = MappingProxyType({
    "values": "a number or matrix the paper prints: each entry agrees when |ours - paper| "
              "<= half a unit of the paper's last printed digit + a model band (for the "
              "Table 1 robot: the change of that entry when every number of Table 1 moves "
              "by half a unit of its own last digit, one at a time, changes added); holds "
              "when every entry agrees, in part when some do",
    "bound": "a bound at one point (\"within 1%\"): holds when ours is within it",
    "range": "a bound over a range of a parameter: holds over the whole claimed range, in "
             "part on a strict sub-range (the largest one is given)",
    "zero": f"a quantity claimed to be zero: holds when |ours| <= {ZERO_RELATIVE:g} x the "
            f"ablation's (the analysis' precision) or <= {ROUNDOFF:g} (round-off), in part "
            f"when below {PART_RELATIVE:g} x the ablation's",
    "count": "an integer (operation counts): holds when equal",
    "samples": f"a statement over random samples: holds when true in >= "
               f"{SAMPLES_HOLD:.0%} of them, differs when in <= {SAMPLES_DIFFER:.0%}, in "
               "part between",
    "less": "one quantity below another: holds when it is",
    "about": f"a magnitude given in words (\"about 5 mm\"): holds within a factor "
             f"{ABOUT_FACTOR:g}",
    "alike": "results called indistinguishable: holds when they differ by less than the "
             "resolution that could have told them apart",
    "order": f"\"an order of magnitude\": a ratio >= {ORDER_RATIO:.2f} (10 on a log scale)",
    "limit": f"a limit (\"tends to\"): holds when the log-log slope over the last decade "
             f"is <= {LIMIT_SLOPE:g}, in part when decreasing more slowly",
    "parts": "a statement over named parts, and compound claims: holds when every part "
             "holds, in part when some do",
})


@dataclass(frozen=True)
class Verdict:
    """A verdict and the reason it was reached.

    Attributes:
        word: One of :data:`VERDICTS`.
        reason: Why, with the numbers and the tolerance.
        rule: The tolerance class (a key of :data:`RULES`).
    """

    word: str
    reason: str
    rule: str

    def __post_init__(self) -> None:
        """Validate the word and the rule."""
        if self.word not in VERDICTS:
            raise AnalysisError(f"verdict {self.word!r}; verdicts are: {', '.join(VERDICTS)}")
        if self.rule not in RULES:
            raise AnalysisError(f"verdict rule {self.rule!r}; rules are: {', '.join(RULES)}")

    def __str__(self) -> str:
        return self.word

    @property
    def holds(self) -> bool:
        """Whether the claim holds fully."""
        return self.word == HOLDS


def _of(ok: int, total: int) -> str:
    return HOLDS if ok == total else DIFFERS if ok == 0 else IN_PART


def _g(x: float) -> str:
    return f"{x:.4g}"


def values(ours: object, paper: object, *, decimals: int, band: object = 0.0,
           names: Sequence[str] | None = None) -> Verdict:
    """A printed number or matrix, entry by entry (rule ``values``).

    Args:
        ours: Our value(s).
        paper: The paper's, as printed.
        decimals: Decimals the paper prints (3 for "1.004").
        band: Model band [same unit], scalar or per entry.
        names: Entry names for the reason (default ``e0, e1, ...``).
    """
    o = np.atleast_1d(np.asarray(ours, dtype=float)).ravel()
    p = np.atleast_1d(np.asarray(paper, dtype=float)).ravel()
    if o.shape != p.shape:
        raise AnalysisError(f"values: ours has {o.size} entries, the paper {p.size}")
    b = np.broadcast_to(np.asarray(band, dtype=float).ravel() if np.ndim(band) else
                        np.asarray(band, dtype=float), o.shape)
    tol = 0.5 * 10.0 ** (-decimals) + b
    diff = np.abs(o - p)
    ok = diff <= tol
    labels = list(names) if names is not None else [f"e{i}" for i in range(o.size)]
    worst = int(np.argmax(diff - tol))
    reason = (f"{int(ok.sum())} of {o.size} entries within tolerance; worst "
              f"{labels[worst]}: |{_g(o[worst])} - {_g(p[worst])}| = {_g(diff[worst])} "
              f"{'<=' if ok[worst] else '>'} {_g(tol[worst])} (print {_g(0.5 * 10.0 ** -decimals)}"
              f" + band {_g(b[worst])})")
    return Verdict(_of(int(ok.sum()), o.size), reason, "values")


def bound(ours: float, limit: float, what: str = "value") -> Verdict:
    """``ours <= limit`` at one point (rule ``bound``)."""
    ok = float(ours) <= float(limit)
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {_g(ours)} {'<=' if ok else '>'} {_g(limit)}", "bound")


def over_range(x: Sequence[float] | np.ndarray, ok: Sequence[bool] | np.ndarray,
               claimed: tuple[float, float], what: str = "parameter") -> Verdict:
    """A statement claimed for every ``x`` in ``claimed`` (rule ``range``).

    Args:
        x: Sampled parameter values (increasing).
        ok: Whether the statement is true at each.
        claimed: The claimed range (inclusive).
        what: The parameter's name, for the reason.
    """
    xs = np.asarray(x, dtype=float)
    good = np.asarray(ok, dtype=bool)
    inside = (xs >= claimed[0] * (1 - 1e-12)) & (xs <= claimed[1] * (1 + 1e-12))
    if not inside.any():
        raise AnalysisError(f"over_range: no sample of {what} in the claimed range {claimed}")
    xs, good = xs[inside], good[inside]
    if good.all():
        return Verdict(HOLDS, f"true at all {xs.size} sampled {what} values "
                              f"{_g(xs[0])}..{_g(xs[-1])}", "range")
    if not good.any():
        return Verdict(DIFFERS, f"false at all {xs.size} sampled {what} values", "range")
    best, start = (0, 0), None
    for i, g in enumerate([*good, False]):
        if g and start is None:
            start = i
        elif not g and start is not None:
            if i - start > best[1] - best[0]:
                best = (start, i)
            start = None
    lo, hi = xs[best[0]], xs[best[1] - 1]
    return Verdict(IN_PART, f"true for {what} {_g(lo)}..{_g(hi)} of the claimed "
                            f"{_g(claimed[0])}..{_g(claimed[1])} ({int(good.sum())} of "
                            f"{xs.size} samples)", "range")


def is_zero(ours: float, reference: float, floor: float = ROUNDOFF,
            what: str = "value") -> Verdict:
    """A quantity claimed to be zero (rule ``zero``).

    Args:
        ours: Its magnitude.
        reference: The magnitude without the claimed cause (an ablation), or the
            scale of the quantity (1 for a deviation of T from the identity).
        floor: Absolute round-off floor.
        what: The quantity's name, for the reason.
    """
    a, r = abs(float(ours)), abs(float(reference))
    ratio = a / r if r > 0 else math.inf
    if a <= max(ZERO_RELATIVE * r, floor):
        return Verdict(HOLDS, f"{what} {_g(a)}: zero to {_g(max(ZERO_RELATIVE * r, floor))}",
                       "zero")
    if ratio <= PART_RELATIVE:
        return Verdict(IN_PART, f"{what} {_g(a)} is {ratio:.2%} of the reference {_g(r)}: "
                                "reduced, not zero", "zero")
    return Verdict(DIFFERS, f"{what} {_g(a)} is {ratio:.2%} of the reference {_g(r)}", "zero")


def count(ours: int, paper: int, what: str = "count") -> Verdict:
    """An integer the paper prints (rule ``count``)."""
    ok = int(ours) == int(paper)
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {ours} {'=' if ok else '!='} {paper}"
                   + ("" if ok else f" (off by {int(ours) - int(paper):+d})"), "count")


def fraction(true: int, total: int, what: str = "samples") -> Verdict:
    """A statement tested on ``total`` random samples, true in ``true`` (rule ``samples``)."""
    if total <= 0 or not 0 <= true <= total:
        raise AnalysisError(f"fraction: need 0 <= true <= total, total > 0; got {true}, {total}")
    f = true / total
    word = HOLDS if f >= SAMPLES_HOLD else DIFFERS if f <= SAMPLES_DIFFER else IN_PART
    return Verdict(word, f"true in {true} of {total} {what} ({f:.0%})", "samples")


def less(ours: float, other: float, what: str = "value", than: str = "the other") -> Verdict:
    """``ours < other`` (rule ``less``)."""
    ok = float(ours) < float(other)
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {_g(ours)} {'<' if ok else '>='} {than} {_g(other)}", "less")


def about(ours: object, paper: object, names: Sequence[str] | None = None) -> Verdict:
    """Magnitudes the paper gives in words, entry by entry (rule ``about``)."""
    o = np.atleast_1d(np.asarray(ours, dtype=float)).ravel()
    p = np.atleast_1d(np.asarray(paper, dtype=float)).ravel()
    if o.shape != p.shape:
        raise AnalysisError(f"about: ours has {o.size} entries, the paper {p.size}")
    ok = (o >= p / ABOUT_FACTOR) & (o <= p * ABOUT_FACTOR)
    labels = list(names) if names is not None else [f"e{i}" for i in range(o.size)]
    parts = [f"{n} {_g(a)} vs {_g(b)} ({'within' if g else 'outside'} x{ABOUT_FACTOR:g})"
             for n, a, b, g in zip(labels, o, p, ok, strict=True)]
    return Verdict(_of(int(ok.sum()), o.size), "; ".join(parts), "about")


def alike(a: object, b: object, resolution: object, what: str = "results") -> Verdict:
    """Two results called indistinguishable, against a resolution (rule ``alike``)."""
    d = np.abs(np.atleast_1d(np.asarray(a, float)) - np.atleast_1d(np.asarray(b, float)))
    res = np.broadcast_to(np.asarray(resolution, float), d.shape)
    ok = d < res
    return Verdict(_of(int(ok.sum()), d.size),
                   f"{what} differ by {', '.join(_g(x) for x in d)} against a resolution "
                   f"of {', '.join(_g(x) for x in res)}", "alike")


def order_of_magnitude(ratio: float, what: str = "ratio") -> Verdict:
    """A saving "of an order of magnitude" (rule ``order``)."""
    ok = float(ratio) >= ORDER_RATIO
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {ratio:.3g}x {'>=' if ok else '<'} {ORDER_RATIO:.3g}x", "order")


def tends_to_zero(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray,
                  what: str = "value") -> Verdict:
    """``y -> 0`` as ``x`` grows, judged on the last decade of ``x`` (rule ``limit``)."""
    xs, ys = np.asarray(x, dtype=float), np.abs(np.asarray(y, dtype=float))
    top = xs >= xs[-1] / 10.0 * (1 - 1e-12)
    if top.sum() < 2 or not np.all(ys[top] > 0):
        raise AnalysisError(f"tends_to_zero: need >= 2 positive samples of {what} over the "
                            "last decade")
    slope = float(np.polyfit(np.log10(xs[top]), np.log10(ys[top]), 1)[0])
    decreasing = bool(np.all(np.diff(ys[top]) <= 0))
    word = HOLDS if decreasing and slope <= LIMIT_SLOPE else IN_PART if decreasing else DIFFERS
    return Verdict(word, f"{what} {_g(ys[top][0])} -> {_g(ys[-1])} over the last decade, "
                         f"log-log slope {slope:.2f}", "limit")


def falls_with(reference: float, limit: float, factor: float,
               what: str = "value") -> Verdict:
    """``y -> 0`` in a limit, from two points ``factor`` apart (rule ``limit``).

    The log-log slope between ``|y| = reference`` and ``|y| = limit`` (the value
    ``factor`` times further towards the limit, e.g. a body ``factor`` times heavier)
    is judged like :func:`tends_to_zero`'s.
    """
    r, y, k = abs(float(reference)), abs(float(limit)), float(factor)
    if not (r > 0 and k > 1):
        raise AnalysisError(f"falls_with: need a positive reference and a factor > 1, got "
                            f"{reference!r}, {factor!r}")
    slope = math.log10(max(y, ROUNDOFF * r) / r) / math.log10(k)
    word = HOLDS if slope <= LIMIT_SLOPE else IN_PART if y < r else DIFFERS
    return Verdict(word, f"{what} {_g(r)} -> {_g(y)} over a factor {_g(k)}, log-log slope "
                         f"{slope:.2f}", "limit")


def share(parts: Mapping[str, bool], what: str = "parts") -> Verdict:
    """A statement over named parts (rule ``parts``)."""
    if not parts:
        raise AnalysisError("share: no parts")
    true = [k for k, v in parts.items() if v]
    false = [k for k, v in parts.items() if not v]
    reason = f"true for {', '.join(true) or 'no ' + what}"
    if false:
        reason += f"; not for {', '.join(false)}"
    return Verdict(_of(len(true), len(parts)), reason, "parts")


def combine(**parts: Verdict) -> Verdict:
    """A compound claim: holds when every part holds, differs when every part differs."""
    if not parts:
        raise AnalysisError("combine: no parts")
    words = [v.word for v in parts.values()]
    word = HOLDS if all(w == HOLDS for w in words) else DIFFERS if all(
        w == DIFFERS for w in words) else IN_PART
    return Verdict(word, "; ".join(f"{k}: {v.word} ({v.reason})" for k, v in parts.items()),
                   "parts")
