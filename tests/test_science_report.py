"""The report's new sections, built in fast mode, and the reproduce command's modes."""

from __future__ import annotations

import re

import pytest

from ffct.cli import main
from ffct.errors import AnalysisError
from ffct.report import generate_report, verdicts

NEW = ("fixed-base", "known-body-accel", "momentum-control", "generalized-jacobian",
       "closed-loop-monte-carlo", "safety", "nominal", "cooperative")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("science")
    result = generate_report(out, fast=True, seed=3, only=NEW, log=lambda _: None)
    return out, result, (out / "report.md").read_text(encoding="utf-8")


def test_new_sections_write_their_figures_and_data(built):
    out, result, text = built
    for name in ("fig_safety_chart.png", "fig_safety_rule.png", "fig_closed_loop_monte_carlo.png",
                 "data/safety_open_loop.csv", "data/safety_closed_loop.csv",
                 "data/closed_loop_monte_carlo.csv"):
        assert (out / name).is_file() and (out / name).stat().st_size > 200, name
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (out / link).is_file(), link
    for heading in ("## Eqs. (1)-(5): the fixed-base arm as the heavy-body limit",
                    "## Eq. (13): a known body acceleration under thrust",
                    "## Eqs. (7)-(8): momentum control with thrusters",
                    "## The generalized-Jacobian controller in closed loop",
                    "## Closed loop with a per-link random 1% model error",
                    "## Beyond the paper: when is the simplification safe?"):
        assert heading in text, heading
    assert "seed 3" in text and "Rule of thumb (fitted on the campaign's points" in text
    assert "upper-arm inertias about the joint" in text and "impossible" in text
    assert "nan%" not in text and "TODO" not in text


def test_every_claim_has_a_rule_verdict_and_the_rule_is_stated(built):
    _, result, text = built
    assert result.claims and all(isinstance(c.verdict, verdicts.Verdict) for c in result.claims)
    summary = text.split("## Claims checked", 1)[1].split("\n## ", 1)[0]
    for rule in verdicts.RULES:
        assert f"- *{rule}*:" in summary
    words = {c.claim: c.verdict.word for c in result.claims}
    assert words["nominal T (Eq. 16)"] == words["cooperative T for a 6.9 kg object (Eq. 17)"]


def test_fast_and_full_exclude_each_other(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--fast", "--full"]) == 2
    assert "not allowed with argument" in capsys.readouterr().err
    with pytest.raises(AnalysisError, match="fast and full modes exclude each other"):
        generate_report(tmp_path, fast=True, full=True)
