"""Figures of the open-loop analysis, drawn with matplotlib's Agg canvas (no display).

- :func:`plot_sweep`: each entry of ``T`` against the mass factor, log x axis, the
  nominal point marked (the paper's Figs. 1 and 2), optionally with the paper's
  nominal values and other sweeps for comparison.
- :func:`plot_curves`: a few named curves against a factor (deviation, ``|f_NL|``).
- :func:`plot_map`: a scalar over a 2D configuration grid.
- :func:`plot_histogram`: distributions of Monte-Carlo errors.

Every function writes a PNG and returns its path. matplotlib is the ``plot`` extra;
figures are built on ``matplotlib.figure.Figure`` directly, so no global backend or
pyplot state is touched.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ffct.analysis.sweeps import SweepResult
from ffct.errors import AnalysisError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["coincident_with", "plot_curves", "plot_histogram", "plot_map", "plot_sweep",
           "shared_half_range"]

_DPI = 110


def _figure(rows: int, cols: int, size: tuple[float, float]) -> tuple[Figure, np.ndarray]:
    try:
        from matplotlib.figure import Figure
    except ImportError:  # pragma: no cover - the plot extra is missing
        raise AnalysisError("plotting needs matplotlib: pip install 'ffct[plot]'") from None
    fig = Figure(figsize=size, layout="constrained")
    axes = np.atleast_2d(fig.subplots(rows, cols, squeeze=False))
    return fig, axes


def _save(fig: Figure, path: str | Path) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=_DPI)
    return out


def _short(label: str) -> str:
    return label.split(".", 1)[-1]


def plot_sweep(result: SweepResult, path: str | Path, *, title: str = "",
               xlabel: str | None = None, paper: np.ndarray | None = None,
               paper_label: str = "paper", compare: Sequence[tuple[str, SweepResult]] = (),
               config: int = 0, band: float | None = 0.01) -> Path:
    """Each entry of ``T`` against the factor (log x), nominal point marked.

    Every panel is drawn on the same scale around the identity (1 on the diagonal,
    0 off it), wide enough for the largest deviation and at least 1.5 times
    ``band``, with the ``+-band`` strip shaded: flat trends look flat, and a glance
    tells whether T stays within the band.

    Args:
        result: A sweep (select a block first: one subplot per entry).
        path: PNG path.
        title: Figure title (a second line states the band and the shared scale).
        xlabel: x-axis label (default from the parameter).
        paper: The paper's T at the nominal factor, drawn as a star per entry.
        paper_label: Legend label of ``paper``.
        compare: ``(label, sweep)`` pairs drawn dashed (same labels).
        config: Configuration index to plot.
        band: Relative band around the identity to shade (None: no band).
    """
    sub = result.at_config(config)
    m = len(sub.labels)
    fig, axes = _figure(m, m, (3.3 * m, 2.6 * m + 0.7))
    k = sub.nominal_point(config)
    target = np.eye(m)
    curves = [sub.T] + [other.at_config(config).T for _, other in compare]
    if paper is not None:
        curves.append(np.asarray(paper)[None])
    half = shared_half_range(curves, target, band)
    for i in range(m):
        for j in range(m):
            ax = axes[i, j]
            name = f"T[{_short(sub.labels[i])},{_short(sub.labels[j])}]"
            if band:
                ax.axhspan(target[i, j] - band, target[i, j] + band, color="0.55", alpha=0.18,
                           lw=0, label=f"identity ± {100 * band:g}%")
            ax.axhline(target[i, j], color="0.2", lw=0.9, label="identity (T = I)")
            ax.semilogx(sub.factors, sub.T[:, i, j], "-", color="C0", label="ffct")
            for c, (label, other) in enumerate(compare, start=1):
                o = other.at_config(config)
                ax.semilogx(o.factors, o.T[:, i, j], "--", color=f"C{c}", label=label)
            ax.axvline(sub.nominal, color="0.5", lw=0.8, ls=":")
            ax.plot([sub.factors[k]], [sub.T[k, i, j]], "o", color="C0", ms=5,
                    label="nominal")
            if paper is not None:
                ax.plot([sub.nominal], [paper[i, j]], "*", color="C3", ms=9, label=paper_label)
            ax.set_ylim(target[i, j] - half, target[i, j] + half)
            ax.set_title(name, fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
            ax.tick_params(labelsize=8)
            ax.ticklabel_format(axis="y", useOffset=False)
            if i == m - 1:
                ax.set_xlabel(xlabel or f"{result.parameter} factor", fontsize=8)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7.5, loc="outside lower center",
               ncol=min(len(labels), 4))
    scale = (f"every panel spans ±{_pct(half)} around the identity"
             + (f"; shaded: within {100 * band:g}% of it" if band else ""))
    fig.suptitle(f"{title}\n{scale}" if title else scale, fontsize=10)
    return _save(fig, path)


def shared_half_range(curves: Sequence[np.ndarray], target: np.ndarray,
                      band: float | None) -> float:
    """Half-height of every panel of :func:`plot_sweep`.

    The largest deviation of any curve from ``target`` (with a 12% margin), and at
    least 1.5 times ``band``.
    """
    dev = max(float(np.nanmax(np.abs(np.asarray(c) - target))) for c in curves)
    return max(1.12 * dev, 1.5 * (band or 0.0), 1e-6)


def coincident_with(curves: Mapping[str, np.ndarray], rtol: float = 0.02) -> dict[str, str]:
    """For each curve within ``rtol`` of an earlier one everywhere, that earlier one's name."""
    out: dict[str, str] = {}
    seen: list[tuple[str, np.ndarray]] = []
    for label, y in curves.items():
        y = np.asarray(y, dtype=float)
        same = next((name for name, other in seen
                     if other.shape == y.shape and np.all(np.isfinite(y))
                     and np.allclose(y, other, rtol=rtol, atol=0.0)), None)
        if same is not None:
            out[label] = same
        seen.append((label, y))
    return out


