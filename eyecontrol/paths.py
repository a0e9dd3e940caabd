"""Muscle paths over the globe: moment arms, lengths and the elastic orbit (eqs. 5-6, 10).

Every muscle ``i`` pulls from its effective origin ``p_i`` (its pulley; for
the superior oblique, the trochlea) on its insertion ``rho_i R c_i``, where
``c_i`` is the unit insertion at primary position and ``rho_i`` its distance
from the centre (``params.insertion_radii``, ``radius`` by default).  The path
lies in the plane through the centre, the insertion and the origin, so the
torque per newton is ``a_i m_i`` with ``m_i = unit(R c_i x p_i)`` (eq. 5) and a
moment arm ``a_i``.  Both depend on the angle ``phi_i`` between ``R c_i`` and
``p_i`` alone.  Two path models (``params.path``):

``"arc"`` (the paper's, eqs. 5-6)
    The muscle always lies on the globe along the great circle from its
    insertion and leaves it tangentially: ``a_i = r`` and its length changes
    by ``r dphi``.  This is the paper's model, kept to the digit for its four
    recti.

``"wrap"`` (an OpenSim wrap sphere of radius ``r``)
    The path is the shortest one from origin to insertion that does not cut
    the globe.  It wraps when ``phi_i`` exceeds
    ``phi_t = acos(r / |p_i|) + acos(r / rho_i)``, the angle at which the
    straight segment touches the sphere; it is then two tangent segments and
    the arc between the tangent points, of length
    ``sqrt(|p|^2 - r^2) + sqrt(rho^2 - r^2) + r (phi - phi_t)``, and the force
    acts at the tangent point along the tangent: ``a_i = r``.  Otherwise it is
    the straight segment of length ``L = sqrt(rho^2 + |p|^2 - 2 rho |p| cos
    phi)`` with the moment arm of the force at the insertion,
    ``a_i = rho |p| sin(phi) / L`` (``= dL/dphi``).  Both the length and the
    arm are continuous at ``phi_t``, where the arm is ``r``.

In both models ``a_i = dL_i/dphi_i``, so the shortening rate is
``a_i m_i . omega`` and the muscle forces ``f`` give the torque
``sum_i f_i a_i m_i``.  The orbit's elastic torque is ``-(K + K3 |u|^2) u`` for a
rotation vector ``u`` (eq. 10 with the UPAT model's cubic term; ``K3 = 0`` in
the paper).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .params import PlantParams

__all__ = ["PathState", "path_state", "moment_arm_rows", "ca_path", "elastic_torque", "ca_elastic_torque", "wrap_onset"]

_TINY = 1e-30  # [m^2] keeps unit(R c x p) finite where an insertion meets its origin's direction


@dataclass(frozen=True)
class PathState:
    """The muscle paths at a batch of orientations.

    Attributes
    ----------
    moment_arms : (..., N, 3) [m], ``a_i m_i``: the torque per newton of each muscle.
    directions : (..., N, 3) unit torque directions ``m_i`` (eq. 5).
    arms : (..., N) [m], the moment arms ``a_i``.
    lengths : (..., N) [m], the path lengths from origin to insertion (``"wrap"``), or
        ``r phi_i`` (``"arc"``: only its changes mean something).
    wrapped : (..., N) bool, the path lies on the globe (always, for ``"arc"``).
    angles : (..., N) [rad], ``phi_i``, the angle between ``R c_i`` and ``p_i``.
    """

    moment_arms: np.ndarray
    directions: np.ndarray
    arms: np.ndarray
    lengths: np.ndarray
    wrapped: np.ndarray
    angles: np.ndarray


def _geometry(params: PlantParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from .geometry import insertion_points, pulley_points  # geometry builds on this module's CasADi path

    rho = np.full(params.n_muscles, params.radius) if params.insertion_radii is None \
        else np.asarray(params.insertion_radii, dtype=float)
    return insertion_points(params), pulley_points(params), rho


def wrap_onset(params: PlantParams) -> np.ndarray:
    """Each muscle's ``phi_t`` [rad]: past it the path wraps on the globe (module docstring)."""
    _, P, rho = _geometry(params)
    r = params.radius
    return np.arccos(r / np.linalg.norm(P, axis=-1)) + np.arccos(np.minimum(r / rho, 1.0))


def path_state(R: np.ndarray, params: PlantParams) -> PathState:
    """The paths of every muscle for rotation matrices ``R`` (..., 3, 3), eqs. (5)-(6) (module docstring)."""
    C, P, rho = _geometry(params)
    r = params.radius
    if params.path == "arc":
        Rc = np.einsum("...jk,ik->...ij", R, C)
        cross = np.cross(Rc, P)
        sin_phi_P = np.linalg.norm(cross, axis=-1)  # |p| sin(phi)
        m = cross / sin_phi_P[..., None]  # as geometry.torque_directions, to the digit
        Pn = np.linalg.norm(P, axis=-1)
        phi = np.arctan2(sin_phi_P / Pn, np.einsum("...ij,ij->...i", Rc, P) / Pn)
        return PathState(r * m, m, np.full(phi.shape, r), r * phi, np.ones(phi.shape, dtype=bool), phi)
    cx, cy, cz, arms, lengths, wrapped, phi = _wrap_components(R, params)
    inv = 1.0 / np.sqrt(cx * cx + cy * cy + cz * cz)
    m = np.stack([cx * inv, cy * inv, cz * inv], -1)
    return PathState(arms[..., None] * m, m, arms, lengths, wrapped, phi)


