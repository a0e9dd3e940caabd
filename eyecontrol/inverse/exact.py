"""Exact batched least-effort QP by active-set enumeration.

The QP of :func:`eyecontrol.inverse.qp_forces` has four variables, two
equality rows (:func:`equilibrium_matrix`) and box bounds.  Its optimum lies
in the relative interior of one face of the box: each force is free, at
``fmin`` or at ``fmax`` (3^4 = 81 faces, 2^4 = 16 without an upper bound).  On
a face the problem is an equality-constrained least-distance problem with the
closed-form solution ``f_F = t_F + A_F^T (A_F A_F^T)^+ (b' - A_F t_F)``.  The
objective is strictly convex, so the feasible face candidate with the least
objective is the unique optimum: the enumeration is exact, in a few vectorised
numpy operations over the whole batch, with no iterations and no tolerances
beyond round-off.

Most faces cannot occur (at tone 0 only 8 of the 81 do: two adjacent agonists
free, or three muscles), so the default path does not try them all.  It finds
the face by a primal-dual active-set iteration on the dual: from multipliers
``y`` the forces are ``f = clip(t - A^T y, fmin, fmax)``; the face they lie on
gives the next ``y`` by one closed-form 2 x 2 solve (Cramer's rule, broadcast
over the batch).  When the face repeats, ``f`` is that face's exact candidate
and satisfies every KKT condition (stationarity and the multiplier signs by
construction, ``A f = b`` to round-off, which is checked), so it is the unique
optimum: the iteration only chooses which face to solve exactly.  Cases that
do not settle within a few steps, or whose face is rank-deficient (theta = 0),
go to the full enumeration.  Both write ``A`` as the two rows ``A0``, ``A1``
(4, N) to work on contiguous (N,) component arrays.

The tone and the bounds are scalars (the inverse problem's QP, the fast path)
or per-muscle arrays broadcast over the batch (the saccade's least-effort
holding drives, :mod:`eyecontrol.saccade.holding`); both paths run the same
arithmetic.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from ..errors import Infeasible, InvalidInput
from ..geometry import MUSCLES
from ..limits import RANGES, THETA_MAX_DEG, check, fmt
from ..params import PlantParams
from ..validation import float_array, require_paper_muscles, validate_listing_angles
from .equilibrium import NUMPY_ROWS_MIN, equilibrium_rows, matrix_rows
from .result import InverseResult

__all__ = ["qp_forces_exact", "solve_box_qp", "solve_range_qp", "range_rows", "check_qp_settings", "BoxQPSolution",
           "binding_bound_message", "RANK_RTOL"]

_CHUNK = 2048  # cases per vectorised block: keeps the (faces x cases x 2 x 4) arrays near 10 MB
_PDAS_CHUNK = 16384  # cases per active-set block: (4, N) float arrays of 0.5 MB stay in cache
_PDAS_STEPS = 4  # active-set steps before a case goes to the full enumeration (3 suffice at tone 0)
_RANK_TOL = 1e-14  # det / trace^2 below this: the 2 x 2 Gram matrix is treated as rank one
# Smallest singular value of three torque rows relative to the largest below which they count as rank 2:
# round-off (~1e-16) for Listing orientations; torsion of t rad gives ~t, so below 1e-8 rad of torsion the
# third row is dropped and its (tiny) torque demand is left as residual, which the callers check.
RANK_RTOL = 1e-8
_NULL_TOL = 1e-12  # entries of the unit null direction below this are round-off


def check_qp_settings(tone: float, fmin: float, fmax: float) -> tuple[float, float, float]:
    """The tonic level and the bounds [N] inside ``RANGES`` (``fmax`` may be inf), with ``fmin <= fmax``."""
    tone, fmin, fmax = check("tone", tone), check("fmin", fmin), check("fmax", fmax)
    if fmin > fmax:
        raise InvalidInput(f"fmin = {fmt(fmin)} N is larger than fmax = {fmt(fmax)} N; expected fmin <= fmax")
    return tone, fmin, fmax


def _per_muscle(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """A tone or bound [N] broadcast to ``shape + (4,)`` and checked elementwise against ``RANGES[name]``."""
    arr = float_array(name, value, " [N]")
    try:
        arr = np.broadcast_to(arr, shape + (4,))
    except ValueError:
        raise InvalidInput(f"{name} must be a number or broadcast to the batch's (..., 4) = {shape + (4,)}, "
                           f"got shape {arr.shape}") from None
    r = RANGES[name]
    bad = ~((arr >= r.lo) & (arr <= r.hi))  # also NaN
    if np.any(bad):
        raise InvalidInput(f"{name} = {fmt(float(arr[bad].flat[0]))} is outside the supported range "
                           f"{r.describe()} ({r.why})")
    return arr


@lru_cache(maxsize=4)
def _faces(has_upper: bool, generic: bool) -> np.ndarray:
    """Faces of the box: 0 free, 1 at fmin, 2 at fmax; shape (faces, 4).

    ``generic`` keeps only faces with at least two free forces, where the
    optimum of a non-degenerate orientation lies (two equality rows); the
    others (e.g. every force at fmin at theta = 0) are searched only where the
    generic faces give no KKT point.
    """
    faces = np.array(list(itertools.product((0, 1, 2) if has_upper else (0, 1), repeat=4)), dtype=np.int8)
    return faces[np.sum(faces == 0, axis=1) >= 2] if generic else faces


@dataclass
class BoxQPSolution:
    """Batched solution of ``min 1/2 |f - t|^2 s.t. A f = b, lo <= f <= hi``.

    ``feasible`` (...) is False where no face candidate is feasible; ``f`` is NaN there.
    ``y`` (..., 2) and ``z`` (..., 4) are the multipliers, ``f - t + A^T y + z = 0``.
    """

    f: np.ndarray
    y: np.ndarray
    z: np.ndarray
    feasible: np.ndarray


def _solve_chunk(A: np.ndarray, b: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 generic: bool) -> tuple[np.ndarray, ...]:
    """All face candidates of N problems at once; arrays are (N, faces) or (N, 4, faces).

    ``t``, ``lo``, ``hi`` are (N, 4).  Returns forces, multipliers y and z,
    feasibility, and whether the chosen candidate passes the dual (sign) part
    of the KKT conditions.
    """
    upper = np.isfinite(hi)
    faces = _faces(bool(upper.any()), generic)
    F = (faces == 0).T.astype(float)  # (4, P): 1 where the force is free
    # fixed forces at their bound, free ones at the tone; a muscle without an upper bound has no
    # face there (NaN makes that candidate fail every check)
    at_hi = np.where(upper, hi, np.nan)[:, :, None]
    base = np.where((faces == 1).T, lo[:, :, None], np.where((faces == 2).T, at_hi, t[:, :, None]))  # (N, 4, P)
    a0, a1 = A[:, 0, :], A[:, 1, :]  # (N, 4)
    # Gram matrix of the free columns, G = A_F A_F^T, one per case and face
    g00, g01, g11 = (a0 * a0) @ F, (a0 * a1) @ F, (a1 * a1) @ F
    rhs = b[:, :, None] - A @ base  # (N, 2, P): b' - A_F t_F
    r0, r1 = rhs[:, 0], rhs[:, 1]
    tr = g00 + g11
    det = g00 * g11 - g01 * g01
    full = det > _RANK_TOL * tr * tr
    inv_det = 1.0 / np.where(full, det, 1.0)
    # Moore-Penrose inverse of G: full rank, rank one (G / tr^2), or zero
    inv_tr2 = np.where(tr > 0, 1.0 / np.where(tr > 0, tr * tr, 1.0), 0.0)
    lam0 = np.where(full, (g11 * r0 - g01 * r1) * inv_det, (g00 * r0 + g01 * r1) * inv_tr2)
    lam1 = np.where(full, (g00 * r1 - g01 * r0) * inv_det, (g01 * r0 + g11 * r1) * inv_tr2)
    f = base + F[None] * (a0[:, :, None] * lam0[:, None, :] + a1[:, :, None] * lam1[:, None, :])
    res = A @ f - b[:, :, None]  # (N, 2, P)
    eq_res = np.sqrt(res[:, 0] ** 2 + res[:, 1] ** 2)
    scale = 1.0 + np.abs(b).sum(-1)[:, None] + np.abs(f).sum(1)
    size = np.maximum(np.maximum(np.abs(lo), np.where(upper, np.abs(hi), 0.0)), np.abs(t)).max(-1)
    tol_b = (1e-12 * (1.0 + size))[:, None, None]
    with np.errstate(invalid="ignore"):
        ok = (eq_res <= 1e-11 * scale) & np.all(f >= lo[:, :, None] - tol_b, 1) & np.all(f <= hi[:, :, None] + tol_b, 1)
    obj = np.where(ok, np.sum((f - t[:, :, None]) ** 2, 1), np.inf)
    best = np.argmin(obj, axis=1)  # (N,)
    n = np.arange(A.shape[0])
    fb = np.clip(f[n, :, best], lo, hi)
    y = -np.stack([lam0[n, best], lam1[n, best]], -1)
    z = -(fb - t + np.einsum("nij,ni->nj", A, y)) * (1.0 - F.T[best])
    feasible = np.isfinite(obj[n, best])
    # KKT signs: z <= 0 at fmin, z >= 0 at fmax (free entries are zero by construction)
    tol_z = 1e-10 * (1.0 + np.abs(t).max(-1) + np.abs(fb).sum(-1))[:, None]
    state = faces[best]
    with np.errstate(invalid="ignore"):
        dual_ok = np.all(((state != 1) | (z <= tol_z)) & ((state != 2) | (z >= -tol_z)), axis=-1)
    fb[~feasible] = np.nan
    return fb, y, z, feasible, feasible & dual_ok


def _rowsum(X: np.ndarray) -> np.ndarray:
    """Sum of the 4 rows of a (4, N) array: cheaper than ``X.sum(0)``'s reduction."""
    return (X[0] + X[1]) + (X[2] + X[3])


