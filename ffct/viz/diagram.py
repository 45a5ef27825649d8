"""The paper's Fig. 3 from code: the closed loop a model-simplified CT controller makes.

Reference -> PD feedback -> CT law (the model simplification inside) -> free-flying
robot, the measured state fed back. The CT law and the robot together act as
``a = T a_des + f_NL`` (Eq. 14): diagonal terms of ``T`` change the loop gain
``K_g`` (Eqs. 18, 19), off-diagonal terms couple the axes ``K_x`` (Eq. 20).
"""

from __future__ import annotations

from pathlib import Path

from ffct.errors import FfctError

__all__ = ["plot_block_diagram"]

_DPI = 110


def plot_block_diagram(path: str | Path, kp: float = 100.0, kv: float = 22.0) -> Path:
    """Draw the controller's block diagram (the paper's Fig. 3) into a PNG (or SVG/PDF).

    Args:
        path: Output file; the format follows the suffix.
        kp: Position gain shown in the PD block [1/s^2] (the paper: 100).
        kv: Velocity gain shown in the PD block [1/s] (the paper: 22).

    Raises:
        FfctError: matplotlib is missing.
    """
    try:
        from matplotlib.figure import Figure
        from matplotlib.patches import FancyArrowPatch, FancyBboxPatch
    except ImportError:
        raise FfctError("the diagram needs matplotlib: pip install 'ffct[plot]'") from None
    fig = Figure(figsize=(10.5, 4.6))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 105)
    ax.set_ylim(0, 46)
    ax.axis("off")

    def box(x: float, y: float, w: float, h: float, title: str, body: str, color: str,
            dashed: bool = False) -> None:
        ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.4,rounding_size=1.2",
                                    facecolor=color, edgecolor="0.2", lw=1.2,
                                    ls="--" if dashed else "-"))
        ax.text(x + w / 2, y + h - 1.6, title, ha="center", va="top", fontsize=10,
                weight="bold")
        ax.text(x + w / 2, y + h - 5.2, body, ha="center", va="top", fontsize=8.2,
                linespacing=1.35)

    def arrow(xy0: tuple[float, float], xy1: tuple[float, float], text: str = "",
              offset: tuple[float, float] = (0.0, 1.4), style: str = "-|>") -> None:
        ax.add_patch(FancyArrowPatch(xy0, xy1, arrowstyle=style, mutation_scale=13,
                                     lw=1.3, color="0.15", shrinkA=0, shrinkB=0))
        if text:
            ax.text((xy0[0] + xy1[0]) / 2 + offset[0], (xy0[1] + xy1[1]) / 2 + offset[1],
                    text, ha="center", va="bottom", fontsize=8.5)

    y = 29.0  # centre line of the forward path
    box(0.5, 22.0, 12.5, 14.0, "reference", "endpoint or object\n"
        r"$x_{ref}(t),\ v_{ref},\ a_{ref}$", "#eef3fb")
    ax.add_patch(FancyBboxPatch((16.7, y - 1.8), 3.6, 3.6, boxstyle="circle,pad=0",
                                facecolor="white", edgecolor="0.2", lw=1.2))
    ax.text(18.5, y, "+\n-", ha="center", va="center", fontsize=8, linespacing=0.8)
    arrow((13.4, y), (16.7, y))
    box(25.0, 22.0, 16.0, 14.0, "PD feedback",
        r"$a_{des} = a_{ref}$" "\n" r"$+\ K_v\,(v_{ref} - v)$" "\n"
        r"$+\ K_p\,(x_{ref} - x)$" f"\nKp = {kp:g}, Kv = {kv:g}", "#fdf3e3")
    arrow((20.3, y), (24.6, y), "errors")
    box(47.5, 15.0, 26.0, 26.0, "CT law", "", "#eaf6ea")
    box(49.5, 17.0, 22.0, 17.5, "model simplification",
        "body acceleration taken as 0:\n"
        r"$J\,\dot{u}_{arms} = a_{des} - \dot{\mathcal{J}}^{*} u$" "\n"
        "(fixed-base Jacobian; body velocity\nkept in the drift, Eq. 12),\n"
        r"then RNEA $\rightarrow$ torques $\tau$", "#ffffff", dashed=True)
    arrow((41.4, y), (47.1, y), r"$a_{des}$")
    box(80.0, 22.0, 17.0, 14.0, "free-flying robot",
        "body and arms, no gravity,\nmomentum conserved", "#f3eefb")
    arrow((73.9, y), (79.6, y), r"$\tau$")
    # feedback path: robot output back under the blocks into the summing junction
    ax.plot([97.4, 101.5, 101.5, 18.5], [y, y, 9.0, 9.0], color="0.15", lw=1.3)
    arrow((18.5, 9.0), (18.5, y - 1.8), "")
    ax.text(60.0, 9.6, "sensed endpoint (or object) state  x, v", ha="center", va="bottom",
            fontsize=8.5)
    ax.text(99.5, y + 1.2, "x, v", ha="center", va="bottom", fontsize=8.5)
    # what the simplification does to the loop
    ax.text(52.0, 44.0, r"CT law + robot act as  $a = T\,a_{des} + f_{NL}$  (Eq. 14);  "
            r"$T = I$ for the full-order law, $T \approx I$ for the simplified one",
            ha="center", va="center", fontsize=9.5)
    ax.text(52.0, 3.5, r"diagonal of $T$: loop gain $K_g$,  $\omega_{new} = \sqrt{K_g}\,"
            r"\omega$,  $\zeta_{new} = \sqrt{K_g}\,\zeta$  (Eqs. 18, 19);   off-diagonal: "
            r"cross coupling $e = K_x\,a_{cross}$  (Eq. 20)", ha="center", va="center",
            fontsize=8.5, color="0.25")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=_DPI)
    return out
