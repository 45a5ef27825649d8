"""The suite's results as text tables and a log-log plot, and where they are kept."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ffct.bench.suite import SuiteRow
from ffct.bench.variants import SUITE_VARIANTS, VARIANTS

__all__ = ["format_floor_table", "format_notes", "format_suite_table", "plot_scaling",
           "results_dir"]

_SHORT = {v.name: v.short for v in VARIANTS}


def format_suite_table(rows: Sequence[SuiteRow], stage: str = "step",
                       markdown: bool = False) -> str:
    """Median time [us] per variant, its spread and its same-run ratio to simplified.

    The spread is half the interquartile range over repetitions, relative to the
    median. Columns: ffct's controllers, then the baselines and peers measured in any
    row ("-" where a row lacks one). ``stage="step"`` also shows the structured
    full-order step over the simplified step, the simplified step's floor and the
    simplified step over it, and, when a row has the compiled backend's C++ floor,
    the simplified step over that floor.
    """
    variants = [v for v in SUITE_VARIANTS if any(f"{stage}:{v}" in r.timings for r in rows)]
    head = ["robot", "n", "tasks", *[_SHORT[v] for v in variants]]
    cpp = stage == "step" and any("simplified" in r.cpp_floor_ratios for r in rows)
    if stage == "step":
        head += ["full-str/simp", "floor simp", "simp/floor"] + (["simp/floor-cpp"] if cpp else [])
    body = []
    for r in rows:
        cells = [r.robot, str(r.nv), f"{r.kind} x{r.arms}"]
        for v in variants:
            t = r.timings.get(f"{stage}:{v}")
            cells.append("-" if t is None else f"{t.median:.1f} \u00b1{100 * t.spread / 2:.0f}% "
                         f"({r.ratios[f'{stage}:{v}']:.2f}x)")
        if stage == "step":
            ratio = r.ratios.get("step:full-structured")
            cells += ["-" if ratio is None else f"{ratio:.2f}",
                      f"{r.timings['floor:simplified'].median:.1f}",
                      f"{r.floor_ratios['simplified']:.2f}"]
            if cpp:
                c = r.cpp_floor_ratios.get("simplified")
                cells.append("-" if c is None else f"{c:.2f}")
        body.append(cells)
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        return "\n".join(lines + ["| " + " | ".join(c) + " |" for c in body])
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    fmt = "  ".join(f"{{:{'<' if i < 3 else '>'}{w}}}" for i, w in enumerate(widths))
    lines = [fmt.format(*head), "-" * (sum(widths) + 2 * (len(widths) - 1))]
    return "\n".join(lines + [fmt.format(*c) for c in body])


def format_floor_table(rows: Sequence[SuiteRow]) -> str:
    """Each variant's step over its own library-call floor (median per repetition).

    With the compiled backend's C++ floor, a second set of columns (``/cpp``) gives
    each variant's step over it.
    """
    variants = [v for v in SUITE_VARIANTS if any(v in r.floor_ratios for r in rows)]
    cpp = [v for v in SUITE_VARIANTS if any(v in r.cpp_floor_ratios for r in rows)]
    columns = [(_SHORT[v], "floor_ratios", v) for v in variants]
    columns += [(f"{_SHORT[v]}/cpp", "cpp_floor_ratios", v) for v in cpp]
    head = f"{'robot':24s} {'n':>4s} " + " ".join(f"{c[0]:>14s}" for c in columns)
    lines = [head, "-" * len(head)]
    for r in rows:
        cells = []
        for _, attr, v in columns:
            value = getattr(r, attr).get(v)
            cells.append(f"{'-':>14s}" if value is None else f"{value:14.2f}")
        lines.append(f"{r.robot:24s} {r.nv:4d} " + " ".join(cells))
    return "\n".join(lines)


def format_notes(rows: Sequence[SuiteRow]) -> str:
    """The rows' notes (absent baselines, how a robot was loaded), one line each."""
    seen: dict[str, list[str]] = {}
    for r in rows:
        for key, note in r.notes.items():
            seen.setdefault(f"{key}: {note}", []).append(r.robot)
    lines = []
    for text, robots in seen.items():
        where = "every row" if len(robots) == len(rows) > 1 else ", ".join(dict.fromkeys(robots))
        lines.append(f"- {text} [{where}]")
    return "\n".join(lines)


def plot_scaling(rows: Sequence[SuiteRow], path: str | os.PathLike[str]) -> Path:
    """Log-log plot of step and Jacobian-solve-stage time against n (the family).

    Raises:
        ImportError: matplotlib is missing (extra ``plot``).
    """
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fam = sorted((r for r in rows if r.family), key=lambda r: r.nv)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    ns = np.array([r.nv for r in fam], dtype=float)
    for ax, stage, title in ((axes[0], "step", "whole control step"),
                             (axes[1], "stage", "Jacobian-solve stage alone")):
        for v in SUITE_VARIANTS:
            key = f"{stage}:{v}"
            if fam and all(key in r.timings for r in fam):
                ax.loglog(ns, [r.timings[key].median for r in fam], "o-", label=v, ms=4)
        if stage == "step" and fam:
            ax.loglog(ns, [r.timings["floor:simplified"].median for r in fam], "k--",
                      label="floor (Pinocchio calls), simplified", lw=1)
        if fam:
            for p, style in ((1, ":"), (3, "-.")):
                ref = fam[0].timings[f"{stage}:simplified"].median * (ns / ns[0]) ** p
                ax.loglog(ns, ref, "k" + style, lw=0.8, alpha=0.6, label=f"~ n^{p}")
        ax.set_title(title)
        ax.set_xlabel("n = 6 + 7 k (k arms, pose tasks)")
        ax.grid(True, which="both", alpha=0.3)
        # every measured n as a plain tick (log axes would print 2x10^1 and skip n = 13),
        # thinned where log spacing would make the labels collide
        ticks: list[float] = []
        for n in ns:
            if not ticks or np.log10(n / ticks[-1]) > 0.06:
                ticks.append(float(n))
        ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator(ticks))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%d"))
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        if fam:
            ax.set_xlim(ns[0] / 1.08, ns[-1] * 1.08)
    axes[0].set_ylabel("median time per call [us]")
    axes[0].legend(fontsize=7, loc="upper left")
    axes[1].legend(fontsize=7, loc="upper left")
    fig.suptitle("ffct controllers vs baselines, spacecraft-<k>x7dof")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def results_dir(ctx: object = None) -> Path:
    """Where the report reads ``ffct bench`` results.

    ``ctx.bench_results`` (``ffct reproduce --bench-results DIR``), else the default
    folder of ``ffct bench``: ``bench-results`` in the current directory.
    """
    folder = getattr(ctx, "bench_results", None)
    return Path("bench-results") if folder is None else Path(folder)