def _pct(x: float) -> str:
    return f"{100 * x:.2g}%"


def plot_curves(path: str | Path, x: np.ndarray, curves: Mapping[str, np.ndarray], *,
                xlabel: str, ylabel: str, title: str = "", logx: bool = True,
                logy: bool = False, nominal: float | None = 1.0,
                hlines: Mapping[str, float] | None = None) -> Path:
    """Named curves against ``x``, with an optional nominal line and horizontal guides.

    Each curve has its own colour, line style and marker, the first drawn widest, so
    that a curve lying on another stays visible; a curve within 2% of an earlier one
    everywhere says so in the legend ("on top of ...").
    """
    fig, axes = _figure(1, 1, (6.0, 3.6))
    ax = axes[0, 0]
    styles = ("-", "--", "-.", ":")
    markers = ("o", "s", "^", "v", "D", "x")
    on_top = coincident_with(curves)
    n = len(curves)
    for c, (label, y) in enumerate(curves.items()):
        text = f"{label} (on top of '{on_top[label]}')" if label in on_top else label
        width = 1.0 + 1.6 * (n - 1 - c) / max(n - 1, 1)
        ax.plot(x, y, styles[c % len(styles)], color=f"C{c}", lw=width,
                marker=markers[c % len(markers)], ms=4, markevery=(c % 3, 3), label=text,
                alpha=0.9)
    for c, (label, y) in enumerate((hlines or {}).items()):
        ax.axhline(y, color=f"C{len(curves) + c}", ls="--", lw=0.9, label=label)
    if nominal is not None:
        ax.axvline(nominal, color="0.5", lw=0.8, ls=":")
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def plot_map(path: str | Path, values: np.ndarray, x: Sequence[float], y: Sequence[float], *,
             xlabel: str, ylabel: str, title: str = "", colorbar: str = "",
             marker: tuple[float, float] | None = None) -> Path:
    """A scalar ``values[iy, ix]`` over a grid (NaN cells blank), optional marker."""
    fig, axes = _figure(1, 1, (5.6, 4.4))
    ax = axes[0, 0]
    mesh = ax.pcolormesh(np.asarray(x), np.asarray(y), np.asarray(values), shading="nearest",
                         cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=colorbar)
    if marker is not None:
        ax.plot([marker[0]], [marker[1]], "r*", ms=12)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def plot_histogram(path: str | Path, samples: Mapping[str, np.ndarray], *, xlabel: str,
                   title: str = "", bins: int = 30) -> Path:
    """Overlaid histograms of positive samples on a log x axis."""
    fig, axes = _figure(1, 1, (6.0, 3.6))
    ax = axes[0, 0]
    finite = [s[np.isfinite(s) & (s > 0)] for s in samples.values()]
    both = np.concatenate([f for f in finite if f.size]) if any(f.size for f in finite) else \
        np.array([1e-6, 1.0])
    edges = np.logspace(np.log10(both.min()), np.log10(both.max()), bins + 1)
    for c, (label, s) in enumerate(zip(samples, finite, strict=True)):
        ax.hist(s, bins=edges, alpha=0.55, color=f"C{c}", label=label)
    ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("samples")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)
