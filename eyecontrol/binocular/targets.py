"""Targets in the head frame: 3-D points, version and distance, lines of sight, vergence.

A target is a point ``T`` [m] in the head frame (:mod:`eyecontrol.binocular.head`).
It can also be given as (version azimuth, version elevation, distance) about the
cyclopean point, the head origin: the direction

``d = (cos(el) sin(az), sin(el), cos(el) cos(az))``,

with the azimuth positive towards ``+h1`` (the subject's left) and the elevation
positive up, and ``T = distance d``.  Each eye's line of sight runs from its globe
centre through the target; the **vergence** is the angle between the two lines.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput
from ..limits import RANGES, fmt
from .head import EYES, Head

__all__ = [
    "NEAR_POINT_M",
    "check_targets",
    "target_from_version",
    "midline_target",
    "version_of",
    "lines_of_sight",
    "vergence_angle",
    "closest_approach",
]

# Nearest supported target, measured from the head origin [m].  The near point of convergence of
# young adults lies at about 5-10 cm; 10 cm keeps both eyes within the 50 deg oculomotor range
# (each eye turns 17.5 deg nasally at 10 cm straight ahead with a 63 mm IPD).
NEAR_POINT_M = 0.10


def _points(target: ArrayLike, name: str = "target") -> np.ndarray:
    try:
        t = np.asarray(target, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name} must be numbers (x, y, z) in metres, got {target!r}") from None
    if t.ndim == 0 or t.shape[-1] != 3:
        raise InvalidInput(f"{name} must be 3 coordinates (x, y, z) in metres, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise InvalidInput(f"{name} must be finite; got NaN or infinity")
    return t


def _index(shape: tuple[int, ...], bad: np.ndarray) -> str:
    if not shape:
        return ""
    k = tuple(int(i) for i in np.argwhere(bad)[0])
    return f" at index {k[0] if len(k) == 1 else k}"


def check_targets(head: Head, target: ArrayLike, *, name: str = "target") -> np.ndarray:
    """Targets (..., 3) [m] that both eyes can fixate: finite, in front, beyond the near point.

    A target must lie in front of both globes (``z`` greater than the larger globe
    radius: not behind the eyes, not inside a globe) and at least
    :data:`NEAR_POINT_M` from the head origin, and no farther than the supported
    distance (``limits.RANGES["distance"]``).

    Raises
    ------
    InvalidInput
        Naming the first offending target of a batch and what was wrong with it.
    """
    t = _points(target, name)
    shape = t.shape[:-1]
    radius = max(head.left.radius, head.right.radius)
    behind = t[..., 2] <= radius
    if np.any(behind):
        z = float(t[..., 2][behind].flat[0])
        raise InvalidInput(f"{name}{_index(shape, behind)} is behind the eyes or inside a globe: z = {fmt(z)} m, "
                           f"expected z > {fmt(radius)} m (the globe radius; +h3 points forward)")
    dist = np.linalg.norm(t, axis=-1)
    near = dist < NEAR_POINT_M
    if np.any(near):
        raise InvalidInput(f"{name}{_index(shape, near)} is {fmt(float(dist[near].flat[0]))} m from the head "
                           f"origin, nearer than the near point {fmt(NEAR_POINT_M)} m")
    far = dist > RANGES["distance"].hi
    if np.any(far):
        raise InvalidInput(f"{name}{_index(shape, far)} is {fmt(float(dist[far].flat[0]))} m away, beyond the "
                           f"supported {fmt(RANGES['distance'].hi)} m")
    return t


def target_from_version(azimuth: ArrayLike, elevation: ArrayLike, distance: ArrayLike) -> np.ndarray:
    """The point at ``distance`` [m] from the head origin in the version direction (azimuth, elevation) [rad].

    ``(cos el sin az, sin el, cos el cos az) distance``: the azimuth is positive towards
    ``+h1`` (the subject's left), the elevation positive up.  Shape (..., 3).
    """
    try:
        az, el, d = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (azimuth, elevation, distance)))
    except (TypeError, ValueError):
        raise InvalidInput("azimuth, elevation and distance must be numbers that broadcast together, got "
                           f"{azimuth!r}, {elevation!r}, {distance!r}") from None
    if not (np.all(np.isfinite(az)) and np.all(np.isfinite(el)) and np.all(np.isfinite(d))):
        raise InvalidInput("azimuth, elevation and distance must be finite")
    if np.any(np.abs(az) >= math.pi / 2) or np.any(np.abs(el) >= math.pi / 2):
        raise InvalidInput("version azimuth and elevation must lie in (-90, 90) deg: the target is in front")
    if np.any(d <= 0):
        raise InvalidInput(f"distance must be positive [m], got {fmt(float(d[d <= 0].flat[0]))}")
    ce = np.cos(el)
    return np.stack([ce * np.sin(az), np.sin(el), ce * np.cos(az)], -1) * d[..., None]


def midline_target(head: Head, vergence: ArrayLike, elevation: ArrayLike = 0.0) -> np.ndarray:
    """The point (..., 3) on the midline, at ``elevation`` [rad], whose lines of sight meet at ``vergence`` [rad].

    Both globe centres lie ``ipd/2`` from the head origin on ``h1``, so a midline
    point at distance ``D`` from the origin is seen under ``2 atan(ipd / (2 D))``
    whatever its elevation: ``D = (ipd/2) / tan(vergence/2)``.
    """
    try:
        verg = np.asarray(vergence, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"vergence must be a number [rad], got {vergence!r}") from None
    if not np.all(np.isfinite(verg)) or np.any(verg <= 0) or np.any(verg >= math.pi):
        raise InvalidInput("vergence must lie in (0, 180) deg: the lines of sight meet in front")
    return target_from_version(0.0, elevation, head.ipd / 2.0 / np.tan(verg / 2.0))


def version_of(point: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(azimuth, elevation, distance)`` [rad, rad, m] of points (..., 3) seen from the head origin.

    The inverse of :func:`target_from_version` for points in front.
    """
    p = _points(point, "point")
    dist = np.linalg.norm(p, axis=-1)
    az = np.arctan2(p[..., 0], p[..., 2])
    el = np.arctan2(p[..., 1], np.hypot(p[..., 0], p[..., 2]))
    return az, el, dist


def lines_of_sight(head: Head, target: ArrayLike) -> dict[str, np.ndarray]:
    """Unit gaze directions (..., 3) in the head frame from each globe centre to the target, by eye."""
    t = _points(target)
    out = {}
    for eye in EYES:
        d = t - head.centre(eye)
        out[eye] = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return out


def vergence_angle(gaze_left: ArrayLike, gaze_right: ArrayLike) -> np.ndarray:
    """The angle between two lines of sight [rad], ``atan2(|gL x gR|, gL . gR)``, (...).

    Accurate at zero vergence (``acos`` of the dot product is not).
    """
    gl, gr = np.asarray(gaze_left, dtype=float), np.asarray(gaze_right, dtype=float)
    return np.arctan2(np.linalg.norm(np.cross(gl, gr), axis=-1), np.sum(gl * gr, axis=-1))


def closest_approach(origin_a: ArrayLike, direction_a: ArrayLike, origin_b: ArrayLike,
                     direction_b: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where two lines ``o + s d`` pass closest: the point nearest both, and the feet on each line.

    Returns ``(point, gap, s_a, s_b)``: the midpoint of the shortest segment between
    the lines (the point nearest both, in the least-squares sense), its length
    ``gap`` [m], and the line parameters of its ends (with unit directions, the
    distances along each line).  Shapes (..., 3), (...), (...), (...).  Parallel
    lines have no nearest point: ``s_a = s_b = inf`` and the point is not finite.
    """
    oa, da = np.asarray(origin_a, dtype=float), np.asarray(direction_a, dtype=float)
    ob, db = np.asarray(origin_b, dtype=float), np.asarray(direction_b, dtype=float)
    # Cross products rather than the normal equations: at small vergence a c - b^2 cancels
    # (~1e-10 m lost at 10 m); |da x db|^2 is the same number without the cancellation.
    n = np.cross(da, db)
    nn = np.sum(n * n, -1)
    w = ob - oa
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = nn > 1e-300 * np.sum(da * da, -1) * np.sum(db * db, -1)
        den = np.where(ok, nn, 1.0)
        s_a = np.where(ok, np.sum(np.cross(w, db) * n, -1) / den, np.inf)
        s_b = np.where(ok, np.sum(np.cross(w, da) * n, -1) / den, np.inf)
        pa = oa + s_a[..., None] * da
        pb = ob + s_b[..., None] * db
        return (pa + pb) / 2.0, np.linalg.norm(pa - pb, axis=-1), s_a, s_b
