"""Exact kinematics along a path: orientation, angular velocity and acceleration, and the torque of eq. (10).

Every derivative is exact.  A map ``y = g(x)`` (the rotation vector's
quaternion, the gaze of an orientation, an eye's Listing orientation for a
target) is differentiated along the path's jet ``(x, x', x'', x''')`` by
forward automatic differentiation in CasADi (:func:`propagate`: each time
derivative is a Jacobian-times-vector product of the previous one), never by
finite differences of sampled orientations.

From the quaternion jet, the angular velocity in the head frame and its
derivatives are (quat_rate of :mod:`eyecontrol.plant`, ``q' = 1/2 [0, w] q``)::

    w = 2 vec(q' q*),   w' = 2 vec(q'' q*),   w'' = 2 vec(q''' q* + q'' q'*)

(``q' q'*`` is real).  The torque the muscles must supply is eq. (10) as the
plant implements it, ``tau = J w' + B w + K u`` with ``u`` the rotation
vector, and its rate ``tau' = J w'' + B w' + K u'``.

Listing's law (L1) in motion: for a path in Listing's plane (``q3 = 0``),
``2 q3' = n . w`` and ``2 q3'' = n . w'`` with ``n = q0 h3 - h3 x vec(q)``, the
normal of the half-angle plane (eq. 1).  So the angular velocity *and* the
angular acceleration lie in the half-angle plane, and so does the torque
(``n . u = 0`` too): the muscles, whose torques lie in that plane, can supply it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..binocular.head import EYES, Head, to_eye_frame
from ..errors import InvalidInput
from ..geometry import H3, quat_multiply
from ..params import PlantParams
from ..validation import check_params

__all__ = [
    "EyeKinematics",
    "propagate",
    "evaluate",
    "listing_kinematics",
    "half_angle_normal",
    "gaze_jet",
    "listing_from_direction",
    "eye_rotation_jet",
]

ORDER = 3  # the drives need the third derivative of the path (module docstring of the pursuit package)
# Below this squared angle the maps use their Taylor series.  Derivatives of sin(t)/t through AD cancel
# catastrophically at small t (a third derivative off by 1e-6 at t = 1e-5, 2e-3 at 1e-7), while a
# polynomial in t^2 differentiates exactly; up to t^10 the series are exact to 1e-21 at t = 0.1.
_SERIES_T2 = 0.01
_TERMS = 6


def _series(x: ca.SX, coefficient, terms: int = _TERMS) -> ca.SX:
    """``sum_k coefficient(k) x^k`` for k < terms (Horner)."""
    out = coefficient(terms - 1)
    for k in range(terms - 2, -1, -1):
        out = out * x + coefficient(k)
    return out


def _ca_rotvec_to_quat(u: ca.SX) -> ca.SX:
    """Rotation vector -> unit quaternion, differentiable to any order near u = 0 (series below 0.1 rad)."""
    t2 = ca.sumsqr(u)
    small = t2 < _SERIES_T2
    t = ca.sqrt(ca.if_else(small, 1.0, t2))  # keeps the unused branch's derivatives finite
    # cos(t/2) = sum (-1)^k t^2k / (4^k (2k)!),  sin(t/2)/t = sum (-1)^k t^2k / (2 4^k (2k+1)!)
    w = ca.if_else(small, _series(t2, lambda k: (-1) ** k / (4**k * math.factorial(2 * k))), ca.cos(t / 2))
    half_sinc = ca.if_else(small, _series(t2, lambda k: (-1) ** k / (2 * 4**k * math.factorial(2 * k + 1))),
                           ca.sin(t / 2) / t)
    return ca.vertcat(w, half_sinc * u)


@dataclass(frozen=True)
class EyeKinematics:
    """One eye's exact kinematics at sample times, in its model frame (SI).

    Attributes
    ----------
    t : (T,) [s].
    rotation_vector, rotation_vector_rate : (T, 3) ``u`` [rad] and ``u'`` [rad/s].
    quaternion, quaternion_rate : (T, 4) ``q`` and ``q'`` (scalar first).
    angular_velocity, angular_acceleration, angular_jerk : (T, 3) ``w, w', w''`` in the head frame.
    torque, torque_rate : (T, 3) ``tau = J w' + B w + K u`` [N m] (eq. 10; ``+ K3 |u|^2 u`` with a cubic
        orbit) and ``tau'`` [N m/s].
    params : the eye's plant parameters.
    """

    t: np.ndarray
    rotation_vector: np.ndarray
    rotation_vector_rate: np.ndarray
    quaternion: np.ndarray
    quaternion_rate: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    angular_jerk: np.ndarray
    torque: np.ndarray
    torque_rate: np.ndarray
    params: PlantParams

    @property
    def half_angle_normal(self) -> np.ndarray:
        """(T, 3) the half-angle plane's unit normal ``n`` (eq. 1) of each orientation."""
        return half_angle_normal(self.quaternion)


