"""The report's verdict rule: each tolerance class against hand-computed verdicts."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import ffct.report
from ffct.errors import AnalysisError
from ffct.report import verdicts as V
from ffct.report.context import ReportContext

EQ16 = np.array([[1.004, 0.008], [0.003, 1.000]])


def test_values_uses_the_printed_precision_plus_the_band():
    ours = np.array([[1.0014, 0.0030], [0.0025, 1.0022]])
    # no band: only the print's half unit 0.0005 -> only T_yx (0.0005 off) agrees
    v = V.values(ours, EQ16, decimals=3)
    assert v.word == V.IN_PART and v.reason.startswith("1 of 4 entries")
    # band 0.002: tolerance 0.0025 -> T_yx (0.0005) and T_yy (0.0022) agree; T_xx (0.0026)
    # and T_xy (0.0050) do not
    v = V.values(ours, EQ16, decimals=3, band=0.002, names=["xx", "xy", "yx", "yy"])
    assert v.word == V.IN_PART and v.reason.startswith("2 of 4 entries")
    assert "worst xy: |0.003 - 0.008| = 0.005 > 0.0025" in v.reason
    assert V.values(ours, EQ16, decimals=3, band=0.005).word == V.HOLDS
    assert V.values([2.0], [1.0], decimals=1).word == V.DIFFERS
    # per-entry band; 4 printed decimals -> half unit 0.00005
    assert V.values([1.0001, 0.0], [1.0, 0.0054], decimals=4, band=[0.0, 0.006]).word == V.IN_PART
    with pytest.raises(AnalysisError, match="ours has 2 entries, the paper 1"):
        V.values([1.0, 2.0], [1.0], decimals=2)


def test_the_same_rule_judges_eq16_and_eq17_alike():
    """Worst entries 0.005 (Eq. 16) and 0.0054 (Eq. 17) outside, others inside: both in part."""
    eq17 = np.array([[1.0005, 0.0054], [0.0015, 1.0007]])
    ours16 = np.array([[1.0014, 0.0030], [0.0025, 1.0022]])
    ours17 = np.array([[1.0006, 0.0], [0.0, 1.0038]])
    v16 = V.values(ours16, EQ16, decimals=3, band=0.002)
    v17 = V.values(ours17, eq17, decimals=4, band=0.0042)
    assert v16.word == v17.word == V.IN_PART


def test_bound_and_less():
    assert V.bound(0.003, 0.01).word == V.HOLDS
    assert V.bound(0.0101, 0.01).word == V.DIFFERS
    assert V.less(0.0096, 0.0177).word == V.HOLDS
    assert V.less(0.0768, 0.0176).word == V.DIFFERS
    assert V.less(1.0, 1.0).word == V.DIFFERS  # "below" is strict


def test_over_range_holds_in_part_on_a_strict_sub_range():
    x = np.logspace(-3, 3, 7)  # 1e-3 .. 1e3
    dev = np.where(x >= 0.1, 0.02, 0.05)  # within 3% from 0.1 up
    v = V.over_range(x, dev, 0.03, (1e-3, 1e3), "factor")
    assert v.word == V.IN_PART
    assert v.reason == "true for factor 0.1..1000 of the claimed 0.001..1000 (5 of 7 samples)"
    assert V.over_range(x, np.full(7, 0.03), 0.03, (1e-3, 1e3)).word == V.HOLDS  # <= the bound
    assert V.over_range(x, np.full(7, 0.04), 0.03, (1e-3, 1e3)).word == V.DIFFERS
    assert V.over_range(x, [np.nan, *[0.0] * 6], 0.03, (1e-3, 1e3)).word == V.IN_PART
    # only the claimed range counts, and only it is recorded
    v = V.over_range(x, dev, 0.03, (0.1, 1e3))
    assert v.word == V.HOLDS and v.x == (0.1, 1.0, 10.0, 100.0, 1000.0) and v.ours == (0.02,) * 5
    assert v.paper_value == (0.1, 1000.0) and v.tolerance == 0.03
    # the largest true run is reported
    v = V.over_range(x, [0, 1, 0, 0, 0, 1, 0], 0.5, (1e-3, 1e3), "k")
    assert "k 0.1..10 of" in v.reason  # samples 0.1, 1, 10
    with pytest.raises(AnalysisError, match="no sample of k in the claimed range"):
        V.over_range(x, dev, 0.03, (1e4, 1e5), "k")


def test_is_zero_is_relative_to_the_ablation_with_a_round_off_floor():
    # f_NL kept 1.89e-4 against 1.92e-2 neglected: 0.98%, reduced but not zero
    v = V.is_zero(1.89e-4, 1.92e-2)
    assert v.word == V.IN_PART and "0.98%" in v.reason
    # the record: |ours|, the reference, and the two limits max(1e-8 r, 1e-12), 0.1 r
    assert (v.ours, v.reference, v.paper_value) == (1.89e-4, 1.92e-2, 0.0)
    assert v.tolerance == pytest.approx((1.92e-10, 1.92e-3), rel=1e-12)
    assert V.is_zero(1.9e-10, 1.92e-2).word == V.HOLDS  # below 1e-8 x 1.92e-2
    assert V.is_zero(5e-13, 0.0).word == V.HOLDS  # round-off floor
    assert V.is_zero(4.4e-16, 1.0).word == V.HOLDS
    assert V.is_zero(2e-3, 1.92e-2).word == V.DIFFERS  # 10.4%: not even mostly cancelled


def test_count_and_fraction():
    assert V.count(1794, 1794).word == V.HOLDS
    v = V.count(6120, 6132)
    assert v.word == V.DIFFERS and v.reason == "count 6120 != 6132 (off by -12)"
    assert V.fraction(95, 100).word == V.HOLDS
    v = V.fraction(78, 100)
    assert v.word == V.IN_PART and (v.n, v.successes, v.estimate) == (100, 78, 0.78)
    assert v.ci95 == V.wilson_interval(78, 100)
    assert V.fraction(5, 100).word == V.DIFFERS
    with pytest.raises(AnalysisError, match="need 0 <= true <= total"):
        V.fraction(3, 2)


def test_the_wilson_interval_against_hand_computed_values():
    # 5 of 10: centre 0.5, half width 1.96 sqrt(0.025 + 1.96^2/400) / (1 + 1.96^2/10)
    lo, hi = V.wilson_interval(5, 10)
    assert (lo, hi) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    # 0 of 10: [0, z^2/n / (1 + z^2/n)] = [0, 0.38415 / 1.38415]
    assert V.wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert V.wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    with pytest.raises(AnalysisError, match="need 0 <= successes <= n"):
        V.wilson_interval(1, 0)


def test_about_alike_order_and_limit():
    assert V.about(5.47, 5.0).word == V.HOLDS
    assert V.about([1.9, 5.3], [4.0, 10.0]).word == V.IN_PART  # 1.9 < 4 / 2
    assert V.about(11.0, 5.0).word == V.DIFFERS
    assert V.alike([5.466e-3, 1.769e-3], [5.463e-3, 1.770e-3], [4e-3, 10e-3]).word == V.HOLDS
    assert V.alike([0.0, 0.0], [5e-3, 0.0], [4e-3, 10e-3]).word == V.IN_PART
    assert V.order_of_magnitude(9.5).word == V.HOLDS
    assert V.order_of_magnitude(2.5).word == V.DIFFERS
    k = np.logspace(0, 3, 13)
    assert V.tends_to_zero(k, 1.0 / k).word == V.HOLDS  # slope -1
    assert V.tends_to_zero(k, k ** -0.2).word == V.IN_PART  # decreasing, slope -0.2
    assert V.tends_to_zero(k, np.ones_like(k) + k * 1e-3).word == V.DIFFERS
    assert V.tends_to_zero(k, np.ones_like(k)).word == V.DIFFERS  # flat: no limit
    v = V.tends_to_zero(k, 1.0 / k)  # the record keeps the last decade only
    assert v.x == tuple(k[k >= 100 * (1 - 1e-12)]) and v.tolerance == V.LIMIT_SLOPE
    # two points a factor 1e6 apart: slope log10(1e-8 / 1e-2) / 6 = -1, -1/6, +1/6
    assert V.falls_with(1e-2, 1e-8, 1e6).word == V.HOLDS
    assert "log-log slope -1.00" in V.falls_with(1e-2, 1e-8, 1e6).reason
    assert V.falls_with(1e-2, 1e-3, 1e6).word == V.IN_PART
    assert V.falls_with(1e-2, 1e-1, 1e6).word == V.DIFFERS


def test_decrease_and_above():
    x = np.logspace(-3, 3, 7)
    assert V.decrease(x, [3.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0]).word == V.HOLDS
    v = V.decrease(x, [1.0, 2.0, 3.0, 3.0, 3.0, 3.0, 3.0], "e")
    assert v.word == V.DIFFERS and v.reason == "e increases: 1 at 0.001 to 3 at 1000"
    # a change below 1e-3 of the largest value is flat, not a decrease
    assert V.decrease(x, [1.0, *[1.0] * 5, 1.0 - 5e-4]).word == V.DIFFERS
    assert V.decrease(x, [1.0, *[1.0] * 5, 1.0 - 2e-3]).word == V.HOLDS
    assert V.above(0.066, 1e-12).word == V.HOLDS
    assert V.above(1e-12, 1e-12).word == V.DIFFERS  # "above" is strict


def test_combine_scores_its_parts():
    h, d = V.bound(0, 1), V.bound(2, 1)
    p = V.is_zero(1.89e-4, 1.92e-2)  # in part
    assert V.combine(a=h, b=h).word == V.HOLDS
    v = V.combine({"the heavy body": h, "nominal masses": p})
    assert v.word == V.IN_PART and v.ours == (1.0, 0.5) and v.rule == "parts"
    assert [name for name, _ in v.parts] == ["the heavy body", "nominal masses"]
    assert V.combine(a=d, b=d).word == V.DIFFERS
    assert V.combine(a=p).word == V.IN_PART
    assert V.combine(a=h, b=d).reason.startswith("1 of 2 parts hold; a: holds")
    with pytest.raises(AnalysisError, match="no parts"):
        V.combine()


def test_a_verdict_is_one_of_three_words_from_a_named_rule():
    with pytest.raises(AnalysisError, match="verdicts are: holds, holds in part, differs"):
        V.Verdict("matches", "", "count")
    with pytest.raises(AnalysisError, match="rules are: values"):
        V.Verdict(V.HOLDS, "", "hand-written")


def test_a_verdict_must_follow_from_its_numbers():
    assert V.Verdict(V.HOLDS, "", "bound", None, 0.5, 1.0).word == V.HOLDS
    with pytest.raises(AnalysisError, match="verdict 'holds' does not follow from its numbers "
                                            "by rule 'bound', which gives 'differs'"):
        V.Verdict(V.HOLDS, "", "bound", None, 2.0, 1.0)
    with pytest.raises(AnalysisError, match="needs ours and a tolerance"):
        V.Verdict(V.IN_PART, "", "bound")
    with pytest.raises(AnalysisError, match="ours must be its parts' scores"):
        V.Verdict(V.HOLDS, "", "parts", ours=(0.5,), parts=(("a", V.bound(0, 1)),))


def test_a_claim_needs_a_verdict_from_the_rules(tmp_path):
    ctx = ReportContext(tmp_path)
    with pytest.raises(AnalysisError, match="must come from a rule of ffct.report.verdicts, "
                                            "got str 'holds'"):
        ctx.claim("full-order-exact", "holds", paper="T = I", ours="4e-16")  # type: ignore[arg-type]
    ctx.claim("full-order-exact", V.is_zero(4e-16, 1.0), paper="T = I", ours="4e-16")
    assert ctx.claims[0].verdict.word == V.HOLDS


def test_no_section_writes_a_verdict_by_hand():
    """Every ``ctx.claim(ID, verdict, ...)`` in the report package passes a rule's result."""
    calls = 0
    for path in Path(ffct.report.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "claim"):
                calls += 1
                verdict = node.args[1] if len(node.args) > 1 else next(
                    (k.value for k in node.keywords if k.arg == "verdict"), None)
                assert verdict is not None, f"{path.name}:{node.lineno}"
                assert not isinstance(verdict, (ast.Constant, ast.JoinedStr, ast.IfExp)), \
                    f"{path.name}:{node.lineno} passes a hand-written verdict"
    assert calls >= 20
