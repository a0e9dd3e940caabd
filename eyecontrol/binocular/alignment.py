"""How two lines of sight align: Helmholtz angles, horizontal vergence, vertical misalignment.

Both globe centres lie on the interocular axis ``h1`` (:mod:`eyecontrol.binocular.head`),
so the natural coordinates of a line of sight ``g`` are Helmholtz's: an **elevation**
about the interocular axis, then an **azimuth** within the plane so reached,

``elevation = atan2(g2, g3)``,  ``azimuth = atan2(g1, hypot(g2, g3))``,

so that ``g = (sin az, cos az sin el, cos az cos el)``; the azimuth is positive towards
``+h1`` (the subject's left), the elevation positive up.  Every plane through the
interocular axis holds both centres, so **two lines of sight meet (or are parallel)
exactly when their elevations are equal**: the difference of the elevations is the
vertical misalignment, zero for every fixated target whatever the torsion, the rule or
the two eyes' parameters.  Within that common plane the angle between the lines is the
difference of their azimuths: the horizontal vergence, which for lines that meet equals
the full angle :func:`~eyecontrol.binocular.targets.vergence_angle`
``atan2(|gL x gR|, gL . gR)``, but is signed (negative for diverging lines) and smooth
through zero, where the full angle has a kink (a cone).

The same formulas exist for CasADi expressions (:func:`casadi_horizontal_vergence`),
so a rootfinder whose pulleys follow the vergence uses this definition and no other.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "helmholtz_angles",
    "horizontal_vergence",
    "vertical_misalignment",
    "casadi_horizontal_vergence",
]


def helmholtz_angles(gaze: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``(azimuth, elevation)`` [rad] of lines of sight (..., 3) in the head frame (module docstring)."""
    g = np.asarray(gaze, dtype=float)
    across = np.hypot(g[..., 1], g[..., 2])
    return np.arctan2(g[..., 0], across), np.arctan2(g[..., 1], g[..., 2])


def horizontal_vergence(gaze_left: ArrayLike, gaze_right: ArrayLike) -> np.ndarray:
    """``az_right - az_left`` [rad]: positive when the lines converge in front, smooth through zero."""
    return helmholtz_angles(gaze_right)[0] - helmholtz_angles(gaze_left)[0] + 0.0  # + 0.0: no -0 for parallel lines


def vertical_misalignment(gaze_left: ArrayLike, gaze_right: ArrayLike) -> np.ndarray:
    """``el_left - el_right`` [rad]: zero when the lines meet, positive when the left eye looks higher."""
    return helmholtz_angles(gaze_left)[1] - helmholtz_angles(gaze_right)[1] + 0.0


def casadi_horizontal_vergence(gaze_left: ca.SX | ca.MX, gaze_right: ca.SX | ca.MX) -> ca.SX | ca.MX:
    """:func:`horizontal_vergence` of two CasADi 3-vectors (head frame)."""

    def azimuth(g: ca.SX | ca.MX) -> ca.SX | ca.MX:
        return ca.atan2(g[0], ca.sqrt(g[1] ** 2 + g[2] ** 2))

    return azimuth(gaze_right) - azimuth(gaze_left)
