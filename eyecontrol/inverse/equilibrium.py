"""Torque equilibrium of a Listing orientation in the half-angle plane (eqs. 22-26).

At rest, ``K theta v = sum_i f_i r m_i`` (eq. 24), with the torque directions
``m_i = (n_omega x r_i) / |n_omega x r_i|`` of eq. (7).  Every ``m_i`` and ``v``
lie in the half-angle plane, orthogonal to ``n_omega`` (eq. 1), so the vector
equation has two independent rows.  They are written in the orthonormal basis
``e1 = v``, ``e2 = n_omega x v`` of that plane::

    A f = b,   A = r [e1 . m_i ; e2 . m_i]   (2 x 4, [m]),   b = [K theta, 0]  [N m].

The QP matrices are defined once, symbolically, from the CasADi geometry
(:func:`eyecontrol.geometry.casadi_geometry`).  Large batches are evaluated by
the same formulas written out in numpy (:func:`equilibrium_rows`), several
times cheaper than a mapped CasADi call; the tests hold both to 1e-12.  The
residual helpers use the numpy geometry, an independent path.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput
from ..geometry import casadi_geometry, insertion_points, n_omega_R_parts, torque_directions_half_angle
from ..limits import THETA_MAX_LIMIT_DEG
from ..params import PlantParams
from ..validation import check_forces, require_paper_muscles, validate_listing_angles

__all__ = ["equilibrium_matrix", "equilibrium_rows", "torque", "equilibrium_residual", "residual_torque"]

NUMPY_ROWS_MIN = 256  # batches at least this large use the numpy rows (a CasADi map costs ~0.5 us per case)


@lru_cache(maxsize=16)
def _equilibrium_function(params: PlantParams) -> ca.Function:
    """CasADi Function (alpha, theta) -> (A 2x4, b 2) from the cached geometry."""
    geo = casadi_geometry(params)
    alpha, theta = ca.SX.sym("alpha"), ca.SX.sym("theta")
    m = geo.torque_directions_half_angle(alpha, theta)  # 3 x 4, eq. (7)
    v = ca.vertcat(ca.cos(alpha), ca.sin(alpha), 0)
    e2 = ca.cross(geo.n_omega(alpha, theta), v)
    A = params.radius * ca.vertcat(v.T @ m, e2.T @ m)
    b = ca.vertcat(params.K * theta, 0)
    return ca.Function("equilibrium_matrix", [alpha, theta], [A, b], ["alpha", "theta"], ["A", "b"])


@lru_cache(maxsize=16)
def _mapped(params: PlantParams, n: int) -> ca.Function:
    """The equilibrium Function mapped over n cases (building a map costs about 0.5 us per case)."""
    fn = _equilibrium_function(params)
    return fn.map(n) if n > 1 else fn


def equilibrium_rows(alpha: np.ndarray, theta: np.ndarray,
                     params: PlantParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rows of :func:`equilibrium_matrix` divided by r, in numpy: ``(A0, A1, b0)``.

    ``A0``, ``A1`` are (4, ...) [dimensionless], the rows ``v . m_i`` and
    ``e2 . m_i``; ``b0 = K theta / r`` [N] (the second entry of b is 0).  In the
    frame rotated back to primary (eq. 26), ``R^T m_i = n^R x c_i / w_i`` with
    ``n^R = (-s sin a, s cos a, c)`` (eq. 20, plus sign, :func:`n_omega_R_parts`;
    s, c of theta/2) and ``w_i = |n^R x c_i|``, ``R^T v = v`` and ``R^T e2 = n^R x v``, so::

        v . m_i  = c_i . (v x n^R) / w_i,   v x n^R = (c sin a, -c cos a, s)
        e2 . m_i = (v . c_i) / w_i           (as n^R . v = 0)

    the same quantities as the CasADi Function, written out component-wise.
    """
    sa, ca_ = np.sin(alpha), np.cos(alpha)
    s = np.sin(theta / 2)
    c = np.sqrt(1.0 - s * s)  # cos(theta/2) > 0 for theta < pi: one sqrt instead of a cos
    n = n_omega_R_parts(s * ca_, s * sa, c)
    vxn = (c * sa, -c * ca_, s)
    v = (ca_, sa, None)
    C = insertion_points(params)
    A0, A1 = np.empty((4,) + np.shape(alpha)), np.empty((4,) + np.shape(alpha))
    for i in range(4):
        # products with exact zeros of c_i skipped: a third fewer operations for the paper's insertions
        d = sum(n[k] * C[i, k] for k in range(3) if C[i, k] != 0.0)
        inv_w = 1.0 / np.sqrt(1.0 - d * d)
        A0[i] = sum(vxn[k] * C[i, k] for k in range(3) if C[i, k] != 0.0) * inv_w
        A1[i] = sum(v[k] * C[i, k] for k in range(2) if C[i, k] != 0.0) * inv_w
    return A0, A1, (params.K / params.radius) * theta