def _active_set(A0: np.ndarray, A1: np.ndarray, b0: np.ndarray, b1: np.ndarray | None, t: float | np.ndarray,
                lo: float | np.ndarray, hi: float | np.ndarray) -> tuple[np.ndarray, ...]:
    """Primal-dual active-set solve of N problems given by rows (4, N) and right-hand sides (N,).

    ``t``, ``lo``, ``hi`` are floats (the fast path) or per-muscle (4, N) arrays.

    Returns f (4, N), y (2, N), z (4, N), the squared residual ``|A f - b|^2``
    (N,) and ``ok`` (N,).  Where ``ok`` is False the case did not settle on a
    full-rank face and its numbers are meaningless (the caller enumerates
    it); where True, y solves the face that f lies on, so f is that face's
    exact candidate.  Settled cases stay settled (the same face gives the same
    y), so every case runs every step: cheaper than compacting the arrays.
    """
    scalar = isinstance(t, float)
    upper = math.isfinite(hi) if isinstance(hi, float) else bool(np.isfinite(hi).any())
    P, Q, S = A0 * A0, A0 * A1, A1 * A1
    # A t, the free forces' tone
    tA0, tA1 = (t * _rowsum(A0), t * _rowsum(A1)) if scalar else (_rowsum(t * A0), _rowsum(t * A1))
    rb1 = 0.0 if b1 is None else b1
    g00, g01, g11 = _rowsum(P), _rowsum(Q), _rowsum(S)  # start: every force free
    r0, r1 = tA0 - b0, tA1 - rb1
    state = np.ones(A0.shape, dtype=np.int8)  # 0 at fmin, 1 free, 2 at fmax
    for step in range(_PDAS_STEPS):
        det = g00 * g11 - g01 * g01
        good = det > _RANK_TOL * (g00 + g11) ** 2
        inv = 1.0 / np.where(good, det, 1.0)
        y0, y1 = (g11 * r0 - g01 * r1) * inv, (g00 * r1 - g01 * r0) * inv
        u = t - A0 * y0 - A1 * y1
        free = u > lo
        f = np.maximum(u, lo)
        new = free.view(np.int8)
        if upper:
            at_hi = u >= hi
            free &= ~at_hi
            new = new + at_hi
            f = np.minimum(f, hi)
        # the same face twice: y solved exactly this face, so f is its candidate
        settled = good & (new == state).all(0)
        if step == _PDAS_STEPS - 1 or settled.all():
            break
        state = new
        fixed = np.where(free, 0.0, f - t)  # fixed forces minus the tone
        g00, g01, g11 = _rowsum(P * free), _rowsum(Q * free), _rowsum(S * free)
        r0 = tA0 + _rowsum(A0 * fixed) - b0
        r1 = tA1 + _rowsum(A1 * fixed) - rb1
    # stationarity f - t + A^T y + z = 0 gives z = u - f: zero on free forces, signed on fixed ones
    res0, res1 = _rowsum(A0 * f) - b0, _rowsum(A1 * f) - rb1
    res2 = res0 * res0 + res1 * res1
    # A f = b to round-off: true by construction on a settled full-rank face, checked all the same
    scale = 1.0 + np.abs(b0) + (0.0 if b1 is None else np.abs(b1)) + _rowsum(np.abs(f))
    ok = settled & (res2 <= (1e-12 * scale) ** 2)
    return f, np.stack([y0, y1]), u - f, res2, ok


