"""The drive that makes an active state change at a given rate: eq. (15) inverted, exactly as simulated.

Eq. (15) is ``dF/dt = g(N - F)`` with ``g(x) = x (w(x) / tau_act + (1 - w(x)) / tau_deact)``
and ``w`` the smooth 50 mN blend of the two time constants
(:func:`eyecontrol.muscles.activation_rate`, the law :func:`eyecontrol.simulate`
integrates).  Given ``F`` and ``dF/dt`` the drive is ``N = F + x`` with
``g(x) = dF/dt``: one scalar equation per muscle and sample, solved here by a
safeguarded Newton iteration over whole arrays, evaluating ``g`` and ``g'``
from the same CasADi expression the plant uses.  Inverting the sharp law
(``x = tau dF/dt``) instead would miss by up to about 2 mN, because pursuit's
``|N - F|`` of a few mN lies inside the blend.

``g`` is strictly increasing, so the drive is unique: with ``s = x / 50 mN``,
``x w'(x) = s sech^2(s) / 2 <= H = 0.2239`` (at ``s = 0.772``), so
``g'(x) >= min(1/tau_act, 1/tau_deact) - H |1/tau_act - 1/tau_deact| > 0``
whenever the two time constants differ by less than a factor
``1 + 1/H = 5.47`` (Enderle's 9 and 5.4 ms: ``g' >= 94.5 /s``).  And
``g(x) / x`` lies between ``1/tau_act`` and ``1/tau_deact``, so ``x`` lies
between ``tau_deact dF/dt`` and ``tau_act dF/dt``: a bracket for Newton.
The law is the same for the linear and the Hill muscle.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import InvalidInput, NotConverged
from ..muscles import activation_rate

__all__ = ["drive_for_rate", "BLEND_SLOPE_BOUND"]

_S = np.linspace(0.0, 5.0, 500_001)
BLEND_SLOPE_BOUND = float(np.max(0.5 * _S / np.cosh(_S) ** 2))  # H = max_s s sech^2(s) / 2
_MAX_ITER = 40


@lru_cache(maxsize=8)
def _law(tau_act: float, tau_deact: float) -> ca.Function:
    """``x -> (g(x), g'(x))`` from :func:`activation_rate` itself (x = N - F)."""
    x = ca.SX.sym("x")
    g = activation_rate(x, 0.0, tau_act, tau_deact)
    return ca.Function("activation_law", [x], [g, ca.jacobian(g, x)])


@lru_cache(maxsize=32)
def _mapped(tau_act: float, tau_deact: float, n: int) -> ca.Function:
    return _law(tau_act, tau_deact).map(n)


def drive_for_rate(F: np.ndarray, F_rate: np.ndarray, tau_act: float, tau_deact: float) -> np.ndarray:
    """Drives ``N`` [N] with ``activation_rate(N, F) = F_rate``, for arrays of any (equal) shape.

    Parameters
    ----------
    F : active states [N]; F_rate : their required rates dF/dt [N/s].
    tau_act, tau_deact : the muscle's time constants [s].

    Raises
    ------
    InvalidInput
        Time constants for which eq. (15) is not monotone in the drive (module docstring).
    NotConverged
        The Newton iteration did not meet its tolerance (not seen in practice).
    """
    ka, kd = 1.0 / tau_act, 1.0 / tau_deact
    if min(ka, kd) <= BLEND_SLOPE_BOUND * abs(ka - kd):
        raise InvalidInput(f"tau_act = {tau_act:g} s and tau_deact = {tau_deact:g} s differ by more than a factor "
                           f"{1 + 1 / BLEND_SLOPE_BOUND:.3g}: eq. (15) with its smooth switch is then not monotone "
                           "in the drive, and the drive is not unique")
    F, rate = np.broadcast_arrays(np.asarray(F, dtype=float), np.asarray(F_rate, dtype=float))
    shape = F.shape
    r = rate.ravel()
    if r.size == 0:
        return np.zeros(shape)
    law = _mapped(float(tau_act), float(tau_deact), r.size)
    lo = np.minimum(tau_act * r, tau_deact * r)
    hi = np.maximum(tau_act * r, tau_deact * r)
    x = np.where(r > 0, tau_act * r, tau_deact * r)  # the sharp law's answer: the start
    tol = 1e-13 * (1.0 + np.abs(r))
    for _ in range(_MAX_ITER):
        g, dg = (np.asarray(v).ravel() for v in law(x[None, :]))
        res = g - r
        if np.all(np.abs(res) <= tol):
            break
        x = np.clip(x - res / dg, lo, hi)
    else:
        worst = float(np.max(np.abs(res)))
        raise NotConverged(f"inverting eq. (15) for the drives left a rate residual of {worst:.3g} N/s "
                           f"after {_MAX_ITER} Newton steps", status="not_converged")
    return (F.ravel() + x).reshape(shape)
