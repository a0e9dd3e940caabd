"""One home for the checks at the API's edge: forces, angles, vectors, parameters, names.

Every public entry point validates its arguments here before any work starts,
so that each rule is written once and says the same thing wherever it is
broken.  Numeric settings are checked against :data:`eyecontrol.limits.RANGES`;
angles are radians in the API and are reported in degrees, as the ranges are.

The force rule (:func:`check_forces`): numbers of shape ``(..., 4)`` in muscle
order (lateral, superior, medial, inferior), finite, non-negative (muscles only
pull) and at most :data:`eyecontrol.limits.MAX_FORCE_N`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidInput
from .limits import MAX_FORCE_N, RANGES, THETA_MAX_DEG, THETA_MAX_LIMIT_DEG, Range, fmt
from .names import labels
from .params import PlantParams

__all__ = [
    "check_params",
    "require_paper_muscles",
    "deg_text",
    "check_choice",
    "check_finite",
    "check_angle",
    "float_array",
    "check_vectors",
    "finite_angles",
    "check_forces",
    "validate_theta_max",
    "validate_listing_angles",
]

_DEFAULT_PARAMS = PlantParams()  # validated once; PlantParams is frozen


def check_params(params: Any, what: str = "params") -> PlantParams:
    """``params`` itself when it is a :class:`PlantParams`, the paper's preset for ``None``."""
    if params is None:
        return _DEFAULT_PARAMS
    if not isinstance(params, PlantParams):
        raise InvalidInput(f"{what} must be a PlantParams (e.g. PlantParams.paper() or eyecontrol.preset('paper')) "
                           f"or None, got {type(params).__name__} {params!r}")
    return params


def require_paper_muscles(params: PlantParams | None, method: str) -> PlantParams:
    """``params`` when it is the paper's four recti on great-circle arcs, else :class:`InvalidInput`.

    The paper's closed form (eqs. 41-47), its recursive algorithm (Section
    4.2) and the methods built on its two Listing rows are four-recti methods:
    on any other plant they would drop muscles, so they refuse it, naming the
    method and the muscle set.
    """
    params = check_params(params)
    if not params.is_paper_set:
        names = ", ".join(params.muscles)
        raise InvalidInput(f"{method} is a method of the paper's four recti (lateral, superior, medial, inferior "
                           f"rectus on great-circle paths); this plant has {params.n_muscles} muscles ({names}) "
                           f"on {params.path!r} paths")
    return params


def check_choice(what: str, value: Any, choices: Sequence[str], exc: type = InvalidInput) -> str:
    """``value`` when it is one of ``choices`` (strings), else ``exc`` naming them."""
    if not isinstance(value, str) or value not in choices:
        raise exc(f"unknown {what} {value!r}; expected one of {list(choices)}")
    return value


