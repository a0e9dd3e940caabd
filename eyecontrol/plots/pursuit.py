"""Smooth pursuit: tracking, tensions and drives against time, and the plant's bandwidth."""

from __future__ import annotations

import matplotlib

import matplotlib.pyplot as plt
import numpy as np

from ..names import labels
from ..pursuit.bandwidth import BandwidthResult
from ..pursuit.binocular import BinocularPursuit
from ..pursuit.dynamic import PursuitResult
from ._save import save_figure

__all__ = ["plot_pursuit", "plot_bandwidth"]


def _eye_columns(axes: np.ndarray, result: PursuitResult, title: str) -> None:
    """Orientation (planned and simulated), tracking error, tensions and drives of one eye in a column."""
    t = result.t
    rv = np.degrees(result.eye_frame()[0])  # the turned frame composed back under L2
    ax = axes[0]
    for k, label in enumerate([r"$u_x$", r"$u_y$", r"$u_z$"]):
        ax.plot(t, rv[:, k], label=f"{label} planned")
    if result.tracking is not None:
        sim = np.degrees(result.tracking.rotation_vector)
        ax.plot(t, sim[:, 0], "k:", lw=1, label="simulated")
        ax.plot(t, sim[:, 1:], "k:", lw=1)
    ax.set_ylabel("rotation vector [deg]")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="best", fontsize=7)
    ax = axes[1]
    if result.tracking is not None:
        ax.semilogy(t, np.maximum(np.degrees(result.tracking.error), 1e-12), color="k")
        ax.set_title(f"largest tracking error {np.degrees(result.tracking.max_error):.2g} deg", fontsize=9)
    ax.set_ylabel("tracking error [deg]")
    for k, name in enumerate(labels(result.params.muscles)):
        axes[2].plot(t, result.forces[:, k], label=name)
        axes[3].plot(t, result.drive[:, k], label=name)
    axes[2].set_ylabel("tension [N]")
    axes[3].set_ylabel("neural drive [N]")
    axes[3].legend(loc="best", fontsize=7)
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)


def plot_pursuit(result: PursuitResult | BinocularPursuit, path: str | None = None) -> "matplotlib.figure.Figure":
    """The planned and simulated orientation, the tracking error, the tensions and the drives against time.

    A binocular pursuit gets one column per eye, each in its own model frame.
    """
    eyes = [("left", result.left), ("right", result.right)] if isinstance(result, BinocularPursuit) \
        else [("", result)]
    fig, axes = plt.subplots(4, len(eyes), figsize=(5.2 * len(eyes), 9.0), sharex=True, squeeze=False,
                             layout="constrained")
    for j, (name, res) in enumerate(eyes):
        _eye_columns(axes[:, j], res, f"{name} eye ({res.muscle} muscles)" if name else f"{res.muscle} muscles")
    fig.suptitle(f"Smooth pursuit: {result.status}")
    return save_figure(fig, path, dpi=120)


def plot_bandwidth(result: BandwidthResult, path: str | None = None) -> "matplotlib.figure.Figure":
    """Peak and least drive, and peak tension, against frequency, with the drive bounds and the limit found."""
    f = result.frequencies
    fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    ax.plot(f, result.peak_drive, "o-", label="peak drive")
    ax.plot(f, result.min_drive, "s-", label="least drive")
    ax.plot(f, result.peak_force, "^--", label="peak tension")
    ax.axhline(0.0, color="k", lw=1)
    ax.axhline(result.drive_max, color="k", lw=1, ls="--", label=f"N_max = {result.drive_max:g} N")
    ax.set_ylim(min(float(np.min(result.min_drive)), 0.0) * 1.2 - 0.02,
                max(float(np.max(result.peak_drive)) * 1.2, 0.1))
    if result.max_frequency is not None:
        ax.axvline(result.max_frequency, color="C3", ls=":", label=f"highest within bounds: "
                   f"{result.max_frequency:.3g} Hz")
    ax.set_xscale("log")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("[N]")
    ax.set_title(f"Sinusoidal pursuit of {np.degrees(result.amplitude):g} deg ({result.muscle} muscles)", fontsize=10)
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(loc="best", fontsize=8)
    return save_figure(fig, path, dpi=120)
