"""The muscle-action chart: each muscle's three actions against the horizontal gaze."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..clinical.actions import ACTION_NAMES, Actions
from ..errors import InvalidInput
from ..names import abbreviation
from ._save import save_figure

__all__ = ["plot_actions"]

_LABELS = {"horizontal": "horizontal action [mm]\n(+ abduction)", "vertical": "vertical action [mm]\n(+ elevation)",
           "torsional": "torsional action [mm]\n(+ intorsion)"}


def plot_actions(actions: Actions, path: str | None = None) -> Figure:
    """Three panels (horizontal, vertical, torsional action) against the horizontal gaze, one line per muscle.

    Gazes of one vertical angle are joined; other vertical angles are drawn dashed (up) or dotted (down).
    """
    if not isinstance(actions, Actions):
        raise InvalidInput(f"plot_actions needs an Actions, got {type(actions).__name__}")
    fig, axes = plt.subplots(1, 3, figsize=(13.0, 4.2), layout="constrained", sharex=True)
    gaze = np.degrees(actions.gaze)
    verticals = np.unique(np.round(gaze[:, 1], 9))
    for k, (ax, name) in enumerate(zip(axes, ACTION_NAMES)):
        for i, muscle in enumerate(actions.muscles):
            for v in verticals:
                rows = np.flatnonzero(np.isclose(gaze[:, 1], v))
                rows = rows[np.argsort(gaze[rows, 0])]
                style = "-" if v == 0 or len(verticals) == 1 else ("--" if v > 0 else ":")
                label = abbreviation(muscle) if v == verticals[len(verticals) // 2] else None
                ax.plot(gaze[rows, 0], 1e3 * actions.actions[rows, i, k], style, color=f"C{i}", label=label)
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.axvline(0.0, color="0.8", lw=0.8)
        ax.set_xlabel("horizontal gaze [deg] (adduction < 0 < abduction)")
        ax.set_ylabel(_LABELS[name])
    axes[0].legend(ncol=2, fontsize="small")
    v_text = ", ".join(f"{v:g}" for v in verticals)
    fig.suptitle(f"muscle actions per newton (left eye; vertical gaze {v_text} deg"
                 f"{'; dashed up, dotted down' if len(verticals) > 1 else ''})")
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig
