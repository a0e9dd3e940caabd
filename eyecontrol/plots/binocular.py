"""Figures of two fixating eyes: a top view of the head, and the L2 torsion against elevation."""

from __future__ import annotations

import math
from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ..binocular.head import EYES, Head
from ..binocular.rules import L2_GAIN_DEFAULT, BinocularOrientation, fixation_orientations
from ..binocular.targets import midline_target
from ..errors import InvalidInput
from ._save import save_figure

__all__ = ["plot_top_view", "plot_l2_torsion"]

# The top view reaches this far forward [m]; a farther target is marked at the edge.
TOP_VIEW_DEPTH_M = 0.4
_COLOURS = {"left": "C0", "right": "C3"}


def _orientation(obj: object) -> BinocularOrientation:
    if isinstance(obj, BinocularOrientation):
        return obj
    inner = getattr(obj, "orientation", None)
    if isinstance(inner, BinocularOrientation):
        return inner
    raise InvalidInput(f"plot_top_view needs a BinocularOrientation or a result with one as .orientation, "
                       f"got {type(obj).__name__}")


def plot_top_view(orientation_or_result: object, head: Head, path: str | None = None) -> Figure:
    """The head seen from above: both globes (to scale), their lines of sight and primary directions, the target.

    The horizontal axis is ``h1`` and the vertical ``h3`` (forward, up the page), in
    millimetres with equal scales.  ``h1`` grows to the viewer's **left**, so that,
    looking down on the head with the face up the page, the subject's left eye is on
    the viewer's left.  The dashed lines are the primary directions, turned temporally
    by ``psi`` under L2.  A target farther than :data:`TOP_VIEW_DEPTH_M` is marked
    at the top edge, halfway between where its lines of sight leave the view.  A
    batch draws its first case.

    Parameters
    ----------
    orientation_or_result : a :class:`~eyecontrol.binocular.BinocularOrientation`, or a
        result whose ``.orientation`` is one (a binocular fixation).
    head : the head the orientation was computed for.
    path : where to save the figure.
    """
    o = _orientation(orientation_or_result)
    if not isinstance(head, Head):
        raise InvalidInput(f"head must be a Head, got {type(head).__name__}")
    targets = np.asarray(o.target, dtype=float).reshape(-1, 3)
    target, cases = targets[0], targets.shape[0]
    far = target[2] > TOP_VIEW_DEPTH_M
    depth = TOP_VIEW_DEPTH_M if far else float(target[2])
    fig, ax = plt.subplots(figsize=(7.0, 6.0), layout="constrained")
    mm = 1e3
    radius = max(head.left.radius, head.right.radius)
    reach = [head.ipd / 2 + 2.5 * radius, 0.3 * depth]  # |h1| the view must show [m]
    exits = []
    for eye in EYES:
        c, r, col = head.centre(eye), head.params(eye).radius, _COLOURS[eye]
        e = o.eye(eye)
        gaze = np.asarray(e.gaze, dtype=float).reshape(-1, 3)[0]
        psi = float(np.asarray(e.primary_turn, dtype=float).reshape(-1)[0])
        temporal = 1.0 if eye == "left" else -1.0  # +h1 is temporal for the left eye, -h1 for the right
        ax.add_patch(Circle((c[0] * mm, c[2] * mm), r * mm, fill=False, color=col, lw=1.2))
        end = c + gaze * (depth - c[2]) / gaze[2]  # to the target, or to the edge of the view
        reach.append(abs(end[0]) + radius)
        exits.append(end[0])
        ax.plot([c[0] * mm, end[0] * mm], [c[2] * mm, end[2] * mm], "-", color=col, lw=1.2,
                label=f"{eye} line of sight")
        p = np.array([temporal * math.sin(psi), 0.0, math.cos(psi)])
        tip = c + p * 0.5 * depth
        ax.plot([c[0] * mm, tip[0] * mm], [c[2] * mm, tip[2] * mm], "--", color=col, lw=0.8,
                label=f"{eye} primary direction")
    ax.axvline(0.0, color="0.7", lw=0.6, ls=":")
    if far:  # where the lines of sight leave the view, halfway between them
        ax.plot([np.mean(exits) * mm], [depth * mm], "k^", ms=8,
                label=f"target at z = {target[2]:.3g} m (beyond the view)")
    else:
        ax.plot([target[0] * mm], [target[2] * mm], "k*", ms=10, label="target")
    half = max(reach)
    ax.set_xlim(half * mm, -half * mm)  # +h1 (the subject's left) on the viewer's left
    ax.set_ylim(-2.5 * radius * mm, depth * 1.08 * mm)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$h_1$ [mm]  (subject's left $\leftarrow$, seen from above)")
    ax.set_ylabel(r"$h_3$ [mm]  (forward)")
    az, el = np.degrees(np.asarray(o.version, dtype=float).reshape(-1, 2)[0])
    verg = math.degrees(float(np.asarray(o.vergence, dtype=float).reshape(-1)[0]))
    case = f", case 1 of {cases}" if cases > 1 else ""
    ax.set_title(f"Top view, globes to scale ({o.rule}{case})\nvergence {verg:.2f}°, version az {az:.1f}°, "
                 f"el {el:.1f}°", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    return save_figure(fig, path, dpi=120)


def _degrees(values: Sequence[float], name: str) -> np.ndarray:
    try:
        a = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name} must be numbers in degrees, got {values!r}") from None
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise InvalidInput(f"{name} must be one or more finite numbers in degrees")
    return a


def plot_l2_torsion(head: Head, vergences_deg: Sequence[float], elevations_deg: Sequence[float],
                    l2_gain: float = L2_GAIN_DEFAULT, path: str | None = None) -> Figure:
    """The L2 torsion of each eye against elevation, one pair of lines per vergence.

    The targets lie on the midline (:func:`~eyecontrol.binocular.targets.midline_target`),
    so that their lines of sight meet at each given vergence at every elevation.
    Torsion is positive for intorsion in either eye: L2 intorts both eyes in upgaze
    and extorts them in downgaze, more with vergence.

    Parameters
    ----------
    head : the head.
    vergences_deg : vergence angles, each in (0, 180) deg.
    elevations_deg : version elevations of the targets [deg], positive up.
    l2_gain : the L2 gain (``limits.RANGES["l2_gain"]``).
    path : where to save the figure.
    """
    verg = _degrees(vergences_deg, "vergences_deg")
    elev = np.sort(_degrees(elevations_deg, "elevations_deg"))
    fig, ax = plt.subplots(figsize=(6.0, 4.0), layout="constrained")
    for k, v in enumerate(verg):
        targets = midline_target(head, math.radians(v), np.radians(elev))
        o = fixation_orientations(head, targets, "l2", l2_gain=l2_gain)
        for eye, style in (("left", "o-"), ("right", "s--")):
            ax.plot(elev, np.degrees(o.eye(eye).torsion), style, color=f"C{k}", ms=3, mfc="none",
                    label=f"vergence {v:g}°, {eye} eye")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("elevation [deg]  (+ up)")
    ax.set_ylabel("torsion [deg]  (+ intorsion)")
    ax.set_title(f"L2 torsion of midline targets, gain {l2_gain:g}", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, path, dpi=120)
