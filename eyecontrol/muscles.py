"""Muscle models: linearized (Section 3.4) and Hill-type (Section 3.3).

Both models share one state per muscle, the active-state tension ``F`` [N],
driven by the neural drive ``N`` [N] through eq. (15),
``dF/dt = (N - F) / tau`` with ``tau = tau_act`` while ``N > F`` and
``tau_deact`` otherwise.  The switch is blended smoothly over
``ACTIVATION_BLEND_N`` (and the agonist/antagonist viscosity over
``VISCOSITY_BLEND_M_S``) so that the optimal-control problem stays twice
differentiable with moderate curvature: with 1 mN and 1 mm/s blends IPOPT
stalls on the saccade OCP (the Hessian of the sharp switches is huge and
indefinite), with 50 mN and 5 mm/s it converges in about 30 iterations.  The
blends only change tau while ``|N - F|`` is below about 0.1 N, and the
viscosity while the muscle moves slower than about 1 cm/s; equilibria do
not depend on them.

The muscle's length enters through its *shortening* ``s`` [m] and
shortening velocity ``sdot`` [m/s].  The plant wraps each rectus on the globe
along the great circle towards its pulley (that is what makes the moment arm
equal ``r`` in eq. 6), so ``s = r (phi_0 - phi)`` with ``phi`` the angle between
the insertion ``R c_i`` and the pulley ``p_i``, and ``sdot = r m_i . omega``
exactly (:mod:`eyecontrol.plant`).  Every function works on CasADi symbols
(SX, MX) and numbers alike.

**The series elastic element.**  Eq. (13) and Figure 7 put the linear
muscle's parallel ``F``, ``B``, ``K_LT`` (the contractile element) in series
with an elastic ``K_SE``.  :func:`linear_tension` takes the series element as
rigid, so that a muscle has one state; the ``"linear-se"`` plant keeps it
(:func:`series_tension`, :func:`series_shortening_rate`), with a second state
per muscle, the contractile element's shortening ``c``.  The tension then
lags the active state by ``B / (K_SE + K_LT)`` (22 ms shortening, 7.6 ms
lengthening with Enderle's values), and at rest it is the rigid model's
times ``K_SE / (K_SE + K_LT) = 0.80``: the same tension takes a larger drive.
"""

from __future__ import annotations

import casadi as ca

from .params import HillMuscleParams, LinearMuscleParams

__all__ = [
    "MUSCLE_MODELS",
    "ACTIVATION_BLEND_N",
    "VISCOSITY_BLEND_M_S",
    "activation_rate",
    "linear_tension",
    "linear_holding_drive",
    "SERIES_BLEND_N",
    "series_tension",
    "series_shortening_rate",
    "series_steady_tension",
    "series_rest_shortening",
    "series_holding_drive",
    "hill_force_length",
    "hill_force_velocity",
    "hill_passive",
    "hill_tension",
    "hill_holding_drive",
]

MUSCLE_MODELS = ("linear", "hill")
ACTIVATION_BLEND_N = 0.05  # width of the tau_act / tau_deact blend [N]
VISCOSITY_BLEND_M_S = 5e-3  # width of the B_AG / B_ANT blend [m/s]
SERIES_BLEND_N = 0.01  # the same blend on the net force of a contractile element in series [N]


def _blend(x: ca.SX, width: float) -> ca.SX:
    """Smooth step: 0 for x << -width, 1 for x >> width."""
    return 0.5 * (1 + ca.tanh(x / width))


def activation_rate(N: ca.SX, F: ca.SX, tau_act: float, tau_deact: float) -> ca.SX:
    """Active-state dynamics, eq. (15): ``(N - F) / tau``.

    Parameters
    ----------
    N : neural drive [N]; F : active-state tension [N].
    tau_act, tau_deact : time constants [s] for rising and falling tension.
    """
    w = _blend(N - F, ACTIVATION_BLEND_N)
    return (N - F) * (w / tau_act + (1 - w) / tau_deact)


def linear_tension(F: ca.SX, s: ca.SX, sdot: ca.SX, p: LinearMuscleParams) -> ca.SX:
    """Tension of the linear homeomorphic muscle, eq. (13), with a rigid tendon.

    ``f = F - K_LT s - B sdot`` (Bahill; Enderle, *Introduction to Biomedical
    Engineering*, ch. 13), where a shortening muscle (``sdot > 0``) has the
    agonist viscosity ``B_AG`` and a lengthening one ``B_ANT``: the asymmetry of
    the force-velocity relation, blended over ``VISCOSITY_BLEND_M_S``.  The
    series element ``K_SE`` is taken as rigid, so the muscle has one state.
    """
    w = _blend(sdot, VISCOSITY_BLEND_M_S)
    B = p.B_ANT + (p.B_AG - p.B_ANT) * w
    return F - p.K_LT * s - B * sdot


def linear_holding_drive(f: ca.SX, s: ca.SX, p: LinearMuscleParams) -> ca.SX:
    """Drive that holds tension ``f`` at rest with shortening ``s``: ``f + K_LT s``."""
    return f + p.K_LT * s


def series_tension(c: ca.SX, s: ca.SX, p: LinearMuscleParams) -> ca.SX:
    """Tension of the linear muscle with its series elastic element, eq. (13): ``f = K_SE (c - s)``.

    ``c`` is the contractile element's shortening (the parallel ``F``, ``B``,
    ``K_LT`` of Figure 7) and ``s`` the muscle's, so the series element is
    stretched by ``c - s``.
    """
    return p.K_SE * (c - s)


