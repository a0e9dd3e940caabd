"""Each muscle's actions at a gaze: its horizontal, vertical and torsional torque per newton.

Ophthalmologists learn the muscles' actions as a chart: which way each muscle
turns the eye, and how that changes with the gaze.  :func:`muscle_actions`
makes the chart from the model.  At a gaze with line of sight ``g`` (the
Listing orientation that looks along it, turned by ``torsion`` about it,
:func:`eyecontrol.inverse.torsion.torsion_rotvec`), a muscle's torque per
newton ``a_i m_i`` (:mod:`eyecontrol.paths`) is split on the eye's own axes:

- **vertical action**: the rotation of the line of sight about the horizontal
  axis perpendicular to it, ``e_v = unit(h2 x g)`` (not about a head-fixed
  axis); positive = elevation, ``-(a_i m_i) . e_v``;
- **horizontal action**: about ``e_h = g x e_v``, the axis perpendicular to
  the line of sight in its vertical plane; positive = abduction;
- **torsional action**: about the line of sight ``g``; positive = intorsion.

Each is a moment arm [m]: the torque [N m] that one newton of the muscle's
force gives.  The eye is eyecontrol's single eye, a left eye: its abduction is
towards ``+h1``, and a gaze is given as ``(horizontal, vertical)`` [rad] with
the horizontal angle positive in abduction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput
from ..geometry import listing_from_gaze, moment_arms
from ..inverse.torsion import torsion_rotvec
from ..limits import check
from ..params import PlantParams
from ..validation import check_params

__all__ = ["Actions", "muscle_actions", "gaze_vector", "ACTION_NAMES"]

ACTION_NAMES = ("horizontal", "vertical", "torsional")
_H2 = np.array([0.0, 1.0, 0.0])


def gaze_vector(horizontal: ArrayLike, vertical: ArrayLike) -> np.ndarray:
    """The line of sight (..., 3) at ``horizontal`` (positive abduction) and ``vertical`` (positive up) [rad].

    Fick angles: ``g = (cos v sin h, sin v, cos v cos h)``.
    """
    h, v = np.broadcast_arrays(np.asarray(horizontal, dtype=float), np.asarray(vertical, dtype=float))
    return np.stack([np.cos(v) * np.sin(h), np.sin(v), np.cos(v) * np.cos(h)], -1)


@dataclass(frozen=True)
class Actions:
    """The muscles' actions at a list of gazes (module docstring).

    Attributes
    ----------
    muscles : the muscle names, in the plant's order.
    gaze : (G, 2) horizontal (positive abduction) and vertical (positive up) gaze [rad].
    torsion : the torsion about each line of sight [rad] (0: Listing's law).
    actions : (G, N, 3) [m], each muscle's horizontal (abduction), vertical (elevation) and
        torsional (intorsion) action per newton.
    """

    muscles: tuple[str, ...]
    gaze: np.ndarray
    torsion: float
    actions: np.ndarray

    def to_dict(self) -> dict:
        return {"muscles": list(self.muscles), "gaze_deg": np.degrees(self.gaze).tolist(),
                "torsion_deg": math.degrees(self.torsion),
                "actions_mm": {name: (1e3 * self.actions[..., k]).tolist() for k, name in enumerate(ACTION_NAMES)},
                "axes": {"horizontal": "abduction positive", "vertical": "elevation positive",
                         "torsional": "intorsion positive"}}


def muscle_actions(params: PlantParams | None, gazes: ArrayLike, torsion: float = 0.0) -> Actions:
    """Each muscle's actions at ``gazes`` (G, 2) ``(horizontal, vertical)`` [rad], module docstring.

    Parameters
    ----------
    params : the plant (any muscle set); the paper's by default.
    gazes : (G, 2) gazes [rad], horizontal positive in abduction, within the oculomotor range.
    torsion : torsion about the line of sight [rad], positive intorsion (0: Listing's law).
    """
    params = check_params(params)
    g = np.asarray(gazes, dtype=float)
    if g.ndim != 2 or g.shape[1] != 2 or g.shape[0] == 0:
        raise InvalidInput(f"gazes must be a list of (horizontal, vertical) pairs, got shape {g.shape}")
    if not np.all(np.isfinite(g)):
        raise InvalidInput("gazes must be finite; got NaN or infinity")
    for h, v in np.degrees(g):
        check("eccentricity", abs(h), "a horizontal gaze")
        check("eccentricity", abs(v), "a vertical gaze")
    torsion = math.radians(check("torsion", math.degrees(float(torsion)), "the torsion"))
    sight = gaze_vector(g[:, 0], g[:, 1])
    alpha, theta = listing_from_gaze(sight)
    M = moment_arms(torsion_rotvec(alpha, theta, torsion), params)  # (G, N, 3)
    ev = np.cross(_H2, sight)
    ev /= np.linalg.norm(ev, axis=-1, keepdims=True)
    eh = np.cross(sight, ev)
    axes = np.stack([eh, -ev, sight], -1)  # (G, 3, 3): abduction, elevation, intorsion
    return Actions(params.muscles, g, torsion, np.einsum("gnk,gka->gna", M, axes))
