"""Figure 13: the components of theta v against time."""

from __future__ import annotations

import matplotlib

import matplotlib.pyplot as plt
import numpy as np

from ..simulate import SimulationResult
from ._save import save_figure

__all__ = ["plot_simulation"]


def plot_simulation(result: SimulationResult, path: str | None = None) -> "matplotlib.figure.Figure":
    """Plot ``v_x theta``, ``v_y theta``, ``v_z theta`` [deg] against time, like Figure 13.

    A batch result plots its first case.  The torsion ``v_z theta`` is drawn
    too: it stays at zero when Listing's law holds.
    """
    rv = np.rad2deg(result.rotation_vector.reshape(-1, len(result.t), 3)[0])
    fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
    for k, label in enumerate([r"$v_x\theta$", r"$v_y\theta$", r"$v_z\theta$ (torsion)"]):
        ax.plot(result.t, rv[:, k], label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("rotation vector [deg]")
    ax.set_title("Eye orientation under constant muscle forces")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center right")
    return save_figure(fig, path, dpi=120)
