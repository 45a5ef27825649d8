"""The report's one verdict rule: every claim is judged by a function of this module.

A verdict is one of three words, with the reason it was reached:

- **holds**: our number satisfies the claim within the tolerance of its class;
- **holds in part**: it does on a strict, non-empty part (some entries of a matrix,
  some points of a range, between 5% and 95% of random samples, some parts of a
  compound claim), or a quantity claimed to be zero is reduced but not zero;
- **differs**: it does not.

Every :class:`~ffct.report.rule.Verdict` carries the numbers it was reached from (``paper_value``,
``ours``, ``tolerance`` and, for some rules, ``x``, ``reference`` or the sample
counts), and its word must follow from them by :func:`judge`: a verdict whose word
does not is refused when it is built (:mod:`ffct.report.rule`). The report writes those numbers to
``claims.json``, so that code written independently of ffct can re-apply the rule
(docs/reproduction.md gives each rule's formula; :data:`RULES` states them, the
report prints them at its top).

Tolerance classes, one function each:

- :func:`values`: a number or matrix the paper prints (half a unit of its last
  printed digit plus what the model's own uncertainty allows).
- :func:`bound`: a bound at one point ("within 1%").
- :func:`over_range`: a bound claimed over a range of a parameter.
- :func:`is_zero`: a quantity claimed to vanish, against the size of what it
  would be without the claimed cause (an ablation) and an absolute round-off floor.
- :func:`count`: an integer (operation counts): equal or not.
- :func:`fraction`: a statement tested on random samples (with a Wilson 95% interval).
- :func:`less` / :func:`above`: one quantity below / above another.
- :func:`about`: a magnitude the paper gives in words ("about 5 mm").
- :func:`alike`: two results the paper calls indistinguishable.
- :func:`order_of_magnitude`: a saving "of an order of magnitude".
- :func:`tends_to_zero` / :func:`falls_with`: a limit.
- :func:`decrease`: a quantity claimed to decrease as a parameter grows.
- :func:`combine`: a compound claim, or the parts of one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ffct.errors import AnalysisError
from ffct.report.rule import (
    ABOUT_FACTOR,
    DIFFERS,
    FLAT_RELATIVE,
    HOLDS,
    IN_PART,
    LIMIT_SLOPE,
    ORDER_RATIO,
    PART_RELATIVE,
    ROUNDOFF,
    RULES,
    SAMPLES_DIFFER,
    SAMPLES_HOLD,
    SCORES,
    VERDICTS,
    Z95,
    ZERO_RELATIVE,
    Verdict,
    _clean,
    _limit_word,
    _of,
    judge,
)

__all__ = [
    "DIFFERS",
    "HOLDS",
    "IN_PART",
    "RULES",
    "VERDICTS",
    "Verdict",
    "about",
    "above",
    "alike",
    "bound",
    "combine",
    "count",
    "decrease",
    "falls_with",
    "fraction",
    "is_zero",
    "judge",
    "less",
    "order_of_magnitude",
    "over_range",
    "tends_to_zero",
    "values",
    "wilson_interval",
]

def _g(x: float) -> str:
    return f"{x:.4g}"


def values(ours: object, paper: object, *, decimals: int, band: object = 0.0,
           names: Sequence[str] | None = None, units: str = "") -> Verdict:
    """A printed number or matrix, entry by entry (rule ``values``).

    Args:
        ours: Our value(s).
        paper: The paper's, as printed.
        decimals: Decimals the paper prints (3 for "1.004").
        band: Model band [same unit], scalar or per entry.
        names: Entry names for the reason (default ``e0, e1, ...``).
        units: Units of the entries.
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
    return Verdict(_of(ok), reason, "values", _clean(p), _clean(o), _clean(tol), units)


def bound(ours: float, limit: float, what: str = "value", *, paper: float | None = None,
          units: str = "", reference: float | None = None) -> Verdict:
    """``ours <= limit`` (rule ``bound``).

    Args:
        ours: Our value.
        limit: The bound.
        what: The quantity's name, for the reason.
        paper: The paper's value of the quantity, where it gives one.
        units: Units of ``ours``.
        reference: The quantity the limit is derived from, where it is (recorded).
    """
    ok = float(ours) <= float(limit)
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {_g(ours)} {'<=' if ok else '>'} {_g(limit)}", "bound",
                   _clean(paper), _clean(ours), _clean(limit), units,
                   reference=None if reference is None else float(reference))


