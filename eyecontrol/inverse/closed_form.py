"""The paper's closed-form static inverse (Section 4.2, eqs. 26-40).

The equilibrium ``K theta v = n^R x sum_i gamma_i c_i`` (eq. 26), with
``gamma_i = f_i r / |n^R x c_i|``, is solved as a particular solution with four
equal ``gamma_i`` (eqs. 28-31) plus a solution of the homogeneous equation
(eqs. 32-39), which adds co-contraction without moving the eye.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.typing import ArrayLike

from ..errors import Infeasible
from ..geometry import MUSCLES, n_omega_R_parts
from ..limits import THETA_MAX_DEG, check
from ..params import PlantParams
from ..validation import require_paper_muscles, validate_listing_angles
from .result import InverseResult

__all__ = ["closed_form_forces", "HOMOGENEOUS_WEIGHT"]

# Figure 11 needs half of the code's homogeneous term: eq. (36)'s average (n_H + n_V) / 2.
HOMOGENEOUS_WEIGHT = 0.5
# The MATLAB code's homogeneous term carries an implicit unit force: lo = gamma_o r, f = l |n x c| / r.
_UNIT_FORCE_N = 1.0


def _x_over_sin(x: np.ndarray) -> np.ndarray:
    """``x / sin x``, exact at x = 0 (the theta = 0 limit of eq. 30)."""
    small = np.abs(x) < 1e-4
    xs = np.where(small, 1.0, x)
    return np.where(small, 1.0 + x * x / 6.0, xs / np.sin(xs))


def _closed_form(alpha: np.ndarray, theta: np.ndarray, params: PlantParams, weight: float) -> np.ndarray:
    sb, cb = math.sin(params.beta), math.cos(params.beta)
    s, c = np.sin(theta / 2), np.cos(theta / 2)
    nx, ny, nz = n_omega_R_parts(s * np.cos(alpha), s * np.sin(alpha), c)  # n^R, eq. (20) with the plus sign
    # n^R . c_i and w_i = |n^R x c_i| (unit vectors)
    d = np.stack([nx * sb + nz * cb, ny * sb + nz * cb, -nx * sb + nz * cb, -ny * sb + nz * cb], -1)
    w = np.sqrt(np.maximum(1.0 - d * d, 0.0))
    # eq. (30); theta / sin(theta/2) = 2 x / sin x with x = theta / 2, which is 2 at theta = 0
    gamma_p = params.K / (2.0 * cb) * _x_over_sin(theta / 2)
    # eqs. (34)-(36) with the code's delta = cos(beta) / cos(theta/2)
    delta = cb / c
    hz = delta * nz * cb
    h1, h3 = 2 * delta * nx * sb + hz, -2 * delta * nx * sb + hz  # n_H . c1, n_H . c3
    v2, v4 = 2 * delta * ny * sb + hz, -2 * delta * ny * sb + hz  # n_V . c2, n_V . c4
    k = cb * cb - sb * sb  # c1 . c3 = c2 . c4 = cos(2 beta)
    den = 1.0 - k * k
    gamma_o = np.stack([(h1 - k * h3), (v2 - k * v4), (h3 - k * h1), (v4 - k * v2)], -1) / den  # eq. (38)
    f_p = gamma_p[..., None] * w / params.radius  # eq. (31)
    f_o = _UNIT_FORCE_N * gamma_o * w  # eq. (39) with the code's |n^R x c_i|
    return f_p + weight * f_o  # eq. (40), homogeneous part weighted


def closed_form_forces(
    alpha: ArrayLike,
    theta: ArrayLike,
    params: PlantParams | None = None,
    *,
    theta_max: float = math.radians(THETA_MAX_DEG),
    homogeneous_weight: float = HOMOGENEOUS_WEIGHT,
) -> InverseResult:
    """Muscle forces that hold a Listing orientation, the paper's closed form (Section 4.2).

    ``f_i = f_i^p + w f_i^o`` (eq. 40) with the particular solution
    ``gamma^p = K theta / (4 cos(beta) sin(theta/2))`` (eq. 30), ``f_i^p =
    gamma^p |n^R x c_i| / r`` (eq. 31) and the homogeneous solution of
    eqs. (34)-(39).  Vectorised over any batch shape.

    Departures from the printed paper (each checked against Figure 11):

    - ``delta = cos(beta) / cos(theta/2)``, as in the MATLAB code of Appendix A,
      not eq. (34)'s ``sin(theta/2) / cos(beta)``.  The code's value scales
      ``n^R`` onto the plane of the insertions, which is what eq. (34) says in words.
    - The homogeneous part is halved, ``w = 1/2``: eq. (36)'s average
      ``(n_H + n_V) / 2``.  The printed code adds it whole and gives forces about
      0.2 N too large ([0.9407 0.8934 0.9407 0.9212] at alpha = 0, theta = 20 deg).
      As in the code, the homogeneous term carries an implicit force unit of 1 N
      (``lo = gamma^o r``, ``f = l |n^R x c_i| / r``), so it does not scale with r.
    - ``f_i^o`` uses ``|n^R x c_i|`` (the code) rather than eq. (39)'s ``|n_H x c_i|``;
      only then is ``f^o`` a solution of the homogeneous equation (32).
    - ``n^R = h3 cos(theta/2) + (h3 x v) sin(theta/2)``, plus sign (eq. 20 prints minus).
    - Eq. (30) is 0/0 at theta = 0; its limit ``gamma^p = K / (2 cos(beta))`` is used.

    With r = 11 mm and ``K = Kp r^2`` this gives all 20 numbers of Figure 11
    to the printed four decimals, with an equilibrium residual near 1e-18 N m.

    Parameters
    ----------
    alpha, theta : Listing orientation(s) [rad] (eq. 41), broadcast together.
    params : plant parameters; the paper's (r = 11 mm) by default.
    theta_max : largest accepted ``theta`` [rad] (50 degrees by default).
    homogeneous_weight : weight of the homogeneous term, in [0, 10]; 1/2 reproduces Figure 11.
        Any value holds the same orientation: it only changes co-contraction.

    Returns
    -------
    InverseResult
        ``forces`` (..., 4) [N], ``residual_torque_Nm``, ``effort``; ``method`` and
        ``solver`` are ``"closed-form"``.  An empty batch gives an empty result.

    Raises
    ------
    InvalidInput
        Bad angles, parameters or weight.
    Infeasible
        Some force would be negative (a muscle would have to push); not seen for
        weights in the supported range up to 90 deg, checked all the same.
    NotConverged
        The forces do not hold the orientation within ``RESIDUAL_TOL_NM``.
    """
    params = require_paper_muscles(params, "the paper's closed form (eqs. 41-47)")
    t0 = time.perf_counter()
    a, t = validate_listing_angles(alpha, theta, theta_max=theta_max)
    weight = check("homogeneous_weight", homogeneous_weight)
    forces = _closed_form(a, t, params, weight)
    solve = time.perf_counter() - t0
    if forces.size and not forces.min() >= 0.0:
        k = np.unravel_index(int(np.argmin(forces)), forces.shape)
        raise Infeasible(f"the closed form needs a negative {MUSCLES[k[-1]]} "
                         f"force ({forces[k]:.4g} N) at flat index {k[:-1]}: a muscle cannot push; lower "
                         "homogeneous_weight or theta", status="infeasible")
    return InverseResult.from_forces(forces, a, t, params, method="closed-form", solver="closed-form",
                                     status="ok", solve_time_s=solve)
