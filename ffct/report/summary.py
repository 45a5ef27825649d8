"""The claims summary: the verdict rule, ``claims.json``, and the table rendered from it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ffct.report import records, verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import table

__all__ = ["build", "claims_table", "rule_text", "write"]


def rule_text() -> str:
    """The verdict rule in words, from :mod:`ffct.report.verdicts` (its constants)."""
    lines = [
        "**How verdicts are decided.** One rule, applied by code to every claim "
        "(`ffct.report.verdicts`): a claim *holds* when our number satisfies it within the "
        "tolerance of its class, *holds in part* when it does on a strict, non-empty part "
        "(some entries, some points of a range, some samples or parts) or when a quantity "
        "claimed to vanish is reduced but not zero, and *differs* otherwise. Each claim is "
        "one sentence or equation of the paper, quoted in `claims.json` with the numbers "
        "its verdict follows from; a sentence checked in several ways has one verdict, from "
        "its parts. The classes (`rule` in `claims.json`), from the record's `paper_value`, "
        "`ours` and `tolerance` to the verdict:",
        "",
    ]
    lines += [f"- *{name}*: {text}." for name, text in verdicts.RULES.items()]
    return "\n".join(lines)


def _mode(ctx: ReportContext) -> str:
    return "fast" if ctx.fast else "full" if ctx.full else "default"


def write(ctx: ReportContext) -> Path:
    """Group the checks made so far and write ``claims.json`` into the report folder."""
    path = records.write_claims(ctx.path(records.FILENAME), records.group(ctx.claims),
                                mode=_mode(ctx), seed=ctx.seed)
    ctx.results["claims_file"] = path
    ctx.results["claims_checks"] = len(ctx.claims)
    return path


def _counts(recs: Sequence[Mapping[str, Any]]) -> str:
    counts = {w: sum(r["verdict"] == w for r in recs) for w in verdicts.VERDICTS}
    return ", ".join(
        f"{n} {w if n == 1 else w.replace('holds', 'hold').replace('differs', 'differ')}"
        for w, n in counts.items())


def claims_table(recs: Sequence[Mapping[str, Any]]) -> str:
    """The summary table of claim records (as read from ``claims.json``).

    One row per claim; a claim checked in parts lists its parts in the row, each with
    its verdict and why.
    """
    rows = []
    for i, r in enumerate(recs, 1):
        name = f"{r['claim']} (`{r['id']}`" + (", ours" if r["origin"] == "ours" else "") + ")"
        if "parts" in r and r["paper_text"] is None:
            parts = r["parts"]
            paper = "<br>".join(f"*{p['name']}*: {p['paper_text']}" for p in parts)
            ours = "<br>".join(f"*{p['name']}*: {p['ours_text']}" for p in parts)
            held = sum(p["verdict"] == verdicts.HOLDS for p in parts)
            why = f"{held} of {len(parts)} parts hold<br>" + "<br>".join(
                f"*{p['name']}*: {p['verdict']} ({p['why']})" for p in parts)
        else:
            paper, ours, why = r["paper_text"], r["ours_text"], r["why"]
        rows.append((i, name, paper, ours, f"**{r['verdict']}**", why))
    return table(["#", "claim (id)", "paper", "ours", "verdict", "why"], rows)


def build(ctx: ReportContext) -> SectionOutput:
    """The rule, then ``claims.json`` and the table rendered from it (built last)."""
    path = write(ctx)
    recs = records.claims(path)
    in_parts = sum(r["paper_text"] is None for r in recs)
    text = [rule_text(), "",
            "Every claim of the paper that this report checks (and, marked *ours*, our "
            "extensions of its sentences), with the paper's number and ours; the sections "
            "below give the details. The table is rendered from `claims.json` (one record "
            "per claim: the quote, its numbers, the rule and the verdict; "
            "docs/reproduction.md says how to re-check and cite one). "
            f"Of {len(recs)} claims ({in_parts} of them checked in parts): {_counts(recs)}.", "",
            claims_table(recs)]
    return SectionOutput("\n".join(text), (path,))
