"""Figures of the report's closed-loop studies, on matplotlib's Agg canvas (no display).

- :func:`plot_measured_errors`: true errors beside the camera-measured ones (Figs. 7, 10).
- :func:`plot_monte_carlo_distributions`: the closed-loop Monte Carlo's distributions.
- :func:`plot_safety_chart`: when the simplification is safe, over mass ratio and reach.
- :func:`plot_rule_check`: a rule of thumb's predictions against the computed points.

Each writes a PNG and returns its path (matplotlib is the ``plot`` extra).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ffct.errors import AnalysisError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ffct.analysis.closed_loop_mc import ClosedLoopMonteCarlo

__all__ = ["plot_measured_errors", "plot_monte_carlo_distributions", "plot_rule_check",
           "plot_safety_chart"]

_DPI = 110


def _figure(rows: int, cols: int, size: tuple[float, float], **kw: object
            ) -> tuple[Figure, np.ndarray]:
    try:
        from matplotlib.figure import Figure
    except ImportError:  # pragma: no cover - the plot extra is missing
        raise AnalysisError("plotting needs matplotlib: pip install 'ffct[plot]'") from None
    fig = Figure(figsize=size, layout="constrained")
    return fig, np.atleast_2d(fig.subplots(rows, cols, squeeze=False, **kw))


def _save(fig: Figure, path: str | Path) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=_DPI)
    return out


def plot_measured_errors(path: str | Path,
                         runs: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
                         resolution: Sequence[float], title: str = "") -> Path:
    """Each run's x and y error, true (line) and as the camera measures it (steps).

    Args:
        path: Output PNG.
        runs: ``{name: (t (N,), true error (N, 3), measured error (N, 3))}`` [s, m].
        resolution: The camera's grid (x, y) [m], for the legend.
        title: Figure title.
    """
    fig, axes = _figure(2, len(runs), (4.4 * len(runs), 4.6), sharex=True, sharey="row")
    for c, (name, (t, true, measured)) in enumerate(runs.items()):
        for r, axis in enumerate("xy"):
            ax = axes[r, c]
            ax.step(t, 1e3 * measured[:, r], where="post", lw=0.8, color="0.55",
                    label=f"camera ({1e3 * resolution[r]:g} mm grid)")
            ax.plot(t, 1e3 * true[:, r], lw=1.0, color=f"C{c}", label="true")
            ax.axhline(0.0, color="k", lw=0.5)
            ax.set_ylabel(f"{axis} error [mm]")
            if r == 0:
                ax.set_title(name, fontsize=10)
            ax.legend(fontsize=7, loc="upper right")
        axes[-1, c].set_xlabel("t [s]")
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def plot_monte_carlo_distributions(path: str | Path, mc: ClosedLoopMonteCarlo) -> Path:
    """Violins of each controller's largest error, and the two effects' histograms."""
    fig, axes = _figure(1, 2, (10.0, 3.8))
    ax = axes[0, 0]
    names = (("error_full", "full order"), ("error_simplified", "simplified"),
             ("error_mass_error", "full order,\nper-link 1% model"))
    data = [1e3 * mc.column(c) for c, _ in names]
    ax.violinplot(data, showmedians=True)
    ax.set_xticks(range(1, len(names) + 1), [n for _, n in names], fontsize=8)
    ax.set_ylabel("largest error of the circling endpoint [mm]")
    ax.set_title(f"{len(mc)} samples, sensing noise", fontsize=10)
    ax = axes[0, 1]
    simp, mass = 1e3 * mc.column("d_simplification"), 1e3 * mc.column("d_mass_error")
    both = np.concatenate([simp, mass])
    both = both[both > 0]
    edges = np.logspace(np.log10(both.min()), np.log10(both.max()), 41)
    ax.hist(simp, bins=edges, alpha=0.6, color="C1", label="simplification (B - A)")
    ax.hist(mass, bins=edges, alpha=0.6, color="C2", label="per-link 1% model error (C - A)")
    ax.set_xscale("log")
    ax.set_xlabel("largest change of the error trajectory [mm]")
    ax.set_ylabel("samples")
    ax.legend(fontsize=8)
    ax.set_title(f"simplification smaller in {mc.simplification_smaller} of {len(mc)}",
                 fontsize=10)
    return _save(fig, path)


def plot_safety_chart(path: str | Path, panels: Sequence[Mapping[str, object]],
                      *, title: str = "", columns: int = 4) -> Path:
    """Filled contours of a quantity over (arm-to-body mass ratio, reach), one per robot.

    Args:
        path: Output PNG.
        panels: One mapping per panel: ``name``, ``ratio`` (mass ratios, (r,)),
            ``reach`` (reach factors, (s,)), ``values`` ((s, r), positive), ``label``
            (colour bar), ``line`` (level of the 1% model-error line) and optionally
            ``rule`` ((s, r), the rule of thumb's prediction, drawn dashed at ``line``).
        title: Figure title.
        columns: Panels per row.
    """
    cols = min(columns, len(panels))
    rows = -(-len(panels) // cols)
    fig, axes = _figure(rows, cols, (3.6 * cols + 0.6, 3.3 * rows + 0.3))
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    for ax, p in zip(axes.ravel(), panels, strict=False):
        x, y = np.asarray(p["ratio"], float), np.asarray(p["reach"], float)
        z = np.log10(np.clip(np.asarray(p["values"], float), 1e-12, None))
        cs = ax.contourf(x, y, z, levels=20, cmap="viridis")
        line = float(np.log10(float(p["line"])))  # type: ignore[arg-type]
        if z.min() < line < z.max():
            ax.contour(x, y, z, levels=[line], colors="w", linewidths=1.6)
        if p.get("rule") is not None:
            zr = np.log10(np.clip(np.asarray(p["rule"], float), 1e-12, None))
            if zr.min() < line < zr.max():
                ax.contour(x, y, zr, levels=[line], colors="r", linewidths=1.2,
                           linestyles="dashed")
        ax.set_xscale("log")
        ax.set_xlabel("arm-to-body mass ratio")
        ax.set_ylabel("reach (x arm length)")
        ax.set_title(str(p["name"]), fontsize=9)
        fig.colorbar(cs, ax=ax, label=f"log10 {p['label']}")
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def plot_rule_check(path: str | Path, pairs: Mapping[str, tuple[np.ndarray, np.ndarray]],
                    *, level: float = 0.01) -> Path:
    """Predicted against computed values, log-log, one colour per robot, with y = x.

    Args:
        path: Output PNG.
        pairs: ``{robot: (computed, predicted)}``, positive.
        level: A level to mark on both axes (the 1% line).
    """
    fig, axes = _figure(1, 1, (5.0, 4.4))
    ax = axes[0, 0]
    every = np.concatenate([np.concatenate([np.ravel(a), np.ravel(b)])
                            for a, b in pairs.values()])
    every = every[np.isfinite(every) & (every > 0)]
    lo, hi = every.min() / 1.5, every.max() * 1.5
    for c, (name, (actual, predicted)) in enumerate(pairs.items()):
        ax.loglog(np.ravel(actual), np.ravel(predicted), ".", ms=3, color=f"C{c}", label=name)
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8, label="rule = computed")
    for f in (0.5, 2.0):
        ax.plot([lo, hi], [f * lo, f * hi], "k:", lw=0.6)
    ax.axvline(level, color="0.6", lw=0.6)
    ax.axhline(level, color="0.6", lw=0.6)
    ax.set_xlabel("computed max |T - I|")
    ax.set_ylabel("rule of thumb")
    ax.legend(fontsize=7)
    ax.set_title("rule of thumb against the campaign (dotted: factor 2)", fontsize=9)
    return _save(fig, path)
