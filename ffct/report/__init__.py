"""The reproduction report: the paper's results regenerated, side by side with ours.

:func:`generate_report` writes ``report.md``, PNG figures and CSV tables into one
directory (``ffct reproduce --out DIR``, ``make run``). Every number in it is
computed when it runs; the only constants are the paper's own numbers
(:mod:`ffct.analysis.paper`), quoted for comparison.

The report is the list :data:`~ffct.report.sections.SECTIONS`, one module per
section, each a function ``build(ctx) -> SectionOutput`` (:mod:`ffct.report.context`)
that returns markdown and the files it wrote, using the helpers of
:mod:`ffct.report.formatting`. A section computes through the library, writes figures
with ``ctx.path(name)``, records each paper claim it checks with ``ctx.claim(ID,
verdict, ...)`` (``ID`` names the quoted sentence in :data:`~ffct.report.quotes.CLAIMS`)
and a verdict from one of the rules of :mod:`ffct.report.verdicts` (the report states
them at its top; a hand-written verdict is refused), and may share results through
``ctx.results``; the open-loop sections share the nominal case through
:mod:`ffct.report.shared`. Fast mode (``ctx.fast``) must keep a section to a second or
so (tests run it); full mode (``ctx.full``, ``ffct reproduce --full``) runs the long
studies (the 1000-sample closed-loop Monte Carlo, the whole safety campaign).

Beside ``report.md`` the report writes ``claims.json``: one record per claim of the
paper (its checks from several sections grouped as its parts), with the quote, the
numbers, the rule and the verdict (:mod:`ffct.report.records`); :func:`claims` returns
those records, and docs/reproduction.md says how to re-check and cite them.
"""

from ffct.report.context import Claim, ReportContext, Section, SectionOutput
from ffct.report.formatting import figure, fmt, matrix, pct, sci, table
from ffct.report.generate import ReportResult, generate_report
from ffct.report.quotes import CLAIMS, PaperClaim
from ffct.report.records import ClaimRecord, claims
from ffct.report.sections import SECTIONS

__all__ = [
    "CLAIMS",
    "SECTIONS",
    "Claim",
    "ClaimRecord",
    "PaperClaim",
    "ReportContext",
    "ReportResult",
    "Section",
    "SectionOutput",
    "claims",
    "figure",
    "fmt",
    "generate_report",
    "matrix",
    "pct",
    "sci",
    "table",
]