def solve_box_qp(A: ArrayLike, b: ArrayLike, tone: ArrayLike = 0.0, fmin: ArrayLike = 0.0,
                 fmax: ArrayLike = math.inf) -> BoxQPSolution:
    """Exact solution of ``min 1/2 sum (f_i - tone_i)^2 s.t. A f = b, fmin_i <= f_i <= fmax_i``.

    Parameters
    ----------
    A : (..., 2, 4) equality rows; b : (..., 2).  Best conditioned when the rows are O(1).
    tone, fmin, fmax : the tonic level and the bounds [N]: scalars (the fast path), or
        per-muscle arrays that broadcast to ``(..., 4)`` (``fmax`` may be inf), each inside
        ``RANGES`` and with ``fmin <= fmax``.

    Returns
    -------
    BoxQPSolution
        ``feasible`` is False (and ``f`` NaN) where no forces within the bounds satisfy ``A f = b``.
    """
    A = float_array("A", A)
    b = float_array("b", b)
    if A.ndim < 2 or A.shape[-2:] != (2, 4) or b.ndim < 1 or b.shape[-1] != 2:
        raise InvalidInput(f"A must have shape (..., 2, 4) and b (..., 2), got {A.shape} and {b.shape}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
        raise InvalidInput("A and b must be finite")
    try:
        shape = np.broadcast_shapes(A.shape[:-2], b.shape[:-1])
    except ValueError:
        raise InvalidInput(f"A (..., 2, 4) and b (..., 2) must broadcast together, got {A.shape} and "
                           f"{b.shape}") from None
    A2 = np.broadcast_to(A, shape + (2, 4)).reshape(-1, 2, 4)
    b2 = np.broadcast_to(b, shape + (2,)).reshape(-1, 2)
    if all(np.ndim(x) == 0 for x in (tone, fmin, fmax)):
        settings = check_qp_settings(tone, fmin, fmax)
    else:
        t, lo, hi = (_per_muscle(n, x, shape).reshape(-1, 4) for n, x in
                     (("tone", tone), ("fmin", fmin), ("fmax", fmax)))
        bad = lo > hi
        if np.any(bad):
            raise InvalidInput(f"fmin = {fmt(float(lo[bad][0]))} N is larger than fmax = {fmt(float(hi[bad][0]))} "
                               "N; expected fmin <= fmax for every muscle")
        settings = tuple(np.ascontiguousarray(x.T) for x in (t, lo, hi))
    sol, _ = _solve_rows(np.ascontiguousarray(A2[:, 0].T), np.ascontiguousarray(A2[:, 1].T), b2[:, 0],
                         b2[:, 1], *settings)
    return BoxQPSolution(sol.f.reshape(shape + (4,)), sol.y.reshape(shape + (2,)),
                         sol.z.reshape(shape + (4,)), sol.feasible.reshape(shape))


def _enumerate(A: np.ndarray, b: np.ndarray, t: np.ndarray, lo: np.ndarray,
               hi: np.ndarray) -> tuple[np.ndarray, ...]:
    """Face enumeration of (N, 2, 4) problems with (N, 4) tones and bounds, in blocks: f, y, z, feasible."""
    n = A.shape[0]
    f, y, z = np.empty((n, 4)), np.empty((n, 2)), np.empty((n, 4))
    feasible = np.empty(n, dtype=bool)
    for start in range(0, n, _CHUNK):
        sl = slice(start, start + _CHUNK)
        fc, yc, zc, okc, kkt = _solve_chunk(A[sl], b[sl], t[sl], lo[sl], hi[sl], generic=True)
        redo = ~kkt
        if np.any(redo):  # degenerate cases: every face; the least feasible objective is the optimum
            fc[redo], yc[redo], zc[redo], okc[redo], _ = _solve_chunk(
                A[sl][redo], b[sl][redo], t[sl][redo], lo[sl][redo], hi[sl][redo], generic=False)
        f[sl], y[sl], z[sl], feasible[sl] = fc, yc, zc, okc
    return f, y, z, feasible


def _columns(x: float | np.ndarray, index: slice | np.ndarray) -> float | np.ndarray:
    """The columns ``index`` of a per-muscle (4, N) array; a scalar stays a scalar."""
    return x if isinstance(x, float) else x[:, index]


def _solve_rows(A0: np.ndarray, A1: np.ndarray, b0: np.ndarray, b1: np.ndarray | None, tone: float | np.ndarray,
                fmin: float | np.ndarray, fmax: float | np.ndarray) -> tuple[BoxQPSolution, np.ndarray]:
    """:func:`solve_box_qp` on rows (4, N) and right-hand sides (N,) (``b1 = None``: zero).

    ``tone``, ``fmin``, ``fmax`` are floats or per-muscle (4, N) arrays.  Returns the
    solution ((N, ...) arrays) and ``|A f - b|`` (N,), computed from the returned forces.
    """
    n = A0.shape[1]
    f, y, z = np.empty((n, 4)), np.empty((n, 2)), np.empty((n, 4))
    res2 = np.empty(n)
    ok = np.empty(n, dtype=bool)
    for start in range(0, n, _PDAS_CHUNK):
        sl = slice(start, start + _PDAS_CHUNK)
        fc, yc, zc, res2[sl], ok[sl] = _active_set(A0[:, sl], A1[:, sl], b0[sl], None if b1 is None else b1[sl],
                                                   _columns(tone, sl), _columns(fmin, sl), _columns(fmax, sl))
        f[sl], y[sl], z[sl] = fc.T, yc.T, zc.T
    feasible = np.ones(n, dtype=bool)
    rest = np.flatnonzero(~ok)
    if rest.size:
        A = np.stack([A0[:, rest].T, A1[:, rest].T], 1)
        b = np.stack([b0[rest], np.zeros(rest.size) if b1 is None else b1[rest]], -1)
        t, lo, hi = (np.ascontiguousarray(np.broadcast_to(_columns(x, rest), (4, rest.size)).T)
                     for x in (tone, fmin, fmax))
        f[rest], y[rest], z[rest], feasible[rest] = _enumerate(A, b, t, lo, hi)
        r = np.einsum("nij,nj->ni", A, f[rest]) - b
        res2[rest] = np.sum(r * r, -1)
    return BoxQPSolution(f, y, z, feasible), np.sqrt(res2)


def range_rows(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Three rows (N, 3, 4), (N, 3) rotated onto the range of ``A``: ``S V^T`` and ``U^T b``, the rank, the null direction.

    ``A = U S V^T`` (full SVD): ``U^T (A f - b) = S V^T f - U^T b``, so the rotated
    rows hold the same equations with orthogonal rows of decreasing norm.  The
    rank is 3 or 2 (:data:`RANK_RTOL`); the null direction ``V[:, 3]`` spans the
    null space of a rank-3 ``A``.
    """
    U, s, Vt = np.linalg.svd(A, full_matrices=True)
    rank = np.where(s[:, 2] > RANK_RTOL * s[:, 0], 3, 2)
    return s[:, :, None] * Vt[:, :3], np.einsum("nji,nj->ni", U, b), rank, Vt[:, 3]


def _line_qp(rows: np.ndarray, c: np.ndarray, n: np.ndarray, tone: float, lo: float | np.ndarray,
             hi: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least effort on the line ``A f = b`` (rank 3) inside the box: forces (N, 4), feasible (N,)."""
    s = np.linalg.norm(rows, axis=-1)  # the singular values
    f0 = np.einsum("nk,nki->ni", c / s, rows / s[..., None])  # V S^-1 U^T b, orthogonal to n
    # n is a unit vector: an entry at round-off means the line leaves that force alone (a muscle with
    # no moment arm); dividing by it would send the step to ~1e15
    n = np.where(np.abs(n) > _NULL_TOL, n, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo, t_hi = (lo - f0) / n, (hi - f0) / n
    lower = np.where(n > 0, t_lo, np.where(n < 0, t_hi, -np.inf)).max(-1)
    upper = np.where(n > 0, t_hi, np.where(n < 0, t_lo, np.inf)).min(-1)
    tol = 1e-12 * (1.0 + np.abs(f0))
    inside = np.all((n != 0) | ((f0 >= lo - tol) & (f0 <= hi + tol)), -1)  # a force the line does not move
    feasible = inside & (lower <= upper)
    step = np.clip(tone * n.sum(-1), lower, upper)  # argmin of |f0 + s n - tone|^2 is s = tone * sum(n)
    return np.clip(f0 + step[:, None] * n, lo, hi), feasible


def solve_range_qp(rows: np.ndarray, c: np.ndarray, rank: np.ndarray, null: np.ndarray, tone: float,
                   lo: float | np.ndarray, hi: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``min 1/2 |f - tone|^2 s.t. A f = b, lo <= f <= hi`` on the rotated rows of :func:`range_rows`.

    Rank 2 is the two-row solver of :func:`solve_box_qp`; rank 3 leaves the line
    ``f0 + s null``, whose least-effort point in the box is closed-form.  ``lo``
    and ``hi`` [N] are scalars or per-case (N, 4) arrays (``hi`` may be inf).
    Returns forces (N, 4), NaN where infeasible, and feasible (N,).  A rank-2
    case meets only its first two rotated rows: the caller checks the residual.
    """
    m = rows.shape[0]
    f = np.full((m, 4), np.nan)
    feasible = np.zeros(m, dtype=bool)
    per_case = np.ndim(lo) > 0 or np.ndim(hi) > 0
    lo_n, hi_n = (np.broadcast_to(np.asarray(x, dtype=float), (m, 4)) for x in (lo, hi))
    for k, idx in ((2, np.flatnonzero(rank == 2)), (3, np.flatnonzero(rank == 3))):
        if not idx.size:
            continue
        bl, bh = (lo_n[idx], hi_n[idx]) if per_case else (float(lo), float(hi))
        if k == 2:
            cols = (lambda x: np.ascontiguousarray(x.T)) if per_case else (lambda x: x)
            sol, _ = _solve_rows(np.ascontiguousarray(rows[idx, 0].T), np.ascontiguousarray(rows[idx, 1].T),
                                 c[idx, 0], c[idx, 1], float(tone), cols(bl), cols(bh))
            f[idx], feasible[idx] = sol.f, sol.feasible
        else:
            f[idx], feasible[idx] = _line_qp(rows[idx], c[idx], null[idx], float(tone), bl, bh)
    f[~feasible] = np.nan
    return f, feasible


def _describe(alpha: float, theta: float) -> str:
    return f"alpha = {math.degrees(alpha):g} deg, theta = {math.degrees(theta):g} deg"


def binding_bound_message(A: np.ndarray, b: np.ndarray, alpha: float, theta: float,
                          tone: float, fmin: float, fmax: float) -> str:
    """Say which bound makes the QP of one orientation infeasible (scaled rows ``A``, ``b``).

    ``fmin`` alone never does: the homogeneous solution of eq. (32) is positive in
    every muscle, so adding enough of it lifts all forces above any floor.  So
    either ``fmax`` is too low even with ``fmin = 0``, or the two together leave
    too narrow a band.
    """
    where = _describe(alpha, theta)
    head = f"no forces within [fmin, fmax] = [{fmin:g}, {fmax:g}] N hold {where}: "
    if not solve_box_qp(A, b, tone, 0.0, fmax).feasible:
        f = solve_box_qp(A, b, tone, 0.0, math.inf).f
        i = int(np.argmax(f))
        return (head + f"the upper bound fmax = {fmax:g} N is binding (without it the least-effort forces "
                f"reach {f[i]:.4g} N in the {MUSCLES[i]} rectus); raise fmax or lower theta")
    return (head + f"fmin = {fmin:g} N and fmax = {fmax:g} N are binding together (either alone could hold "
            "this orientation); widen the band")


def qp_forces_exact(
    alpha: ArrayLike,
    theta: ArrayLike,
    params: PlantParams | None = None,
    *,
    tone: float = 0.0,
    fmin: float = 0.0,
    fmax: float = math.inf,
    theta_max: float = math.radians(THETA_MAX_DEG),
) -> InverseResult:
    """Least-effort forces about a tone, exactly, for a whole batch of orientations.

    Solves ``min 1/2 sum_i (f_i - tone)^2`` subject to the two equilibrium rows of
    eq. (24) (:func:`equilibrium_matrix`) and ``fmin <= f_i <= fmax`` by
    enumerating the faces of the box (module docstring).  It agrees with
    :func:`qp_forces` (qpsolvers) to 1e-8 N and is vectorised over any batch.

    Parameters
    ----------
    alpha, theta : Listing orientation(s) [rad] (eq. 41).
    params : plant parameters; the paper's by default.
    tone : tonic level [N]; 0 is pure least effort (antagonists fall silent).
    fmin, fmax : force bounds [N].
    theta_max : largest accepted ``theta`` [rad].

    Returns
    -------
    InverseResult
        Converged only if every equilibrium residual, computed from the returned forces
        by the equilibrium rows, is at most ``RESIDUAL_TOL_NM``.  An empty batch gives an
        empty result.

    Raises
    ------
    InvalidInput
        Bad angles, parameters or settings (``RANGES``).
    Infeasible
        When some orientation cannot be held within the bounds; the message names
        the first such orientation and the binding bound.
    NotConverged
        Some answer does not hold its orientation (never seen; checked all the same).
    """
    params = require_paper_muscles(params, "the exact two-row Listing QP (eq. 40)")
    tone, fmin, fmax = check_qp_settings(tone, fmin, fmax)
    a, t = validate_listing_angles(alpha, theta, theta_max=theta_max)
    shape = a.shape
    t0 = time.perf_counter()
    # rows divided by r: O(1) entries in N, so that the absolute tolerances mean the same for every plant
    if a.size >= NUMPY_ROWS_MIN:
        A0, A1, b0 = equilibrium_rows(a.ravel(), t.ravel(), params)
    else:
        A, b = matrix_rows(a.ravel(), t.ravel(), params, "casadi")
        A0, A1, b0 = np.ascontiguousarray(A[:, 0].T) / params.radius, np.ascontiguousarray(A[:, 1].T) / params.radius, \
            b[:, 0] / params.radius
    t1 = time.perf_counter()
    flat, res = _solve_rows(A0, A1, b0, None, tone, fmin, fmax)
    t2 = time.perf_counter()
    sol = BoxQPSolution(flat.f.reshape(shape + (4,)), flat.y.reshape(shape + (2,)), flat.z.reshape(shape + (4,)),
                        flat.feasible.reshape(shape))
    y = sol.y / params.radius
    # the rows' residual is the torque residual of eq. (24): m_i and v lie in the half-angle plane, and
    # (v, e2) is an orthonormal basis of it
    residual = (params.radius * res).reshape(shape)
    if not np.all(sol.feasible):
        k = tuple(int(i) for i in np.unravel_index(int(np.argmin(sol.feasible.ravel())), sol.feasible.shape))
        j = int(np.ravel_multi_index(k, shape)) if shape else 0
        Ak = np.stack([A0[:, j], A1[:, j]])
        message = binding_bound_message(Ak, np.array([b0[j], 0.0]), float(a[k]), float(t[k]),
                                        tone, fmin, fmax)
        count = int(np.sum(~sol.feasible))
        if sol.feasible.ndim:
            where = k[0] if len(k) == 1 else k
            message = f"{count} of {sol.feasible.size} orientations infeasible; first at index {where}: {message}"
        raise Infeasible(message, status="infeasible")
    return InverseResult.from_forces(sol.f, a, t, params, method="qp", solver="exact", status="optimal",
                                     tone=tone, fmin=fmin, fmax=fmax, lagrange_eq=y,
                                     lagrange_box=sol.z, build_time_s=t1 - t0, solve_time_s=t2 - t1,
                                     residual_torque_Nm=residual)
