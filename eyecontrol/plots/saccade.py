"""Saccade trajectories and the main sequence."""

from __future__ import annotations

import matplotlib

import matplotlib.pyplot as plt
import numpy as np

from ..names import labels
from ..saccade.result import MainSequenceResult, SaccadeResult
from ..saccade.solve import reference_duration
from ._save import save_figure

__all__ = ["plot_saccade", "plot_main_sequence", "plot_main_sequence_rows", "plot_cost_comparison"]


def plot_saccade(result: SaccadeResult, path: str | None = None) -> "matplotlib.figure.Figure":
    """Orientation, speed, muscle tensions and neural drives of one saccade against time.

    The drives are drawn as steps (constant on each control interval), so
    the pulse-step pattern and the antagonist's inhibition show directly.
    """
    t_ms = result.t * 1e3
    fig, axes = plt.subplots(2, 2, figsize=(9.6, 6.4), sharex=True, layout="constrained")
    ax = axes[0, 0]
    rv = np.degrees(result.rotation_vector)
    for k, label in enumerate([r"$u_x$", r"$u_y$", r"$u_z$ (torsion)"]):
        ax.plot(t_ms, rv[:, k], label=label)
    ax.set_ylabel("rotation vector [deg]")
    ax.legend(loc="best")
    ax = axes[0, 1]
    ax.plot(t_ms, np.degrees(result.speed), color="k")
    ax.axvline(result.peak_time_s * 1e3, color="0.6", ls="--", lw=1)
    ax.set_ylabel("speed |omega| [deg/s]")
    ax.set_title(f"peak {np.degrees(result.peak_velocity):.0f} deg/s at "
                 f"{100 * result.acceleration_fraction:.0f}% of {result.duration_s * 1e3:.1f} ms", fontsize=9)
    for k, name in enumerate(labels(result.muscles)):  # the paper's short names for its four recti
        axes[1, 0].plot(t_ms, result.forces[:, k], label=name)
        axes[1, 1].step(t_ms, result.drive[:, k], where="post", label=name)
    axes[1, 0].set_ylabel("tension [N]")
    axes[1, 1].set_ylabel("neural drive [N]")
    axes[1, 1].legend(loc="best", fontsize=8)
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time [ms]")
    fig.suptitle(f"Optimal saccade: {np.degrees(result.amplitude):g} deg, direction "
                 f"{np.degrees(result.direction):g} deg ({result.muscle} muscles)")
    return save_figure(fig, path, dpi=120)


def plot_main_sequence(result: MainSequenceResult, path: str | None = None) -> "matplotlib.figure.Figure":
    """Duration and peak velocity against amplitude, with the human ``D = 2.2 A + 21`` ms."""
    return plot_main_sequence_rows(np.degrees(result.amplitudes), result.duration_s,
                                   np.degrees(result.peak_velocity), path)


def plot_main_sequence_rows(amplitude_deg: np.ndarray, duration_s: np.ndarray, peak_velocity_deg_s: np.ndarray,
                            path: str | None = None) -> "matplotlib.figure.Figure":
    """:func:`plot_main_sequence` from the columns of its table (e.g. rows resumed from a file)."""
    amp = np.asarray(amplitude_deg, dtype=float)
    duration_s = np.asarray(duration_s, dtype=float)
    peak = np.asarray(peak_velocity_deg_s, dtype=float)
    order = np.argsort(amp)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9.6, 3.8), layout="constrained")
    grid = np.linspace(0.0, max(amp.max(), 1.0) * 1.05, 50)
    ax1.plot(grid, reference_duration(np.radians(grid)) * 1e3, "k--", label="human: 2.2 A + 21 ms")
    ax1.fill_between(grid, 0.7 * reference_duration(np.radians(grid)) * 1e3,
                     1.3 * reference_duration(np.radians(grid)) * 1e3, color="0.85", label="+-30 %")
    ax1.plot(amp[order], duration_s[order] * 1e3, "o-", label="model")
    ax1.set_xlabel("amplitude [deg]")
    ax1.set_ylabel("duration [ms]")
    ax1.legend(loc="upper left", fontsize=8)
    ax2.plot(amp[order], peak[order], "o-")
    ax2.set_xlabel("amplitude [deg]")
    ax2.set_ylabel("peak velocity [deg/s]")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
    fig.suptitle("Main sequence")
    return save_figure(fig, path, dpi=120)


def plot_cost_comparison(rows, path: str | None = None) -> "matplotlib.figure.Figure":
    """One row (a subfigure) per cost: normalised velocity profiles, duration and peak velocity.

    ``rows`` are the comparison's rows (:data:`eyecontrol.saccade.compare_costs.COMPARE_COLUMNS`,
    as mappings).  Left: speed over peak speed against time over duration, one curve per
    amplitude (the rows' ``speed_profile``).  Middle: duration against the human
    ``2.2 A + 21`` ms.  Right: peak velocity against the human means and SDs of
    :data:`eyecontrol.saccade.compare_costs.HUMAN_PEAK_VELOCITY` (Hopf et al. 2018).
    """
    from ..saccade.compare_costs import HUMAN_PEAK_VELOCITY, parse_profile

    rows = list(rows)
    names = list(dict.fromkeys(r["cost"] for r in rows))
    fig = plt.figure(figsize=(11.0, 3.2 * len(names)), layout="constrained")
    subs = np.atleast_1d(fig.subfigures(len(names), 1))
    amp_max = max(float(r["amplitude_deg"]) for r in rows)
    grid = np.linspace(0.0, amp_max * 1.05, 50)
    human = np.array(HUMAN_PEAK_VELOCITY)
    cmap = plt.get_cmap("viridis")
    for sub, name in zip(subs, names):
        mine = sorted((r for r in rows if r["cost"] == name), key=lambda r: float(r["amplitude_deg"]))
        amps = np.array([float(r["amplitude_deg"]) for r in mine])
        ax1, ax2, ax3 = sub.subplots(1, 3)
        for a, r in zip(amps, mine):
            profile = parse_profile(r["speed_profile"])
            ax1.plot(np.linspace(0.0, 1.0, len(profile)), profile, color=cmap(a / max(amp_max, 1.0)),
                     label=f"{a:g} deg")
        ax1.set_xlabel("t / T")
        ax1.set_ylabel("speed / peak")
        ax1.legend(fontsize=7, loc="upper right")
        ax2.plot(grid, reference_duration(np.radians(grid)) * 1e3, "k--", label="human 2.2 A + 21 ms")
        ax2.plot(amps, [float(r["duration_s"]) * 1e3 for r in mine], "o-", label=name)
        ax2.set_xlabel("amplitude [deg]")
        ax2.set_ylabel("duration [ms]")
        ax2.legend(fontsize=7, loc="upper left")
        ax3.errorbar(human[:, 0], human[:, 1], yerr=human[:, 2], fmt="ks", capsize=3,
                     label="human (Hopf et al. 2018)")
        ax3.plot(amps, [float(r["peak_velocity_deg_s"]) for r in mine], "o-", label=name)
        ax3.set_xlabel("amplitude [deg]")
        ax3.set_ylabel("peak velocity [deg/s]")
        ax3.legend(fontsize=7, loc="upper left")
        for ax in (ax1, ax2, ax3):
            ax.grid(True, alpha=0.3)
        for ax in (ax2, ax3):
            ax.set_xlim(left=0)
            ax.set_ylim(bottom=0)
        sub.suptitle(f"cost: {name}", fontsize=10)
    return save_figure(fig, path, dpi=110)