def deg_text(deg: float) -> str:
    """An angle converted to degrees, to 12 digits: ``55`` for degrees(radians(55)), ``50.0000001``, ``1e-300``."""
    return f"{deg:.12g}"


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool):
        raise InvalidInput(f"{what} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInput(f"{what} must be a number, got {value!r}") from None


def check_finite(what: str, value: Any) -> float:
    """``value`` as a finite float (an axis angle or direction, meaningful for any turn), else InvalidInput."""
    x = _number(value, what)
    if not math.isfinite(x):
        raise InvalidInput(f"{what} must be finite, got {value!r}")
    return x


def check_angle(name: str, value: Any, what: str | None = None, *, rng: Range | None = None) -> float:
    """An angle [rad] inside ``RANGES[name]`` (or ``rng``; ranges are in degrees); the angle in radians.

    ``what`` names the value in the message; ``name`` by default.
    """
    label = what or name
    x = _number(value, label)
    r = rng if rng is not None else RANGES[name]
    deg = math.degrees(x) if math.isfinite(x) else x
    # degrees(radians(d)) may differ from d in its last bit: a bound given in radians still counts
    if not (r.contains(deg) or any(math.isclose(deg, end, rel_tol=1e-13) for end in (r.lo, r.hi)
                                   if not (r.lo_open and end == r.lo or r.hi_open and end == r.hi))):
        raise InvalidInput(f"{label} = {fmt(x)} rad ({deg_text(deg)} deg) "
                           f"is outside the supported range {r.describe()} ({r.why})")
    return x


def float_array(what: str, value: Any, unit: str = "") -> np.ndarray:
    """``value`` as a float array; InvalidInput for text, ragged lists, objects and complex numbers."""
    if isinstance(value, (str, bytes)) or value is None:
        raise InvalidInput(f"{what} must be a number or an array of numbers{unit}, got {value!r}")
    try:
        with np.errstate(all="ignore"):
            arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInput(f"{what} must be a number or an array of numbers{unit}, got {value!r}") from None
    return arr


def _where(arr: np.ndarray, bad: np.ndarray) -> str:
    """`` at index i`` of the first True entry of ``bad`` (nothing for a scalar)."""
    if arr.ndim == 0:
        return ""
    index = tuple(int(i) for i in np.argwhere(bad)[0])
    return f" at index {index[0] if len(index) == 1 else index}"


def _check_finite(what: str, arr: np.ndarray, unit: str) -> None:
    bad = ~np.isfinite(arr)
    if np.any(bad):
        raise InvalidInput(f"{what} must be finite{unit}{_where(arr, bad)}, got {arr[bad].flat[0]!r}")


def check_vectors(what: str, value: Any, size: int = 3, unit: str = "") -> np.ndarray:
    """Finite float vectors of shape ``(..., size)``."""
    arr = float_array(what, value, unit)
    if arr.ndim == 0 or arr.shape[-1] != size:
        raise InvalidInput(f"{what} must have shape (..., {size}){unit}, got shape {arr.shape}")
    _check_finite(what, arr, unit)
    return arr


def finite_angles(alpha: Any, theta: Any) -> tuple[np.ndarray, np.ndarray]:
    """Finite angles ``alpha``, ``theta`` [rad] broadcast to one shape (any value: no range)."""
    a = float_array("alpha", alpha, " [rad]")
    t = float_array("theta", theta, " [rad]")
    try:
        a, t = np.broadcast_arrays(a, t)
    except ValueError:
        raise InvalidInput(
            f"alpha and theta must have shapes that broadcast together, got {a.shape} and {t.shape}"
        ) from None
    for name, arr in (("alpha", a), ("theta", t)):
        _check_finite(name, arr, " [rad]")
    return a, t


def check_forces(forces: Any, what: str = "forces", params: PlantParams | None = None) -> np.ndarray:
    """Forces as a float array ``(..., N)`` [N], one per muscle of ``params`` (the paper's four by default):
    finite, non-negative, at most ``MAX_FORCE_N``.

    Raises
    ------
    InvalidInput
        Text, a wrong last dimension, NaN or infinity, a negative force or one
        beyond ``MAX_FORCE_N``; the message names the first offending entry.
    """
    f = float_array(what, forces, " [N]")
    n = 4 if params is None else params.n_muscles
    # one pass for the common, valid case: a NaN or inf makes the sum non-finite
    if f.ndim and f.shape[-1] == n and f.size and math.isfinite(f.sum()) and f.min() >= 0 and f.max() <= MAX_FORCE_N:
        return f
    if f.ndim == 0 or f.shape[-1] != n:
        names = "lateral, superior, medial, inferior" if params is None else ", ".join(labels(params.muscles))
        raise InvalidInput(f"{what} must have shape (..., {n}) ({names}) [N], got shape {f.shape}")
    if f.size == 0:
        return f
    _check_finite(what, f, " [N]")
    bad = f < 0
    if np.any(bad):
        raise InvalidInput(f"{what} must be non-negative (muscles only pull){_where(f, bad)}, "
                           f"got {fmt(float(f[bad].flat[0]))} N")
    bad = f > MAX_FORCE_N
    raise InvalidInput(f"{what} must be at most {fmt(MAX_FORCE_N)} N{_where(f, bad)} ({RANGES['force'].why}: "
                       f"far beyond any rectus), got {fmt(float(f[bad].flat[0]))} N")


def validate_theta_max(theta_max: Any) -> float:
    """Check a configurable upper limit of the rotation angle [rad] against ``RANGES["theta_max"]``."""
    return check_angle("theta_max", theta_max)


def validate_listing_angles(alpha: ArrayLike, theta: ArrayLike, *,
                            theta_max: float = math.radians(THETA_MAX_DEG)) -> tuple[np.ndarray, np.ndarray]:
    """Check and broadcast a Listing orientation (eq. 41): axis angle ``alpha``, rotation ``theta`` [rad].

    Parameters
    ----------
    alpha : angle of the rotation axis ``v = (cos alpha, sin alpha, 0)`` in Listing's plane [rad];
        any finite value.
    theta : rotation angle about ``v`` [rad], in ``[0, theta_max]``.
    theta_max : upper limit of ``theta`` [rad]; 50 degrees by default, at most 90 degrees.

    Returns
    -------
    alpha, theta : float arrays broadcast to one shape ``(...)`` (possibly empty).

    Raises
    ------
    InvalidInput
        Non-numeric or non-finite values, shapes that do not broadcast, ``theta`` out of range.
        The message names the first offending entry of a batch.
    """
    limit = validate_theta_max(theta_max)
    a, t = finite_angles(alpha, theta)
    bad = (t < 0) | (t > limit)
    if np.any(bad):
        raise InvalidInput(
            f"theta = {deg_text(math.degrees(float(t[bad].flat[0])))} deg{_where(t, bad)} is outside the "
            f"supported range [0, {deg_text(math.degrees(limit))}] deg; use a rotation angle in that range "
            f"(theta_max, --theta-max on the command line, can be raised to {fmt(THETA_MAX_LIMIT_DEG)} deg)"
        )
    return np.array(a, dtype=float), np.array(t, dtype=float)

