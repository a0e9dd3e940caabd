"""The globe's joint and the orbit's torques, eq. (10)'s ``K u`` and ``B omega``, in OpenSim terms.

The joint
---------
The globe turns on a GimbalJoint: three coordinates ``q = (a, b, c)``, the
X-Y-Z body-fixed Euler angles about ``h1, h2, h3``, so ``R = Rx(a) Ry(b)
Rz(c)`` (:func:`gimbal_matrix`).  Its generalised speeds are ``q'``, which
Moco needs; a BallJoint's quaternion does not give that.  The head-frame
angular velocity is ``omega = W(q) q'`` with the columns of ``W``
``h1``, ``Rx(a) h2`` and ``Rx(a) Ry(b) h3`` (:func:`gimbal_rates`).  The
angles are singular only at ``b = 90 deg``, far outside the oculomotor range.

Elasticity
----------
The orbit's restoring torque is ``-K u`` with ``u`` the rotation vector of
``R`` (the plant's eq. 10 with SEED-NOTES' correction of eq. 3).  It is the
conservative torque of the potential ``V = K |u|^2 / 2``: along any motion
``dV/dt = K u . omega``, because ``u`` is an eigenvector of the rotation
vector's Jacobian.  An ExpressionBasedBushingForce takes the generalised
forces ``dV/dq`` in the coordinates of its own deflection (the X-Y-Z angles
of frame 2 in frame 1, the same as the joint's) and applies them as the
torque whose power they are, so the moments written here are
``dV/dq = K W(q)^T u(q)`` (:func:`elastic_moment_expressions`), with ``u``
in closed form: ``u = phi vee(R - R^T) / |vee(R - R^T)|`` and
``phi = 2 atan(|vee| / (1 + tr R))``, the half-angle form that stays
accurate near ``phi = 0`` (OpenSim's expression parser has no atan2).

Viscosity
---------
A bushing's damping acts on the Euler-angle rates ``q'``, which is not
``B omega``: ``|omega|^2 = q'^T W^T W q'`` and ``W^T W`` is not the identity
(it couples ``a'`` with ``c'`` through ``sin b``), and no three coordinates
make it so (the rotation group is curved).  The torque ``-B omega`` is
instead the sum of nine point dampers (:func:`damper_layout`): globe points
``rho e_j`` and head points ``L e_i`` (i, j = 1..3, from the centre) joined
by ExpressionBasedPointToPointForces of tension ``c d^2 d'``.  With
``z = (L e_i) . (R rho e_j) = (L^2 + rho^2 - d^2) / 2`` that tension is the
generalised force of the dissipation ``c z'^2 / 2``, and
``sum_ij (e_i . R' e_j)^2 = |R'|_F^2 = 2 |omega|^2``, so
``c = B / (2 L^2 rho^2)`` gives the dissipation ``B |omega|^2 / 2`` for
every orientation and velocity: the torque ``-B omega`` exactly.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "gimbal_matrix",
    "gimbal_angles",
    "gimbal_rates",
    "elastic_moment_expressions",
    "damper_layout",
    "DAMPER_GLOBE_RADII",
    "DAMPER_HEAD_RADII",
]

# Damper anchors, in globe radii from the centre: a globe point and a head point can then never
# meet (their distance stays within [r, 3 r]), and both stay clear of the recti's paths' ends.
DAMPER_GLOBE_RADII = 1.0
DAMPER_HEAD_RADII = 2.0


def _rot(axis: int, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3  # the cyclic pair: Ry has +sin at (x, z)
    R = np.zeros(np.shape(angle) + (3, 3))
    R[..., axis, axis] = 1.0
    R[..., i, i], R[..., j, j] = c, c
    R[..., i, j], R[..., j, i] = -s, s
    return R


def gimbal_matrix(angles: np.ndarray) -> np.ndarray:
    """``R = Rx(a) Ry(b) Rz(c)`` of X-Y-Z body-fixed angles (..., 3) [rad], shape (..., 3, 3)."""
    q = np.asarray(angles, dtype=float)
    return _rot(0, q[..., 0]) @ _rot(1, q[..., 1]) @ _rot(2, q[..., 2])


def gimbal_angles(R: np.ndarray) -> np.ndarray:
    """The X-Y-Z body-fixed angles (..., 3) [rad] of rotation matrices (..., 3, 3), middle angle in [-90, 90] deg."""
    R = np.asarray(R, dtype=float)
    b = np.arcsin(np.clip(R[..., 0, 2], -1.0, 1.0))
    a = np.arctan2(-R[..., 1, 2], R[..., 2, 2])
    c = np.arctan2(-R[..., 0, 1], R[..., 0, 0])
    return np.stack([a, b, c], -1)


def gimbal_rates(angles: np.ndarray) -> np.ndarray:
    """``W(q)`` (..., 3, 3) with head-frame angular velocity ``omega = W q'``."""
    q = np.asarray(angles, dtype=float)
    sa, ca, sb, cb = np.sin(q[..., 0]), np.cos(q[..., 0]), np.sin(q[..., 1]), np.cos(q[..., 1])
    one, zero = np.ones_like(sa), np.zeros_like(sa)
    cols = [np.stack([one, zero, zero], -1), np.stack([zero, ca, sa], -1), np.stack([sb, -sa * cb, ca * cb], -1)]
    return np.stack(cols, -1)


