"""The claims summary: the verdict rule, and every claim the other sections checked."""

from __future__ import annotations

from ffct.report import verdicts
from ffct.report.context import ReportContext, SectionOutput
from ffct.report.formatting import table

__all__ = ["build", "rule_text"]


def rule_text() -> str:
    """The verdict rule in words, from :mod:`ffct.report.verdicts` (its constants)."""
    lines = [
        "**How verdicts are decided.** One rule, applied by code to every claim "
        "(`ffct.report.verdicts`): a claim *holds* when our number satisfies it within "
        "the tolerance of its class, *holds in part* when it does on a strict, non-empty "
        "part (some entries, a sub-range, some samples or parts) or when a quantity "
        "claimed to vanish is reduced but not zero, and *differs* otherwise. The "
        "tolerance classes:",
        "",
    ]
    lines += [f"- *{name}*: {text}." for name, text in verdicts.RULES.items()]
    return "\n".join(lines)


def build(ctx: ReportContext) -> SectionOutput:
    """The rule, then the table of claims, built after every other section."""
    rows = [(i, c.claim, c.paper, c.ours, f"**{c.verdict.word}**", c.verdict.reason)
            for i, c in enumerate(ctx.claims, 1)]
    counts = {w: sum(c.verdict.word == w for c in ctx.claims) for w in verdicts.VERDICTS}
    text = [rule_text(), "",
            "Every claim of the paper that this report checks (and, marked, our "
            "extensions), with the paper's number and ours; the sections below give the "
            "details. "
            + "Of " + str(len(ctx.claims)) + ": " + ", ".join(
                f"{n} {w if n == 1 else w.replace('holds', 'hold').replace('differs', 'differ')}"
                for w, n in counts.items()) + ".", "",
            table(["#", "claim", "paper", "ours", "verdict", "why"], rows)]
    return SectionOutput("\n".join(text))
