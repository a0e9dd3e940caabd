"""The static inverse problem for any orientation, torsion included, on the 3-D pulley model (eq. 5).

At rest the muscle torques balance the orbit's elastic torque in all three
dimensions, with no Listing assumption::

    A f = b,   A = r [m_1(u) .. m_4(u)]   (3 x 4, [m]),   b = K u   [N m],

where ``u`` is the rotation vector (eye frame) and ``m_i(u)`` are the unit
torque directions of eq. (5), ``(r_i x p_i) / |r_i x p_i|`` with the insertions
``r_i = R(u) c_i`` and the pulleys ``p_i`` of :func:`eyecontrol.geometry.pulley_points`.

**Fixed pulleys.**  This is the plant with its pulleys fixed in the orbit (head
frame) and the elastic rest orientation at primary position: what the four
recti must do to hold an arbitrary orientation.  For a Listing orientation the
mirror pulleys put every ``m_i`` in the half-angle plane (eq. 7), ``K u`` lies
there too, and the three rows have rank 2: the problem is the two-row one of
:func:`eyecontrol.inverse.qp_forces`, with the same least-effort answer.  With
torsion the ``m_i`` span all three dimensions and the equality leaves a line of
force vectors; holding the orientation needs a point of that line inside the
force box.  When there is none, the orientation is **not holdable**, and the
least-residual forces (``min |A f - b|`` within the bounds) say how much torque
is left over.

Solvers: :func:`pulley_forces` solves ``min 1/2 sum (f_i - tone)^2`` s.t.
``A f = b``, ``fmin <= f <= fmax`` through any qpsolvers backend or exactly,
for whole batches (``solver="exact"``): the rows are first rotated onto the
range of ``A`` (its SVD; rank 2 or 3); rank 2 is the exact two-row solver of
:func:`eyecontrol.inverse.solve_box_qp`, rank 3 the closed-form minimum of the
objective along the line ``f0 + s n`` (``n`` spanning the null space of ``A``)
clipped to the interval where the line is in the box.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import Infeasible, InvalidInput, NotConverged
from ..geometry import rotvec_to_matrix, torque_directions
from ..limits import THETA_MAX_DEG, fmt
from ..params import PlantParams
from ..paths import elastic_torque, moment_arm_rows
from ..results import SolveResult
from .boxqp import solve_box_qp_n
from .exact import RANK_RTOL, check_qp_settings, range_rows, solve_range_qp
from .qp import EXACT, SOLVER_SETTINGS, _prepare, _problem, _qpsolvers, resolve_qp_solver, solve_one
from ..validation import check_params, validate_theta_max

__all__ = [
    "PulleyInverseResult",
    "pulley_equilibrium",
    "pulley_forces",
    "least_residual_forces",
    "holding_tolerance",
    "HOLD_RTOL",
    "RANK_RTOL",
]

# A torque residual below HOLD_RTOL * K * (1 rad) counts as held: 1e-7 of the torque of a 1 rad rotation
# (8e-10 N m for the paper's plant), far above the solvers' ~1e-12 N m and far below any torque that moves
# the eye (an orientation error of 1e-7 rad).
HOLD_RTOL = 1e-7


@dataclass(kw_only=True)
class PulleyInverseResult(SolveResult):
    """Forces that hold orientations on the 3-D pulley model (eq. 5), and how well they hold them.

    Attributes
    ----------
    forces : (..., 4) [N], lateral, superior, medial, inferior.
    rotation_vector : (..., 3) the orientations [rad], eye frame.
    method : ``"qp"`` (least effort about a tone) or ``"least-residual"``.
    residual_torque_Nm : (...) ``|sum_i f_i r m_i(u) - K u|`` [N m].
    needed_torque_Nm : (...) ``|K u|`` [N m], the torque the muscles must supply.
    holdable : (...) the residual is within :func:`holding_tolerance`.
    torque_rank : (...) the rank of the torque directions (2 for Listing orientations, 3 with torsion).
    effort : (...) ``sum f_i^2`` [N^2].
    tone, fmin, fmax : the tonic level and bounds [N].
    residual : the largest ``residual_torque_Nm`` [N m].
    """

    forces: np.ndarray
    rotation_vector: np.ndarray
    method: str
    residual_torque_Nm: np.ndarray
    needed_torque_Nm: np.ndarray
    holdable: np.ndarray
    torque_rank: np.ndarray
    effort: np.ndarray
    tone: float = 0.0
    fmin: float = 0.0
    fmax: float = math.inf

    @property
    def residual_share(self) -> np.ndarray:
        """``residual_torque_Nm / needed_torque_Nm`` (0 where no torque is needed)."""
        need = np.asarray(self.needed_torque_Nm)
        return np.divide(self.residual_torque_Nm, need, out=np.zeros(need.shape), where=need > 0)


def holding_tolerance(params: PlantParams) -> float:
    """The torque residual [N m] below which forces hold an orientation: ``HOLD_RTOL * K * 1 rad``."""
    return HOLD_RTOL * params.K


def _check_rotvecs(u: ArrayLike, theta_max: float) -> np.ndarray:
    limit = validate_theta_max(theta_max)
    try:
        a = np.array(u, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"rotation vectors must be numbers [rad], got {u!r}") from None
    if a.ndim == 0 or a.shape[-1] != 3:
        raise InvalidInput(f"rotation vectors must have shape (..., 3) [rad], got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InvalidInput("rotation vectors must be finite; got NaN or infinity")
    angle = np.linalg.norm(a, axis=-1)
    if np.any(angle > limit):
        raise InvalidInput(f"a rotation of {fmt(round(math.degrees(float(angle.max())), 6))} deg is beyond the "
                           f"supported range of {fmt(math.degrees(limit))} deg")
    return a


def pulley_equilibrium(u: ArrayLike, params: PlantParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The three torque rows of the pulley model, ``A f = b`` (module docstring), for rotation vectors (..., 3).

    Returns ``A`` (..., 3, N) [m], the torque per newton of each muscle in its
    columns (``r m_i``, eq. 5, on the paper's arcs; ``a_i m_i`` on wrapping
    paths, :mod:`eyecontrol.paths`), and the elastic torque ``b = (K + K3 |u|^2) u``
    (..., 3) [N m].
    """
    params = check_params(params)
    u = np.asarray(u, dtype=float)
    if params.path == "arc":
        A = params.radius * np.swapaxes(torque_directions(u, params), -1, -2)
    else:
        A = moment_arm_rows(rotvec_to_matrix(u), params)
    return A, elastic_torque(u, params)


def _residual(A: np.ndarray, b: np.ndarray, f: np.ndarray) -> np.ndarray:
    r = np.einsum("...ij,...j->...i", A, f) - b
    return np.linalg.norm(r, axis=-1)


def _backend(name: str, rows: np.ndarray, c: np.ndarray, rank: np.ndarray, n: np.ndarray, tone: float,
             lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, int, str]:
    """One qpsolvers solve per orientation on its independent rows; infeasible cases are left NaN."""
    _prepare(name)
    sparse = name in _qpsolvers().sparse_solvers
    opts = dict(SOLVER_SETTINGS.get(name, {}))
    f = np.full((rows.shape[0], rows.shape[-1]), np.nan)
    feasible = np.ones(rows.shape[0], dtype=bool)
    iterations, statuses = 0, set()
    for k in range(rows.shape[0]):
        x, _, status, iters, error = solve_one(name, _problem(rows[k, :rank[k]], c[k, :rank[k]], tone, lo, hi,
                                                             sparse), opts, lo, hi)
        iterations = max(iterations, iters)
        if x is not None:
            f[k] = np.clip(x, lo, hi)
            statuses.add(status)
            continue
        ok = _exact(rows[k:k + 1], c[k:k + 1], rank[k:k + 1], n[k:k + 1], tone, lo, hi)[1]
        if ok[0]:
            detail = f": {type(error).__name__}: {error}" if error is not None else ""
            raise NotConverged(f"{name} did not solve the pulley-model QP of orientation {k} (status {status}"
                               f"{detail}); a solution exists: try solver='exact' or another backend",
                               status=status) from error
        feasible[k] = False
    return f, feasible, iterations, ", ".join(sorted(statuses)) or "optimal"


