"""Static holding drives at the ends of a saccade.

A saccade starts and ends at rest in static equilibrium (eq. 24).  Which of
the many equilibrium force sets holds the eye there is a choice.

- ``"least_effort"`` (default): the drives ``N`` that minimise the OCP's own
  effort ``sum N_i^2`` at rest, subject to the equilibrium ``A f = b`` (the
  two rows of eq. 24, :func:`eyecontrol.inverse.equilibrium_matrix`), taut
  tendons ``f_i >= 0`` and a resting tone ``N_i >= REST_TONE_N``.  This is the
  inverse problem's least-effort QP written in drives: the muscle model's
  tension is affine in its active state (linear muscle:
  ``f = F - K_LT s - B sdot``), so the QP is
  ``min 1/2 |N|^2 s.t. (A a) N = b - A c, N_i >= max(tone, -c_i / a_i)``
  (with the tension ``f = a N + c`` at rest).  At rest the effort is then
  nearly the least the plant allows, and a saccade costs what its flight
  adds.  At primary position every muscle holds just its tone.
- ``"closed_form"``: the paper's closed-form forces (Section 4.2), with the
  co-contraction of Figure 11 (about 0.73 N per muscle at primary).  In
  flight the OCP can drop that co-contraction, so every millisecond of
  flight is cheaper than holding: free-time optima then run to the duration
  bound unless the cost of time is large, and the agonist needs no burst
  (the antagonist's release moves the eye).  Offered for comparison.

The least-effort QP has four variables and two equality rows; it is solved
exactly, vectorised over a batch of orientations, by the force QP's solver
(:mod:`eyecontrol.inverse.exact`).  :func:`least_effort_state` also serves the clinical
statics (:mod:`eyecontrol.clinical.statics`): per-muscle floors, an upper
bound ``ceiling`` and the three rows of the full pulley model, eq. (5), for any orientation.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import Infeasible, InvalidInput
from ..geometry import listing_axis, listing_from_rotvec, n_omega, rotvec_to_quat
from ..inverse import closed_form_forces, equilibrium_matrix
from ..inverse.exact import _solve_rows, check_qp_settings, range_rows, solve_range_qp
from ..inverse.pulley import _exact, _ranked_rows, pulley_equilibrium
from ..limits import THETA_MAX_LIMIT_DEG, check
from ..plant import Plant
from ..validation import check_choice, check_vectors

__all__ = ["HOLDING_MODELS", "REST_TONE_N", "TORQUE_ROWS", "holding_state", "least_effort_state"]

# Least drive of a resting muscle [N]: at primary position every rectus pulls with 0.05 N (5 g).
# Larger tones raise the holding forces that the agonist's pulse is measured against (0.1 N
# gives a tendon pulse of only 1.2x holding at 20 deg, 0.05 N gives 1.35x).  It must be positive:
# an active state decays towards a zero drive only exponentially, so a muscle that is active at
# the start could never reach a zero holding level in finite time, and a state fixed at zero
# (start or end) pins its deactivation control between two constraints, which stalls IPOPT.
REST_TONE_N = 0.05
HOLDING_MODELS = ("least_effort", "closed_form")
# "half-angle": the two rows of eq. (24) in the half-angle plane (Listing orientations, mirror pulleys);
# "pulley": the three rows of eq. (5), for any orientation and any insertions and pulleys.
TORQUE_ROWS = ("half-angle", "pulley")


def _least_effort_drives(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray | None = None,
                         tone: float = 0.0, radius: float = 1.0) -> np.ndarray:
    """``argmin 1/2 |N - tone|^2 s.t. A N = b, lo <= N <= hi`` for (n, k, M) rows [m], (n, k) [N m], (n, M) [N].

    The rows are divided by the radius, as the force QP's are, so that the
    solvers' absolute tolerances are in newtons.  Both the two rows of the
    half-angle plane and the three of eq. (5) go to the inverse problem's exact
    solvers (:mod:`eyecontrol.inverse.exact`: the box QP, and for three rows
    its reduction to the range of ``A``).  Rows where no drives within the
    bounds hold are NaN.
    """
    A, b = A / radius, b / radius
    k = A.shape[1]
    upper = np.full(lo.shape, np.inf) if hi is None else np.asarray(hi, dtype=float)
    empty = np.any(lo > upper, axis=-1)
    upper = np.maximum(upper, lo)
    if k == 2:
        sol, _ = _solve_rows(np.ascontiguousarray(A[:, 0].T), np.ascontiguousarray(A[:, 1].T), b[:, 0], b[:, 1],
                             float(tone), np.ascontiguousarray(lo.T), np.ascontiguousarray(upper.T))
        N, ok = sol.f, sol.feasible
    elif A.shape[-1] == 4:
        N, ok = solve_range_qp(*range_rows(A, b), float(tone), lo, upper)
    else:  # any other number of muscles: the N-variable exact solver on the rows' range
        N, ok = _exact(*_ranked_rows(A, b), float(tone), lo, upper)
    if k != 2:
        # a rank-2 reduction meets two rotated rows only: the third must hold too
        res = np.linalg.norm(np.einsum("nij,nj->ni", A, np.nan_to_num(N)) - b, axis=-1)
        scale = 1.0 + np.abs(b).sum(-1) + np.abs(A).sum((-1, -2)) * np.abs(np.nan_to_num(N)).sum(-1)
        ok &= res <= 1e-11 * scale
    N = np.clip(N, lo, upper)
    N[~ok | empty] = np.nan
    return N


def _affine_tension(plant: Plant, q: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(a, c)`` with tension ``f = a F + c`` in the active state ``F``, per node (n, N) each.

    Both muscle models are affine in ``F`` at a given orientation and velocity.
    """
    n, m = q.shape[0], plant.nu
    tension = plant.steady_tension.map(n)  # a series element at its steady length
    rest = np.zeros((n, plant.nx - 7 - m))  # the contractile elements', which the steady tension ignores
    x0 = np.concatenate([q, omega, np.zeros((n, m)), rest], axis=1).T
    x1 = np.concatenate([q, omega, np.ones((n, m)), rest], axis=1).T
    c = np.array(tension(x0, np.zeros((m, n)))).T
    return np.array(tension(x1, np.zeros((m, n)))).T - c, c