def propagate(fn: ca.Function, order: int = ORDER) -> ca.Function:
    """``(x, x', ..., x^(order)) -> (y, y', ..., y^(order))`` for ``y = fn(x)``, by forward AD.

    ``fn`` has one vector input and one vector output.  Each time derivative is
    the previous one's directional derivative along the shifted jet:
    ``y^(k+1) = d y^(k) / d(x, ..., x^(k)) . (x', ..., x^(k+1))``.
    """
    n = fn.size1_in(0)
    X = [ca.SX.sym(f"x{k}", n) for k in range(order + 1)]
    Y = [fn(X[0])]
    for k in range(order):
        Y.append(ca.jtimes(Y[-1], ca.vertcat(*X[: k + 1]), ca.vertcat(*X[1: k + 2])))
    return ca.Function(f"{fn.name()}_jet", X, Y, {"cse": True})


@lru_cache(maxsize=64)
def _mapped(fn: ca.Function, n: int) -> ca.Function:
    return fn.map(n) if n > 1 else fn


def evaluate(fn: ca.Function, *inputs: np.ndarray) -> list[np.ndarray]:
    """``fn`` on (T, n_i) arrays, one row per sample, in one mapped call; outputs (T, m_j)."""
    n = inputs[0].shape[0]
    out = _mapped(fn, n)(*[np.asarray(x, dtype=float).T for x in inputs])
    out = out if isinstance(out, (list, tuple)) else [out]
    return [np.asarray(y).T.reshape(n, -1) for y in out]


def _jet_through(fn: ca.Function, jet: np.ndarray) -> np.ndarray:
    """(4, T, m): the jet (4, T, n) of ``x`` carried through ``fn``."""
    return np.stack(evaluate(fn, *jet))


@lru_cache(maxsize=1)
def _quaternion_jet() -> ca.Function:
    u = ca.SX.sym("u", 3)
    return propagate(ca.Function("rotvec_to_quat", [u], [_ca_rotvec_to_quat(u)]))


def _conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def half_angle_normal(q: np.ndarray) -> np.ndarray:
    """(..., 3) ``n = q0 h3 - h3 x vec(q)``: eq. (1) for Listing quaternions ``q = (cos t/2, sin t/2 v)``."""
    q = np.asarray(q, dtype=float)
    n = q[..., :1] * H3 - np.cross(H3, q[..., 1:])
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def listing_kinematics(t: np.ndarray, jet: np.ndarray, params: PlantParams | None = None) -> EyeKinematics:
    """The kinematics and the torque (eq. 10) of a rotation-vector jet (4, T, 3) at times ``t`` (T,).

    Raises
    ------
    InvalidInput
        A jet of the wrong shape or with non-finite numbers.
    """
    params = check_params(params)
    jet = np.asarray(jet, dtype=float)
    t = np.asarray(t, dtype=float)
    if jet.shape != (ORDER + 1, t.size, 3):
        raise InvalidInput(f"a path's jet must have shape (4, {t.size}, 3), got {jet.shape}")
    if not np.all(np.isfinite(jet)):
        raise InvalidInput("the path's orientation or its derivatives are not finite")
    q, q1, q2, q3 = _jet_through(_quaternion_jet(), jet)
    qc = _conj(q)
    w = 2.0 * quat_multiply(q1, qc)[:, 1:]
    w1 = 2.0 * quat_multiply(q2, qc)[:, 1:]
    w2 = 2.0 * (quat_multiply(q3, qc) + quat_multiply(q2, _conj(q1)))[:, 1:]
    J, B, K = params.J, params.B, params.K
    elastic, elastic_rate = K * jet[0], K * jet[1]
    if params.K3:  # the cubic orbit (K + K3 |u|^2) u and its rate
        uu = np.sum(jet[0] * jet[0], -1, keepdims=True)
        elastic = elastic + params.K3 * uu * jet[0]
        elastic_rate = elastic_rate + params.K3 * (uu * jet[1] + 2 * np.sum(jet[0] * jet[1], -1, keepdims=True)
                                                   * jet[0])
    return EyeKinematics(t=t, rotation_vector=jet[0], rotation_vector_rate=jet[1], quaternion=q, quaternion_rate=q1,
                         angular_velocity=w, angular_acceleration=w1, angular_jerk=w2,
                         torque=J * w1 + B * w + elastic, torque_rate=J * w2 + B * w1 + elastic_rate,
                         params=params)


