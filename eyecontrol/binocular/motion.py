"""Version and vergence of two moving lines of sight, and their rates.

A moving pair of lines of sight need not meet (in flight the eyes can look past
each other), so version is defined by the gaze directions alone:

- **vergence** ``V`` is the angle between the lines of sight,
  ``atan2(|gL x gR|, gL . gR)`` (:func:`eyecontrol.binocular.vergence_angle`);
- **version** is the direction ``d`` of the sum of the two unit gaze vectors
  ``gL + gR``, the bisector of the lines of sight, given as its azimuth
  (towards ``+h1``) and elevation (up) as in
  :func:`eyecontrol.binocular.target_from_version`.

For a fixated target on the mid-sagittal plane the bisector points from the
head origin to the target (the triangle eye-target-eye is isosceles), so the
version is the target's version.  Off the midline the bisector meets the
interocular axis not at the head origin but at the point that divides it in
the ratio of the eyes' distances to the target (the angle-bisector theorem),
so it deviates from the direction head origin -> target: with a 63 mm IPD by
-0.165 deg in azimuth and +0.008 deg in elevation at (0.10, 0.05, 0.30) m,
-0.20 deg at 20 deg left and 0.30 m, -0.018 deg at 20 deg left and 1 m (the
bisector is less eccentric); the difference vanishes with distance.

Rates follow from each eye's head-frame angular velocity ``w``: ``dg/dt = w x g``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["BinocularMotion", "binocular_motion"]


@dataclass(frozen=True)
class BinocularMotion:
    """Version and vergence of a pair of lines of sight and their rates (SI units, head frame).

    Attributes
    ----------
    version : (..., 2) azimuth and elevation of the bisector [rad].
    vergence : (...) angle between the lines of sight [rad].
    version_velocity : (..., 2) rates of azimuth and elevation [rad/s].
    version_speed : (...) angular speed of the bisector's direction [rad/s].
    vergence_velocity : (...) rate of the vergence [rad/s], positive when converging.
    """

    version: np.ndarray
    vergence: np.ndarray
    version_velocity: np.ndarray
    version_speed: np.ndarray
    vergence_velocity: np.ndarray


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1)


def binocular_motion(gaze_left: ArrayLike, gaze_right: ArrayLike, omega_left: ArrayLike | None = None,
                     omega_right: ArrayLike | None = None) -> BinocularMotion:
    """Version and vergence (module docstring) of unit gazes (..., 3), with rates from angular velocities.

    Parameters
    ----------
    gaze_left, gaze_right : unit lines of sight in the head frame.
    omega_left, omega_right : the eyes' angular velocities in the head frame [rad/s];
        zero when omitted.
    """
    gl, gr = np.asarray(gaze_left, dtype=float), np.asarray(gaze_right, dtype=float)
    zero = np.zeros_like(gl)
    dgl = zero if omega_left is None else np.cross(np.asarray(omega_left, dtype=float), gl)
    dgr = zero if omega_right is None else np.cross(np.asarray(omega_right, dtype=float), gr)

    n = np.cross(gl, gr)
    s, c = np.linalg.norm(n, axis=-1), _dot(gl, gr)
    dn = np.cross(dgl, gr) + np.cross(gl, dgr)
    with np.errstate(invalid="ignore", divide="ignore"):
        ds = np.where(s > 0, _dot(n, dn) / np.where(s > 0, s, 1.0), np.linalg.norm(dn, axis=-1))
    dc = _dot(dgl, gr) + _dot(gl, dgr)
    vergence = np.arctan2(s, c)
    vergence_rate = (c * ds - s * dc) / (s * s + c * c)

    total = gl + gr
    size = np.linalg.norm(total, axis=-1, keepdims=True)
    d = total / size
    dd = dgl + dgr
    dd = (dd - d * _dot(d, dd)[..., None]) / size
    h = np.hypot(d[..., 0], d[..., 2])
    az, el = np.arctan2(d[..., 0], d[..., 2]), np.arctan2(d[..., 1], h)
    daz = (d[..., 2] * dd[..., 0] - d[..., 0] * dd[..., 2]) / (h * h)
    dh = (d[..., 0] * dd[..., 0] + d[..., 2] * dd[..., 2]) / h
    d_el = h * dd[..., 1] - d[..., 1] * dh
    return BinocularMotion(version=np.stack([az, el], -1), vergence=vergence,
                           version_velocity=np.stack([daz, d_el], -1), version_speed=np.linalg.norm(dd, axis=-1),
                           vergence_velocity=vergence_rate)