def _torque_rows(plant: Plant, u2: np.ndarray, torque: np.ndarray | None,
                 rows: str) -> tuple[np.ndarray, np.ndarray]:
    """Equilibrium rows ``A f = b`` (n, k, N) [m] and (n, k) [N m] of rest at ``u2`` (n, 3), or of ``torque``."""
    n = u2.shape[0]
    p = plant.params
    if rows == "pulley":  # eq. (5): tau = sum_i f_i r m_i(u), all three components (a_i m_i on wrapping paths)
        A, b = pulley_equilibrium(u2, p)
        return A, b if torque is None else np.asarray(torque, dtype=float).reshape(n, 3)
    alpha, theta, _ = listing_from_rotvec(u2)
    A, b = equilibrium_matrix(alpha, theta, p)
    A, b = A.reshape(n, 2, 4), b.reshape(n, 2).copy()
    if torque is not None:
        tau = np.asarray(torque, dtype=float).reshape(n, 3)
        e1 = listing_axis(alpha)
        e2 = np.cross(n_omega(alpha, theta), e1)
        b = np.stack([np.sum(tau * e1, -1), np.sum(tau * e2, -1)], -1)
    return A, b


def _bounds(value: ArrayLike, name: str, n: int, upper: bool, m: int = 4) -> np.ndarray:
    """A drive bound [N], scalar or per muscle (m,), as (n, m): finite and >= 0 (``inf`` allowed above)."""
    x = np.asarray(value, dtype=float)
    if x.shape not in ((), (m,)) or np.any(np.isnan(x)) or np.any(x < 0) or np.any(x == -np.inf) or (
            not upper and not np.all(np.isfinite(x))):
        raise InvalidInput(f"{name} must be a drive >= 0 N{' or inf' if upper else ''}, one number or one per "
                           f"muscle ({m}), got {value!r}")
    return np.broadcast_to(x, (n, m))


