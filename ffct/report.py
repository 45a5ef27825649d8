"""The reproduction report: the paper's results regenerated, side by side with ours.

:func:`generate_report` writes ``report.md``, PNG figures and CSV tables into one
directory (``ffct reproduce --out DIR``, ``make run``). Every number in it is
computed when it runs; the only constants are the paper's own numbers, quoted
for comparison.

The report is a registry of *sections*, each a function ``build(ctx) ->
SectionOutput`` that returns markdown (and the files it wrote). Sections are placed
by ``order``; a ``deferred`` section (the claims summary) is built after all the
others but placed by its order, so it can collect what they found through
:meth:`ReportContext.claim`.

Adding a section (for example the cooperative ``T`` of issue 4, the closed-loop
simulation of issue 5, the benchmark suite of issue 7) takes one of two forms:

1. In the component's own module, define ``report_section(ctx: ReportContext) ->
   SectionOutput``. The slots registered here with :func:`delegated_section` look for
   it: the cooperative slot in ``ffct.controllers.cooperative``, the simulation slot
   in ``ffct.simulation.scenarios``, the benchmark slot in ``ffct.bench``. Until the
   module exists (or defines the hook) the slot writes one sentence saying which
   component will provide it.
2. Or register a function in :mod:`ffct.report_sections` (where the shipped
   sections live) with ``@section(key, title, order)``; a section registered with
   the key of a slot replaces the slot, whichever is registered first.

A section computes through the library (``ffct.analysis``, its own component),
writes figures with ``ctx.path(name)``, records each paper claim it checks with
``ctx.claim(...)``, and may share results through ``ctx.results``. Fast mode
(``ctx.fast``) must keep a section to a second or so (tests run it).
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ffct.errors import AnalysisError
from ffct.executor import Executor, SerialExecutor, as_executor

__all__ = [
    "SECTIONS",
    "Claim",
    "ReportContext",
    "ReportResult",
    "Section",
    "SectionOutput",
    "delegated_section",
    "generate_report",
    "section",
]


# ------------------------------------------------------------------------ registry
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
    """A paper claim checked against our numbers (collected into the summary).

    Attributes:
        claim: What the paper says.
        paper: The paper's number or wording.
        ours: Our number.
        verdict: "holds", "holds in part", "does not hold", "matches", "differs", ...
        section: Key of the section that checked it.
    """

    claim: str
    paper: str
    ours: str
    verdict: str
    section: str


@dataclass
class ReportContext:
    """Shared state of one report run.

    Attributes:
        out: Output directory.
        fast: Reduced mode (fewer sweep points, coarser grids, fewer samples).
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
    """

    out: Path
    fast: bool = False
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

    def path(self, name: str) -> Path:
        """Path of an output file in the report directory (created as needed)."""
        p = self.out / name
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def claim(self, claim: str, paper: str, ours: str, verdict: str) -> None:
        """Record a checked claim for the summary."""
        self.claims.append(Claim(claim, paper, ours, verdict, self.section))


@dataclass(frozen=True)
class Section:
    """A report section.

    Attributes:
        key: Identifier (a later registration with the same key replaces it).
        title: Heading.
        order: Placement (ascending).
        build: ``build(ctx) -> SectionOutput``.
        deferred: Build after every other section (placement still by ``order``).
    """

    key: str
    title: str
    order: int
    build: Callable[[ReportContext], SectionOutput]
    deferred: bool = False


#: The registered sections, by key.
SECTIONS: dict[str, Section] = {}


def section(key: str, title: str, order: int, deferred: bool = False
            ) -> Callable[[Callable[[ReportContext], SectionOutput]],
                          Callable[[ReportContext], SectionOutput]]:
    """Register ``build(ctx) -> SectionOutput`` as a section (replacing one of that key)."""
    def wrap(fn: Callable[[ReportContext], SectionOutput]
             ) -> Callable[[ReportContext], SectionOutput]:
        SECTIONS[key] = Section(key, title, order, fn, deferred)
        return fn
    return wrap


def _import_optional(name: str) -> object | None:
    """The module ``name``, or ``None`` if it (not one of its imports) does not exist."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name is not None and (name == exc.name or name.startswith(exc.name + ".")):
            return None
        raise


def delegated_section(key: str, title: str, order: int, modules: Sequence[str],
                      pending: str,
                      fallback: Callable[[ReportContext], SectionOutput | None] | None = None
                      ) -> None:
    """Register a slot that a component fills by defining ``report_section(ctx)``.

    A slot never replaces a section already registered under ``key``.

    Args:
        key: Section key.
        title: Heading.
        order: Placement.
        modules: Modules that may define ``report_section``; the first that does wins.
        pending: The sentence written while none does.
        fallback: Optional builder tried before ``pending`` (returns ``None`` when
            it has nothing either).
    """
    if key in SECTIONS:  # a real section of that key was registered first: keep it
        return

    def build(ctx: ReportContext) -> SectionOutput:
        present = []
        for name in modules:
            mod = _import_optional(name)
            if mod is None:
                continue
            hook = getattr(mod, "report_section", None)
            if callable(hook):
                return hook(ctx)
            present.append(name)
        if fallback is not None:
            out = fallback(ctx)
            if out is not None:
                return out
        note = ""
        if present:
            note = (f" (`{'`, `'.join(present)}` is installed but defines no "
                    "`report_section(ctx)` yet.)")
        return SectionOutput(pending + note)

    SECTIONS[key] = Section(key, title, order, build)


