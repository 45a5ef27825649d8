"""Figures of simulated runs in the paper's style (commanded dotted, actual solid).

- :func:`plot_tracking`: Figs. 6 and 9: each tracked coordinate against time, and
  the body's x-y path.
- :func:`plot_error_comparison`: Figs. 7 and 10: position errors of two or more
  controllers side by side.
- :func:`plot_snapshots`: Figs. 5 and 8: the robot seen from above at a few instants,
  with the commanded and actual endpoint paths.

Matplotlib is imported lazily with the Agg backend (no display needed); it is the
``plot`` extra.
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
            ax.plot(log.t, log.reference_position[:, j, a], ":", color="k", lw=1.4,
                    label="commanded")
            ax.plot(log.t, log.position[:, j, a], "-", color="C0", lw=1.0, label="actual")
            ax.set_ylabel(f"{'xyz'[a]} [m]")
            ax.ticklabel_format(axis="y", useOffset=False)
            if r == 0:
                ax.set_title(label, fontsize=10)
        if rotated[j]:
            ax = axs[len(axes_idx), j]
            if planar:  # the angle about z, commanded and actual
                ax.plot(log.t, np.degrees(log.reference_rotation[:, j, 2]), ":", color="k",
                        lw=1.4)
                ax.plot(log.t, np.degrees(log.rotation[:, j, 2]), "-", color="C0", lw=1.0)
                ax.set_ylabel("theta [deg]")
            else:
                angle = np.linalg.norm(log.rotation_error[:, j], axis=1)
                ax.plot(log.t, np.degrees(angle), "-", color="C0", lw=1.0)
                ax.set_ylabel("orientation error [deg]")
            ax.ticklabel_format(axis="y", useOffset=False)
        elif any(rotated):
            axs[len(axes_idx), j].axis("off")
        axs[n_rows - 1, j].set_xlabel("t [s]")
        axs[0, j].legend(fontsize=8, loc="best")
    ax = axs[0, k]
    body_mm = 1e3 * (log.body_position - log.body_position[0])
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
            ax.plot(log.t, 1e3 * err[:, a], "-", lw=0.9, color=f"C{c}")
            ax.axhline(0.0, color="k", lw=0.5)
            ax.set_ylabel(f"{'xyz'[a]} error [mm]")
            if r == 0:
                ax.set_title(name, fontsize=10)
        axs[-1, c].set_xlabel("t [s]")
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

    Links are drawn as segments between consecutive joint origins of each arm and the
    endpoint; the body as the polygon of its arm mounts around its origin; in the
    cooperative scenario the object as a bar between the hands.
    """
    plt = _pyplot()
    model, data = robot.model, robot.model.createData()
    held = log.meta.get("scenario") == "cooperative"
    fig, ax = plt.subplots(figsize=(6.0, 6.0))
    picks = np.linspace(0, log.t.size - 1, count).round().astype(int)
    for n, i in enumerate(picks):
        pin.framesForwardKinematics(model, data, log.q[i])
        shade = 0.25 + 0.75 * n / max(count - 1, 1)
        body = data.oMi[robot.body_joint_id].translation
        mounts = []
        for arm in robot.arms:
            pts = [data.oMi[j].translation for j in arm.joint_ids]
            pts.append(data.oMf[arm.endpoint_id].translation)
            mounts.append(pts[0])
            xy = np.array(pts)[:, :2]
            ax.plot(xy[:, 0], xy[:, 1], "-o", color=(0.1, 0.3, 0.8, shade), ms=2.5, lw=1.5)
        if mounts:
            poly = np.array([body, *mounts, body])[:, :2]
            ax.plot(poly[:, 0], poly[:, 1], "-", color=(0.6, 0.1, 0.1, shade), lw=1.2)
        if held and len(robot.arms) >= 2:  # the grasped object, between the hands
            hands = np.array([data.oMf[a.endpoint_id].translation for a in robot.arms[:2]])
            ax.plot(hands[:, 0], hands[:, 1], "-", color=(0.2, 0.6, 0.2, shade), lw=4.0,
                    solid_capstyle="round")
        ax.plot(body[0], body[1], "s", color=(0.6, 0.1, 0.1, shade), ms=4)
    for j, label in enumerate(log.labels):
        ax.plot(log.reference_position[:, j, 0], log.reference_position[:, j, 1], ":",
                color="k", lw=1.2)
        ax.plot(log.position[:, j, 0], log.position[:, j, 1], "-", color=f"C{j + 1}", lw=0.9,
                label=label)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.axis("equal")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(textwrap.fill(title or _title(log) + " (from above; dotted: commanded)", 70),
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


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