def elastic_moment_expressions(K: float) -> tuple[str, str, str]:
    """The bushing's moments ``K W(q)^T u(q)`` [N m] as expressions in ``theta_x, theta_y, theta_z``.

    ``K`` is the orbit stiffness [N m/rad] (``PlantParams.K``).  The
    expressions use only ``+ - * /``, ``sin``, ``cos``, ``atan`` and
    ``sqrt``, which OpenSim's parser (Lepton) and Python both read.
    """
    sa, ca = "sin(theta_x)", "cos(theta_x)"
    sb, cb = "sin(theta_y)", "cos(theta_y)"
    sc, cc = "sin(theta_z)", "cos(theta_z)"
    # vee(R - R^T) and tr R for R = Rx Ry Rz
    vx = f"({sa}*{cc}+{ca}*{sb}*{sc}+{sa}*{cb})"
    vy = f"({sb}-{sa}*{sc}+{ca}*{sb}*{cc})"
    vz = f"({ca}*{sc}+{sa}*{sb}*{cc}+{cb}*{sc})"
    tr = f"({cb}*{cc}+{ca}*{cc}-{sa}*{sb}*{sc}+{ca}*{cb})"
    norm = f"sqrt({vx}*{vx}+{vy}*{vy}+{vz}*{vz})"
    # u = k vee with k = phi / |vee|; the 1e-300 keeps k finite at phi = 0, where vee = 0 and so u = 0
    k = f"({K!r}*2*atan({norm}/(1+{tr}))/({norm}+1e-300))"
    return (
        f"{k}*{vx}",
        f"{k}*({ca}*{vy}+{sa}*{vz})",
        f"{k}*({sb}*{vx}-{sa}*{cb}*{vy}+{ca}*{cb}*{vz})",
    )


def damper_layout(B: float, radius: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Anchors and coefficient of the nine point dampers whose torque is ``-B omega``.

    Returns
    -------
    globe_points : (9, 3) globe-fixed offsets from the centre [m], ``rho e_j``.
    head_points : (9, 3) head-fixed offsets from the centre [m], ``L e_i``.
    coefficient : ``c = B / (2 L^2 rho^2)`` [N s/m^3]; each damper's tension is ``c d^2 d'``.
    """
    rho, L = DAMPER_GLOBE_RADII * radius, DAMPER_HEAD_RADII * radius
    pairs = [(i, j) for i in range(3) for j in range(3)]
    eye = np.eye(3)
    globe = np.array([rho * eye[j] for _, j in pairs])
    head = np.array([L * eye[i] for i, _ in pairs])
    return globe, head, B / (2.0 * L**2 * rho**2)