@lru_cache(maxsize=1)
def _gaze_jet() -> ca.Function:
    u = ca.SX.sym("u", 3)
    q = _ca_rotvec_to_quat(u)
    w, v = q[0], q[1:4]
    h3 = ca.DM(H3)
    # R h3 = h3 + 2 w (v x h3) + 2 v x (v x h3), from R = I + 2 w [v]x + 2 [v]x^2
    g = h3 + 2 * w * ca.cross(v, h3) + 2 * ca.cross(v, ca.cross(v, h3))
    return propagate(ca.Function("gaze", [u], [g]))


def gaze_jet(jet: np.ndarray) -> np.ndarray:
    """(4, T, 3): the jet of the line of sight ``R(u) h3`` for a rotation-vector jet (4, T, 3)."""
    return _jet_through(_gaze_jet(), np.asarray(jet, dtype=float))


def listing_from_direction(d: ca.SX) -> ca.SX:
    """The Listing rotation vector (L1) that looks along ``d`` (3, any length, pointing forward), differentiable."""
    s2 = d[0] ** 2 + d[1] ** 2
    r2 = s2 / d[2] ** 2
    small = r2 < _SERIES_T2
    s = ca.sqrt(ca.if_else(small, 1.0, s2))  # keeps the unused branch's derivatives finite
    # theta / s with theta = atan2(s, d3) = atan(r), r = s / d3: the series sum (-r^2)^k / (2k + 1) / d3,
    # which converges slowly: 10 terms leave r^20 / 21 < 1e-21 at r = 0.1
    scale = ca.if_else(small, _series(r2, lambda k: (-1) ** k / (2 * k + 1), 10) / d[2], ca.atan2(s, d[2]) / s)
    return scale * ca.vertcat(-d[1], d[0], 0)  # theta (h3 x g) / |h3 x g| = theta v(alpha), eq. (41)


@lru_cache(maxsize=1)
def _listing_from_direction_jet() -> ca.Function:
    d = ca.SX.sym("d", 3)
    return propagate(ca.Function("listing_from_direction", [d], [listing_from_direction(d)]))


def eye_rotation_jet(head: Head, eye: str, target_jet: np.ndarray) -> np.ndarray:
    """(4, T, 3) the jet of ``eye``'s Listing rotation vector (L1), in its model frame, fixating a target jet.

    The line of sight runs from the globe centre to the target; in the eye's
    model frame (:func:`eyecontrol.binocular.head.to_eye_frame`) the
    orientation is the Listing rotation that takes ``h3`` to it, ``u = theta v``
    with ``v = h3 x g / |h3 x g|`` and ``theta = angle(h3, g)`` (as
    :func:`eyecontrol.binocular.rules.orient_eye` under ``"listing"``).
    """
    if eye not in EYES:
        raise InvalidInput(f"eye must be 'left' or 'right', got {eye!r}")
    jet = np.asarray(target_jet, dtype=float)
    rel = jet.copy()
    rel[0] = rel[0] - head.centre(eye)
    d = to_eye_frame(eye, rel)  # a constant linear map: it commutes with d/dt
    return _jet_through(_listing_from_direction_jet(), d)
