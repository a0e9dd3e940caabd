"""Figures of the static direct problem: Figure 14, convergence, pulley displacement."""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..direct import DirectResult, PulleySweep
from ._save import save_figure

__all__ = ["plot_fig14", "plot_convergence", "plot_pulley_sweep"]

# Figure 14 of the paper: theta [deg] at the printed steps.
FIG14_PAPER = {1: 9.7299, 2: 14.6904, 3: 17.2352, 20: 20.0000}


def plot_fig14(result: DirectResult, path: str | None = None) -> Figure:
    """Theta after each step of the recursive algorithm (eqs. 17-21), with Figure 14's values.

    Parameters
    ----------
    result
        A single-case :func:`~eyecontrol.direct.direct_recursive` result.
    path
        Where to save the figure.
    """
    if result.trace_theta is None or np.ndim(result.trace_theta) != 1:
        raise ValueError("plot_fig14 needs a single-case recursive result (with trace_theta)")
    trace = np.degrees(result.trace_theta)
    steps = np.arange(1, trace.size + 1)
    fig, ax = plt.subplots(figsize=(6.0, 3.6), layout="constrained")
    ax.plot(steps, trace, "o-", ms=3, label="this implementation")
    ax.plot(list(FIG14_PAPER), list(FIG14_PAPER.values()), "s", mfc="none", ms=8, color="C3",
            label="paper, Figure 14")
    ax.axhline(trace[-1], color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("step K")
    ax.set_ylabel(r"$\theta[K]$ [deg]")
    f = ", ".join(f"{x:.4f}" for x in result.forces)
    ax.set_title(f"Recursive algorithm, f = [{f}] N", fontsize=9)
    ax.legend(loc="lower right")
    return save_figure(fig, path, dpi=150)


def plot_convergence(errors: Mapping[str, np.ndarray], path: str | None = None) -> Figure:
    """Orientation error [deg] against iteration, one line per method, log scale.

    Parameters
    ----------
    errors
        Method label -> errors after iterations 0, 1, 2, ... (zeros are drawn
        at the bottom of the axis, as converged to round-off).
    """
    fig, ax = plt.subplots(figsize=(6.0, 3.6), layout="constrained")
    floor = 1e-17
    for label, err in errors.items():
        err = np.maximum(np.asarray(err, dtype=float), floor)
        ax.semilogy(np.arange(err.size), err, "o-", ms=3, label=label)
    ax.set_xlabel("iteration")
    ax.set_ylabel("orientation error [deg]")
    ax.set_ylim(bottom=floor)
    ax.grid(True, which="major", lw=0.3)
    ax.legend()
    return save_figure(fig, path, dpi=150)


def plot_pulley_sweep(sweep: PulleySweep, path: str | None = None) -> Figure:
    """Torsion of the pulley model's equilibrium against pulley displacement.

    One line per force set; the displacement is the length of the common
    shift of all four pulleys [mm].
    """
    d = sweep.distance * 1e3
    tors = np.degrees(sweep.torsion).reshape(len(d), -1)
    forces = sweep.forces.reshape(-1, 4)
    fig, ax = plt.subplots(figsize=(6.0, 3.6), layout="constrained")
    for j in range(tors.shape[1]):
        label = "f = [" + ", ".join(f"{x:.3g}" for x in forces[j]) + "] N"
        ax.plot(d, tors[:, j], "o-", ms=3, label=label)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("pulley displacement [mm]")
    ax.set_ylabel(r"torsion $u_z$ [deg]")
    ax.set_title("Listing's law against pulley misplacement", fontsize=9)
    ax.legend(fontsize=8)
    return save_figure(fig, path, dpi=150)
