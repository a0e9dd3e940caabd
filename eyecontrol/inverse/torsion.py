"""Torsion as an input of the static inverse problem, and the torsion of least effort.

An orientation is a gaze and a torsion about it: ``R = Rot(g, T) R_L(alpha,
theta)``, where ``R_L`` is the Listing orientation of eq. (41), ``g = R_L h3``
its line of sight and ``T`` [rad] a rotation about ``g``, positive for
intorsion (the top of the eye towards the nose; for eyecontrol's single eye, a
left eye, a rotation about ``+g``).  ``T = 0`` is Listing's law.

:func:`free_torsion_forces` lets the torsion go free and asks for the one
whose least-effort forces (:func:`eyecontrol.inverse.pulley_forces`) have the
least effort, ``min_T min_f 1/2 sum (f_i - tone)^2``: with six muscles, *does
Listing's law emerge from least effort?*  It searches a grid of torsions over
``[-bound, bound]`` for every orientation of the batch at once, then refines
the best bracket by golden sections to :data:`TORSION_XTOL`.

Head tilt (ocular counter-roll): with the head rolled by ``tilt`` (positive
right ear down) the eyes roll against it by ``gain * tilt``
(:data:`COUNTER_ROLL_GAIN`): the left eye extorts on a right tilt, so its
torsion is ``T = -gain * tilt`` (:func:`counter_roll`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput
from ..geometry import axis_angle_to_matrix, gaze_direction, listing_rotvec, matrix_to_rotvec, rotvec_to_matrix
from ..limits import check
from ..params import PlantParams
from ..validation import check_params
from .boxqp import solve_box_qp_n
from .exact import check_qp_settings
from .pulley import PulleyInverseResult, _ranked_rows, holding_tolerance, pulley_equilibrium, pulley_forces

__all__ = ["COUNTER_ROLL_GAIN", "TORSION_XTOL", "torsion_rotvec", "counter_roll", "free_torsion_forces",
           "least_effort"]

#: Ocular counter-roll per degree of head tilt: Collewijn, Van der Steen, Ferman & Jansen (1985), "Human ocular
#: counterroll: assessment of static and dynamic properties from electromagnetic scleral coil recordings",
#: Exp Brain Res 59:185-196, found a gain of about 0.1 (others report up to ~0.14).
COUNTER_ROLL_GAIN = 0.1
#: The free torsion is found to this precision [rad] (1e-7 rad = 6e-6 deg).
TORSION_XTOL = 1e-7
_GRID_STEP = math.radians(0.5)
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def torsion_rotvec(alpha: ArrayLike, theta: ArrayLike, torsion: ArrayLike = 0.0) -> np.ndarray:
    """Rotation vectors (..., 3) of ``Rot(g, T) R_L(alpha, theta)`` (module docstring); angles in rad."""
    alpha, theta, torsion = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (alpha, theta, torsion)))
    RL = rotvec_to_matrix(listing_rotvec(alpha, theta))
    g = gaze_direction(alpha, theta)
    return matrix_to_rotvec(axis_angle_to_matrix(g, torsion) @ RL)


def counter_roll(tilt: ArrayLike, gain: float = COUNTER_ROLL_GAIN) -> np.ndarray:
    """The single (left) eye's torsion [rad] for a head tilt [rad], positive right ear down: ``-gain * tilt``."""
    gain = check("counter_roll_gain", gain)
    return -gain * np.asarray(tilt, dtype=float)


