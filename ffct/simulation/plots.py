"""Figures of simulated runs in the paper's style (commanded dotted, actual solid).

- :func:`plot_tracking`: Figs. 6 and 9: each tracked coordinate against time, and
  the body's x-y path.
- :func:`plot_error_comparison`: Figs. 7 and 10: position errors of two or more
  controllers side by side.
- :func:`plot_snapshots`: Figs. 5 and 8: the robot seen from above at a few instants,
  with the commanded and actual endpoint paths.

Matplotlib is imported lazily with the Agg backend (no display needed); it is the
``plot`` extra. A curve of more than :data:`MAX_PLOT_POINTS` samples (a long run) is
thinned before it is drawn: per time bucket the samples with the smallest and the
largest value, so every peak stays in the figure; paths keep every k-th point.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.errors import FfctError
from ffct.robot import Robot
from ffct.simulation.simulator import SimulationLog


def _pyplot():  # noqa: ANN202 - matplotlib's module
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - the plot extra is installed by make
        raise FfctError("plots need matplotlib: pip install 'ffct[plot]'") from exc
    return plt


#: Most points drawn per curve (a figure is a few thousand pixels wide).
MAX_PLOT_POINTS = 8000


def _thin(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)`` with at most :data:`MAX_PLOT_POINTS` samples: per bucket, min and max."""
    n = len(t)
    if n <= MAX_PLOT_POINTS:
        return t, y
    buckets = MAX_PLOT_POINTS // 2
    size = -(-n // buckets)
    padded = np.full(buckets * size, np.nan)
    padded[:n] = y
    rows = padded.reshape(buckets, size)
    finite = np.isfinite(rows)
    low = np.argmin(np.where(finite, rows, np.inf), axis=1)
    high = np.argmax(np.where(finite, rows, -np.inf), axis=1)
    start = np.arange(buckets) * size
    keep = np.unique(np.concatenate([start + low, start + high, [0, n - 1]]))
    keep = keep[keep < n]
    return t[keep], np.asarray(y)[keep]


def _thin_path(xy: np.ndarray) -> np.ndarray:
    """Every k-th point of a path (and its last), at most about :data:`MAX_PLOT_POINTS`."""
    step = -(-len(xy) // MAX_PLOT_POINTS)
    return xy if step <= 1 else np.concatenate([xy[::step], xy[-1:]])


def _axes_of(log: SimulationLog) -> list[int]:
    """Coordinates that move (x, y, and z only in 3D)."""
    span = np.nanmax(np.abs(log.position[:, :, 2])) if log.position.size else 0.0
    return [0, 1, 2] if span > 1e-9 else [0, 1]


def plot_tracking(log: SimulationLog, path: str | Path, title: str = "") -> Path:
    """Commanded (dotted) and actual (solid) coordinates, and the body path (Figs. 6, 9).

    One column per monitored frame (x, y and, in 3D, z against time, plus the
    orientation when it is tracked: the angle about z in the plane, the error angle
    in 3D) and one for the body's x-y path relative to its start [mm].
    """
    plt = _pyplot()
    axes_idx = _axes_of(log)
    planar = len(axes_idx) == 2
    k = len(log.labels)
    rotated = [np.all(np.isfinite(log.reference_rotation[:, j])) for j in range(k)]
    n_rows = len(axes_idx) + (1 if any(rotated) else 0)
    fig, axs = plt.subplots(n_rows, k + 1, figsize=(4.2 * (k + 1), 2.3 * n_rows),
                            squeeze=False)
    for j, label in enumerate(log.labels):
        for r, a in enumerate(axes_idx):
            ax = axs[r, j]
            ax.plot(*_thin(log.t, log.reference_position[:, j, a]), ":", color="k", lw=1.4,
                    label="commanded")
            ax.plot(*_thin(log.t, log.position[:, j, a]), "-", color="C0", lw=1.0,
                    label="actual")
            ax.set_ylabel(f"{'xyz'[a]} [m]")
            ax.ticklabel_format(axis="y", useOffset=False)
            if r == 0:
                ax.set_title(label, fontsize=10)
        if rotated[j]:
            ax = axs[len(axes_idx), j]
            if planar:  # the angle about z, commanded and actual
                ax.plot(*_thin(log.t, np.degrees(log.reference_rotation[:, j, 2])), ":",
                        color="k", lw=1.4)
                ax.plot(*_thin(log.t, np.degrees(log.rotation[:, j, 2])), "-", color="C0",
                        lw=1.0)
                ax.set_ylabel("theta [deg]")
            else:
                angle = np.linalg.norm(log.rotation_error[:, j], axis=1)
                ax.plot(*_thin(log.t, np.degrees(angle)), "-", color="C0", lw=1.0)
                ax.set_ylabel("orientation error [deg]")
            ax.ticklabel_format(axis="y", useOffset=False)
        elif any(rotated):
            axs[len(axes_idx), j].axis("off")
        axs[n_rows - 1, j].set_xlabel("t [s]")
        axs[0, j].legend(fontsize=8, loc="best")
    ax = axs[0, k]
    body_mm = _thin_path(1e3 * (log.body_position - log.body_position[0]))
    ax.plot(body_mm[:, 0], body_mm[:, 1], "-", color="C3")
    ax.plot(0.0, 0.0, "o", color="C3", ms=4)
    ax.set_title("body x-y path from its start (actual)", fontsize=10)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_aspect("equal", adjustable="datalim")
    for r in range(1, n_rows):
        axs[r, k].axis("off")
    fig.suptitle(textwrap.fill(title or _title(log), 110), fontsize=10)
    fig.tight_layout()
    log.release()  # a spooled log: its pages back to disk
    return _save(fig, path)


def plot_error_comparison(logs: Mapping[str, SimulationLog], path: str | Path,
                          monitor: int | None = None, title: str = "") -> Path:
    """Position errors of several runs side by side, per axis (Figs. 7 and 10).

    Args:
        logs: Run name (e.g. "full-order", "simplified") to log.
        path: Output PNG.
        monitor: Index of the monitored frame (default: the last one with a reference).
        title: Figure title.
    """
    plt = _pyplot()
    first = next(iter(logs.values()))
    if monitor is None:
        with_ref = [j for j in range(len(first.labels))
                    if np.all(np.isfinite(first.reference_position[:, j]))]
        monitor = with_ref[-1] if with_ref else 0
    axes_idx = _axes_of(first)
    fig, axs = plt.subplots(len(axes_idx), len(logs), figsize=(4.2 * len(logs),
                                                               2.3 * len(axes_idx)),
                            squeeze=False, sharex=True, sharey="row")
    for c, (name, log) in enumerate(logs.items()):
        err = log.position_error[:, monitor]
        for r, a in enumerate(axes_idx):
            ax = axs[r, c]
            ax.plot(*_thin(log.t, 1e3 * err[:, a]), "-", lw=0.9, color=f"C{c}")
            ax.axhline(0.0, color="k", lw=0.5)
            ax.set_ylabel(f"{'xyz'[a]} error [mm]")
            if r == 0:
                ax.set_title(name, fontsize=10)
        axs[-1, c].set_xlabel("t [s]")
        log.release()
    meta = first.meta
    context = " / ".join(str(meta[k]) for k in ("scenario", "robot") if meta.get(k))
    imp = meta.get("imperfections")
    if imp and imp != "none":
        context += f" [{imp}]"
    fig.suptitle(textwrap.fill(title or f"{first.labels[monitor]}: position error ({context})",
                               90), fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_snapshots(log: SimulationLog, robot: Robot, path: str | Path, count: int = 6,
                   title: str = "") -> Path:
    """The robot seen from above at ``count`` instants, with endpoint paths (Figs. 5, 8).

    Each snapshot is drawn in the colour of its time (colour bar, and its number
    1..count at the moving endpoint); in each, the body is the thick outline through
    its origin and the arm mounts, the arms the thin lines through the joints (dots),
    and in the cooperative scenario the object the green bar between the hands.
    Actual paths are solid, commanded ones dots on top; a frame that stays put (a
    held endpoint) is a star.
    """
    plt = _pyplot()
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.lines import Line2D

    model, data = robot.model, robot.model.createData()
    held = log.meta.get("scenario") == "cooperative" or "cooperative" in str(
        log.meta.get("text", ""))
    fig, ax = plt.subplots(figsize=(6.6, 6.0))
    picks = np.linspace(0, log.t.size - 1, count).round().astype(int)
    cmap = ListedColormap(plt.get_cmap("viridis")(np.linspace(0.0, 0.85, 256)))  # no pale yellow
    norm = Normalize(float(log.t[0]), float(log.t[-1]))
    moving = next((j for j in range(len(log.labels)) if not stays_put(log, j)), None)
    for n, i in enumerate(picks):
        color = cmap(norm(log.t[i]))
        pin.framesForwardKinematics(model, data, log.q[i])
        body = data.oMi[robot.body_joint_id].translation
        mounts = []
        for arm in robot.arms:
            pts = [data.oMi[j].translation for j in arm.joint_ids]
            pts.append(data.oMf[arm.endpoint_id].translation)
            mounts.append(pts[0])
            xy = np.array(pts)[:, :2]
            ax.plot(xy[:, 0], xy[:, 1], "-o", color=color, ms=2.5, lw=1.3, alpha=0.9)
        if mounts:
            poly = np.array([body, *mounts, body])[:, :2]
            ax.plot(poly[:, 0], poly[:, 1], "-", color=color, lw=4.0, alpha=0.45,
                    solid_capstyle="round")
        if held and len(robot.arms) >= 2:  # the grasped object, between the hands
            hands = np.array([data.oMf[a.endpoint_id].translation for a in robot.arms[:2]])
            ax.plot(hands[:, 0], hands[:, 1], "-", color=(0.2, 0.6, 0.2), lw=5.0, alpha=0.55,
                    solid_capstyle="round")
        if moving is not None:
            tip = log.position[i, moving, :2]
            ax.annotate(str(n + 1), tip, xytext=(5, 4) if n % 2 else (-11, -12),
                        textcoords="offset points",
                        fontsize=8, color=color, weight="bold")
    handles = [Line2D([], [], color="0.4", lw=4.0, alpha=0.6,
                      label="body (outline through the arm mounts)"),
               Line2D([], [], color="0.4", lw=1.3, marker="o", ms=2.5,
                      label="arms (dots: joints)")]
    if held:
        handles.append(Line2D([], [], color=(0.2, 0.6, 0.2), lw=5.0, alpha=0.6,
                              label="object (held by both hands)"))
    for j, label in enumerate(log.labels):
        c = f"C{j + 1}"
        pos = _thin_path(log.position[:, j])
        ref = _thin_path(log.reference_position[:, j])
        if stays_put(log, j):  # a frame held in place: a star
            ax.plot(pos[0, 0], pos[0, 1], "*", color=c, ms=13, mec="k", mew=0.6, zorder=5)
            handles.append(Line2D([], [], ls="none", marker="*", color=c, ms=11, mec="k",
                                  mew=0.6, label=f"{label}: stays within 2 mm"))
            continue
        ax.plot(pos[:, 0], pos[:, 1], "-", color=c, lw=1.8, zorder=5)
        handles.append(Line2D([], [], color=c, lw=1.6, label=f"{label}: actual path"))
        if np.any(np.isfinite(ref)):
            ax.plot(ref[:, 0], ref[:, 1], ls="none", marker="o", ms=3.4,
                    markevery=max(1, len(ref) // 36), color="k", zorder=4)
            handles.append(Line2D([], [], ls="none", marker="o", ms=3.4, color="k",
                                  label=f"{label}: commanded (dots)"))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.axis("equal")
    ax.legend(handles=handles, fontsize=7.5, loc="best", framealpha=0.85)
    bar = fig.colorbar(ScalarMappable(norm, cmap), ax=ax, shrink=0.8, pad=0.02)
    bar.set_label(f"snapshot time [s] (numbered 1-{count} in time order)")
    for t in log.t[picks]:
        bar.ax.axhline(t, color="w", lw=1.0)
    ax.set_title(textwrap.fill(title or _title(log) + " (seen from above)", 70), fontsize=10)
    fig.tight_layout()
    log.release()
    return _save(fig, path)


def stays_put(log: SimulationLog, monitor: int, tol: float = 2e-3) -> bool:
    """Whether a monitored frame stays within ``tol`` [m] of its start (x-y) all run."""
    xy = log.position[:, monitor, :2]
    return bool(np.all(np.isfinite(xy)) and np.abs(xy - xy[0]).max() <= tol)


def _title(log: SimulationLog) -> str:
    meta = log.meta
    parts = [str(meta.get(k)) for k in ("scenario", "robot", "controller") if meta.get(k)]
    imp = meta.get("imperfections")
    if imp and imp != "none":
        parts.append(f"[{imp}]")
    return " / ".join(parts)


def _save(fig: object, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)  # type: ignore[attr-defined]
    import matplotlib.pyplot as plt

    plt.close(fig)  # type: ignore[arg-type]
    return path