def _ranked_rows(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`range_rows` for four muscles; for N muscles the same rotation, with no single null direction.

    With N muscles the rotation only matters where the rows are rank-deficient: cases whose Gram
    determinant proves rank 3 (``det(A A^T) > RANK_RTOL^2 tr(A A^T)^3`` implies ``s3 > RANK_RTOL s1``)
    keep their rows as they are, and only the others pay for an SVD.
    """
    if A.shape[-1] == 4:
        return range_rows(A, b)
    a = np.ascontiguousarray(A.transpose(1, 2, 0))  # (3, N, cases): the Gram sums run over contiguous rows
    g00, g11, g22 = ((x * x).sum(0) for x in a)
    g01, g02, g12 = ((a[i] * a[j]).sum(0) for i, j in ((0, 1), (0, 2), (1, 2)))
    tr = g00 + g11 + g22
    det = g00 * (g11 * g22 - g12 * g12) - g01 * (g01 * g22 - g12 * g02) + g02 * (g01 * g12 - g11 * g02)
    full = det > RANK_RTOL**2 * tr**3
    rank = np.full(A.shape[0], 3)
    low = np.flatnonzero(~full)
    rows, c = (A.copy(), b.copy()) if low.size else (A, b)
    if low.size:
        U, sv, Vt = np.linalg.svd(A[low], full_matrices=False)
        rank[low] = np.where(sv[:, 2] > RANK_RTOL * sv[:, 0], 3, np.where(sv[:, 1] > RANK_RTOL * sv[:, 0], 2, 1))
        rows[low], c[low] = sv[:, :, None] * Vt, np.einsum("nji,nj->ni", U, b[low])
    return rows, c, rank, np.zeros(A.shape[:1] + (0,))


def _exact(rows: np.ndarray, c: np.ndarray, rank: np.ndarray, n: np.ndarray, tone: float, lo: float,
           hi: float) -> tuple[np.ndarray, np.ndarray]:
    """The exact solver on the rotated rows: four muscles as before, N muscles by :func:`solve_box_qp_n`."""
    if rows.shape[-1] == 4:
        return solve_range_qp(rows, c, rank, n, tone, lo, hi)
    if np.any(rank < 3):  # rows past the rank hold 0 = round-off: drop them
        keep = np.arange(3)[None, :] < rank[:, None]
        rows, c = rows * keep[..., None], c * keep
    sol = solve_box_qp_n(rows, c, tone, lo, hi)
    return sol.f, sol.feasible


def _least_residual(A: np.ndarray, b: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``argmin |A f - b|`` within ``[lo, hi]`` per case, (M, 3, N) rows [dimensionless] -> (M, N) [N]."""
    from scipy.optimize import lsq_linear

    f = np.empty((A.shape[0], A.shape[-1]))
    for k in range(A.shape[0]):
        # BVLS is an active-set method: exact on its final face (no interior-point tolerance)
        f[k] = np.clip(lsq_linear(A[k], b[k], bounds=(lo, hi), method="bvls", tol=1e-15).x, lo, hi)
    return f


def least_residual_forces(u: ArrayLike, params: PlantParams | None = None, *, fmin: float = 0.0,
                          fmax: float = math.inf,
                          theta_max: float = math.radians(THETA_MAX_DEG)) -> PulleyInverseResult:
    """The forces within ``[fmin, fmax]`` that come nearest to holding ``u``: ``min |A f - b|`` (eq. 5).

    With ``fmin = 0`` and no upper bound this is non-negative least squares: the
    torque the four recti cannot supply is ``residual_torque_Nm``.  One bounded
    least-squares solve (scipy's BVLS) per orientation.

    Parameters
    ----------
    u : rotation vectors (..., 3) [rad], eye frame, torsion allowed.
    params : plant parameters; the paper's by default.
    fmin, fmax : force bounds [N].
    theta_max : largest accepted rotation [rad].
    """
    params = check_params(params)
    _, fmin, fmax = check_qp_settings(0.0, fmin, fmax)
    u = _check_rotvecs(u, theta_max)
    t0 = time.perf_counter()
    A, b = pulley_equilibrium(u, params)
    r, n = params.radius, params.n_muscles
    flat = _least_residual(A.reshape(-1, 3, n) / r, b.reshape(-1, 3) / r, fmin, fmax).reshape(u.shape[:-1] + (n,))
    return _result(flat, u, A, b, params, "least-residual", "bvls", "optimal", 0, 0.0,
                   time.perf_counter() - t0, 0.0, fmin, fmax)


def _result(f: np.ndarray, u: np.ndarray, A: np.ndarray, b: np.ndarray, params: PlantParams, method: str,
            solver: str, status: str, iterations: int, build: float, solve: float, tone: float, fmin: float,
            fmax: float, rank: np.ndarray | None = None) -> PulleyInverseResult:
    residual = _residual(A, b, f)
    shape = u.shape[:-1]
    if rank is None:
        rank = _ranked_rows(A.reshape(-1, 3, params.n_muscles) / params.radius, b.reshape(-1, 3))[2]
    return PulleyInverseResult(
        forces=f, rotation_vector=u, method=method, residual_torque_Nm=residual,
        needed_torque_Nm=np.linalg.norm(b, axis=-1), holdable=residual <= holding_tolerance(params),
        torque_rank=np.asarray(rank).reshape(shape), effort=np.sum(f * f, -1), tone=tone, fmin=fmin, fmax=fmax,
        status=status, converged=bool(np.all(residual <= holding_tolerance(params))), solver=solver,
        iterations=iterations, build_time_s=build, solve_time_s=solve,
        residual=float(np.max(residual)) if residual.size else 0.0)


def _muscle_set(params: PlantParams) -> str:
    return "four recti" if params.muscles == PlantParams().muscles else f"{params.n_muscles} muscles"


def _deg(u: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in np.degrees(u)) + ") deg"


def _not_held(u: np.ndarray, params: PlantParams, k: int, batch: bool, tone: float, fmin: float,
              fmax: float) -> Infeasible:
    """The error for orientation ``k`` (flat index): which bound binds, and the least-residual torque."""
    uk = u.reshape(-1, 3)[k]
    tol = holding_tolerance(params)
    best = least_residual_forces(uk, params, fmin=fmin, fmax=fmax)
    share = float(best.residual_share)
    left = (f"the least-residual forces [{', '.join(f'{x:.4g}' for x in best.forces)}] N leave "
            f"{float(best.residual_torque_Nm):.3e} N m, {100 * share:.3g} % of the needed torque "
            f"|K u| = {float(best.needed_torque_Nm):.3e} N m")
    where = f"orientation {k} " if batch else ""
    if not bool(least_residual_forces(uk, params).holdable):
        status = "not holdable"
        message = (f"not holdable: {where}u = {_deg(uk)} (torsion {math.degrees(uk[2]):.4g} deg) cannot be held "
                   f"on fixed pulleys by {_muscle_set(params)} that only pull: the binding bound is f >= 0; {left}")
    else:
        status = "infeasible"
        if fmax < math.inf and least_residual_forces(uk, params, fmax=fmax).residual_torque_Nm > tol:
            bound = f"the upper bound fmax = {fmax:g} N is binding; raise fmax"
        elif least_residual_forces(uk, params, fmin=fmin).residual_torque_Nm > tol:
            bound = f"the lower bound fmin = {fmin:g} N is binding; lower fmin"
        else:
            bound = f"fmin = {fmin:g} N and fmax = {fmax:g} N are binding together; widen the band"
        message = f"no forces within [{fmin:g}, {fmax:g}] N hold {where}u = {_deg(uk)}: {bound}; {left}"
    return Infeasible(message, status=status, result=best)


def pulley_forces(
    u: ArrayLike,
    params: PlantParams | None = None,
    *,
    tone: float = 0.0,
    fmin: float = 0.0,
    fmax: float = math.inf,
    solver: str = "osqp",
    theta_max: float = math.radians(THETA_MAX_DEG),
) -> PulleyInverseResult:
    """Least-effort forces that hold any orientation ``u`` on the 3-D pulley model with fixed pulleys.

    ``min 1/2 sum_i (f_i - tone)^2`` s.t. ``sum_i f_i r m_i(u) = K u`` (three
    rows, ``m_i`` from eq. 5) and ``fmin <= f_i <= fmax``.  For a Listing
    orientation with mirror pulleys this is the QP of
    :func:`eyecontrol.inverse.qp_forces` (the rows have rank 2); with torsion
    the rows have rank 3 (module docstring).

    Parameters
    ----------
    u : rotation vectors (..., 3) [rad] in the eye frame; torsion allowed.
    params : plant parameters (pulley positions included); the paper's by default.
    tone, fmin, fmax : tonic level and bounds [N].
    solver : a qpsolvers backend (OSQP by default; one solve per orientation) or
        ``"exact"``, the batched closed-form solver.
    theta_max : largest accepted rotation ``|u|`` [rad].

    Returns
    -------
    PulleyInverseResult
        ``residual_torque_Nm`` is recomputed from the forces through eq. (5).

    Raises
    ------
    Infeasible
        Status ``"not holdable"`` when no forces ``f >= 0`` hold an orientation,
        ``"infeasible"`` when only the bounds ``[fmin, fmax]`` prevent it; the
        message names the first such orientation, the binding bound and the
        residual torque of the least-residual forces, which are the error's ``result``.
    NotConverged
        A backend failed although a solution exists.
    """
    params = check_params(params)
    name = resolve_qp_solver(solver)
    tone, fmin, fmax = check_qp_settings(tone, fmin, fmax)
    u = _check_rotvecs(u, theta_max)
    shape = u.shape[:-1]
    t0 = time.perf_counter()
    A, b = pulley_equilibrium(u, params)
    r, nm = params.radius, params.n_muscles
    rows, c, rank, n = _ranked_rows(A.reshape(-1, 3, nm) / r, b.reshape(-1, 3) / r)
    t1 = time.perf_counter()
    iterations, status = 0, "optimal"
    if name == EXACT:
        f, feasible = _exact(rows, c, rank, n, tone, fmin, fmax)
    else:
        f, feasible, iterations, status = _backend(name, rows, c, rank, n, tone, fmin, fmax)
    solve = time.perf_counter() - t1
    res = _residual(A.reshape(-1, 3, nm), b.reshape(-1, 3), np.nan_to_num(f))
    for k in np.flatnonzero(~feasible | (res > holding_tolerance(params))):
        # on the boundary of the box the exact test can miss by round-off: the least-residual forces decide
        best = least_residual_forces(u.reshape(-1, 3)[k], params, fmin=fmin, fmax=fmax)
        if not bool(best.holdable):
            raise _not_held(u, params, int(k), bool(shape), tone, fmin, fmax)
        f[k] = best.forces
    return _result(f.reshape(shape + (nm,)), u, A, b, params, "qp", name, status, iterations, t1 - t0, solve,
                   tone, fmin, fmax, rank)
