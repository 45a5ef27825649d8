"""`ffct reproduce` and the report's section registry."""

from __future__ import annotations

import re

import pytest

from ffct import report
from ffct.cli import main
from ffct.errors import AnalysisError


def test_reproduce_writes_the_report_and_its_figures(fast_report):
    out, text = fast_report
    for name in ("fig1_body_mass.png", "fig1_deviation.png", "fig2_payload_mass.png",
                 "fig2_payload_models.png", "fig2_held_endpoint.png", "fig_configurations.png",
                 "fig_monte_carlo.png", "fig_velocity_ablation.png",
                 "data/fig1_body_mass.csv", "data/fig2_payload_0.csv"):
        path = out / name
        assert path.is_file() and path.stat().st_size > 1000, name
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):  # every image it shows exists
        assert (out / link).is_file(), link
    assert (out / "fig1_body_mass.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_puts_the_papers_numbers_beside_ours(fast_report):
    _, text = fast_report
    from ffct.analysis.paper import paper_case

    t = paper_case().error().T
    assert "[[1.004, 0.008], [0.003, 1.000]]" in text  # Eq. (16)
    assert f"| T_xy | 0.008 | {t[0, 1]:.4f} |" in text  # ours, computed
    for phrase in ("no more than 3%", "errors due to neglecting robot body accelerations "
                   "decrease", "0.4%", "6132", "6120", "47 of 265", "Kp = 100",
                   "## Cooperative T beside Eq. (17)", "## Closed-loop simulation",
                   "## Benchmark timings"):
        assert phrase in text, phrase
    for marker in ("TODO", "TBD", "placeholder", "nan%"):
        assert marker not in text
    sections = [line[3:] for line in text.splitlines() if line.startswith("## ")]
    assert sections[:4] == ["Contents", "Claims checked",
                            "What is computed, and the conventions chosen",
                            "Nominal T beside Eq. (16)"]
    assert sections[-1] == "How this report was made"


def test_the_registry_is_one_immutable_list_in_report_order(fast_report):
    _, text = fast_report
    assert isinstance(report.SECTIONS, tuple)
    keys = [s.key for s in report.SECTIONS]
    assert len(set(keys)) == len(keys)
    headings = [line[3:] for line in text.splitlines() if line.startswith("## ")][1:]
    assert headings == [s.title for s in report.SECTIONS]
    assert [s.key for s in report.SECTIONS if s.deferred] == ["summary", "reproducibility"]
    with pytest.raises(TypeError):
        report.SECTIONS[0] = report.SECTIONS[1]  # type: ignore[index]


def test_claims_summary_has_a_verdict_for_each_claim(fast_report):
    out, text = fast_report
    summary = text.split("## Claims checked", 1)[1].split("\n## ", 1)[0]
    rows = [r for r in summary.splitlines() if re.match(r"\| \d+ \|", r)]
    assert len(rows) >= 12
    assert len(rows) == len(report.claims(out))  # one row per record of claims.json
    assert all(re.search(r"\| \*\*(holds|holds in part|differs)\*\* \| [^|]", r) for r in rows)
    assert any("T within 3%" in r and "holds in part" in r for r in rows)
    assert "**How verdicts are decided.**" in summary


def test_a_section_is_a_build_function_and_one_entry(tmp_path):
    built = []

    def extra(ctx: report.ReportContext) -> report.SectionOutput:
        built.append(ctx.section)
        ctx.claim("operations-one-arm", report.verdicts.count(1, 1), paper="1", ours="1")
        path = ctx.path("data/extra.csv")
        path.write_text("x\n1\n")
        return report.SectionOutput(f"extra section (fast={ctx.fast})", (path,))

    sections = (*report.SECTIONS[:2], report.Section("extra", "An extra section", extra),
                *report.SECTIONS[2:])
    res = report.generate_report(tmp_path, fast=True, only=["extra"], log=lambda m: None,
                                 sections=sections)
    text = res.path.read_text()
    assert built == ["extra"]
    assert res.sections == ("summary", "extra", "reproducibility")
    assert "## An extra section\n\nextra section (fast=True)" in text
    # the summary, built after it, from claims.json
    assert ("| 1 | operations of the Jacobian solve, one 7-DoF arm: 1794 full, 322 simplified "
            "(`operations-one-arm`) | 1 | 1 | **holds** | count 1 = 1 |") in text
    assert text.index("## Claims checked") < text.index("## An extra section")
    assert res.files == (tmp_path / "claims.json", tmp_path / "data/extra.csv")
    assert [r.id for r in res.claims] == ["operations-one-arm"]
    assert report.claims(tmp_path) == report.claims(res)


def test_a_key_listed_twice_is_an_error(tmp_path):
    twice = (*report.SECTIONS, report.SECTIONS[2])
    with pytest.raises(AnalysisError, match="report sections \\['nominal'\\] are listed "
                                            "more than once"):
        report.generate_report(tmp_path, sections=twice, log=lambda m: None)


def test_unknown_section_is_an_error(tmp_path):
    with pytest.raises(AnalysisError, match="unknown report sections \\['nope'\\]"):
        report.generate_report(tmp_path, only=["nope"], log=lambda m: None)


def test_reproduce_cli_rejects_bad_jobs(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--fast", "--jobs", "-3",
                 "--section", "nominal"]) == 2
    assert "argument --jobs: must be an integer >= 1" in capsys.readouterr().err
