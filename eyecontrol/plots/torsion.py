"""Does Listing's law emerge from least effort?  The free torsion over the field of gaze."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..errors import InvalidInput
from ._save import save_figure

__all__ = ["plot_free_torsion"]


def plot_free_torsion(horizontal: np.ndarray, vertical: np.ndarray, torsion: np.ndarray,
                      listing_plane_u3: np.ndarray, path: str | None = None, title: str = "") -> Figure:
    """Two panels over the gaze grid (degrees): the least-effort torsion about the line of sight (Listing's is 0),
    and the torsional component ``u3`` of its rotation vector (Listing's plane is ``u3 = 0``) against eccentricity.

    ``horizontal``, ``vertical`` (G,) gaze [deg], positive abduction and up; ``torsion`` and
    ``listing_plane_u3`` (G,) [deg].
    """
    h, v, t, u3 = (np.asarray(x, dtype=float) for x in (horizontal, vertical, torsion, listing_plane_u3))
    if not (h.shape == v.shape == t.shape == u3.shape) or h.ndim != 1 or h.size == 0:
        raise InvalidInput("plot_free_torsion needs four 1-D arrays of one length")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11.0, 4.4), layout="constrained")
    lim = max(float(np.nanmax(np.abs(t))), 1e-3)
    sc = a.scatter(h, v, c=t, cmap="coolwarm", vmin=-lim, vmax=lim, s=120, marker="s")
    fig.colorbar(sc, ax=a, label="least-effort torsion [deg] (+ intorsion; Listing's law: 0)")
    a.set_xlabel("horizontal gaze [deg] (adduction < 0 < abduction)")
    a.set_ylabel("vertical gaze [deg] (+ up)")
    a.set_aspect("equal")
    ecc = np.degrees(np.arccos(np.cos(np.radians(h)) * np.cos(np.radians(v))))
    b.scatter(ecc, u3, s=14, color="C0", label="least effort, torsion free")
    b.axhline(0.0, color="k", lw=1.0, label="Listing's law (u3 = 0)")
    b.set_xlabel("eccentricity from primary position [deg]")
    b.set_ylabel("torsional component of the rotation vector [deg]")
    sd = float(np.sqrt(np.mean(u3 ** 2)))
    b.set_title(f"off Listing's plane: RMS {sd:.2f} deg, largest {float(np.max(np.abs(u3))):.2f} deg")
    b.legend(fontsize="small")
    fig.suptitle(title or "the torsion of least effort against Listing's law")
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig
