"""The claims summary: every paper claim the other sections checked, with its verdict."""

from __future__ import annotations

from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import table

__all__ = ["build"]


def build(ctx: ReportContext) -> SectionOutput:
    """The table of claims, built after every other section."""
    rows = [(i, c.claim, c.paper, c.ours, f"**{c.verdict}**")
            for i, c in enumerate(ctx.claims, 1)]
    text = ("Every claim of the paper that this report checks, with the paper's number "
            "and ours; the sections below give the details and the reasons for each "
            "difference.\n\n")
    return SectionOutput(text + table(["#", "claim", "paper", "ours", "verdict"], rows))