@dataclass(frozen=True)
class ReportResult:
    """What :func:`generate_report` wrote.

    Attributes:
        path: The report (``report.md``).
        files: Every figure and table written.
        sections: Section keys, in report order.
        claims: The claims checked.
        seconds: Wall time per section [s].
    """

    path: Path
    files: tuple[Path, ...]
    sections: tuple[str, ...]
    claims: tuple[Claim, ...]
    seconds: dict[str, float]


def _load_sections() -> None:
    # the sections ffct ships are defined in ffct.report_sections (imported lazily:
    # it imports the whole analysis stack)
    importlib.import_module("ffct.report_sections")


def generate_report(out: str | Path, *, fast: bool = False, executor: object = None,
                    log: Callable[[str], None] = print,
                    only: Sequence[str] | None = None, bench_results: str | Path | None = None,
                    command: str = "") -> ReportResult:
    """Build every section and write ``report.md`` with its figures into ``out``.

    Args:
        out: Output directory (created).
        fast: Reduced mode for tests and quick looks (13-point sweeps, coarse grids).
        executor: Anything :func:`ffct.executor.as_executor` accepts.
        log: Progress printer (one line per section).
        only: Build only these section keys (the summary and timing still appear).
        bench_results: Folder holding ``bench.json`` from ``ffct bench --out DIR``.
        command: The command line to record in the report.

    Returns:
        The paths written and the claims checked.

    Raises:
        AnalysisError: An unknown key in ``only``.
    """
    _load_sections()
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    ex = as_executor(executor)
    ctx = ReportContext(out_dir, fast, ex, log, points=13 if fast else 61,
                        grid_step=45.0 if fast else 15.0, samples=12 if fast else 200,
                        bench_results=None if bench_results is None else Path(bench_results),
                        command=command)
    ordered = sorted(SECTIONS.values(), key=lambda s: (s.order, s.key))
    if only is not None:
        unknown = sorted(set(only) - set(SECTIONS))
        if unknown:
            raise AnalysisError(f"unknown report sections {unknown}; sections are: "
                                f"{', '.join(s.key for s in ordered)}")
        ordered = [s for s in ordered if s.key in set(only) or s.deferred
                   or s.key == "reproducibility"]
    build_order = [s for s in ordered if not s.deferred and s.key != "reproducibility"] + \
        [s for s in ordered if s.deferred] + [s for s in ordered if s.key == "reproducibility"]
    outputs: dict[str, SectionOutput] = {}
    seconds: dict[str, float] = {}
    start = time.perf_counter()
    ctx.results["seconds"] = seconds
    ctx.results["started"] = start
    for i, sec in enumerate(build_order, 1):
        log(f"[{i}/{len(build_order)}] {sec.title}")
        ctx.section = sec.key
        t0 = time.perf_counter()
        outputs[sec.key] = sec.build(ctx)
        seconds[sec.key] = time.perf_counter() - t0
    lines = ["# Reproduction of *Experiments with Model-Simplified Computed-Torque "
             "Manipulator Controllers for Free-Flying Robots*", "",
             "Generated by `ffct reproduce`" + (" in fast mode (reduced sweeps: numbers "
                                                 "are coarse)" if fast else "") +
             ". Every number marked *ours* is computed when the report is built; the "
             "paper's numbers are quoted from its text.", ""]
    lines += ["## Contents", ""] + [f"{k}. [{s.title}](#{_anchor(s.title)})"
                                    for k, s in enumerate(ordered, 1)] + [""]
    files: list[Path] = []
    for sec in ordered:
        lines += [f"## {sec.title}", "", outputs[sec.key].markdown.rstrip(), ""]
        files += outputs[sec.key].files
    path = out_dir / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    log(f"wrote {path} ({len(files)} figures and tables) in "
        f"{time.perf_counter() - start:.1f} s")
    return ReportResult(path, tuple(files), tuple(s.key for s in ordered), tuple(ctx.claims),
                        seconds)


def _anchor(title: str) -> str:
    """GitHub's heading anchor for a title."""
    keep = "".join(c for c in title.lower() if c.isalnum() or c in " -_")
    return keep.replace(" ", "-")


# ------------------------------------------------------------------------ formatting
def fmt(x: float, digits: int = 4) -> str:
    """A number with ``digits`` decimals (``nan`` as an en dash)."""
    if x is None or not math.isfinite(float(x)):
        return "-"
    return f"{float(x):.{digits}f}"


def sci(x: float, digits: int = 2) -> str:
    """A number in scientific notation."""
    if x is None or not math.isfinite(float(x)):
        return "-"
    return f"{float(x):.{digits}e}"


def pct(x: float, digits: int = 2) -> str:
    """A fraction as a percentage."""
    if x is None or not math.isfinite(float(x)):
        return "-"
    return f"{100.0 * float(x):.{digits}f}%"


def matrix(t: np.ndarray, digits: int = 4) -> str:
    """``[[a, b], [c, d]]`` with ``digits`` decimals."""
    return "[" + ", ".join("[" + ", ".join(fmt(x, digits) for x in row) + "]"
                           for row in np.asarray(t)) + "]"


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def figure(ctx: ReportContext, path: Path, caption: str) -> str:
    """Markdown for an image in the report directory."""
    rel = path.relative_to(ctx.out).as_posix()
    return f"![{caption}]({rel})\n\n*{caption}*"