def over_range(x: Sequence[float] | np.ndarray, ours: Sequence[float] | np.ndarray,
               limit: float, claimed: tuple[float, float], what: str = "parameter",
               units: str = "") -> Verdict:
    """``ours <= limit`` claimed for every ``x`` in ``claimed`` (rule ``range``).

    Only the samples inside the claimed range are judged and recorded.

    Args:
        x: Sampled parameter values (increasing).
        ours: The quantity at each (NaN: not computed, does not pass).
        limit: The bound.
        claimed: The claimed range (inclusive, to a relative 1e-12).
        what: The parameter's name, for the reason.
        units: Units of ``ours`` (and what ``x`` is).
    """
    xs = np.asarray(x, dtype=float)
    ys = np.asarray(ours, dtype=float)
    inside = (xs >= claimed[0] * (1 - 1e-12)) & (xs <= claimed[1] * (1 + 1e-12))
    if not inside.any():
        raise AnalysisError(f"over_range: no sample of {what} in the claimed range {claimed}")
    xs, ys = xs[inside], ys[inside]
    good = ys <= limit
    if good.all():
        reason = f"true at all {xs.size} sampled {what} values {_g(xs[0])}..{_g(xs[-1])}"
    elif not good.any():
        reason = f"false at all {xs.size} sampled {what} values"
    else:
        best, start = (0, 0), None
        for i, g in enumerate([*good, False]):
            if g and start is None:
                start = i
            elif not g and start is not None:
                if i - start > best[1] - best[0]:
                    best = (start, i)
                start = None
        lo, hi = xs[best[0]], xs[best[1] - 1]
        reason = (f"true for {what} {_g(lo)}..{_g(hi)} of the claimed {_g(claimed[0])}.."
                  f"{_g(claimed[1])} ({int(good.sum())} of {xs.size} samples)")
    return Verdict(_of(good), reason, "range", _clean(claimed), _clean(ys), float(limit),
                   units, x=_clean(xs))  # type: ignore[arg-type]


def is_zero(ours: float, reference: float, floor: float = ROUNDOFF,
            what: str = "value", units: str = "") -> Verdict:
    """A quantity claimed to be zero (rule ``zero``).

    Args:
        ours: Its magnitude.
        reference: The magnitude without the claimed cause (an ablation), or the
            scale of the quantity (1 for a deviation of T from the identity).
        floor: Absolute round-off floor.
        what: The quantity's name, for the reason.
        units: Units of ``ours``.
    """
    a, r = abs(float(ours)), abs(float(reference))
    hold, part = max(ZERO_RELATIVE * r, float(floor)), PART_RELATIVE * r
    if a <= hold:
        word, reason = HOLDS, f"{what} {_g(a)}: zero to {_g(hold)}"
    elif a <= part:
        word, reason = IN_PART, (f"{what} {_g(a)} is {a / r:.2%} of the reference {_g(r)}: "
                                 "reduced, not zero")
    else:
        share = f"{a / r:.2%} of" if r > 0 else "against"
        word, reason = DIFFERS, f"{what} {_g(a)} is {share} the reference {_g(r)}"
    return Verdict(word, reason, "zero", 0.0, a, (hold, part), units, reference=r)


