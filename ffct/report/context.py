"""What a report section receives and returns: the context, its claims and its output.

A section is a function ``build(ctx: ReportContext) -> SectionOutput``. It computes
through the library, writes its figures and tables with :meth:`ReportContext.path`,
records each paper claim it checks with :meth:`ReportContext.claim` (by the id of its
quote in :data:`ffct.report.quotes.CLAIMS`; the summary section groups the checks of
one claim into its parts and writes ``claims.json``), and may share results with later
sections through :attr:`ReportContext.results`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ffct.errors import AnalysisError
from ffct.executor import Executor, SerialExecutor
from ffct.progress import Bars, bars
from ffct.report.quotes import paper_claim
from ffct.report.verdicts import Verdict

__all__ = ["Claim", "ReportContext", "Section", "SectionOutput"]


@dataclass(frozen=True)
class SectionOutput:
    """What a section produced.

    Attributes:
        markdown: The section body (without its title).
        files: Figures and tables it wrote (paths).
    """

    markdown: str
    files: tuple[Path, ...] = ()


@dataclass(frozen=True)
class Claim:
    """One check of a paper claim, or of one part of it (the summary groups them).

    Attributes:
        id: The claim's id, a key of :data:`ffct.report.quotes.CLAIMS`.
        verdict: The verdict with its numbers, from a rule of
            :mod:`ffct.report.verdicts` (never a hand-written string).
        paper: What the paper says, in a few words (the summary's "paper" column).
        ours: Our finding, in a few words (the summary's "ours" column).
        section: Key of the section that checked it.
        part: The part of the claim this check is (``None``: the whole claim).
    """

    id: str
    verdict: Verdict
    paper: str
    ours: str
    section: str
    part: str | None = None


@dataclass
class ReportContext:
    """Shared state of one report run.

    Attributes:
        out: Output directory.
        fast: Reduced mode (fewer sweep points, coarser grids, fewer samples); a
            section must then take a second or so (the tests run it).
        full: Long mode (``ffct reproduce --full``): the closed-loop Monte Carlo
            with at least 1000 samples and the whole safety campaign.
        seed: Seed of every random draw (Monte-Carlo samples, sensing noise, sensor
            grid origins); the report records it.
        executor: Where sweeps and Monte-Carlo studies run.
        log: Progress printer.
        points: Points per mass sweep.
        grid_step: Configuration-grid step [deg].
        samples: Monte-Carlo samples.
        results: Results shared between sections, by name.
        claims: Claims checked so far.
        section: Key of the section being built.
        bench_results: Folder of the ``ffct bench`` results the benchmark section
            renders (``None``: ``bench-results`` in the current directory).
        command: The command line that built the report (for the reproducibility note).
        bars: Makes the progress bar of a section's long phase (:meth:`bar`); default
            :func:`ffct.progress.bars` (stderr, on a terminal only).
    """

    out: Path
    fast: bool = False
    full: bool = False
    seed: int = 0
    executor: Executor = field(default_factory=SerialExecutor)
    log: Callable[[str], None] = print
    points: int = 61
    grid_step: float = 15.0
    samples: int = 200
    results: dict[str, object] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    section: str = ""
    bench_results: Path | None = None
    command: str = ""
    bars: Bars = field(default_factory=bars)

    def bar(self, total: float, desc: str, unit: str = "it") -> Any:
        """The progress bar of a phase of the current section (a context manager)."""
        return self.bars(total, desc, unit)

    def path(self, name: str) -> Path:
        """Path of an output file in the report directory (created as needed)."""
        p = self.out / name
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def claim(self, claim_id: str, verdict: Verdict, *, paper: str, ours: str,
              part: str | None = None) -> None:
        """Record a check of the claim ``claim_id`` (or of its ``part``) for the summary.

        Args:
            claim_id: A key of :data:`ffct.report.quotes.CLAIMS` (the quoted sentence).
            verdict: From a rule of :mod:`ffct.report.verdicts`.
            paper: What the paper says, in a few words.
            ours: Our finding, in a few words.
            part: The part's name when the claim is checked in parts (by several
                sections, or several checks in one); unique within the claim.

        Raises:
            AnalysisError: An unknown claim id; ``verdict`` is not a
                :class:`~ffct.report.verdicts.Verdict` (verdicts come from the rules of
                :mod:`ffct.report.verdicts`, so that one rule decides every claim); a
                claim checked twice as a whole, or as a whole and in parts, or one part
                twice.
        """
        paper_claim(claim_id)
        if not isinstance(verdict, Verdict):
            raise AnalysisError(f"claim {claim_id!r}: the verdict must come from a rule of "
                                f"ffct.report.verdicts, got {type(verdict).__name__} "
                                f"{verdict!r}")
        before = [c for c in self.claims if c.id == claim_id]
        if before and (part is None or any(c.part is None or c.part == part for c in before)):
            what = "as a whole" if part is None else f"part {part!r}"
            raise AnalysisError(f"claim {claim_id!r} is already checked (by section "
                                f"{before[0].section!r}); it cannot be checked {what} "
                                "again: give each check its own part name")
        self.claims.append(Claim(claim_id, verdict, paper, ours, self.section, part))


@dataclass(frozen=True)
class Section:
    """A report section: an entry of :data:`ffct.report.sections.SECTIONS`.

    Attributes:
        key: Identifier (``ffct reproduce --section KEY``).
        title: Heading.
        build: ``build(ctx) -> SectionOutput``.
        deferred: Build after every other section, though placed where it is listed
            (the claims summary, which collects what the others found, and the
            reproducibility note, which reports their timings).
    """

    key: str
    title: str
    build: Callable[[ReportContext], SectionOutput]
    deferred: bool = False
