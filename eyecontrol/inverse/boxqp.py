"""Exact batched least-effort box QP with up to 16 variables and up to 3 equality rows.

Solves, for every case of a batch,

    minimise 1/2 sum_i (f_i - t_i)^2   s.t.   A f = b,   lo_i <= f_i <= hi_i

with ``A`` (B, m, N), ``m <= 3``, ``N <= 16`` (typically N = 6 muscles and
m = 3 torque rows).  The objective is strictly convex, so the KKT point is
the unique optimum.

Method (the N-variable, m-row form of :mod:`eyecontrol.inverse.exact`).
For multipliers ``y`` (m,) the forces are ``f(y) = clip(t - A^T y, lo, hi)``:
that is stationarity, complementarity and the multiplier signs at once, so
``f(y)`` is the optimum exactly when also ``A f(y) = b``.  The face of ``f(y)``
(free set F: ``lo < t - A^T y < hi``, the others fixed at a bound) gives the
next ``y`` by one closed-form m x m solve,

    (A_F A_F^T) y = A_F t_F + A_X f_X - b ,

which in Newton form is ``y <- y + (A_F A_F^T)^-1 (A f(y) - b)``: a
primal-dual active-set (semismooth Newton) step on the dual, solved by
Cramer's rule over the whole batch.  When the face repeats, ``y`` solves it
exactly and ``A f(y) = b`` holds to round-off.  The iteration only chooses
which face to solve exactly; a case counts as solved when the independent KKT
check (:func:`_kkt_check`) passes.  Typical problems settle in 3-5 steps.

Cases that do not settle within ``_MAX_STEPS`` steps, whose face Gram matrix is
rank-deficient, or that fail the check go to a fallback that is still exact:
the rows are first rank-reduced by an SVD (singular values below
``rank_rtol`` times the largest are dropped, as :func:`range_rows` does, and
the rest are rotated to orthonormal rows), then every face of the box is
enumerated (each variable at ``lo``, free or at ``hi``: 3^N faces, 2^N without
finite upper bounds).  Each face's candidate is the exact projection of ``t``
onto that face's affine set; the optimum lies in the relative interior of
one face and equals its candidate, so the feasible candidate of least
objective is the unique optimum, and no candidate feasible means no feasible
point.  Faces with at least as many free variables as rows go first; the
rest only where the best of those fails the KKT check.  Problems with too
many faces to enumerate (``3^N > _ENUM_MAX_FACES``) are warm-started from a
penalised bounded least-squares solve (``scipy.optimize.lsq_linear``,
``bvls``) and finished by the same active-set steps; their infeasibility is
decided by a phase-1 ``bvls`` solve.

The arrays of the fast path are component-major, (N, cases) per row, in blocks
of ``_CHUNK`` cases so that they stay in cache.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput, NotConverged
from ..limits import fmt
from ..validation import float_array

__all__ = ["BoxQPResult", "solve_box_qp_n", "MAX_ROWS", "MAX_VARIABLES", "EQ_RTOL", "KKT_RTOL"]

MAX_ROWS = 3  # Cramer's rule is written out for 1, 2 and 3 rows
MAX_VARIABLES = 16  # 2^16 faces are still enumerable for the fallback without upper bounds

_CHUNK = 16384  # cases per fast-path block: (N, cases) float arrays of 0.8 MB (N = 6) stay in cache
_MAX_STEPS = 8  # active-set steps before a case goes to the fallback (3-5 suffice for typical problems)
# A singular face's Gram matrix gets this fraction of the all-free one's diagonal added (1e-4..1e-1
# settle alike; 1e-2 leaves the fewest cases to the fallback, ~0.1 % of random N = 6, m = 3 problems).
_REG = 1e-2
_COMPACT_AT = 3  # after this many steps, the unsettled minority continues on compacted arrays
_WARM_STEPS = 30  # active-set steps after the warm start of a problem too large to enumerate
# Hadamard ratio det(G) / prod(diag G) of a face's Gram matrix below which the fast path does not step
# (G is then close to singular: cond(G) ~ 1e12); such cases go to the fallback.
_GRAM_RTOL = 1e-12
# Equality rows: |(A f - b)_k| <= EQ_RTOL * (|b_k| + |A_k|_1 * fscale), where fscale is the largest
# force, tone or finite bound of the case: round-off of N products of O(fscale) terms is ~1e-15.
EQ_RTOL = 1e-12
# The same test inside the enumeration, looser by the conditioning a free set can have (round-off of
# an m x m solve with cond ~ 1e2..1e3): a face's candidate is not lost to round-off.
_ENUM_EQ_RTOL = 1e-10
# KKT: max_i |f_i - clip(t_i - (A^T y)_i, lo_i, hi_i)| <= KKT_RTOL * fscale (see _kkt_check).
KKT_RTOL = 1e-10
_BOUND_RTOL = 1e-12  # a force may lie this far (times fscale) outside its bounds before it is clipped
_ENUM_MAX_FACES = 3 ** 10  # faces per case the fallback enumerates (3^10, or 2^16 without upper bounds)
_ENUM_PAIRS = 1 << 15  # (case, face) pairs per enumeration block: (pairs x m x N) arrays of a few MB
_PENALTY = 1e8  # weight of the equality rows (orthonormal) in the warm start of a large problem
_PHASE1_RTOL = 1e-9  # phase-1 bvls: |A f - b| above this (relative) means infeasible
_PHASE1_FACES = 3 ** 7  # problems with more faces than this get the phase-1 solve before enumeration


@dataclass(frozen=True)
class BoxQPResult:
    """Solution of a batch of least-effort box QPs (:func:`solve_box_qp_n`).

    Attributes
    ----------
    f : (B, N) ndarray
        The optimal forces; NaN rows where the case is infeasible.
    feasible : (B,) ndarray of bool
        False where no ``f`` within the bounds satisfies ``A f = b``.
    residual : (B,) ndarray
        ``|A f - b|`` (Euclidean norm, original rows), computed from the returned forces; inf where
        infeasible.
    kkt : (B,) ndarray
        The largest KKT violation ``max_i |f_i - clip(t_i - (A^T y)_i, lo_i, hi_i)|`` divided by the
        case's force scale (largest force, tone or finite bound): zero exactly when stationarity,
        complementarity and the multiplier signs hold.  inf where infeasible.
    iterations : int
        Active-set steps of the fast path (the largest over the batch); the fallback's enumeration
        is not iterative and does not count.
    """

    f: np.ndarray
    feasible: np.ndarray
    residual: np.ndarray
    kkt: np.ndarray
    iterations: int


# ----------------------------------------------------------------------------------------------- checks

def _bound_array(name: str, value: ArrayLike, shape: tuple[int, int]) -> np.ndarray:
    """``value`` as a float scalar array or broadcast to ``shape``; NaN refused."""
    arr = float_array(name, value)
    try:
        fits = np.broadcast_shapes(arr.shape, shape) == shape
    except ValueError:
        fits = False
    if not fits:
        raise InvalidInput(f"{name} must be a number or an array that broadcasts to (B, N) = {shape}, "
                           f"got shape {arr.shape}")
    if np.any(np.isnan(arr)):
        raise InvalidInput(f"{name} must not contain NaN")
    return arr


def _check_inputs(A: ArrayLike, b: ArrayLike, tone: ArrayLike, lo: ArrayLike, hi: ArrayLike,
                  rank_rtol: float) -> tuple[np.ndarray, ...]:
    A = float_array("A", A)
    b = float_array("b", b)
    if A.ndim != 3:
        raise InvalidInput(f"A must have shape (B, m, N) with 1 <= m <= {MAX_ROWS} and 1 <= N <= "
                           f"{MAX_VARIABLES}, got shape {A.shape}")
    B, m, N = A.shape
    if not (1 <= m <= MAX_ROWS and 1 <= N <= MAX_VARIABLES):
        raise InvalidInput(f"A must have shape (B, m, N) with 1 <= m <= {MAX_ROWS} and 1 <= N <= "
                           f"{MAX_VARIABLES}, got shape {A.shape}")
    if b.shape != (B, m):
        raise InvalidInput(f"b must have shape (B, m) = {(B, m)} to match A {A.shape}, got shape {b.shape}")
    if not np.all(np.isfinite(A)):
        raise InvalidInput("A must be finite (no NaN or inf)")
    if not np.all(np.isfinite(b)):
        raise InvalidInput("b must be finite (no NaN or inf)")
    t = _bound_array("tone", tone, (B, N))
    lo = _bound_array("lo", lo, (B, N))
    hi = _bound_array("hi", hi, (B, N))
    if not np.all(np.isfinite(t)):
        raise InvalidInput("tone must be finite")
    if np.any(lo == np.inf):
        raise InvalidInput("lo must be below +inf")
    if np.any(hi == -np.inf):
        raise InvalidInput("hi must be above -inf")
    bad = lo > hi
    if np.any(bad):
        lo_b, hi_b = np.broadcast_arrays(lo, hi)
        k = tuple(int(i) for i in np.argwhere(np.broadcast_to(bad, lo_b.shape))[0])
        raise InvalidInput(f"lo = {fmt(float(lo_b[k]))} is larger than hi = {fmt(float(hi_b[k]))}"
                           f"{' at index ' + str(k) if k else ''}; expected lo <= hi")
    if isinstance(rank_rtol, bool) or not isinstance(rank_rtol, (int, float, np.floating, np.integer)) or \
            not (0.0 <= float(rank_rtol) < 1.0):
        raise InvalidInput(f"rank_rtol must be a number in [0, 1), got {rank_rtol!r}")
    return A, b, t, lo, hi


# -------------------------------------------------------------------------------------------- fast path

def _cramer(g: dict[tuple[int, int], np.ndarray], r: list[np.ndarray]) -> tuple[list[np.ndarray], np.ndarray]:
    """Solve ``G x = r`` for symmetric 1x1, 2x2 or 3x3 ``G`` (entries ``g[k, l]``, k <= l) over the batch.

    Returns the solution (zero where ``G`` is close to singular) and the mask of well-conditioned cases.
    """
    m = len(r)
    if m == 1:
        g00 = g[0, 0]
        good = g00 > 0.0
        inv = good / np.where(good, g00, 1.0)
        return [r[0] * inv], good
    if m == 2:
        g00, g01, g11 = g[0, 0], g[0, 1], g[1, 1]
        det = g00 * g11 - g01 * g01
        good = det > _GRAM_RTOL * (g00 * g11)
        inv = good / np.where(good, det, 1.0)
        return [(g11 * r[0] - g01 * r[1]) * inv, (g00 * r[1] - g01 * r[0]) * inv], good
    g00, g01, g02, g11, g12, g22 = g[0, 0], g[0, 1], g[0, 2], g[1, 1], g[1, 2], g[2, 2]
    c00 = g11 * g22 - g12 * g12
    c01 = g02 * g12 - g01 * g22
    c02 = g01 * g12 - g02 * g11
    c11 = g00 * g22 - g02 * g02
    c12 = g01 * g02 - g00 * g12
    c22 = g00 * g11 - g01 * g01
    det = g00 * c00 + g01 * c01 + g02 * c02
    good = det > _GRAM_RTOL * (g00 * g11 * g22)
    inv = good / np.where(good, det, 1.0)
    r0, r1, r2 = r
    return [(c00 * r0 + c01 * r1 + c02 * r2) * inv,
            (c01 * r0 + c11 * r1 + c12 * r2) * inv,
            (c02 * r0 + c12 * r1 + c22 * r2) * inv], good


def _force_scale(f: np.ndarray, t: float | np.ndarray, lo: float | np.ndarray,
                 hi: float | np.ndarray) -> np.ndarray:
    """Largest |force|, |tone| or finite |bound| of each case (columns of (N, C) arrays); 1 where all are 0."""
    s = np.abs(f).max(0)
    for x in (t, lo, hi):
        ax = np.abs(x)
        ax = np.where(np.isinf(ax), 0.0, ax) if np.ndim(x) else (0.0 if math.isinf(ax) else ax)
        s = np.maximum(s, ax.max(0) if np.ndim(ax) else ax)
    return np.where(s > 0.0, s, 1.0)


def _dot(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Column sums of ``X * Y`` for (N, C) arrays, without the temporary (einsum is ~2x faster)."""
    return np.einsum("ij,ij->j", X, Y)


def _subset(x: float | np.ndarray, idx: np.ndarray) -> float | np.ndarray:
    """The cases ``idx`` (columns) of an (N, C) array; a scalar stays a scalar."""
    return x if np.ndim(x) == 0 else x[:, idx]


def _pdas(rows: list[np.ndarray], c: list[np.ndarray], t: float | np.ndarray, lo: float | np.ndarray,
          hi: float | np.ndarray, steps: int, y0: list[np.ndarray] | None = None
          ) -> tuple[np.ndarray, list[np.ndarray], np.ndarray, int]:
    """Primal-dual active-set steps on C problems with rows (N, C) each and right-hand sides (C,).

    ``t``, ``lo``, ``hi`` are floats or (N, C) arrays.  Starts from ``y0`` or from the all-free face
    (the unconstrained optimum).  Returns f = clip(t - A^T y) (N, C), y, whether ``A f = b`` to
    :data:`EQ_RTOL` (C,), and the steps used (at most ``steps``).  A converged case no longer moves;
    once most cases have converged the rest continue on compacted arrays.
    """
    m = len(rows)
    C = rows[0].shape[1]
    pairs = [(k, l) for k in range(m) for l in range(k, m)]
    P = {kl: rows[kl[0]] * rows[kl[1]] for kl in pairs}
    absrow = [np.einsum("ij->j", np.abs(a)) for a in rows]
    upper = bool(np.any(np.isfinite(hi)))
    lower = bool(np.any(np.isfinite(lo)))
    nonneg = lower and bool(np.all(np.asarray(lo) >= 0.0))  # then |f| = f
    gfull = [np.einsum("ij->j", P[k, k]) for k in range(m)]
    n_steps = 0
    if y0 is None:
        g = {kl: np.einsum("ij->j", P[kl]) for kl in pairs}
        tA = [t * np.einsum("ij->j", a) if np.ndim(t) == 0 else _dot(a, t) for a in rows]
        y, _ = _cramer(g, [tA[k] - c[k] for k in range(m)])
        n_steps = 1
    else:
        y = list(y0)
    while True:
        v = rows[0] * y[0]
        for k in range(1, m):
            v += rows[k] * y[k]
        u = np.subtract(t, v, out=v)  # the unconstrained forces of these multipliers
        f = np.maximum(u, lo) if lower else u.copy()
        if upper:
            np.minimum(f, hi, out=f)
        fscale = f.max(0) if nonneg else np.abs(f).max(0)
        res = [_dot(rows[k], f) - c[k] for k in range(m)]
        conv = np.abs(res[0]) <= EQ_RTOL * (np.abs(c[0]) + absrow[0] * fscale)
        for k in range(1, m):
            conv &= np.abs(res[k]) <= EQ_RTOL * (np.abs(c[k]) + absrow[k] * fscale)
        if n_steps >= steps or conv.all():
            return f, y, conv, n_steps
        if n_steps >= _COMPACT_AT and C >= 64 and np.count_nonzero(conv) * 2 > C:
            idx = np.flatnonzero(~conv)
            fs, ys, cs, ns = _pdas([a[:, idx] for a in rows], [ck[idx] for ck in c], _subset(t, idx),
                                   _subset(lo, idx), _subset(hi, idx), steps - n_steps, [yk[idx] for yk in y])
            f[:, idx] = fs
            for k in range(m):
                y[k][idx] = ys[k]
            conv[idx] = cs
            return f, y, conv, n_steps + ns
        # the face of f: free where lo < u < hi; its Gram matrix and the Newton step on the dual
        free = u > lo if lower else np.ones(u.shape, dtype=bool)
        if upper:
            free &= u < hi
        mask = free.astype(float)
        g = {kl: _dot(P[kl], mask) for kl in pairs}
        dy, good = _cramer(g, res)
        if not good.all():
            # a singular face (e.g. fewer free forces than rows) would stall: a regularised step
            # towards the all-free face instead; the step is exact again once the face is regular
            bad = np.flatnonzero(~good)
            gb = {kl: g[kl][bad] for kl in pairs}
            for k in range(m):
                gb[k, k] = gb[k, k] + _REG * gfull[k][bad]
            dr, good_r = _cramer(gb, [rk[bad] for rk in res])
            for k in range(m):
                dy[k][bad] = dr[k]
            good[bad] = good_r
        move = good & ~conv
        y = [y[k] + dy[k] * move for k in range(m)]
        n_steps += 1


def _kkt_check(rows: list[np.ndarray], c: list[np.ndarray], t: float | np.ndarray, lo: float | np.ndarray,
               hi: float | np.ndarray, f: np.ndarray, y: list[np.ndarray], eq_rtol: float = EQ_RTOL
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Independent KKT check of forces ``f`` (N, C) with multipliers ``y`` on rows (N, C) each.

    Recomputes from the data: bounds (to ``_BOUND_RTOL``), every equality row (to ``eq_rtol``),
    (relative to ``|b_k| + |A_k|_1 fscale``, the size of the terms), and the natural residual
    ``max_i |f_i - clip(t_i - (A^T y)_i, lo_i, hi_i)|``, which is zero
    exactly when stationarity ``f - t + A^T y + z = 0`` holds with ``z_i = 0`` on free forces,
    ``z_i <= 0`` at ``lo`` and ``z_i >= 0`` at ``hi`` (the reduced gradient ``(f_i - t_i) + (A^T y)_i``
    is >= 0 at ``lo`` and <= 0 at ``hi``).  Returns ``ok`` (C,), ``|A f - c|`` (C,) and the scaled
    KKT violation (C,).
    """
    fscale = _force_scale(f, t, lo, hi)
    tol_b = _BOUND_RTOL * fscale
    with np.errstate(invalid="ignore"):
        ok = np.all((f >= lo - tol_b) & (f <= hi + tol_b), 0)
        res2 = np.zeros(f.shape[1])
        for k in range(len(rows)):
            rk = np.einsum("ij,ij->j", rows[k], f) - c[k]
            res2 += rk * rk
            ok &= np.abs(rk) <= eq_rtol * (np.abs(c[k]) + np.einsum("ij->j", np.abs(rows[k])) * fscale)
        u = np.array(t, dtype=float) - sum(rows[k] * y[k] for k in range(len(rows)))
        kkt = np.abs(f - np.minimum(np.maximum(u, lo), hi)).max(0) / fscale
        ok &= kkt <= KKT_RTOL
    return ok, np.sqrt(res2), kkt


# --------------------------------------------------------------------------------------------- fallback

@lru_cache(maxsize=64)
def _faces(n: int, has_lo: bool, has_hi: bool, rank: int) -> tuple[np.ndarray, np.ndarray]:
    """Faces of the box as codes (0 at lo, 1 free, 2 at hi), shape (faces, n): those with at least
    ``rank`` free variables (where a non-degenerate optimum lies) and the rest."""
    states = [s for s, keep in ((0, has_lo), (1, True), (2, has_hi)) if keep]
    faces = np.array(list(itertools.product(states, repeat=n)), dtype=np.int8).reshape(-1, n)
    many = np.sum(faces == 1, axis=1) >= rank
    return faces[many], faces[~many]


def _face_candidates(Q: np.ndarray, c: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     faces: np.ndarray, cutoff: float) -> tuple[np.ndarray, ...]:
    """The exact candidate of every face for K problems: rows Q (K, r, N), c (K, r), t/lo/hi (K, N).

    Returns forces (K, P, N), multipliers (K, P, r), primal feasibility (K, P) and objective (K, P)
    (inf where infeasible).  Full-rank faces are solved by LU, the others by the SVD pseudo-inverse
    (the minimum-norm correction; an inconsistent face fails the equality test), whose singular
    values below ``cutoff`` count as zero: the rows are orthonormal, so the cutoff is absolute, and
    a column that is zero but for round-off (a variable the rows do not reach) stays out.
    """
    free = faces == 1  # (P, N)
    at_lo, at_hi = faces == 0, faces == 2
    base = np.where(at_lo, lo[:, None], np.where(at_hi, hi[:, None], t[:, None]))  # (K, P, N)
    valid = np.all(np.isfinite(base), -1)  # a face at an infinite bound does not exist
    base = np.where(np.isfinite(base), base, 0.0)
    Qf = Q[:, None] * free[None, :, None, :]  # (K, P, r, N): the free columns
    G = Qf @ np.swapaxes(Q, -1, -2)[:, None]  # (K, P, r, r)
    d = np.einsum("krn,kpn->kpr", Q, base) - c[:, None]  # A base - c
    diag = np.einsum("kpii->kpi", G)
    det = np.linalg.det(G)
    good = det > _GRAM_RTOL * np.prod(diag, -1)
    y = np.zeros(d.shape)
    if np.any(good):
        y[good] = np.linalg.solve(G[good], d[good][..., None])[..., 0]
    bad = ~good & valid
    if np.any(bad):
        Us, Ss, Vs = np.linalg.svd(Qf[bad], full_matrices=False)  # (n, r, r), (n, r), (n, r, N)
        Sinv = np.where(Ss > cutoff, 1.0 / np.where(Ss > cutoff, Ss, 1.0), 0.0)
        Ap = np.einsum("kjn,kj,krj->knr", Vs, Sinv, Us)  # the pseudo-inverse (n, N, r)
        corr = np.einsum("knr,kr->kn", Ap, d[bad])
        y[bad] = np.einsum("knr,kn->kr", Ap, corr)  # minimum-norm multipliers: A_F^T y = corr
    f = base - np.einsum("kprn,kpr->kpn", Qf, y)
    fscale = np.maximum(np.abs(f).max(-1), np.maximum(np.abs(t).max(-1), 0.0)[:, None])
    for x in (lo, hi):
        ax = np.where(np.isinf(x), 0.0, np.abs(x)).max(-1)
        fscale = np.maximum(fscale, ax[:, None])
    fscale = np.where(fscale > 0.0, fscale, 1.0)
    tol_b = _BOUND_RTOL * fscale[..., None]
    res = np.einsum("krn,kpn->kpr", Q, f) - c[:, None]
    eq_tol = _ENUM_EQ_RTOL * (np.abs(c)[:, None] + np.abs(Q).sum(-1)[:, None] * fscale[..., None])
    with np.errstate(invalid="ignore"):
        ok = valid & np.all(np.abs(res) <= eq_tol, -1) & np.all((f >= lo[:, None] - tol_b) &
                                                                (f <= hi[:, None] + tol_b), -1)
    obj = np.where(ok, np.sum((f - t[:, None]) ** 2, -1), np.inf)
    return f, y, ok, obj


def _best_face(Q: np.ndarray, c: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               faces: np.ndarray, cutoff: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The least-objective feasible candidate over ``faces`` (P, N), in blocks: f (K, N), y (K, r), found (K,)."""
    K, r, N = Q.shape
    f = np.full((K, N), np.nan)
    y = np.zeros((K, r))
    best = np.full(K, np.inf)
    if K == 0:
        return f, y, np.zeros(0, dtype=bool)
    per = max(1, _ENUM_PAIRS // max(1, faces.shape[0]))  # cases per block
    fblock = max(1, _ENUM_PAIRS // min(K, per))  # faces per block
    for k0 in range(0, K, per):
        ks = slice(k0, k0 + per)
        for p0 in range(0, faces.shape[0], fblock):
            fc, yc, _, obj = _face_candidates(Q[ks], c[ks], t[ks], lo[ks], hi[ks], faces[p0:p0 + fblock],
                                              cutoff)
            j = np.argmin(obj, axis=1)
            n = np.arange(fc.shape[0])
            o = obj[n, j]
            better = o < best[ks]
            idx = np.flatnonzero(better) + k0
            f[idx], y[idx], best[idx] = fc[n, j][better], yc[n, j][better], o[better]
    return f, y, np.isfinite(best)


def _certificate(Q: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Multipliers y (r,) that minimise the KKT violation of one optimum ``f`` (N,): an LP in (y, s).

    A degenerate face (fewer free forces than rows, or rows dependent on the free set) leaves ``y``
    non-unique and the minimum-norm choice need not have the right signs; this finds one that does.
    """
    from scipy.optimize import linprog

    r, N = Q.shape
    fscale = max(float(np.abs(f).max()), 1e-300)
    tol = _BOUND_RTOL * fscale * 10
    rows_ub, rhs = [], []
    for i in range(N):  # u_i = t_i - q_i . y
        q = Q[:, i]
        at_lo, at_hi = f[i] <= lo[i] + tol, f[i] >= hi[i] - tol
        if at_lo and at_hi:  # lo = hi: clip(u) = f whatever u is
            continue
        if not at_hi:  # free or at lo: u - f <= s (at lo, f = lo: u <= lo)
            rows_ub.append(np.r_[-q, -1.0])
            rhs.append(f[i] - t[i])
        if not at_lo:  # free or at hi: f - u <= s
            rows_ub.append(np.r_[q, -1.0])
            rhs.append(t[i] - f[i])
    if not rows_ub:
        return np.zeros(r)
    cost = np.r_[np.zeros(r), 1.0]
    sol = linprog(cost, A_ub=np.array(rows_ub), b_ub=np.array(rhs),
                  bounds=[(None, None)] * r + [(0.0, None)], method="highs")
    return sol.x[:r] if sol.status == 0 else np.full(r, np.nan)


def _columns(Q: np.ndarray, c: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Rows (K, r, N) and right-hand sides (K, r) as component lists ((N, K) and (K,) arrays)."""
    return ([np.ascontiguousarray(Q[:, k].T) for k in range(Q.shape[1])],
            [np.ascontiguousarray(c[:, k]) for k in range(Q.shape[1])])


def _bvls(C: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``argmin |C x - d|`` within ``lo <= x <= hi`` by ``scipy.optimize.lsq_linear`` (``bvls``, an exact
    active-set method); variables with ``lo = hi`` are fixed first (bvls wants ``lo < hi``)."""
    from scipy.optimize import lsq_linear

    x = lo.copy()
    free = lo < hi
    if np.any(free):
        rhs = d - C[:, ~free] @ lo[~free]
        x[free] = lsq_linear(C[:, free], rhs, bounds=(lo[free], hi[free]), method="bvls").x
    return np.clip(x, lo, hi)


def _phase1(Q: np.ndarray, c: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Whether some ``f`` within the bounds meets ``Q f = c`` (K,): the least residual in the box by
    bounded least squares, against :data:`_PHASE1_RTOL` relative.  One case at a time (rare cases)."""
    K = Q.shape[0]
    feasible = np.zeros(K, dtype=bool)
    for k in range(K):
        x = _bvls(Q[k], c[k], lo[k], hi[k])
        fscale = float(_force_scale(x[:, None], t[k][:, None], lo[k][:, None], hi[k][:, None])[0])
        scale = np.abs(c[k]).sum() + np.abs(Q[k]).sum(-1).max() * fscale
        feasible[k] = np.linalg.norm(Q[k] @ x - c[k]) <= _PHASE1_RTOL * scale
    return feasible


def _warm_start(Q: np.ndarray, c: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Multipliers (K, r) of the penalised problem ``min |f - t|^2 + PENALTY |Q f - c|^2`` within the
    bounds, ``y = PENALTY (Q f - c)``: close to the optimum's, a start for the active-set steps."""
    K, r, N = Q.shape
    y = np.zeros((K, r))
    w = math.sqrt(_PENALTY)
    for k in range(K):
        x = _bvls(np.vstack([np.eye(N), w * Q[k]]), np.r_[t[k], w * c[k]], lo[k], hi[k])
        y[k] = _PENALTY * (Q[k] @ x - c[k])
    return y


def _fallback(A: np.ndarray, b: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              rank_rtol: float) -> tuple[np.ndarray, ...]:
    """The exact solution of K hard cases: rank reduction, then enumeration (or warm-started steps).

    Arrays are (K, m, N), (K, m) and (K, N).  Returns f (K, N) (NaN where infeasible), feasible (K,)
    and the scaled KKT violation (K,).
    """
    K, m, N = A.shape
    U, sv, Vt_full = np.linalg.svd(A, full_matrices=True)  # (K, m, m), (K, min(m, N)), (K, N, N)
    p = min(m, N)
    s = np.zeros((K, m))  # singular values, zero past min(m, N) (more rows than variables)
    s[:, :p] = sv
    Vt = np.zeros((K, m, N))
    Vt[:, :p] = Vt_full[:, :p]
    cr = np.einsum("kji,kj->ki", U, b)  # U^T b
    keep = s > rank_rtol * s[:, :1]  # rank-reduced rows (all dropped when A = 0)
    rank = keep.sum(-1)
    f = np.full((K, N), np.nan)
    y = np.zeros((K, m))
    found = np.zeros(K, dtype=bool)
    kkt = np.full(K, np.inf)
    has_lo, has_hi = bool(np.isfinite(lo).any()), bool(np.isfinite(hi).any())
    cutoff = max(rank_rtol, 64 * np.finfo(float).eps)  # for the orthonormal rows Q
    for r in range(m + 1):
        idx = np.flatnonzero(rank == r)
        if not idx.size:
            continue
        # orthonormal rows V_r^T and right-hand sides (U^T b) / s: the same equations
        Q = Vt[idx, :r]
        c = cr[idx, :r] / np.where(r > 0, s[idx, :r], 1.0)
        ti, li, hi_ = t[idx], lo[idx], hi[idx]
        if r == 0:
            fi, yi, fd = np.clip(ti, li, hi_), np.zeros((idx.size, 0)), np.ones(idx.size, dtype=bool)
        else:
            n_states = 1 + has_lo + has_hi
            fi, yi = np.full((idx.size, N), np.nan), np.zeros((idx.size, r))
            # many faces: a phase-1 solve first spares infeasible cases the enumeration
            fd = _phase1(Q, c, ti, li, hi_) if n_states ** N > _PHASE1_FACES else np.ones(idx.size, dtype=bool)
            sub = np.flatnonzero(fd)
            Qs, cs, ts, ls, hs = Q[sub], c[sub], ti[sub], li[sub], hi_[sub]
            rows, cc = _columns(Qs, cs)
            if n_states ** N <= _ENUM_MAX_FACES or (n_states <= 2 and N <= MAX_VARIABLES):
                many, few = _faces(N, has_lo, has_hi, r)
                fs, ys, fds = _best_face(Qs, cs, ts, ls, hs, many, cutoff)
                ok, _, _ = _kkt_check(rows, cc, ts.T, ls.T, hs.T, fs.T, list(ys.T), _ENUM_EQ_RTOL)
                redo = np.flatnonzero(~ok)
                if redo.size and few.size:  # degenerate optimum: every face, least objective wins
                    allf = np.concatenate([many, few])
                    fs[redo], ys[redo], fds[redo] = _best_face(Qs[redo], cs[redo], ts[redo], ls[redo],
                                                               hs[redo], allf, cutoff)
            else:  # too many faces: active-set steps from the penalised solution's multipliers
                y0 = _warm_start(Qs, cs, ts, ls, hs)
                fw, yw, _, _ = _pdas(rows, cc, ts.T, ls.T, hs.T, _WARM_STEPS, list(y0.T))
                fs, ys = fw.T.copy(), np.stack(yw, -1)
                fds, _, _ = _kkt_check(rows, cc, ts.T, ls.T, hs.T, fw, yw, _ENUM_EQ_RTOL)
                if not np.all(fds):
                    raise NotConverged(f"{int(np.sum(~fds))} of {idx.size} feasible problems with N = {N} "
                                       f"(too many faces to enumerate) did not settle in {_WARM_STEPS} "
                                       "active-set steps from the warm start", status="not_converged")
            fi[sub], yi[sub], fd[sub] = fs, ys, fds
        # the dropped rows' demand must be within what their singular values could meet
        fi = np.where(fd[:, None], np.clip(fi, li, hi_), np.nan)
        if r < m:
            fscale = np.maximum(np.nan_to_num(np.abs(fi).max(-1), nan=0.0), np.abs(ti).max(-1))
            drop = cr[idx, r:] - np.einsum("kj,kjn,kn->kj", s[idx, r:], Vt[idx, r:], np.nan_to_num(fi))
            tol = ((rank_rtol + EQ_RTOL) * s[idx, 0] * np.maximum(fscale, 1e-300)
                   + EQ_RTOL * np.linalg.norm(b[idx], axis=-1))
            fd &= np.all(np.abs(drop) <= tol[:, None], -1)
        f[idx], found[idx] = fi, fd
        if r:
            y[idx, :r] = yi
        # the independent KKT check, on the rank-reduced rows; a degenerate face gets an LP certificate
        rows, cc = _columns(Q, c) if r else ([], [])
        fT = np.nan_to_num(f[idx]).T
        yl = [np.ascontiguousarray(y[idx, k]) for k in range(r)]
        if r:
            _, _, kk = _kkt_check(rows, cc, ti.T, li.T, hi_.T, fT, yl, _ENUM_EQ_RTOL)
        else:
            kk = np.abs(fT - np.clip(ti, li, hi_).T).max(0) / _force_scale(fT, ti.T, li.T, hi_.T)
        for j in np.flatnonzero(fd & (kk > KKT_RTOL) & (r > 0)):
            yc = _certificate(Q[j], ti[j], li[j], hi_[j], f[idx[j]])
            if np.all(np.isfinite(yc)):
                rj, cj = _columns(Q[j:j + 1], c[j:j + 1])
                _, _, kc = _kkt_check(rj, cj, ti[j:j + 1].T, li[j:j + 1].T, hi_[j:j + 1].T,
                                      f[idx[j]][:, None], [np.array([v]) for v in yc], _ENUM_EQ_RTOL)
                kk[j] = min(kk[j], kc[0])
        kkt[idx] = np.where(fd, kk, np.inf)
    f[~found] = np.nan
    return f, found, kkt


# ----------------------------------------------------------------------------------------------- driver

def solve_box_qp_n(A: ArrayLike, b: ArrayLike, tone: ArrayLike = 0.0, lo: ArrayLike = 0.0,
                   hi: ArrayLike = np.inf, *, rank_rtol: float = 1e-8) -> BoxQPResult:
    """Exact least-effort forces of a batch: ``min 1/2 |f - t|^2 s.t. A f = b, lo <= f <= hi``.

    Parameters
    ----------
    A : (B, m, N) array_like
        Equality rows, ``1 <= m <= 3``, ``1 <= N <= 16``; finite.  Any scale (e.g. torque
        directions times a 0.012 m radius): the tests are relative.
    b : (B, m) array_like
        Right-hand sides; finite.
    tone : float or array_like broadcasting to (B, N)
        The target ``t`` of the least-distance objective (the tonic level); finite.
    lo, hi : float or array_like broadcasting to (B, N)
        Bounds with ``lo <= hi``; ``hi`` may be +inf (and ``lo`` -inf).
    rank_rtol : float
        Singular values of ``A`` below ``rank_rtol`` times the largest count as zero: those
        (rotated) rows are dropped, and their demand must be within ``rank_rtol * s_max * |f|``
        or the case is infeasible.  Only the fallback uses it (well-conditioned cases never
        reach it).

    Returns
    -------
    BoxQPResult
        Forces (NaN rows where infeasible), feasibility, ``|A f - b|``, the scaled KKT violation
        and the active-set steps.  Every feasible answer has passed an independent KKT check
        (bounds, ``A f = b`` to :data:`EQ_RTOL` relative, multiplier signs to :data:`KKT_RTOL`)
        or is the least-objective feasible face candidate of the complete enumeration.

    Raises
    ------
    InvalidInput
        Wrong shapes, NaN or inf in ``A``, ``b`` or ``tone``, NaN bounds, ``lo > hi``, a bad
        ``rank_rtol``.
    NotConverged
        Only for ``N`` too large to enumerate (``3^N > 59049`` with finite upper bounds) when the
        warm-started steps do not settle (never seen).

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[[1.0, -1.0, 0.5]]]); b = np.array([[0.2]])
    >>> r = solve_box_qp_n(A, b)
    >>> bool(r.feasible[0]), np.round(r.f[0], 6).tolist()
    (True, [0.16, 0.0, 0.08])
    """
    A, b, t, lo, hi = _check_inputs(A, b, tone, lo, hi, rank_rtol)
    B, m, N = A.shape
    scalar = all(x.ndim == 0 for x in (t, lo, hi))
    f = np.full((B, N), np.nan)
    feasible = np.zeros(B, dtype=bool)
    residual = np.full(B, np.inf)
    kkt = np.full(B, np.inf)
    iterations = 0
    rest = []
    if not scalar:
        t, lo, hi = (np.broadcast_to(x, (B, N)) for x in (t, lo, hi))
    for start in range(0, B, _CHUNK):
        sl = slice(start, min(B, start + _CHUNK))
        rows_c = np.ascontiguousarray(A[sl].transpose(1, 2, 0))  # (m, N, C)
        rows = [rows_c[k] for k in range(m)]
        bt = np.ascontiguousarray(b[sl].T)
        c = [bt[k] for k in range(m)]
        if scalar:
            tc, lc, hc = float(t), float(lo), float(hi)
        else:
            tc, lc, hc = (np.ascontiguousarray(x[sl].T) for x in (t, lo, hi))
        fc, yc, conv, n = _pdas(rows, c, tc, lc, hc, _MAX_STEPS)
        iterations = max(iterations, n)
        ok, res, kk = _kkt_check(rows, c, tc, lc, hc, fc, yc)
        ok &= conv
        f[sl] = fc.T
        feasible[sl] = ok
        residual[sl] = res
        kkt[sl] = kk
        rest.append(np.flatnonzero(~ok) + start)
    rest = np.concatenate(rest) if rest else np.zeros(0, dtype=int)
    if rest.size:
        tb, lb, hb = (np.broadcast_to(x, (B, N))[rest] for x in (t, lo, hi))
        fr, okr, kr = _fallback(A[rest], b[rest], np.ascontiguousarray(tb), np.ascontiguousarray(lb),
                                np.ascontiguousarray(hb), float(rank_rtol))
        f[rest], feasible[rest], kkt[rest] = fr, okr, kr
        r = np.einsum("kij,kj->ki", A[rest], np.nan_to_num(fr)) - b[rest]
        residual[rest] = np.where(okr, np.sqrt(np.sum(r * r, -1)), np.inf)
    return BoxQPResult(f, feasible, residual, kkt, iterations)
