"""`ffct reproduce` and the report's section registry."""

from __future__ import annotations

import re
import sys
import types

import pytest

from ffct import report
from ffct.cli import main
from ffct.errors import AnalysisError


@pytest.fixture(scope="module")
def fast_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    assert main(["reproduce", "--out", str(out), "--fast"]) == 0
    return out, (out / "report.md").read_text(encoding="utf-8")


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


def test_pending_slots_name_the_component_that_will_fill_them(fast_report):
    _, text = fast_report
    if report._import_optional("ffct.controllers.cooperative") is None:
        coop = text.split("## Cooperative T beside Eq. (17)", 1)[1].split("\n## ", 1)[0]
        assert "[[1.0005, 0.0054], [0.0015, 1.0007]]" in coop  # Eq. (17), quoted
        assert "`ffct.controllers.cooperative`" in coop and "not part of this" in coop
        assert len([ln for ln in coop.splitlines() if ln.strip()]) == 1  # one sentence
    if report._import_optional("ffct.simulation.scenarios") is None:
        assert "will come from `ffct.simulation.scenarios`" in text


def test_claims_summary_has_a_verdict_for_each_claim(fast_report):
    _, text = fast_report
    summary = text.split("## Claims checked", 1)[1].split("\n## ", 1)[0]
    rows = [r for r in summary.splitlines() if re.match(r"\| \d+ \|", r)]
    assert len(rows) >= 12
    assert all(r.rstrip().endswith("** |") for r in rows)
    assert any("T within 3%" in r and "holds in part" in r for r in rows)


def test_a_component_fills_its_slot_by_defining_report_section(tmp_path, monkeypatch):
    report._load_sections()
    fake = types.ModuleType("ffct.controllers.cooperative")
    fake.report_section = lambda ctx: report.SectionOutput(
        f"cooperative T computed by the component (fast={ctx.fast})")
    monkeypatch.setitem(sys.modules, "ffct.controllers.cooperative", fake)
    res = report.generate_report(tmp_path, fast=True, only=["cooperative"], log=lambda m: None)
    text = res.path.read_text()
    assert "cooperative T computed by the component (fast=True)" in text
    assert res.sections == ("summary", "cooperative", "reproducibility")


def test_a_registered_section_replaces_a_slot_and_pending_slots_say_who_provides(
        tmp_path, monkeypatch):
    report._load_sections()
    monkeypatch.setitem(report.SECTIONS, "simulation", report.SECTIONS["simulation"])
    res = report.generate_report(tmp_path, fast=True, only=["simulation"], log=lambda m: None)
    assert "The endpoint experiment (Figs. 5-7)" in res.path.read_text()  # the module's hook
    report.delegated_section("later", "Later", 99, ("ffct.not_yet_written",),
                             "will come from `ffct.not_yet_written`")
    res = report.generate_report(tmp_path, fast=True, only=["later"], log=lambda m: None)
    assert "will come from `ffct.not_yet_written`" in res.path.read_text()
    del report.SECTIONS["later"]

    @report.section("simulation", "Closed-loop simulation", 80)
    def _sim(ctx):
        ctx.claim("a claim", "1", "1", "matches")
        return report.SectionOutput("simulated")

    res = report.generate_report(tmp_path, fast=True, only=["simulation"], log=lambda m: None)
    text = res.path.read_text()
    assert "simulated" in text and "| 1 | a claim | 1 | 1 | **matches** |" in text
    report.delegated_section("simulation", "slot", 80, ("nowhere",), "pending")
    assert report.SECTIONS["simulation"].build is _sim  # a slot never replaces a section


def test_unknown_section_is_an_error(tmp_path):
    with pytest.raises(AnalysisError, match="unknown report sections \\['nope'\\]"):
        report.generate_report(tmp_path, only=["nope"], log=lambda m: None)


def test_reproduce_cli_rejects_bad_jobs(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--fast", "--jobs", "-3",
                 "--section", "nominal"]) == 2
    assert "argument --jobs: must be an integer >= 1" in capsys.readouterr().err
