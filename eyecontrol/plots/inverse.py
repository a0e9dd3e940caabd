"""Figures of the static inverse problem: closed form against least-effort forces."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..geometry import MUSCLES
from ..inverse.compare import Comparison, co_contraction_index
from ._save import save_figure

__all__ = ["plot_comparison", "plot_force_profiles"]


def _closed(values: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Append alpha = first + 360 deg so that the polar map closes (alpha grid covers the circle)."""
    a = np.concatenate([alpha[:, 0], [alpha[0, 0] + 2 * np.pi]])
    return a, np.concatenate([values, values[:1]], axis=0)


def plot_comparison(comparison: Comparison, path: str | None = None) -> Figure:
    """Polar maps of each muscle's force: closed form, QP, and their difference.

    Angle: the axis angle alpha of the Listing rotation (eq. 41); radius: the
    rotation angle theta in degrees.  Rows: the closed form of Section 4.2, the
    least-effort QP, and QP minus closed form; columns: the four recti.

    Parameters
    ----------
    comparison : from :func:`eyecontrol.inverse.compare_methods`.
    path : where to save the figure (the format follows the extension).
    """
    c = comparison
    theta_deg = np.degrees(c.theta[0])
    rows = [("closed form (Sec. 4.2)", c.closed_form.forces, "force [N]"),
            (f"least-effort QP (tone {c.tone:g} N)", c.qp.forces, "force [N]"),
            ("QP − closed form", c.difference, "difference [N]")]
    vmax = float(max(c.closed_form.forces.max(), c.qp.forces.max()))
    dmax = float(np.abs(c.difference).max()) or 1.0
    fig = plt.figure(figsize=(13, 10), layout="constrained")
    axes = fig.subplots(3, 4, subplot_kw={"projection": "polar"})
    for r, (label, values, unit) in enumerate(rows):
        diff = r == 2
        mesh = None
        for m, name in enumerate(MUSCLES):
            ax = axes[r, m]
            a, v = _closed(values[..., m], c.alpha)
            kw = dict(cmap="RdBu_r", vmin=-dmax, vmax=dmax) if diff else dict(cmap="viridis", vmin=0, vmax=vmax)
            mesh = ax.pcolormesh(a, theta_deg, v.T, shading="gouraud", **kw)
            top = theta_deg.max() if theta_deg.max() > 0 else 1.0
            ax.set_ylim(0, top)
            ax.set_yticks([top / 2, top], [f"{top / 2:g}°", f"{top:g}°"])
            ax.set_title(f"{name} rectus" if r == 0 else "", fontsize=10)
            ax.tick_params(labelsize=7)
            if m == 0:
                ax.set_ylabel(f"{label}\n\nθ [deg]", labelpad=28, fontsize=9)
        fig.colorbar(mesh, ax=axes[r, :].tolist(), shrink=0.8, label=unit)
    fig.suptitle("Muscle forces over Listing orientations: angle α [deg] of the axis v = (cos α, sin α, 0), "
                 "radius θ [deg]", fontsize=11)
    return save_figure(fig, path, dpi=110)


def plot_force_profiles(comparison: Comparison, alpha_deg: Sequence[float] = (0.0, 45.0, 90.0),
                        path: str | None = None) -> Figure:
    """Forces, effort and co-contraction against theta along a few axis angles, both methods.

    Solid lines: closed form; dashed: least-effort QP.  The alphas must lie on
    the comparison's grid.
    """
    c = comparison
    grid = np.degrees(c.alpha[:, 0])
    picks = []
    for a in alpha_deg:
        hit = np.flatnonzero(np.isclose(grid, float(a) % 360.0, atol=1e-9))
        if hit.size == 0:
            raise ValueError(f"alpha = {a:g} deg is not on the grid {grid.tolist()}")
        picks.append(int(hit[0]))
    theta = np.degrees(c.theta[0])
    fig, axes = plt.subplots(1, len(picks) + 1, figsize=(4.2 * (len(picks) + 1), 3.8), layout="constrained")
    colors = plt.get_cmap("tab10")
    for ax, i in zip(axes, picks):
        for m, name in enumerate(MUSCLES):
            ax.plot(theta, c.closed_form.forces[i, :, m], color=colors(m), label=name)
            ax.plot(theta, c.qp.forces[i, :, m], color=colors(m), ls="--")
        ax.set_title(f"α = {grid[i]:g} deg")
        ax.set_xlabel("θ [deg]")
        ax.set_ylabel("force [N]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, title="solid: closed form, dashed: QP", title_fontsize=7)
    ax = axes[-1]
    ax.plot(theta, c.closed_form.effort.mean(0), color="k", label="effort, closed form")
    ax.plot(theta, c.qp.effort.mean(0), color="k", ls="--", label="effort, QP")
    ax.set_xlabel("θ [deg]")
    ax.set_ylabel("effort Σf² [N²] (mean over α)")
    ax2 = ax.twinx()
    ax2.plot(theta, co_contraction_index(c.closed_form.forces).mean(0), color="tab:red", label="CCI, closed form")
    ax2.plot(theta, co_contraction_index(c.qp.forces).mean(0), color="tab:red", ls="--", label="CCI, QP")
    ax2.set_ylabel("co-contraction index [-]", color="tab:red")
    ax2.set_ylim(0, 1.05)
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], fontsize=7)
    ax.set_title("effort and co-contraction")
    return save_figure(fig, path, dpi=110)