def count(ours: int, paper: int, what: str = "count") -> Verdict:
    """An integer the paper prints (rule ``count``)."""
    ok = int(ours) == int(paper)
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {ours} {'=' if ok else '!='} {paper}"
                   + ("" if ok else f" (off by {int(ours) - int(paper):+d})"), "count",
                   int(paper), int(ours), 0, "operations")


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial share (two-sided, ``z`` standard errors).

    ``(p + z^2/2n -+ z sqrt(p (1 - p)/n + z^2/4n^2)) / (1 + z^2/n)`` with ``p = k / n``,
    clipped to [0, 1].
    """
    if n <= 0 or not 0 <= successes <= n:
        raise AnalysisError(f"wilson_interval: need 0 <= successes <= n, n > 0; got "
                            f"{successes}, {n}")
    p, z2 = successes / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def fraction(true: int, total: int, what: str = "samples", units: str = "") -> Verdict:
    """A statement tested on ``total`` random samples, true in ``true`` (rule ``samples``).

    The share's Wilson 95% interval is recorded with it (:func:`wilson_interval`).
    """
    if total <= 0 or not 0 <= true <= total:
        raise AnalysisError(f"fraction: need 0 <= true <= total, total > 0; got {true}, {total}")
    f = true / total
    lo, hi = wilson_interval(int(true), int(total))
    word = HOLDS if f >= SAMPLES_HOLD else DIFFERS if f <= SAMPLES_DIFFER else IN_PART
    return Verdict(word, f"true in {true} of {total} {what} ({f:.0%}, 95% interval "
                         f"{lo:.0%}-{hi:.0%})", "samples", 1.0, f,
                   (SAMPLES_HOLD, SAMPLES_DIFFER), units or "share of samples",
                   n=int(total), successes=int(true), ci95=(lo, hi))


def less(ours: float, other: float, what: str = "value", than: str = "the other",
         units: str = "") -> Verdict:
    """``ours < other`` (rule ``less``)."""
    ok = float(ours) < float(other)
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {_g(ours)} {'<' if ok else '>='} {than} {_g(other)}", "less",
                   None, _clean(ours), _clean(other), units)


def above(ours: float, other: float, what: str = "value", than: str = "the other",
          units: str = "") -> Verdict:
    """``ours > other`` (rule ``above``)."""
    ok = float(ours) > float(other)
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {_g(ours)} {'>' if ok else '<='} {than} {_g(other)}", "above",
                   None, _clean(ours), _clean(other), units)


def about(ours: object, paper: object, names: Sequence[str] | None = None,
          units: str = "") -> Verdict:
    """Magnitudes the paper gives in words, entry by entry (rule ``about``)."""
    o = np.atleast_1d(np.asarray(ours, dtype=float)).ravel()
    p = np.atleast_1d(np.asarray(paper, dtype=float)).ravel()
    if o.shape != p.shape:
        raise AnalysisError(f"about: ours has {o.size} entries, the paper {p.size}")
    ok = (o >= p / ABOUT_FACTOR) & (o <= p * ABOUT_FACTOR)
    labels = list(names) if names is not None else [f"e{i}" for i in range(o.size)]
    parts = [f"{n} {_g(a)} vs {_g(b)} ({'within' if g else 'outside'} x{ABOUT_FACTOR:g})"
             for n, a, b, g in zip(labels, o, p, ok, strict=True)]
    return Verdict(_of(ok), "; ".join(parts), "about", _clean(p), _clean(o), ABOUT_FACTOR,
                   units)


def alike(a: object, b: object, resolution: object, what: str = "results",
          units: str = "") -> Verdict:
    """Two results called indistinguishable, against a resolution (rule ``alike``)."""
    d = np.abs(np.atleast_1d(np.asarray(a, float)) - np.atleast_1d(np.asarray(b, float)))
    res = np.broadcast_to(np.asarray(resolution, float), d.shape)
    ok = d < res
    return Verdict(_of(ok), f"{what} differ by {', '.join(_g(x) for x in d)} against a "
                            f"resolution of {', '.join(_g(x) for x in res)}", "alike",
                   _clean(np.zeros_like(d)), _clean(d), _clean(res), units)


def order_of_magnitude(ratio: float, what: str = "ratio", *,
                       paper: float | None = None) -> Verdict:
    """A saving "of an order of magnitude" (rule ``order``)."""
    ok = float(ratio) >= ORDER_RATIO
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {ratio:.3g}x {'>=' if ok else '<'} {ORDER_RATIO:.3g}x", "order",
                   _clean(paper), float(ratio), ORDER_RATIO, "ratio")


def tends_to_zero(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray,
                  what: str = "value", units: str = "") -> Verdict:
    """``y -> 0`` as ``x`` grows, judged on the last decade of ``x`` (rule ``limit``)."""
    xs, ys = np.asarray(x, dtype=float), np.abs(np.asarray(y, dtype=float))
    top = xs >= xs[-1] / 10.0 * (1 - 1e-12)
    if top.sum() < 2:
        raise AnalysisError(f"tends_to_zero: need >= 2 samples of {what} over the last decade")
    return _limit_verdict(xs[top], ys[top], what, units, "over the last decade")


def falls_with(reference: float, limit: float, factor: float,
               what: str = "value", units: str = "") -> Verdict:
    """``y -> 0`` in a limit, from two points ``factor`` apart (rule ``limit``).

    The log-log slope between ``|y| = reference`` at 1 and ``|y| = limit`` at
    ``factor`` (the value ``factor`` times further towards the limit, e.g. a body
    ``factor`` times heavier) is judged like :func:`tends_to_zero`'s.
    """
    r, y, k = abs(float(reference)), abs(float(limit)), float(factor)
    if not (r > 0 and k > 1):
        raise AnalysisError(f"falls_with: need a positive reference and a factor > 1, got "
                            f"{reference!r}, {factor!r}")
    return _limit_verdict(np.array([1.0, k]), np.array([r, y]), what, units,
                          f"over a factor {_g(k)}")


def _limit_verdict(x: np.ndarray, y: np.ndarray, what: str, units: str,
                   span: str) -> Verdict:
    word, slope = _limit_word(x, y, LIMIT_SLOPE)
    return Verdict(word, f"{what} {_g(y[0])} -> {_g(y[-1])} {span}, log-log slope "
                         f"{slope:.2f}", "limit", 0.0, _clean(y), LIMIT_SLOPE, units,
                   x=_clean(x))  # type: ignore[arg-type]


def decrease(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray,
             what: str = "value", units: str = "") -> Verdict:
    """``y`` claimed to decrease as ``x`` grows, last value against first (rule ``decrease``).

    A change smaller than :data:`FLAT_RELATIVE` of the largest ``|y|`` is flat, no
    decrease.
    """
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if xs.size < 2 or xs.shape != ys.shape:
        raise AnalysisError(f"decrease: need >= 2 samples of {what} with one x each")
    scale = float(np.max(np.abs(ys)))
    change = float(ys[-1] - ys[0])
    ok = ys[-1] < ys[0] - FLAT_RELATIVE * scale
    trend = ("decreases" if ok else "is flat" if abs(change) <= FLAT_RELATIVE * scale
             else "increases")
    return Verdict(HOLDS if ok else DIFFERS,
                   f"{what} {trend}: {_g(ys[0])} at {_g(xs[0])} to {_g(ys[-1])} at "
                   f"{_g(xs[-1])}", "decrease", None, _clean(ys), FLAT_RELATIVE, units,
                   x=_clean(xs))  # type: ignore[arg-type]


def combine(parts: Mapping[str, Verdict] | None = None, /, **named: Verdict) -> Verdict:
    """A compound claim, or the parts of one (rule ``parts``).

    Holds when every part holds, differs when every part differs, holds in part
    otherwise.

    Args:
        parts: Part verdicts by name (names may have spaces).
        **named: More parts, by keyword.
    """
    items = {**(parts or {}), **named}
    if not items:
        raise AnalysisError("combine: no parts")
    bad = [k for k, v in items.items() if not isinstance(v, Verdict)]
    if bad:
        raise AnalysisError(f"combine: parts {bad} are not verdicts of ffct.report.verdicts")
    words = [v.word for v in items.values()]
    word = HOLDS if all(w == HOLDS for w in words) else DIFFERS if all(
        w == DIFFERS for w in words) else IN_PART
    held = sum(w == HOLDS for w in words)
    return Verdict(word, f"{held} of {len(words)} parts hold; " + "; ".join(
        f"{k}: {v.word} ({v.reason})" for k, v in items.items()), "parts", None,
        tuple(SCORES[w] for w in words), None, "verdict scores", parts=tuple(items.items()))
