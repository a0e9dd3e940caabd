"""Figures of binocular statics: each muscle's force in both eyes along a sweep of target distances."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..binocular.fixate import BinocularFixation
from ..names import labels
from ._save import save_figure

__all__ = ["plot_depth_sweep"]


def plot_depth_sweep(sweep: BinocularFixation, path: str | None = None) -> Figure:
    """Each muscle's force in both eyes against the target distance, with the vergence (any plant).

    As a straight-ahead target comes nearer the eyes converge: each medial rectus
    takes over from its lateral.  The left eye is drawn as lines, the right as
    circles (with two equal eyes they coincide: the mirror symmetry of the head;
    straight ahead the superior and inferior recti pull alike).  The distance
    axis runs from far to near.

    Parameters
    ----------
    sweep : a batch :func:`~eyecontrol.binocular.fixate` result over targets (n, 3),
        e.g. ``(0, 0, d)`` for d from 10 m to 0.15 m.
    path : where to save the figure (the format follows the extension).
    """
    if not isinstance(sweep, BinocularFixation) or np.ndim(sweep.vergence) != 1:
        raise ValueError("plot_depth_sweep needs a fixate() result over a 1-D batch of targets")
    d = np.asarray(sweep.orientation.distance)
    order = np.argsort(d)
    d = d[order]
    fig, (ax, av) = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True, height_ratios=(3, 1), layout="constrained")
    for m, name in enumerate(labels(sweep.muscles)):  # the paper's short names for its four recti
        ax.plot(d, sweep.left.forces[order, m], color=f"C{m}", lw=2, label=f"{name} (left)")
        ax.plot(d, sweep.right.forces[order, m], color=f"C{m}", lw=0, marker="o", ms=4, mfc="none",
                markevery=max(1, d.size // 15), label=f"{name} (right)")
    ax.set_xscale("log")
    ax.invert_xaxis()  # shared with the vergence panel: far on the left, near on the right
    ax.set_ylabel("force [N]")
    ax.legend(ncol=2, fontsize=8)
    title = f"Fixating straight ahead: rule {sweep.rule}, pulleys {sweep.pulleys}, method {sweep.method}"
    ax.set_title(title + (f" ({sweep.solver})" if sweep.method == "qp" else ""), fontsize=10)
    av.plot(d, np.degrees(np.asarray(sweep.vergence)[order]), color="0.2")
    av.set_xlabel("target distance from the head origin [m]")
    av.set_ylabel("vergence [deg]")
    return save_figure(fig, path, dpi=150)