def series_shortening_rate(F: ca.SX, c: ca.SX, s: ca.SX, p: LinearMuscleParams) -> ca.SX:
    """``dc/dt`` of the contractile element, eq. (13): ``F - K_LT c - B dc/dt = K_SE (c - s)``.

    The viscosity is ``B_AG`` while the contractile element shortens and
    ``B_ANT`` while it lengthens, as in :func:`linear_tension`.  Its velocity has
    the sign of the net force ``D = F - K_LT c - K_SE (c - s)`` on it, so the
    switch is blended over ``D`` (``SERIES_BLEND_N``, about the rigid model's
    5 mm/s at these viscosities), which keeps the rate explicit.
    """
    D = F - p.K_LT * c - series_tension(c, s, p)
    B = p.B_ANT + (p.B_AG - p.B_ANT) * _blend(D, SERIES_BLEND_N)
    return D / B


def series_steady_tension(F: ca.SX, s: ca.SX, sdot: ca.SX, p: LinearMuscleParams) -> ca.SX:
    """The tension while the series element keeps its length (``dc/dt = ds/dt``): the rigid
    tension :func:`linear_tension` scaled by ``K_SE / (K_SE + K_LT)``."""
    return p.K_SE / (p.K_SE + p.K_LT) * linear_tension(F, s, sdot, p)


def series_rest_shortening(F: ca.SX, s: ca.SX, p: LinearMuscleParams) -> ca.SX:
    """The contractile element's shortening at rest: ``c = (F + K_SE s) / (K_SE + K_LT)``."""
    return (F + p.K_SE * s) / (p.K_SE + p.K_LT)


def series_holding_drive(f: ca.SX, s: ca.SX, p: LinearMuscleParams) -> ca.SX:
    """Drive that holds tension ``f`` at rest with shortening ``s`` through the series element:
    ``f (1 + K_LT / K_SE) + K_LT s``."""
    return f * (1 + p.K_LT / p.K_SE) + p.K_LT * s


def hill_force_length(l_norm: ca.SX, p: HillMuscleParams) -> ca.SX:
    """Gaussian active force-length relation (Thelen 2003): ``exp(-(l - 1)^2 / width)``."""
    return ca.exp(-((l_norm - 1) ** 2) / p.fl_width)


def hill_force_velocity(v_norm: ca.SX, p: HillMuscleParams) -> ca.SX:
    """Force-velocity relation; ``v_norm`` is lengthening speed in ``v_max l_opt`` units.

    Shortening (``v < 0``): Hill's hyperbola ``(1 + v) / (1 - v / A_f)`` (Thelen
    2003).  Lengthening: ``F_len - (F_len - 1) c / (c + v)``, rising to the
    eccentric plateau ``F_len``, with ``c`` chosen so that the slope is
    continuous at ``v = 0``.  The shortening branch is clipped at ``v = -1``
    (no tension beyond the maximum shortening speed).
    """
    c = (p.fv_flen - 1) / (1 + 1 / p.fv_af)
    vs = ca.fmax(v_norm, -1.0)
    shortening = (1 + vs) / (1 - vs / p.fv_af)
    vl = ca.fmax(v_norm, 0.0)
    lengthening = p.fv_flen - (p.fv_flen - 1) * c / (c + vl)
    return ca.if_else(v_norm < 0, shortening, lengthening)


def hill_passive(l_norm: ca.SX, p: HillMuscleParams) -> ca.SX:
    """Passive elasticity ``F_pe`` (Thelen 2003), zero at the optimal length.

    ``f_max (exp(k (l - 1) / e0) - 1) / (exp(k) - 1)``.  It is kept smooth below
    the optimal length, where it is slightly negative (at most
    ``f_max / (e^k - 1)``, 1.7 % of ``f_max``), rather than clamped with a kink at
    primary position.
    """
    return p.f_max * (ca.exp(p.pe_k * (l_norm - 1) / p.pe_strain) - 1) / (ca.exp(p.pe_k) - 1)


def hill_tension(F: ca.SX, s: ca.SX, sdot: ca.SX, p: HillMuscleParams) -> ca.SX:
    """Tendon force of the Hill-type muscle, eq. (11), with a rigid tendon.

    ``F_t = F f_l(l) f_v(ldot) + F_pe(l) + B_m ldot`` with the muscle length
    ``l = l_opt - s`` (optimal at primary position) and ``ldot = -sdot``.
    ``F`` [N] is the active-state tension ``a f_max``.
    """
    l_norm = (p.l_opt - s) / p.l_opt
    v_norm = -sdot / (p.v_max * p.l_opt)
    return F * hill_force_length(l_norm, p) * hill_force_velocity(v_norm, p) + hill_passive(l_norm, p) - p.B_m * sdot


def hill_holding_drive(f: ca.SX, s: ca.SX, p: HillMuscleParams) -> ca.SX:
    """Drive that holds tension ``f`` at rest with shortening ``s``: ``(f - F_pe) / f_l``."""
    l_norm = (p.l_opt - s) / p.l_opt
    return (f - hill_passive(l_norm, p)) / hill_force_length(l_norm, p)