def equilibrium_matrix(
    alpha: ArrayLike, theta: ArrayLike, params: PlantParams | None = None, *, backend: str = "auto"
) -> tuple[np.ndarray, np.ndarray]:
    """The two independent rows of eq. (24), ``A f = b``, for one or many orientations.

    Parameters
    ----------
    alpha, theta : Listing orientation(s) [rad] (eq. 41), broadcast together, shape (...).
    params : plant parameters; the paper's by default.
    backend : ``"casadi"`` (the mapped CasADi Function, the symbolic source),
        ``"numpy"`` (:func:`equilibrium_rows`), or ``"auto"``: numpy for batches
        of at least ``NUMPY_ROWS_MIN`` orientations, CasADi below.

    Returns
    -------
    A : (..., 2, 4) [m], rows ``r v . m_i`` and ``r (n_omega x v) . m_i``.
    b : (..., 2) [N m], ``(K theta, 0)``.
    """
    params = require_paper_muscles(params, "the paper's Listing equilibrium rows (eq. 40)")
    if backend not in ("auto", "casadi", "numpy"):
        raise InvalidInput(f"backend must be 'auto', 'casadi' or 'numpy', got {backend!r}")
    a, t = validate_listing_angles(alpha, theta, theta_max=math.radians(THETA_MAX_LIMIT_DEG))
    return matrix_rows(a, t, params, backend)


def matrix_rows(a: np.ndarray, t: np.ndarray, params: PlantParams,
                backend: str = "auto") -> tuple[np.ndarray, np.ndarray]:
    """:func:`equilibrium_matrix` of checked float arrays of one shape (the solvers' internal call)."""
    shape = a.shape
    n = int(a.size)
    if n == 0:
        return np.zeros(shape + (2, 4)), np.zeros(shape + (2,))
    if backend == "numpy" or (backend == "auto" and n >= NUMPY_ROWS_MIN):
        A0, A1, b0 = equilibrium_rows(a, t, params)
        A = params.radius * np.stack([np.moveaxis(A0, 0, -1), np.moveaxis(A1, 0, -1)], -2)
        return A, np.stack([params.radius * b0, np.zeros(shape)], -1)
    fn = _mapped(params, n)
    A, b = fn(a.reshape(1, n), t.reshape(1, n))
    A = np.asarray(A).reshape(2, n, 4).transpose(1, 0, 2)
    b = np.asarray(b).T
    return A.reshape(shape + (2, 4)), b.reshape(shape + (2,))


def _checked(forces: ArrayLike, alpha: ArrayLike, theta: ArrayLike,
             params: PlantParams | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, PlantParams]:
    """Forces (..., 4) and a Listing orientation (...) that broadcast together, and the parameters."""
    params = require_paper_muscles(params, "the paper's Listing equilibrium rows (eq. 40)")
    f = check_forces(forces)
    a, t = validate_listing_angles(alpha, theta, theta_max=math.radians(THETA_MAX_LIMIT_DEG))
    try:
        np.broadcast_shapes(f.shape[:-1], a.shape)
    except ValueError:
        raise InvalidInput(f"forces (..., 4) and the angles (...) must have shapes that broadcast together, "
                           f"got {f.shape} and {a.shape}") from None
    return f, a, t, params


def torque(forces: ArrayLike, alpha: ArrayLike, theta: ArrayLike, params: PlantParams | None = None) -> np.ndarray:
    """Muscle torque ``sum_i f_i r m_i`` in the head frame, eqs. (23)-(24) with eq. (7) [N m], (..., 3)."""
    f, a, t, params = _checked(forces, alpha, theta, params)
    m = torque_directions_half_angle(a, t, params)
    return params.radius * np.einsum("...i,...ij->...j", f, m)


def equilibrium_residual(
    forces: ArrayLike, alpha: ArrayLike, theta: ArrayLike, params: PlantParams | None = None
) -> np.ndarray:
    """``|sum_i f_i r m_i - K theta v|`` [N m], (...): how far the forces are from holding (alpha, theta).

    Computed in the frame rotated back to primary position, eq. (26):
    ``n^R x c_i / |n^R x c_i|`` is ``R^T m_i``, and ``R^T v = v``.
    """
    return residual_torque(*_checked(forces, alpha, theta, params))


def residual_torque(f: np.ndarray, alpha: np.ndarray, theta: np.ndarray, params: PlantParams) -> np.ndarray:
    """:func:`equilibrium_residual` of checked arrays: the solvers' independent check of their answers.

    NaN forces give a NaN residual, so a check ``residual <= tol`` refuses them.
    """
    C = insertion_points(params)
    # component-wise on (...) arrays: several times faster than (..., 4, 3) cross products
    s, sa, ca_ = np.sin(theta / 2), np.sin(alpha), np.cos(alpha)
    n = n_omega_R_parts(s * ca_, s * sa, np.cos(theta / 2))  # n^R (eq. 20, plus sign), unit
    S = [0.0, 0.0, 0.0]
    for i in range(4):
        d = n[0] * C[i, 0] + n[1] * C[i, 1] + n[2] * C[i, 2]
        w = np.sqrt(np.maximum(1.0 - d * d, 0.0))  # |n^R x c_i|; zero: no lever arm, no torque
        g = np.divide(f[..., i], w, out=np.zeros(np.broadcast_shapes(f.shape[:-1], w.shape)), where=w > 0)
        S = [S[k] + g * C[i, k] for k in range(3)]
    r, kt = params.radius, params.K * theta
    tx = r * (n[1] * S[2] - n[2] * S[1]) - kt * ca_
    ty = r * (n[2] * S[0] - n[0] * S[2]) - kt * sa
    tz = r * (n[0] * S[1] - n[1] * S[0])
    return np.sqrt(tx * tx + ty * ty + tz * tz)