def _wrap_components(R: np.ndarray, params: PlantParams) -> tuple[np.ndarray, ...]:
    """``R c_i x p_i`` by components, the arms, lengths, wrap flags and angles of ``"wrap"`` paths, each (..., N).

    Contiguous (..., N) component arrays: a third of the work of the (..., N, 3) form for large batches.
    """
    C, P, rho = _geometry(params)
    r = params.radius
    R = np.asarray(R, dtype=float)
    # R c_i by components: nine broadcast products (a BLAS call with an inner size of 3 is slower)
    x, y, z = (R[..., k, 0, None] * C[:, 0] + R[..., k, 1, None] * C[:, 1] + R[..., k, 2, None] * C[:, 2]
               for k in range(3))
    px, py, pz = P.T
    cx, cy, cz = y * pz - z * py, z * px - x * pz, x * py - y * px
    s = np.sqrt(cx * cx + cy * cy + cz * cz)  # |p| sin(phi)
    dot = x * px + y * py + z * pz  # |p| cos(phi)
    Pn = np.linalg.norm(P, axis=-1)
    phi = np.arctan2(s, dot)
    onset = wrap_onset(params)
    wrapped = phi > onset
    straight = np.sqrt(np.maximum(rho**2 + Pn**2 - 2 * rho * dot, _TINY))
    on_globe = np.sqrt(Pn**2 - r**2) + np.sqrt(np.maximum(rho**2 - r**2, 0.0)) + r * (phi - onset)
    arms = np.where(wrapped, r, rho * s / straight)
    return cx, cy, cz, arms, np.where(wrapped, on_globe, straight), wrapped, phi


def moment_arm_rows(R: np.ndarray, params: PlantParams) -> np.ndarray:
    """The torque rows ``[a_1 m_1 .. a_N m_N]`` (..., 3, N) [m] for rotation matrices ``R`` (..., 3, 3).

    The transpose of :attr:`PathState.moment_arms`, built in the layout of the equilibrium ``A f = b``.
    """
    if params.path == "arc":
        return np.swapaxes(path_state(R, params).moment_arms, -1, -2)
    cx, cy, cz, arms, *_ = _wrap_components(R, params)
    scale = arms / np.sqrt(cx * cx + cy * cy + cz * cz)
    out = np.empty(cx.shape[:-1] + (3,) + cx.shape[-1:])
    for k, c in enumerate((cx, cy, cz)):
        np.multiply(c, scale, out=out[..., k, :])
    return out


def ca_path(Rc: ca.SX, params: PlantParams) -> tuple[ca.SX, ca.SX, ca.SX]:
    """The CasADi paths for the rotated unit insertions ``Rc`` (3 x N): ``(m, a, L)``.

    ``m`` (3 x N) are the unit torque directions, ``a`` (N) the moment arms [m]
    and ``L`` (N) the lengths [m] (``r phi`` for ``"arc"``), as :func:`path_state`.
    """
    C, P, rho = _geometry(params)
    r = params.radius
    n = params.n_muscles
    onset = wrap_onset(params) if params.path == "wrap" else None
    ms, arms, lengths = [], [], []
    for i in range(n):
        p = ca.DM(P[i])
        Pn = float(np.linalg.norm(P[i]))
        cross = ca.cross(Rc[:, i], p)
        s = ca.sqrt(ca.sumsqr(cross) + _TINY)
        ms.append(cross / s)
        cos_phi = ca.dot(Rc[:, i], p) / Pn
        phi = ca.atan2(ca.norm_2(cross) / Pn, cos_phi)
        if onset is None:
            arms.append(ca.SX(r))
            lengths.append(r * phi)
            continue
        straight = ca.sqrt(rho[i] ** 2 + Pn**2 - 2 * rho[i] * Pn * cos_phi)
        on_globe = float(np.sqrt(Pn**2 - r**2) + np.sqrt(max(rho[i] ** 2 - r**2, 0.0))) + r * (phi - onset[i])
        wrapped = phi > onset[i]
        arms.append(ca.if_else(wrapped, r, rho[i] * s / straight))
        lengths.append(ca.if_else(wrapped, on_globe, straight))
    return ca.horzcat(*ms), ca.vertcat(*arms), ca.vertcat(*lengths)


def elastic_torque(u: np.ndarray, params: PlantParams) -> np.ndarray:
    """The torque [N m] the muscles must supply to hold rotation vectors ``u`` (..., 3): ``(K + K3 |u|^2) u``."""
    u = np.asarray(u, dtype=float)
    if params.K3 == 0.0:
        return params.K * u  # the paper's, to the digit
    return (params.K + params.K3 * np.sum(u * u, axis=-1, keepdims=True)) * u


def ca_elastic_torque(u: ca.SX, params: PlantParams) -> ca.SX:
    """:func:`elastic_torque` for a CasADi rotation vector ``u`` (3)."""
    if params.K3 == 0.0:
        return params.K * u
    return (params.K + params.K3 * ca.sumsqr(u)) * u