def least_effort(u: np.ndarray, params: PlantParams, tone: float, fmin: float, fmax: float) -> np.ndarray:
    """``1/2 sum (f - tone)^2`` of the least-effort forces that hold each ``u`` (..., 3); inf where none do."""
    A, b = pulley_equilibrium(u, params)
    r, n = params.radius, params.n_muscles
    A2, b2 = A.reshape(-1, 3, n), b.reshape(-1, 3)
    rows, c, rank, _ = _ranked_rows(A2 / r, b2 / r)
    keep = np.arange(3)[None, :] < rank[:, None]
    sol = solve_box_qp_n(rows * keep[..., None], c * keep, tone, fmin, fmax)
    f = np.nan_to_num(sol.f)
    residual = np.linalg.norm(np.einsum("kij,kj->ki", A2, f) - b2, axis=-1)
    held = sol.feasible & (residual <= holding_tolerance(params))
    effort = 0.5 * np.sum((f - tone) ** 2, axis=-1)
    return np.where(held, effort, np.inf).reshape(u.shape[:-1])


def free_torsion_forces(alpha: ArrayLike, theta: ArrayLike, params: PlantParams | None = None, *,
                        tone: float = 0.0, fmin: float = 0.0, fmax: float = math.inf, solver: str = "exact",
                        bound: float = math.radians(15.0)) -> tuple[PulleyInverseResult, np.ndarray]:
    """The torsion of least effort at each gaze ``(alpha, theta)`` [rad], and its forces.

    Parameters
    ----------
    alpha, theta : the gaze, as the Listing orientation of eq. (41) [rad].
    params : the plant; the paper's by default (four recti: their torsion is
        bound to the gaze, so the free torsion only moves within what they can hold).
    tone, fmin, fmax : tonic level and bounds [N] of the QP.
    solver : the qpsolvers backend (or ``"exact"``) of the final solve at the found torsion.
    bound : the torsions searched, ``[-bound, bound]`` [rad], at most 30 deg.

    Returns
    -------
    (PulleyInverseResult, ndarray)
        The forces at the torsion of least effort, and that torsion [rad]
        (positive intorsion), shaped as the gazes.

    Raises
    ------
    Infeasible
        No torsion in ``[-bound, bound]`` can be held at some gaze.
    """
    params = check_params(params)
    tone, fmin, fmax = check_qp_settings(tone, fmin, fmax)
    bound_deg = check("torsion", math.degrees(bound), "the torsion bound")
    if bound_deg <= 0:
        raise InvalidInput(f"the torsion bound must be positive, got {bound_deg} deg")
    bound = math.radians(bound_deg)
    alpha, theta = np.broadcast_arrays(np.asarray(alpha, dtype=float), np.asarray(theta, dtype=float))
    shape = alpha.shape
    a, t = alpha.reshape(-1), theta.reshape(-1)
    grid = np.linspace(-bound, bound, 2 * int(math.ceil(bound / _GRID_STEP)) + 1)
    h = grid[1] - grid[0]

    def effort(T: np.ndarray) -> np.ndarray:
        return least_effort(torsion_rotvec(a[:, None], t[:, None], T), params, tone, fmin, fmax)

    E = effort(np.broadcast_to(grid, (a.size, grid.size)))
    best = np.argmin(E, axis=1)
    lo = grid[np.maximum(best - 1, 0)]
    hi = grid[np.minimum(best + 1, grid.size - 1)]
    x1, x2 = hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo)
    f1, f2 = effort(x1[:, None])[:, 0], effort(x2[:, None])[:, 0]
    for _ in range(int(math.ceil(math.log(TORSION_XTOL / (2 * h)) / math.log(_GOLDEN)))):
        left = f1 <= f2  # the minimum lies in [lo, x2], else in [x1, hi]
        hi, lo = np.where(left, x2, hi), np.where(left, lo, x1)
        x1, x2 = np.where(left, hi - _GOLDEN * (hi - lo), x2), np.where(left, x1, lo + _GOLDEN * (hi - lo))
        probe = effort(np.where(left, x1, x2)[:, None])[:, 0]
        f1, f2 = np.where(left, probe, f2), np.where(left, f1, probe)
    T = 0.5 * (lo + hi)
    result = pulley_forces(torsion_rotvec(a, t, T).reshape(shape + (3,)), params, tone=tone, fmin=fmin, fmax=fmax,
                           solver=solver)
    return result, T.reshape(shape)
