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
exactly by enumerating its 16 faces (which drives sit at their lower bound),
vectorised over a batch of orientations, as :mod:`eyecontrol.inverse.exact`
does for the force QP.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..errors import Infeasible, InvalidInput
from ..geometry import listing_axis, listing_from_rotvec, n_omega, rotvec_to_quat
from ..inverse import closed_form_forces, equilibrium_matrix
from ..plant import Plant

__all__ = ["HOLDING_MODELS", "REST_TONE_N", "holding_state", "least_effort_state"]

# Least drive of a resting muscle [N]: at primary position every rectus pulls with 0.05 N (5 g).
# Larger tones raise the holding forces that the agonist's pulse is measured against (0.1 N
# gives a tendon pulse of only 1.2x holding at 20 deg, 0.05 N gives 1.35x).  It must be positive:
# an active state decays towards a zero drive only exponentially, so a muscle that is active at
# the start could never reach a zero holding level in finite time, and a state fixed at zero
# (start or end) pins its deactivation control between two constraints, which stalls IPOPT.
REST_TONE_N = 0.05
HOLDING_MODELS = ("least_effort", "closed_form")
_FACES = np.array(list(itertools.product((0, 1), repeat=4)), dtype=bool)  # True: drive at its bound


def _least_effort_drives(A: np.ndarray, b: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """``argmin 1/2 |N|^2 s.t. A N = b, N >= lo`` for (n, 2, 4), (n, 2), (n, 4) arrays, by face enumeration."""
    n = A.shape[0]
    free = (~_FACES).astype(float)  # (P, 4)
    base = lo[:, None, :] * _FACES[None]  # (n, P, 4): bound drives at lo, free ones 0
    AF = A[:, None, :, :] * free[None, :, None, :]  # (n, P, 2, 4) free columns
    rhs = b[:, None, :] - np.einsum("npj,nij->npi", base, A)
    G = AF @ np.swapaxes(AF, -1, -2)  # (n, P, 2, 2)
    # least-norm solution on the face; pinv copes with faces of rank < 2
    y = np.einsum("npij,npj->npi", np.linalg.pinv(G, rcond=1e-12), rhs)
    N = base + np.einsum("npij,npi->npj", AF, y)
    res = np.linalg.norm(np.einsum("nij,npj->npi", A, N) - b[:, None, :], axis=-1)
    scale = 1.0 + np.abs(b).sum(-1)[:, None] + np.abs(A).sum((-1, -2))[:, None] * np.abs(N).sum(-1)
    ok = (res <= 1e-11 * scale) & np.all(N >= lo[:, None, :] - 1e-12, axis=-1)
    obj = np.where(ok, np.sum(N * N, axis=-1), np.inf)
    best = np.argmin(obj, axis=1)
    if not np.all(np.isfinite(obj[np.arange(n), best])):
        raise Infeasible("no non-negative drives hold this orientation at rest (taut tendons, N >= 0)")
    return np.maximum(N[np.arange(n), best], lo)


def _affine_tension(plant: Plant, q: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(a, c)`` with tension ``f = a F + c`` in the active state ``F``, per node (n, 4) each.

    Both muscle models are affine in ``F`` at a given orientation and velocity.
    """
    n = q.shape[0]
    tension = plant.tension.map(n)
    x0 = np.concatenate([q, omega, np.zeros((n, 4))], axis=1).T
    x1 = np.concatenate([q, omega, np.ones((n, 4))], axis=1).T
    c = np.array(tension(x0, np.zeros((4, n)))).T
    return np.array(tension(x1, np.zeros((4, n)))).T - c, c


def least_effort_state(plant: Plant, u: np.ndarray, omega: np.ndarray | None = None,
                       torque: np.ndarray | None = None, floor: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Least active states ``F`` (min ``sum F_i^2``) whose tensions give ``torque`` at ``(u, omega)``.

    At rest (``omega = 0``, ``torque = K u``, eq. 24) ``F`` is the least-effort
    holding drive.  In motion it is the quasi-static inverse dynamics that
    :func:`eyecontrol.saccade.solve.guess_trajectory` starts from.  The torque is
    matched in the half-angle plane (``e1 = v``, ``e2 = n_omega x v``), where
    the muscles act (eq. 7); ``u`` must be a Listing orientation.  ``floor``
    [N] is a lower bound on every ``F``.

    Returns
    -------
    f, F : (..., 4) tensions and active states [N].

    Raises
    ------
    Infeasible
        No taut-tendon, non-negative active state produces the torque.
    """
    u = np.asarray(u, dtype=float)
    shape = u.shape[:-1]
    u2 = u.reshape(-1, 3)
    n = u2.shape[0]
    alpha, theta, _ = listing_from_rotvec(u2)
    w = np.zeros((n, 3)) if omega is None else np.asarray(omega, dtype=float).reshape(n, 3)
    a, c = _affine_tension(plant, rotvec_to_quat(u2), w)
    A, b = equilibrium_matrix(alpha, theta, plant.params)
    A, b = A.reshape(n, 2, 4), b.reshape(n, 2).copy()
    if torque is not None:
        tau = np.asarray(torque, dtype=float).reshape(n, 3)
        e1 = listing_axis(alpha)
        e2 = np.cross(n_omega(alpha, theta), e1)
        b = np.stack([np.sum(tau * e1, -1), np.sum(tau * e2, -1)], -1)
    # f = a F + c:  (A a) F = b - A c,  F >= 0,  f >= 0  <=>  F >= -c / a
    A_F = A * a[:, None, :]
    F = _least_effort_drives(A_F, b - np.einsum("nij,nj->ni", A, c), np.maximum(-c / a, floor))
    f = np.maximum(a * F + c, 0.0)
    return f.reshape(shape + (4,)), F.reshape(shape + (4,))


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
    """
    if holding not in HOLDING_MODELS:
        raise InvalidInput(f"unknown holding model {holding!r}; expected one of {list(HOLDING_MODELS)}")
    if holding == "least_effort":
        return least_effort_state(plant, u, floor=tone)
    u = np.asarray(u, dtype=float)
    u2 = u.reshape(-1, 3)
    alpha, theta, _ = listing_from_rotvec(u2)
    n = u2.shape[0]
    f = closed_form_forces(alpha, theta, plant.params).forces.reshape(n, 4)
    N = np.array(plant.holding_drive.map(n)(rotvec_to_quat(u2).T, f.T)).T
    return f.reshape(u.shape[:-1] + (4,)), N.reshape(u.shape[:-1] + (4,))
