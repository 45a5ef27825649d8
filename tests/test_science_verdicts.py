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
    ok = x >= 0.1  # true from 0.1 up
    v = V.over_range(x, ok, (1e-3, 1e3), "factor")
    assert v.word == V.IN_PART
    assert v.reason == "true for factor 0.1..1000 of the claimed 0.001..1000 (5 of 7 samples)"
    assert V.over_range(x, np.ones(7, bool), (1e-3, 1e3)).word == V.HOLDS
    assert V.over_range(x, np.zeros(7, bool), (1e-3, 1e3)).word == V.DIFFERS
    # only the claimed range counts
    assert V.over_range(x, ok, (0.1, 1e3)).word == V.HOLDS
    # the largest true run is reported
    v = V.over_range(x, [True, False, True, True, True, False, True], (1e-3, 1e3), "k")
    assert "k 0.1..10 of" in v.reason  # samples 0.1, 1, 10
    with pytest.raises(AnalysisError, match="no sample of k in the claimed range"):
        V.over_range(x, ok, (1e4, 1e5), "k")


def test_is_zero_is_relative_to_the_ablation_with_a_round_off_floor():
    # f_NL kept 1.89e-4 against 1.92e-2 neglected: 0.98%, reduced but not zero
    v = V.is_zero(1.89e-4, 1.92e-2)
    assert v.word == V.IN_PART and "0.98%" in v.reason
    assert V.is_zero(1.9e-10, 1.92e-2).word == V.HOLDS  # below 1e-8 x 1.92e-2
    assert V.is_zero(5e-13, 0.0).word == V.HOLDS  # round-off floor
    assert V.is_zero(4.4e-16, 1.0).word == V.HOLDS
    assert V.is_zero(2e-3, 1.92e-2).word == V.DIFFERS  # 10.4%: not even mostly cancelled


def test_count_and_fraction():
    assert V.count(1794, 1794).word == V.HOLDS
    v = V.count(6120, 6132)
    assert v.word == V.DIFFERS and v.reason == "count 6120 != 6132 (off by -12)"
    assert V.fraction(95, 100).word == V.HOLDS
    assert V.fraction(78, 100).word == V.IN_PART
    assert V.fraction(5, 100).word == V.DIFFERS
    with pytest.raises(AnalysisError, match="need 0 <= true <= total"):
        V.fraction(3, 2)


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
    # two points a factor 1e6 apart: slope log10(1e-8 / 1e-2) / 6 = -1, -1/6, +1/6
    assert V.falls_with(1e-2, 1e-8, 1e6).word == V.HOLDS
    assert "log-log slope -1.00" in V.falls_with(1e-2, 1e-8, 1e6).reason
    assert V.falls_with(1e-2, 1e-3, 1e6).word == V.IN_PART
    assert V.falls_with(1e-2, 1e-1, 1e6).word == V.DIFFERS


def test_share_and_combine():
    assert V.share({"a": True, "b": True}).word == V.HOLDS
    v = V.share({"T_xx": True, "T_xy": False})
    assert v.word == V.IN_PART and v.reason == "true for T_xx; not for T_xy"
    assert V.share({"a": False}).word == V.DIFFERS
    h, d = V.bound(0, 1), V.bound(2, 1)
    assert V.combine(a=h, b=h).word == V.HOLDS
    assert V.combine(a=h, b=d).word == V.IN_PART
    assert V.combine(a=d, b=d).word == V.DIFFERS
    assert V.combine(a=V.Verdict(V.IN_PART, "", "bound")).word == V.IN_PART


def test_a_verdict_is_one_of_three_words_from_a_named_rule():
    with pytest.raises(AnalysisError, match="verdicts are: holds, holds in part, differs"):
        V.Verdict("matches", "", "count")
    with pytest.raises(AnalysisError, match="rules are: values"):
        V.Verdict(V.HOLDS, "", "hand-written")


def test_a_claim_needs_a_verdict_from_the_rules(tmp_path):
    ctx = ReportContext(tmp_path)
    with pytest.raises(AnalysisError, match="must come from a rule of ffct.report.verdicts, "
                                            "got str 'holds'"):
        ctx.claim("T = I", "T = I", "4e-16", "holds")  # type: ignore[arg-type]
    ctx.claim("T = I", "T = I", "4e-16", V.is_zero(4e-16, 1.0))
    assert ctx.claims[0].verdict.word == V.HOLDS


def test_no_section_writes_a_verdict_by_hand():
    """Every ``ctx.claim(...)`` in the report package passes a rule's result, not a literal."""
    calls = 0
    for path in Path(ffct.report.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "claim"):
                calls += 1
                verdict = node.args[3] if len(node.args) > 3 else next(
                    (k.value for k in node.keywords if k.arg == "verdict"), None)
                assert verdict is not None, f"{path.name}:{node.lineno}"
                assert not isinstance(verdict, (ast.Constant, ast.JoinedStr, ast.IfExp)), \
                    f"{path.name}:{node.lineno} passes a hand-written verdict"
    assert calls >= 20