def least_effort_state(plant: Plant, u: np.ndarray, omega: np.ndarray | None = None,
                       torque: np.ndarray | None = None, floor: ArrayLike = 0.0, *,
                       ceiling: ArrayLike = math.inf, tone: float = 0.0, fmin: float = 0.0,
                       fmax: float = math.inf, rows: str = "half-angle",
                       strict: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Least active states ``F`` (min ``sum (F_i - tone)^2``) whose tensions give ``torque`` at ``(u, omega)``.

    At rest (``omega = 0``, ``torque = K u``, eq. 24) ``F`` is the least-effort
    holding drive.  In motion it is the quasi-static inverse dynamics that
    :func:`eyecontrol.saccade.solve.guess_trajectory` starts from, and the
    per-instant problem of smooth pursuit (:mod:`eyecontrol.pursuit`).  With
    ``rows="half-angle"`` the torque is matched in the half-angle plane
    (``e1 = v``, ``e2 = n_omega x v``), where the muscles act (eq. 7); ``u``
    must then be a Listing orientation of a plant with mirror pulleys.  With
    ``rows="pulley"`` all three components of eq. (5) are matched, for any
    orientation and geometry.  ``floor`` and ``ceiling`` [N] bound every ``F``
    (one number, or one per muscle); ``tone`` [N] is the level the effort is
    measured from; ``fmin <= f <= fmax`` [N] bound the tensions, as in
    :func:`eyecontrol.inverse.qp_forces`.

    Tendons stay taut (``f >= 0``): a drive is at least what pulls its tendon
    taut, except for a muscle that no drive up to its ceiling can pull taut
    (a paralysed or very weak, shortened muscle), which rests slack at its floor.

    Returns
    -------
    f, F : (..., N) tensions and active states [N]; NaN where infeasible when not ``strict``.

    Raises
    ------
    Infeasible
        (``strict`` only) no active state within the bounds produces the torque.
    """
    if rows not in TORQUE_ROWS:
        raise InvalidInput(f"rows must be one of {list(TORQUE_ROWS)}, got {rows!r}")
    tone, fmin, fmax = check_qp_settings(tone, fmin, fmax)
    u = np.asarray(u, dtype=float)
    shape = u.shape[:-1]
    u2 = u.reshape(-1, 3)
    n = u2.shape[0]
    m = plant.nu
    if rows == "half-angle" and not plant.params.is_paper_set:
        raise InvalidInput("the half-angle rows (eq. 24) are the paper's four recti's; use rows='pulley' for "
                           f"a plant of {plant.params.n_muscles} muscles ({', '.join(plant.params.muscles)})")
    lo, hi = _bounds(floor, "floor", n, False, m), _bounds(ceiling, "ceiling", n, True, m)
    if np.any(lo > hi):
        raise InvalidInput(f"floor {floor!r} N is above ceiling {ceiling!r} N; expected floor <= ceiling")
    w = np.zeros((n, 3)) if omega is None else np.asarray(omega, dtype=float).reshape(n, 3)
    a, c = _affine_tension(plant, rotvec_to_quat(u2), w)
    A, b = _torque_rows(plant, u2, torque, rows)
    # f = a F + c:  (A a) F = b - A c,  F >= floor,  fmin <= f <= fmax  <=>  (fmin - c) / a <= F <= (fmax - c) / a
    with np.errstate(invalid="ignore"):  # 0 * inf for a paralysed muscle without a ceiling
        limp = (a == 0.0) | (a * hi + c <= fmin)  # no drive within the bounds pulls this tendon to fmin
    a_eff = np.where(limp, 0.0, a)
    c_eff = np.where(limp, np.maximum(a * lo + c, 0.0), c)  # limp: 0, or a paralysed one's passive pull
    with np.errstate(divide="ignore", invalid="ignore"):
        taut = np.where(limp, lo, (fmin - c) / np.where(limp, 1.0, a))
        if math.isfinite(fmax):
            hi = np.where(limp, hi, np.minimum(hi, (fmax - c) / np.where(limp, 1.0, a)))
    bounded = bool(np.any(np.isfinite(hi)))
    F = _least_effort_drives(A * a_eff[:, None, :], b - np.einsum("nij,nj->ni", A, c_eff), np.maximum(taut, lo),
                             np.where(limp, lo, hi) if bounded else None, tone, plant.params.radius)
    bad = np.isnan(F).any(-1)
    if strict and np.any(bad):
        raise Infeasible("no non-negative drives hold this orientation at rest (taut tendons, N >= 0"
                         + (", N <= ceiling)" if bounded else ")"))
    f = np.clip(a_eff * F + c_eff, fmin, fmax)
    return f.reshape(shape + (m,)), F.reshape(shape + (m,))


def holding_state(plant: Plant, u: np.ndarray, holding: str = "least_effort",
                  tone: float = REST_TONE_N) -> tuple[np.ndarray, np.ndarray]:
    """Tendon forces [N] and drives [N] that hold Listing orientations ``u`` (..., 3) at rest.

    Parameters
    ----------
    plant : a plant with a muscle model.
    u : rotation vectors [rad] in Listing's plane.
    holding : one of :data:`HOLDING_MODELS` (see the module docstring).
    tone : the resting tone [N], the least drive of a muscle at rest ("least_effort" only).

    Returns
    -------
    f, N : (..., 4) tendon forces and the drives (= active states at rest) that hold them.

    Raises
    ------
    InvalidInput
        A plant without a muscle model, rotation vectors that are not finite (..., 3) Listing
        orientations within ``RANGES["theta_max"]``, an unknown model, a tone outside ``RANGES["tone"]``.
    Infeasible
        No taut-tendon, non-negative drives hold an orientation.
    """
    check_choice("holding model", holding, HOLDING_MODELS)
    if not isinstance(plant, Plant) or plant.muscle is None:
        raise InvalidInput(f"plant must be a Plant with a muscle model (build_plant(params, 'linear' or 'hill')), "
                           f"got {plant!r}"[:200])
    tone = check("tone", tone)
    u = check_vectors("u", u, 3, " [rad]")
    if np.any(np.abs(u[..., 2]) > 1e-9 * (1.0 + np.linalg.norm(u, axis=-1))):
        raise InvalidInput("u must be Listing orientations (rotation vectors in Listing's plane, u_z = 0)")
    if u.size and np.degrees(np.max(np.linalg.norm(u, axis=-1))) > THETA_MAX_LIMIT_DEG:
        raise InvalidInput(f"u must lie within {THETA_MAX_LIMIT_DEG:g} deg of primary (the half-angle model's reach)")
    if holding == "least_effort":
        return least_effort_state(plant, u, floor=tone)
    u = np.asarray(u, dtype=float)
    u2 = u.reshape(-1, 3)
    alpha, theta, _ = listing_from_rotvec(u2)
    n = u2.shape[0]
    f = closed_form_forces(alpha, theta, plant.params).forces.reshape(n, 4)
    N = np.array(plant.holding_drive.map(n)(rotvec_to_quat(u2).T, f.T)).T
    return f.reshape(u.shape[:-1] + (4,)), N.reshape(u.shape[:-1] + (4,))
