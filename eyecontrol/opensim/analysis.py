"""Moment arms and path lengths of an exported model, measured by OpenSim at given orientations.

OpenSim's own moment arm is per coordinate (``-dl/dq``); with three Euler
angles that is ``W^T a`` for the physical moment-arm vector ``a``.  Here
``a`` is measured directly: the path's lengthening speed at angular
velocity ``omega`` is ``-a . omega``, so setting ``omega = h1, h2, h3`` in
turn (``q' = W^-1 omega``, :func:`eyecontrol.opensim.orbit.gimbal_rates`)
gives its three components.  A tension ``f`` then exerts the torque
``f a`` on the globe; the plant's is ``f r m_i`` (eq. 6 with eq. 5's ``m_i``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput
from ..geometry import listing_rotvec, matrix_to_rotvec, rotvec_to_matrix
from ..params import PlantParams
from .model import model_spec
from .orbit import gimbal_angles, gimbal_matrix, gimbal_rates
from .runtime import run_worker

__all__ = ["PathKinematics", "path_kinematics", "muscles_per_eye", "MomentArmRow", "moment_arm_table", "rotation_vectors_of"]


@dataclass
class PathKinematics:
    """The muscles' paths at ``n`` orientations of each of the model's ``E`` eyes (``N`` muscles each).

    Attributes
    ----------
    rotation_vector : (n, E, 3) the orientations [rad].
    length : (n, E, N) path lengths [m], muscles in the plant's order (the paper's: lateral, superior,
        medial, inferior).
    moment_arm : (n, E, N, 3) moment-arm vectors ``a`` [m] in the head frame:
        lengthening speed ``-a . omega``, torque ``f a``.
    names : the muscles' names in the model, eye by eye.
    """

    rotation_vector: np.ndarray
    length: np.ndarray
    moment_arm: np.ndarray
    names: list[str]


def _per_eye(spec: dict, rotation_vectors: np.ndarray) -> np.ndarray:
    u = np.asarray(rotation_vectors, dtype=float)
    n_eyes = len(spec["eyes"])
    if u.ndim == 2 and n_eyes == 1:
        u = u[:, None, :]
    if u.ndim != 3 or u.shape[1:] != (n_eyes, 3) or not np.all(np.isfinite(u)):
        raise InvalidInput(f"rotation vectors must be finite, shape (n, {n_eyes}, 3) for this model "
                           f"(or (n, 3) for one eye), got {u.shape}")
    return u


def muscles_per_eye(spec: dict) -> int:
    """The number of muscles of each of ``spec``'s eyes (the same in every eye: a mirrored pair)."""
    counts = {len(eye["muscles"]) for eye in spec["eyes"]}
    if len(counts) != 1:
        raise InvalidInput(f"the eyes of one model must have the same number of muscles, got {sorted(counts)}")
    return counts.pop()


def rotation_vectors_of(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., E, 3) [rad] from the model's coordinates (..., 3 E), eye by eye."""
    q = np.asarray(q, dtype=float)
    return matrix_to_rotvec(gimbal_matrix(q.reshape(q.shape[:-1] + (-1, 3))))


def path_kinematics(spec: dict, rotation_vectors: np.ndarray) -> PathKinematics:
    """Lengths and moment-arm vectors of every muscle of ``spec``'s model, measured by OpenSim.

    Parameters
    ----------
    spec : a model specification (:func:`eyecontrol.opensim.model.model_spec`).
    rotation_vectors : (n, E, 3) orientation of each eye [rad] (``(n, 3)`` for one eye), at rest.
    """
    u = _per_eye(spec, rotation_vectors)
    n, n_eyes = u.shape[:2]
    q = gimbal_angles(rotvec_to_matrix(u))  # (n, E, 3)
    W_inv = np.linalg.inv(gimbal_rates(q))  # (n, E, 3, 3)
    # per orientation three states: omega = h_k for every eye at once
    qs = np.repeat(q.reshape(n, 3 * n_eyes), 3, axis=0)
    qdots = np.stack([W_inv[:, :, :, k].reshape(n, 3 * n_eyes) for k in range(3)], axis=1).reshape(3 * n, -1)
    out = run_worker({"task": "paths", "spec": spec, "q": qs.tolist(), "qdot": qdots.tolist()})
    N = muscles_per_eye(spec)
    length = np.array(out["length"]).reshape(n, 3, n_eyes, N)[:, 0]
    speed = np.array(out["lengthening_speed"]).reshape(n, 3, n_eyes, N)  # (n, k, E, muscle)
    arm = -np.moveaxis(speed, 1, -1)  # (n, E, N, 3): component k from omega = h_k
    names = [m["name"] for eye in spec["eyes"] for m in eye["muscles"]]
    return PathKinematics(rotation_vector=u, length=length, moment_arm=arm, names=names)


@dataclass
class MomentArmRow:
    """The exact-wrapping model's moment arms at one eccentricity, over every direction.

    ``least_ratio`` (N,) is each muscle's smallest ``|a| / r`` over the directions
    (eq. 6 says 1); ``unwrapped_fraction`` the share of directions where some
    muscle has left the sphere (``|a| < r (1 - 1e-9)``); ``worst_alpha_deg``
    the direction of the overall smallest ratio.
    """

    theta_deg: float
    least_ratio: np.ndarray
    unwrapped_fraction: float
    worst_alpha_deg: float


def moment_arm_table(params: PlantParams | None = None, thetas_deg: Sequence[float] = (10, 20, 30, 40, 50),
                     n_directions: int = 72) -> list[MomentArmRow]:
    """How far eq. (6)'s constant moment arm ``r`` is from exact wrapping, across the oculomotor range.

    The model is the exact-wrapping export (pulleys at ``pulley_distance`` r);
    each row covers the Listing orientations ``(alpha, theta)`` with
    ``n_directions`` directions ``alpha`` evenly spread over 360 deg.
    """
    params = params or PlantParams.paper()
    if not 1 <= int(n_directions) <= 3600:
        raise InvalidInput(f"n_directions must be in [1, 3600], got {n_directions!r}")
    thetas = np.radians(np.asarray(thetas_deg, dtype=float))
    if thetas.ndim != 1 or not np.all((thetas > 0) & (thetas <= math.radians(80.0))):
        raise InvalidInput(f"thetas_deg must be a list of angles in (0, 80] deg, got {list(thetas_deg)}")
    alphas = np.arange(int(n_directions)) * (2 * math.pi / int(n_directions))
    A, T = np.meshgrid(alphas, thetas)
    kin = path_kinematics(model_spec(params, wrap="exact"), listing_rotvec(A.ravel(), T.ravel()))
    ratio = (np.linalg.norm(kin.moment_arm[:, 0], axis=-1) / params.radius).reshape(len(thetas), len(alphas), -1)
    rows = []
    for k, theta in enumerate(thetas):
        worst = np.unravel_index(np.argmin(ratio[k]), ratio[k].shape)
        rows.append(MomentArmRow(theta_deg=math.degrees(theta), least_ratio=ratio[k].min(axis=0),
                                 unwrapped_fraction=float(np.mean(np.any(ratio[k] < 1 - 1e-9, axis=-1))),
                                 worst_alpha_deg=math.degrees(alphas[worst[0]])))
    return rows
