"""Number and markdown formatting shared by the report's sections."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ffct.report.context import ReportContext

__all__ = ["figure", "fmt", "matrix", "pct", "sci", "table"]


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
    """A markdown table (a ``|`` inside a cell is escaped, so ``|T - I|`` stays one cell)."""
    def cell(c: object) -> str:
        return str(c).replace("\\|", "|").replace("|", "\\|")

    out = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def figure(ctx: ReportContext, path: Path, caption: str) -> str:
    """Markdown for an image in the report directory."""
    rel = path.relative_to(ctx.out).as_posix()
    return f"![{caption}]({rel})\n\n*{caption}*"
