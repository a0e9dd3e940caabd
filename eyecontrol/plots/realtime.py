"""Real-time planning: the double-step trial and the closed loop's tracking error and latencies."""

from __future__ import annotations

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from ._save import save_figure

__all__ = ["plot_double_step", "plot_track"]


def plot_double_step(result, path: str | None = None) -> "matplotlib.figure.Figure":
    """The eye's path of a double-step trial (:class:`eyecontrol.saccade.double_step.DoubleStepResult`): both
    plans, the switch point, and the fresh saccade to the second target; the speed below."""
    fig, axes = plt.subplots(2, 1, figsize=(8.0, 6.4), sharex=True, layout="constrained")
    first, fresh = result.first.saccade, result.fresh.saccade
    ax = axes[0]
    for k, (name, color) in enumerate([("$u_x$", "C0"), ("$u_y$", "C1")]):
        ax.plot(first.t * 1e3, np.degrees(first.rotation_vector[:, k]), color=color, ls="--", lw=1,
                label=f"{name} first plan" if k == 0 else "first plan (as planned)")
        ax.plot(fresh.t * 1e3, np.degrees(fresh.rotation_vector[:, k]), color=color, ls=":", lw=1,
                label="fresh saccade to the second target" if k == 0 else None)
        ax.plot(result.t * 1e3, np.degrees(result.rotation_vector[:, k]), color=color, lw=2, label=f"{name} eye")
    ax.axvline(result.step_time_s * 1e3, color="0.5", lw=1)
    ax.axvline(result.switch_time_s * 1e3, color="k", lw=1)
    ax.annotate("target jumps", (result.step_time_s * 1e3, ax.get_ylim()[1]), fontsize=8, va="top", ha="right",
                rotation=90)
    ax.annotate(f"replan ready (+{result.replan_latency_s * 1e3:.0f} ms)", (result.switch_time_s * 1e3,
                ax.get_ylim()[1]), fontsize=8, va="top", ha="left", rotation=90)
    ax.set_ylabel("rotation vector [deg]")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"double step: rest on the second target at {result.total_time_s * 1e3:.0f} ms "
                 f"(a fresh saccade: {result.fresh_time_s * 1e3:.0f} ms)", fontsize=10)
    ax = axes[1]
    ax.plot(first.t * 1e3, np.degrees(first.speed), color="0.5", ls="--", lw=1, label="first plan")
    ax.plot(result.t * 1e3, np.degrees(result.speed), color="k", lw=2, label="eye")
    ax.axvline(result.switch_time_s * 1e3, color="k", lw=1)
    ax.set_xlabel("time from the first saccade's onset [ms]")
    ax.set_ylabel("speed [deg/s]")
    ax.legend(fontsize=8)
    return save_figure(fig, path, 120)


def plot_track(result, path: str | None = None) -> "matplotlib.figure.Figure":
    """The closed loop (:class:`eyecontrol.saccade.track.TrackResult`): target and eye against time, the
    tracking error, and the histogram of the control steps' latencies against the period."""
    fig, axes = plt.subplots(3, 1, figsize=(8.0, 8.4), layout="constrained")
    t = result.t
    ax = axes[0]
    for k, (name, color) in enumerate([("$u_x$", "C0"), ("$u_y$", "C1")]):
        ax.plot(t, np.degrees(result.target[:, k]), color=color, ls="--", lw=1, label=f"target {name}")
        ax.plot(t, np.degrees(result.rotation_vector[:, k]), color=color, lw=1.5, label=f"eye {name}")
    for tp in result.replan_times_s:
        if tp <= t[-1]:  # a plan ready after the run's end never acted
            ax.axvline(tp, color="0.85", lw=0.6, zorder=0)
    ax.set_ylabel("rotation vector [deg]")
    ax.legend(fontsize=8, ncol=2)
    ax.set_title(f"{result.rate_hz:g} Hz loop, noise {result.noise_deg:g} deg, mismatch {100 * result.mismatch:g} %",
                 fontsize=10)
    ax = axes[1]
    ax.semilogy(t, np.maximum(result.error_deg, 1e-4), color="k", lw=1)
    ax.axhline(0.1, color="C3", ls="--", lw=1, label="0.1 deg")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tracking error [deg]")
    ax.legend(fontsize=8)
    ax = axes[2]
    lat = np.asarray(result.step_latency_s) * 1e6
    ax.hist(lat, bins=60, color="C0")
    ax.axvline(1e6 / result.rate_hz, color="C3", ls="--", label="period")
    ax.axvline(np.percentile(lat, 99), color="k", ls=":", label="p99")
    ax.set_xscale("log")
    ax.set_xlabel("control-step latency [us]")
    ax.set_ylabel("steps")
    ax.legend(fontsize=8)
    return save_figure(fig, path, 120)
