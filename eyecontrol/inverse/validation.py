"""Validation of Listing orientations ``(alpha, theta)`` at the API's edge.

Shared by the inverse, direct and saccade modules, so that every entry point
accepts the same range and says the same thing when it refuses an angle.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput

__all__ = ["THETA_MAX_DEG", "THETA_MAX_LIMIT_DEG", "validate_listing_angles", "validate_theta_max"]

# The physiological oculomotor range; Figure 11 and the paper's simulations stay within it.
THETA_MAX_DEG = 50.0
# Beyond 90 degrees an insertion point can pass its pulley; the half-angle model no longer describes the plant.
THETA_MAX_LIMIT_DEG = 90.0


def validate_theta_max(theta_max: float) -> float:
    """Check a configurable upper limit of the rotation angle [rad], in (0, 90] degrees."""
    try:
        value = float(theta_max)
    except (TypeError, ValueError):
        raise InvalidInput(f"theta_max must be a number of radians, got {theta_max!r}") from None
    if not math.isfinite(value) or value <= 0 or value > math.radians(THETA_MAX_LIMIT_DEG) + 1e-15:
        raise InvalidInput(
            f"theta_max must lie in (0, {THETA_MAX_LIMIT_DEG:g}] deg, got {math.degrees(value):g} deg; "
            "the half-angle model of the plant does not reach further"
        )
    return value


def _as_array(name: str, value: ArrayLike) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name} must be a number or an array of numbers [rad], got {value!r}") from None
    return arr


def _where(arr: np.ndarray, bad: np.ndarray) -> str:
    if arr.ndim == 0:
        return ""
    index = tuple(int(i) for i in np.argwhere(bad)[0])
    return f" at index {index[0] if len(index) == 1 else index}"


def validate_listing_angles(
    alpha: ArrayLike, theta: ArrayLike, *, theta_max: float = math.radians(THETA_MAX_DEG)
) -> tuple[np.ndarray, np.ndarray]:
    """Check and broadcast a Listing orientation (eq. 41): axis angle ``alpha``, rotation ``theta`` [rad].

    Parameters
    ----------
    alpha : angle of the rotation axis ``v = (cos alpha, sin alpha, 0)`` in Listing's plane [rad];
        any finite value.
    theta : rotation angle about ``v`` [rad], in ``[0, theta_max]``.
    theta_max : upper limit of ``theta`` [rad]; 50 degrees by default, at most 90 degrees.

    Returns
    -------
    alpha, theta : float arrays broadcast to one shape ``(...)``.

    Raises
    ------
    InvalidInput
        Non-numeric or non-finite values, shapes that do not broadcast, ``theta`` out of range.
        The message names the first offending entry of a batch.
    """
    limit = validate_theta_max(theta_max)
    a = _as_array("alpha", alpha)
    t = _as_array("theta", theta)
    try:
        a, t = np.broadcast_arrays(a, t)
    except ValueError:
        raise InvalidInput(
            f"alpha and theta must have shapes that broadcast together, got {a.shape} and {t.shape}"
        ) from None
    for name, arr in (("alpha", a), ("theta", t)):
        bad = ~np.isfinite(arr)
        if np.any(bad):
            raise InvalidInput(
                f"{name} must be finite{_where(arr, bad)}, got {arr[bad].flat[0]!r}; "
                "pass angles in radians as finite numbers"
            )
    bad = (t < 0) | (t > limit)
    if np.any(bad):
        raise InvalidInput(
            f"theta = {math.degrees(float(t[bad].flat[0])):g} deg{_where(t, bad)} is outside the supported "
            f"range [0, {math.degrees(limit):g}] deg; use a rotation angle in that range "
            f"(theta_max, --theta-max on the command line, can be raised to {THETA_MAX_LIMIT_DEG:g} deg)"
        )
    return np.array(a, dtype=float), np.array(t, dtype=float)
