"""The saccade's cost: named costs, their parameters and sources, and the NLP terms they add.

:data:`COSTS` holds every cost by name; :func:`get_cost` returns one with
its parameters validated (against :data:`eyecontrol.limits.RANGES`).

- ``effort`` (the default): effort ``int w(t) sum_i N_i^2 dt`` with the
  late-effort weight ``w(t) = exp(c t / T) / mean(exp(c t / T))``, plus a
  linear cost of time, free duration.  A stand-in for signal-dependent noise
  (late drive costs accuracy), fitted to the human main sequence
  (:mod:`eyecontrol.saccade.solve` gives its weights and what they give).
- ``min-variance``: the variance of the eye's orientation over a fixation
  period after the saccade, caused by signal-dependent noise in the drives
  (Harris & Wolpert, "Signal-dependent noise determines motor planning",
  Nature 394:780, 1998), at a fixed duration: the human ``2.2 A + 21`` ms
  unless given, since the variance falls with every millisecond added and has
  no free-time optimum.  The noise model and its linearisation:
  :mod:`eyecontrol.saccade.variance`.
- ``min-variance+time``: the same variance plus, as in Shadmehr, Orban de
  Xivry, Xu-Wilson & Shih, "Temporal discounting of reward and the cost of
  time in motor control", J. Neurosci. 30:10507, 2010, a motor cost
  ``mu_F int sum F^2 dt + mu int sum N^2 dt`` (no time weight) on the
  muscles' active forces ``F`` (eq. 15; the squared muscle forces of static
  optimisation, Pedotti, Krishnan & Stark, Math. Biosci. 38:57, 1978) and,
  as Shadmehr et al., on the drives ``N``, and a cost of time
  ``lambda T_REF (T / T_REF)^e / (1 + beta T)``, with free duration: ``e = 1``
  and ``beta > 0`` is their hyperbolic discount of a reward, ``beta = 0`` a
  power of the duration; by default ``e = 1.5``, ``beta = 0``, a cost of time
  convex over short durations.  That is a fitted choice for this plant (the
  calibration below says why) and a departure from the literature: Berret &
  Jean, "Why don't we move slower?", J. Neurosci. 36:1056, 2016, inferred a
  concave (hyperbolic-like) cost of time from human saccades, and a
  sigmoidal one, convex only over its early part, from reaching.
  van Beers, "Saccadic eye movements minimize the consequences of motor
  noise", PLoS ONE 3:e2070, 2008, finds the duration from a constant noise
  instead.
- ``min-jerk``: the kinematic classic, ``int |d^2 omega / dt^2|^2 dt``
  (Flash & Hogan, "The coordination of arm movements", J. Neurosci. 5:1688,
  1985), at the human duration, for comparison.  An effort term picks,
  among the drives that move the eye the same way, the least-effort ones
  (the jerk depends on 3 of the 8 controls per interval of the four recti; without it the
  optimum is not unique).  At its default weight (1, about a fifth of the
  cost at 20 deg) the peak velocity stays within 2.5 % of the analytic
  minimum-jerk ``1.875 A / T`` at 5-40 deg and the peak at 0.49-0.50 of the
  duration; at 0.1 the 40 deg solve fails (IPOPT: Error_In_Step_Computation).

How a cost enters the NLP (the hook into :func:`eyecontrol.saccade.ocp.build_problem`):
each cost's :class:`CostTerms` give the NLP builder exactly three things,
and nothing else of the OCP depends on the cost:

1. ``stage(StepSymbols)``: the objective's term of one lifted RK4 step, with
   ``n_theta`` per-step parameters ``theta`` (:mod:`.assembly` puts its
   Hessian into each step's Lagrangian Hessian, so the cost's curvature
   lies in the banded blocks the steps already have);
2. ``step_weights(p, K, M)``: each step's weight and its ``theta``, as
   expressions of the NLP's parameter vector ``p``;
3. ``time_cost(T, p)``: the cost of time and its second derivative, the only
   Hessian entry outside the steps.

A cost whose parameters depend on the solution (``resolved``: the variance
costs, whose noise weights are recomputed from each solution) also gets a
warm-start solver of the same NLP.  No cost needs extra states.  The
``exp(c t / T)`` weight belongs to ``effort`` alone: the variance costs'
weights are the noise sensitivities of the trajectory, nothing else.

Several eyes (binocular saccades): the NLP is the eyes' single-eye NLPs
side by side, and so is the cost: each eye's terms are the single-eye
terms, on the parameters :meth:`CostTerms.eye_params` picks for that eye
from ``p = [shared (n_global), eye 1's own, eye 2's own, ...]``; the cost
is the sum of the eyes' costs, the cost of time included for each eye.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import ClassVar

import casadi as ca
import numpy as np

from ..errors import InvalidInput
from ..limits import check
from .assembly import StepSymbols

__all__ = [
    "COSTS",
    "DEFAULT_COST",
    "DEFAULT_WEIGHTS",
    "VARIANCE_REF_RAD2",
    "Parameter",
    "CostTerms",
    "EffortTerms",
    "VarianceTerms",
    "JerkTerms",
    "SaccadeCost",
    "get_cost",
]

VARIANCE_REF_RAD2 = math.radians(1.0) ** 2  # the variance costs are measured in deg^2
DEFAULT_COST = "effort"
# The effort cost's defaults (their reasons: eyecontrol.saccade.solve).
DEFAULT_WEIGHTS: dict[str, float] = {"late_growth": 0.5, "time_weight": 0.24, "time_exponent": 1.0}


# ----------------------------------------------------------------------------- NLP terms

@dataclass(frozen=True)
class CostTerms:
    """What a cost adds to one eye's NLP (see the module docstring); one class per kind, hashable."""

    kind: ClassVar[str] = ""
    n_global: ClassVar[int] = 0  # leading entries of p that are not per-step parameters
    resolved: ClassVar[bool] = False  # solved again and again (a fixed point): the build adds a warm-start solver
    mesh: ClassVar[str] = "uniform"  # where the control intervals lie in the duration (:mod:`.mesh`)

    @property
    def n_theta(self) -> int:
        """Per-step parameters of :meth:`stage`."""
        return 0

    def n_own(self, n_steps: int) -> int:
        """Entries of ``p`` that are each eye's own, for ``n_steps`` lifted steps."""
        return self.n_theta * n_steps

    def for_muscles(self, n_muscles: int) -> "CostTerms":
        """The same terms for a plant of ``n_muscles`` muscles: themselves, unless their per-step parameters
        are per muscle (:class:`VarianceTerms`)."""
        return self

    def n_params(self, n_steps: int, n_eyes: int = 1) -> int:
        """Length of the NLP's parameter vector ``p`` for ``n_steps`` lifted steps and ``n_eyes`` eyes."""
        return self.n_global + n_eyes * self.n_own(n_steps)

    def eye_params(self, p: ca.MX, eye: int, n_steps: int) -> ca.MX:
        """Eye ``eye``'s parameters: the shared ones, then its own (the layout of one eye's ``p``)."""
        m, g = self.n_own(n_steps), self.n_global
        return ca.vertcat(p[:g], p[g + eye * m:g + (eye + 1) * m])

    def join_params(self, per_eye: list[np.ndarray]) -> np.ndarray:
        """The NLP's ``p`` from each eye's own ``p`` (:meth:`SaccadeCost.nlp_parameters`); shared from the first."""
        return np.concatenate([per_eye[0][:self.n_global]] + [np.asarray(q)[self.n_global:] for q in per_eye])

    def stage(self, s: StepSymbols) -> ca.SX:
        raise NotImplementedError

    def step_weights(self, p: ca.MX, intervals: int, substeps: int) -> tuple[ca.MX, ca.MX | None]:
        """``(weights (1 x S), theta (n_theta x S) or None)`` of the ``S = K M`` steps."""
        n = intervals * substeps
        theta = ca.reshape(p[self.n_global:], self.n_theta, n) if self.n_theta else None
        return ca.MX.ones(1, n), theta

    def time_cost(self, Ts: ca.MX, p: ca.MX) -> tuple[ca.MX, ca.MX]:
        """``(cost of time, its second derivative in Ts)`` at the scaled duration ``Ts``."""
        return ca.MX(0), ca.MX(0)


def _discounted_time_cost(Ts: ca.MX, weight: ca.MX, rate: ca.MX, exponent: ca.MX) -> tuple[ca.MX, ca.MX]:
    """``weight Ts^exponent / (1 + rate Ts)`` and its second derivative in ``Ts``: with ``exponent = 1`` a
    reward ``weight / rate`` discounted hyperbolically, with ``rate = 0`` a power of the duration."""
    t, w, b, e = (ca.SX.sym(n) for n in ("t", "w", "b", "e"))
    c = w * t ** e / (1 + b * t)
    f = ca.Function("time_cost", [t, w, b, e], [c, ca.hessian(c, t)[0]])
    return f(Ts, weight, rate, exponent)


def _power_time_cost(Ts: ca.MX, weight: ca.MX, exponent: ca.MX) -> tuple[ca.MX, ca.MX]:
    """``weight Ts^exponent`` and its second derivative."""
    return weight * Ts ** exponent, weight * exponent * (exponent - 1) * Ts ** (exponent - 2)


@dataclass(frozen=True)
class EffortTerms(CostTerms):
    """Effort with the late-effort weight, plus ``lambda Ts^p``; ``p = [c, lambda, p]``.

    The step Functions build this cost's stage themselves, as in every build
    before the cost library (``terms=None`` in :mod:`.assembly`), so that its
    compiled code, and its answers, are unchanged.
    """

    kind: ClassVar[str] = "effort"
    n_global: ClassVar[int] = 3

    def stage(self, s: StepSymbols) -> ca.SX:
        return s.h / (3 * s.t_ref) * ca.sum1(s.n0 * s.n0 + s.n0 * s.n1 + s.n1 * s.n1)

    def step_weights(self, p: ca.MX, intervals: int, substeps: int) -> tuple[ca.MX, None]:
        tau = (np.arange(intervals) + 0.5) / intervals
        wk = ca.exp(p[0] * ca.DM(tau).T)
        wk = wk / ca.sum2(wk) * intervals
        return wk[:, np.repeat(np.arange(intervals), substeps).tolist()], None

    def time_cost(self, Ts: ca.MX, p: ca.MX) -> tuple[ca.MX, ca.MX]:
        return _power_time_cost(Ts, p[1], p[2])


@dataclass(frozen=True)
class VarianceTerms(CostTerms):
    """Noise-weighted squared drives and a motor cost on the drives and the active forces,
    ``sum_i (s_i exp(r_i (Ts - Ts0)) + mu) int N_i^2 dt + mu_F sum_i int F_i^2 dt``, plus the cost of
    time ``lambda Ts^e / (1 + b Ts)``; with ``jerk``, also ``nu int |d^2 omega / dt^2|^2 dt``.

    ``p = [lambda, b, e, theta_0, theta_1, ...]`` with, per step, ``theta =
    [s (N), r (N), Ts0, mu, mu_F(, nu)]`` for the plant's ``N`` muscles (``muscles``, 4
    for the paper's recti): the noise weights of the drives at the duration
    ``Ts0`` and their logarithmic slopes in the duration
    (:func:`eyecontrol.saccade.variance.noise_weights`), in units of
    ``VARIANCE_REF_RAD2 / (N^2 T_REF)`` and ``1 / T_REF``, and the motor cost's
    weights ``mu`` and ``mu_F`` in the same units (``min-variance`` has both 0), and
    with ``jerk`` the jerk's ``nu`` over the minimum-jerk value.

    The jerk term leaves out the first step, as the kink measure
    (:func:`eyecontrol.saccade.measures.acceleration_jump`) leaves out the
    first transition: the saccade starts with a jump in the drives (the
    agonist's pulse, the antagonist silenced), which this plant's 0.3 ms
    mechanics pass to the acceleration within that step; counted, it would
    be penalised like a kink, and the antagonist would fade instead of
    falling silent.  Every later step's jerk counts, so the drives do not
    jump again, and at the landing they meet the holding drives smoothly.

    The exponential keeps every weight positive while matching the weight and
    its derivative in the duration at ``Ts0``, so a fixed point of the weights is
    stationary in the duration for the variance itself.  ``b = 0`` is a power of
    the duration (linear for ``e = 1``).  The active state ``F`` (eq. 15, the
    states ``x[7:7+N]``) is linear in time over a step (the split controls are
    constant), so ``int_step F^2 dt`` is exact by Simpson's rule, as for the drives.
    """

    kind: ClassVar[str] = "variance"
    n_global: ClassVar[int] = 3
    resolved: ClassVar[bool] = True
    mesh: ClassVar[str] = "landing"
    jerk: bool = False  # its own build: without it the NLP is exactly the one before the jerk term
    muscles: int = 4  # the plant's muscles N: theta holds N noise weights and N slopes

    @property
    def n_theta(self) -> int:
        return 2 * self.muscles + (4 if self.jerk else 3)

    def for_muscles(self, n_muscles: int) -> "VarianceTerms":
        return self if n_muscles == self.muscles else replace(self, muscles=int(n_muscles))

    def stage(self, s: StepSymbols) -> ca.SX:
        n = self.muscles  # with the four recti: theta[:4], theta[4:8], theta[8], ... as always
        w = s.theta[:n] * ca.exp(s.theta[n:2 * n] * (s.Ts - s.theta[2 * n])) + s.theta[2 * n + 1]
        f0, f1 = s.x[7:7 + n], s.x1[7:7 + n]  # the active states at the step's ends
        forces = s.h / (3 * s.t_ref) * ca.sum1(f0 * f0 + f0 * f1 + f1 * f1)
        cost = ca.dot(w, s.drive_squares()) + s.theta[2 * n + 2] * forces
        return cost + s.theta[2 * n + 3] * _mean_jerk_squared(s) if self.jerk else cost

    def time_cost(self, Ts: ca.MX, p: ca.MX) -> tuple[ca.MX, ca.MX]:
        return _discounted_time_cost(Ts, p[0], p[1], p[2])


@dataclass(frozen=True)
class JerkTerms(CostTerms):
    """``a int |jerk|^2 dt + b int sum N^2 dt / T_REF``, ``p = [a, b]``.

    Each step contributes its mean angular jerk squared times its length,
    ``|omega_dot(x1) - omega_dot(x0)|^2 / h`` (``omega_dot`` from the ODE: the
    mechanics depend on the state only), which converges to ``int |jerk|^2 dt``
    under refinement.  The exact jerk ``(d omega_dot / dx) dx/dt`` would put
    third derivatives of the ODE into the step's Hessian, whose generated code
    is then too large to compile.
    """

    kind: ClassVar[str] = "jerk"

    @property
    def n_theta(self) -> int:
        return 2

    def n_own(self, n_steps: int) -> int:
        return 2  # each eye's (a, b): a depends on its amplitude

    def step_weights(self, p: ca.MX, intervals: int, substeps: int) -> tuple[ca.MX, ca.MX]:
        n = intervals * substeps
        return ca.MX.ones(1, n), ca.repmat(p, 1, n)

    def stage(self, s: StepSymbols) -> ca.SX:
        return s.theta[0] * _mean_jerk_squared(s) + s.theta[1] * ca.sum1(s.drive_squares())


def _mean_jerk_squared(s: StepSymbols) -> ca.SX:
    """The step's mean angular jerk squared times its length, ``|omega_dot(x1) - omega_dot(x0)|^2 / h``
    (:class:`JerkTerms` says why)."""
    a0, a1 = s.rate(s.x, s.u), s.rate(s.x1, s.u)
    return ca.sumsqr(a1[4:7] - a0[4:7]) / s.h


def _per_min_jerk(amplitude: float, duration: float) -> float:
    """``T^5 / (720 A^2)``, one over ``int |jerk|^2 dt`` of the minimum-jerk rotation by ``amplitude`` in
    ``duration``: the jerk term's normalisation."""
    return duration ** 5 / (720.0 * amplitude ** 2)


# ----------------------------------------------------------------------------- named costs

@dataclass(frozen=True)
class Parameter:
    """One parameter of a cost: default, unit, range key in ``limits.RANGES`` and meaning."""

    name: str
    default: float
    unit: str
    limit: str
    doc: str


@dataclass(frozen=True)
class SaccadeCost:
    """A named cost with its parameter values (see the module docstring).

    Attributes
    ----------
    values : the parameters, validated; :attr:`parameters` lists them.
    given : the names of the parameters that were given (:func:`get_cost`'s ``weights``), the
        others being defaults; not part of the cost's identity (``==``).  A default that is
        calibrated per plant (the effort's ``time_weight`` for a plant other than the paper's,
        :func:`eyecontrol.saccade.solve.plant_time_weight`) is replaced only when not given.
    """

    values: Mapping[str, float] = field(default_factory=dict)
    given: frozenset[str] = field(default=frozenset(), compare=False)
    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    citation: ClassVar[str] = ""
    terms_class: ClassVar[type[CostTerms]] = CostTerms
    free_time: ClassVar[bool] = True  # its duration is free unless one is given
    fixed_point: ClassVar[bool] = False  # its NLP parameters depend on the solution (noise weights)
    parameters: ClassVar[tuple[Parameter, ...]] = ()

    def terms(self) -> CostTerms:
        return self.terms_class()

    def describe(self) -> dict:
        """Name, parameters and source, for JSON and the documentation."""
        return {"name": self.name, "parameters": dict(self.values), "summary": self.summary,
                "citation": self.citation}

    def nlp_parameters(self, amplitude: float, duration: float, t_ref: float, noise=None) -> np.ndarray:
        """The NLP's parameter vector ``p`` (see the cost's :class:`CostTerms`).

        ``amplitude`` [rad] and ``duration`` [s] are the saccade's (the
        duration fixed, or the guess in free time); ``noise`` the current
        :class:`eyecontrol.saccade.variance.NoiseWeights` of a fixed-point cost.
        One eye's ``p``; :meth:`CostTerms.join_params` makes several eyes' one.
        """
        raise NotImplementedError

    @classmethod
    def validated(cls, weights: Mapping[str, float] | None) -> dict[str, float]:
        """The defaults with ``weights`` over them, each inside its ``RANGES`` entry."""
        out = {p.name: p.default for p in cls.parameters}
        limits = {p.name: p.limit for p in cls.parameters}
        for key, value in _mapping(weights).items():
            if key not in out:
                raise InvalidInput(f"unknown parameter {key!r} of the {cls.name} cost; expected some of "
                                   f"{sorted(out)}")
            out[key] = check(limits[key], value, key)
        return out


def _mapping(weights: Mapping[str, float] | None) -> Mapping[str, float]:
    if weights is not None and not isinstance(weights, Mapping):
        raise InvalidInput(f"weights must be a mapping of cost weights or None, got {type(weights).__name__}")
    return weights or {}


@dataclass(frozen=True)
class EffortCost(SaccadeCost):
    name: ClassVar[str] = "effort"
    summary: ClassVar[str] = ("effort int w(t) sum N^2 dt, w = exp(c t/T) normalised, plus a linear cost of "
                              "time; free duration")
    citation: ClassVar[str] = ("cost of time: Harris & Wolpert 2006, J. Neurosci. 26:3642; Shadmehr et al. 2010, "
                               "J. Neurosci. 30:10507")
    terms_class: ClassVar[type[CostTerms]] = EffortTerms
    parameters: ClassVar[tuple[Parameter, ...]] = (
        Parameter("late_growth", DEFAULT_WEIGHTS["late_growth"], "", "late_growth", "c of the weight exp(c t / T)"),
        Parameter("time_weight", DEFAULT_WEIGHTS["time_weight"], "N^2", "time_weight",
                  "lambda of lambda (T / 0.1 s)^p, in the effort's units"),
        Parameter("time_exponent", DEFAULT_WEIGHTS["time_exponent"], "", "time_exponent",
                  "p of lambda (T / 0.1 s)^p"),
    )

    @classmethod
    def validated(cls, weights: Mapping[str, float] | None) -> dict[str, float]:
        """:data:`DEFAULT_WEIGHTS` with ``weights`` over them, each inside ``RANGES``."""
        out = dict(DEFAULT_WEIGHTS)
        for key, value in _mapping(weights).items():
            if key not in out:
                raise InvalidInput(f"unknown cost weight {key!r}; expected some of {sorted(out)}")
            out[key] = check(key, value)
        return out

    def nlp_parameters(self, amplitude: float, duration: float, t_ref: float, noise=None) -> np.ndarray:
        v = self.values
        return np.array([v["late_growth"], v["time_weight"], v["time_exponent"]])


# Calibration of the variance costs (eyecontrol.saccade.variance has the model):
# - NOISE_CONSTANT k [s^0.5]: a drive N carries white noise of intensity (k N)^2, so over a
#   10 ms window its relative SD is k / sqrt(0.01 s).  It scales the variance by k^2 and does
#   not move a fixed-duration optimum; with the cost of time it sets the exchange rate.
#   Chosen so that the motor-noise SD of saccade endpoints is a few percent of the amplitude:
#   endpoint SDs are 5-6 % of the amplitude (Kowler & Blaser 1995, Vision Res. 35:1741), and
#   noise in the motor command explains a little less than half of that variance (van Beers
#   2007, J. Neurosci. 27:8757).  With k = 0.01 the min-variance+time saccades have endpoint SDs
#   (over the 10 ms window) of 6.5, 4.9, 3.9 and 3.4 % of 5, 10, 20 and 40 deg.
# - FIXATION_S: both variance costs average the positional variance over the first 10 ms of
#   fixation, the landing's variance (van Beers 2008, PLoS ONE 3:e2070, finds saccades minimise the
#   endpoint variance); until 2026-12-24 it was 50 ms, about a quarter of a typical intersaccadic
#   fixation (200-300 ms).  A longer window weighs the plant's 60 ms slow drift after the landing,
#   which the late drive controls and the early drive hardly does, and makes small saccades too
#   symmetric: with the motor cost below, the 5 deg acceleration fraction is 0.40-0.418 for every
#   window of 15-50 ms tried, 0.42-0.44 with 10 ms.
# - The rest of min-variance+time follows Shadmehr et al. 2010's cost: beside the variance, a motor
#   cost and a cost of time.  With the variance alone and a linear cost of time the durations
#   cannot follow 2.2 A + 21 ms: the variance's marginal saving -dV/dT at the human durations is
#   3.9, 6.0, 7.4, 7.9 and 7.6 deg^2/s at 5, 10, 20, 30 and 40 deg (measured, 50 ms fixation,
#   k = 0.01), so 8 deg^2/s leaves 5 and 10 deg 18 % and 10 % short; and, the plant forgetting
#   early noise (its 60 ms slow mode), large saccades are driven hard at the start (40 deg:
#   991 deg/s, peak at 12 % of the duration, no saturation of the peak velocity).
# - FORCE_WEIGHT mu_F and EFFORT_WEIGHT mu [deg^2 per N^2 0.1 s]: the motor cost
#   mu_F int sum F^2 dt + mu int sum N^2 dt, on the muscles' active forces F (eq. 15; Pedotti,
#   Krishnan & Stark 1978, Math. Biosci. 38:57, static optimisation's squared muscle forces) and on
#   the drives N (Shadmehr et al.).  The force lags the drive by the activation time constant, so
#   the F^2 term saturates the peak velocity by holding the force down without spreading the
#   drive's early pulse; the N^2 term, small, smooths the landing.  Measured at the defaults (50
#   intervals on the landing mesh, horizontal, 5/10/20/40 deg): acceleration fractions 0.434, 0.324,
#   0.247, 0.219; peak velocities 210, 282, 393, 512 deg/s (slopes 14.3, 11.1, 6.0 deg/s per deg); the
#   agonist's pulse 3.28, 2.55, 1.99, 1.51 times its holding drive, in the first interval; jerk-index
#   growth 50 -> 100 intervals 2.00, 1.17, 1.02 at 5, 20, 40 deg and 100 -> 200 1.68, 3.27, 2.50
#   (the bound is 1.5; below, the landing); refinement moves the 20 deg peak velocity by 0.21 % and
#   the 40 deg one by 0.53 %.
#   The numbers that follow, up to the refinement, were measured on the uniform mesh.  The motor
#   cost on N^2 alone (mu = 1.2, 50 ms window, the earlier default) spread the 40 deg drive into a late ramp (1.38x
#   at 47 % of the duration) and made the 40 deg profile more symmetric than the 20 deg one
#   (0.424, 0.359, 0.316, 0.324).  Against the 10 ms window the F^2 and N^2 terms pull opposite
#   ways at 40 deg: a larger mu_F smooths its landing (jerk-index growth 2.10, 1.67, 1.49, 1.45 at
#   mu_F = 0.4, 1, 1.5, 2, mu = 0.2) but makes its profile turn over (acceleration fraction 0.40 at
#   2); a larger mu spreads its pulse (1.48x at mu = 0.3, mu_F = 0.4).  With a 30-50 ms window the
#   40 deg landing is smooth (1.16-1.33) but the 5 deg acceleration fraction is 0.40-0.41.
# - TIME_WEIGHT lambda [deg^2/s] and TIME_EXPONENT e: the cost of time lambda T_REF (T / T_REF)^e,
#   which grows faster than linearly over short durations (e = 1.5).  A departure: Berret & Jean
#   2016 (J. Neurosci. 36:1056) inferred a concave cost of time from saccades (sigmoidal, convex at
#   first, from reaching); this plant's 60 ms slow mode needs the convex one.  lambda = 8.0 with
#   e = 1.5 places 5-40 deg at -1.3, +8.9, +7.0, -8.7 % of 2.2 A + 21 ms on the landing mesh (-0.9,
#   +9.2, +7.3, -8.6 % on the uniform one it was fitted on; one constant for every amplitude).
#   The durations move the landings: a shorter 5 deg saccade kinks (jerk-index growth 1.35 at
#   lambda 8.5, -2.4 %; 1.81 at lambda 9, e 1.3, -6.0 %), a longer 40 deg one a little more (1.49
#   at -5.4 %, 1.47 at -11.1 %); lambda 8.5 puts 40 deg at -9.9 %, lambda 8.7 with e = 1.4 gives
#   -4.2, +6.3, +5.8, -8.9 % with a 5 deg growth of 1.40.
# - DISCOUNT_RATE beta [1/s]: Shadmehr et al.'s hyperbolic discount of the reward lambda / beta,
#   lambda T / (1 + beta T).  Its marginal cost falls with the duration, which lengthens long saccades
#   more than short ones: with the earlier motor cost (N^2, mu 1.2, 50 ms window), at beta = 1.5 1/s
#   (lambda 7.2) 10 deg came out 10.7 % long while 40 deg was 4.9 % short, so the default is 0 (no
#   discount over a saccade's 30-110 ms).
# - Tried and not adopted (2026-12-24, 50 intervals, 5/10/20/40 deg): F^2 alone (mu 1.2, 10 ms
#   window, lambda 8, e 1.3) meets the monotone skew and the pulse but brakes abruptly at the
#   landing (jerk-index growth 1.83 and 2.08 at 5 and 40 deg); with N^2 alone and a 10 ms window
#   the pulse and skew pass only for mu = 0.3-0.4, where the peak velocity barely saturates (40 deg:
#   690-724 deg/s); a cost on the force's rate (N - F)^2 flattens the pulse; a drive ceiling
#   (1.5-1.7 N) flattens the 40 deg acceleration, and the skew stops falling.
#   The angular jerk, jerk_weight nu (off by default; the first step left out), against the brake at
#   the landing (below).  At the other defaults nu = 0.003 and 0.03 bring the speed at 0.95 T from
#   0.31-0.51 of the peak to 0.15-0.20 and 0.06-0.09, but from nu = 0.0003 the 40 deg pulse is a ramp
#   (1.34-1.39x at half the duration) and 10 deg runs 12-19 % long.  Counting the first step as
#   well, the onset's jump becomes the kink and, on a mesh fine at the onset, the 5 deg antagonist
#   fades (0.66 of its holding drive after the first interval).  Refitted (random and local search,
#   about 300 sets on 50 intervals): nu 0.018, lambda 11.1, e 1.36, mu 0.095, mu_F 0.29, a 19.7 ms
#   window meet every acceptance number on 50 intervals (durations -6.4 to +0.9 %, acceleration
#   fractions 0.436, 0.363, 0.297, 0.292, pulses 3.62-1.57x, speed at 0.95 T 0.04-0.07) and the jerk
#   index converges (growth 1.07-1.10, then at most 1.07), but 50 -> 100 moves the 20 deg duration by
#   1.12 %, the peak velocities are 259, 350, 493, 606, 702 deg/s at 5-40 deg (humans: 455 +- 67 at
#   30 deg), the 40 deg pulse peaks at 0.27 T, and the 5 deg pulse grows with the grid (3.62, 4.03,
#   5.91x on 50, 100, 200 intervals).  Not adopted as the default: it trades the landing for the
#   refinement and the peak velocities, and it is a tuned blend of two costs.
#   A lag between the active state and the force, dG/dt = (F - G) / tau_G with the tension taken
#   from G (a third pole, as Robinson's plant has; a departure from eqs. 10 and 15, tried on a
#   scratch branch at the other defaults, 5/10/20/40 deg on 50-200 intervals): tau_G = 5 ms brings
#   the speed at 0.95 T to 0.09, 0.14, 0.21, 0.32 of the peak (10 ms: 0.07-0.25), but the plan then
#   brakes with the drives: the agonist's active state falls below its holding level and its
#   largest drive is an end burst at 0.98-1.00 T (2.3-6.7x its holding drive), the antagonist
#   fires at 5-8x its holding drive, the jerk index still grows 1.3-1.9x per halving at 10-40 deg,
#   and 5-10 deg run 21-40 % long.  With 1-2 ms the landing keeps its brake (0.12-0.49 at 0.95 T)
#   and the index grows up to 2.2x.
#   The series elastic element of eq. 13 (muscle "linear-se") is such a pole, the paper's own: at
#   these defaults the jerk index converges (1.01-1.21 per halving, 50-200 intervals, 5-40 deg) and
#   the speed at 0.95 T is 0.09-0.37 of the peak, but the acceleration fractions are 0.59, 0.46,
#   0.40, 0.46 (5/10/20/40 deg; the tension rises through B_AG, 22 ms, and falls through B_ANT,
#   7.6 ms) and 5-20 deg run 27-36 % long.  Refitted (about 40 random sets, 50 intervals), 20 and
#   40 deg come right (0.42, 0.35) but 5 deg never below 0.506 (best lambda 16.2, e 1.35, mu 0.51,
#   mu_F 0.36, 10 ms: 0.59, 0.55, 0.42, 0.35, 5-10 deg 14 % long; its 40 deg jerk index grows 1.59x
#   from 50 to 100 intervals, where an agonist end burst appears), and the antagonist's braking
#   drive grows with the grid (5 deg: 12, 22, 27x its holding drive on 50, 100, 200 intervals).
# - The refinement (50 -> 100 intervals) and the landing mesh.  On a uniform mesh the 40 deg peak
#   velocity is 518.9, 512.1, 509.3 and 508.7 deg/s on 50, 100, 200 and 400 intervals (1.32 % from 50
#   to 100; 20 deg: 0.91 %).  The cause is the landing: the agonist holds its active state until the
#   last ~5 % of the duration, then the eye stops within ~4 ms (eyecontrol.saccade.mesh).  Tying
#   the controls pairwise in the last 4 % of a 100-interval solve reproduces the 50-interval peak
#   (518.7); tying them anywhere else moves it by at most 0.05 %.  The constant split controls'
#   sawtooth (the drive follows F within an interval: 0.19 of the drive range at 40 deg, 50
#   intervals) is not it: a zero-order hold on the drive (split controls that decay with tau_act and
#   tau_deact, so that N is constant and F is eq. (15)'s exact response) has no sawtooth and moves the
#   peak by 1.41 %.  Nor is the fixation window (1.09 % at 30 ms, 1.10 % at 50 ms) or mu (1.37-1.52 %
#   at mu = 0.3-0.6).  The variance costs therefore use the landing mesh, a quarter of the intervals in
#   the last tenth of the duration: 50 -> 100 intervals then moves the 40 deg peak velocity by
#   0.53 %, 20 deg by 0.21 %, 5 deg by 0.17 % (2026-12-24).  What the finer landing shows: the eye
#   stops with a last agonist burst in a layer that thins with the grid, at every amplitude and on
#   either mesh, so the jerk index grows under refinement (5, 20, 40 deg on 50, 100, 200, 400 uniform
#   intervals: 8.3, 10.8, 36.6, 75.4; 29.4, 32.6, 36.0, 112.6; 37.4, 55.3, 54.1, 99.4; the final
#   agonist drive at 20 deg 0.55, 0.59, 0.91, 1.16 N).  The kink check from 50 to 100 intervals
#   passed on the uniform mesh because neither grid sees that layer; on the landing mesh it fails at
#   5 deg (growth 2.00), and the same layer is there with a 50 ms window (5 deg: 7.9, 23.0, 38.7, 75.9).
#   Why the burst: the noise weights peak at about 0.8 T and fall to a third of that by T (20 deg, 100
#   intervals: the lateral rectus' 0.99 at 0.80 T, 0.58 at 0.95 T, 0.33 at T), since noise just before
#   the landing has only the fixation window left to move the eye; so the plan puts the drive that the
#   landing needs into its last instants, where noise is cheapest.  Freeing the final active states by
#   +-0.01 N (a scratch test) removes the burst, but the eye then lands with 70-80 % of its peak
#   deceleration and the index still grows (5 deg: 9.8, 11.0, 28.2, 57.6), at 400 intervals most at the
#   onset: with this plant's 0.3 ms mechanics a jump in the drive is a jump in the acceleration.
#   The brake itself does not depend on the grid: the eye still moves at 0.31, 0.49, 0.51 of its peak
#   speed at 0.95 T at 5, 20, 40 deg on 50-400 intervals (effort: 0.20, 0.42, 0.54), and the
#   deceleration peaks at 0.98-0.99 T; the 100 -> 200 check sees it at 20 and 40 deg too.  A longer
#   fixation window keeps it (speed at 0.95 T at 5, 10, 20, 40 deg: 50 ms 0.23, 0.36, 0.41, 0.53;
#   100 ms 0.20, 0.32, 0.46, 0.60; 200 ms 0.17, 0.28, 0.48, 0.68) and shortens large saccades
#   (40 deg: -15, -21, -27 %).
NOISE_CONSTANT = 0.01
FIXATION_S = 0.01
TIME_WEIGHT_DEG2_S = 8.0
DISCOUNT_RATE_1_S = 0.0
TIME_EXPONENT = 1.5
EFFORT_WEIGHT = 0.2
FORCE_WEIGHT = 1.5

_NOISE = Parameter("noise_constant", NOISE_CONSTANT, "s^0.5", "noise_constant",
                   "k: the drive N carries white noise of intensity (k N)^2")
_FIXATION = Parameter("fixation_s", FIXATION_S, "s", "fixation_period",
                      "length of the post-saccadic period whose mean positional variance is minimised")


@dataclass(frozen=True)
class MinVarianceCost(SaccadeCost):
    name: ClassVar[str] = "min-variance"
    summary: ClassVar[str] = ("variance of the orientation over a post-saccadic fixation period under "
                              "signal-dependent noise in the drives; fixed duration (2.2 A + 21 ms unless given)")
    citation: ClassVar[str] = "Harris & Wolpert 1998, Nature 394:780"
    terms_class: ClassVar[type[CostTerms]] = VarianceTerms
    free_time: ClassVar[bool] = False
    fixed_point: ClassVar[bool] = True
    parameters: ClassVar[tuple[Parameter, ...]] = (_NOISE, _FIXATION)

    def nlp_parameters(self, amplitude: float, duration: float, t_ref: float, noise=None) -> np.ndarray:
        if noise is None:
            raise InvalidInput(f"the {self.name} cost needs the noise weights of a trajectory")
        v = self.values
        s = noise.weights * t_ref / VARIANCE_REF_RAD2  # (S, N)
        r = noise.d_weights_dT / np.maximum(noise.weights, np.finfo(float).tiny) * t_ref
        ts0 = np.full((s.shape[0], 1), noise.duration_s / t_ref)
        mu = np.full((s.shape[0], 2), [v.get("effort_weight", 0.0), v.get("force_weight", 0.0)])
        if self.terms().jerk:  # over the minimum-jerk value at the human duration, fixed as T varies
            from .solve import reference_duration  # here: solve imports this module

            nu = np.full((s.shape[0], 1), v["jerk_weight"] * _per_min_jerk(amplitude, reference_duration(amplitude)))
            nu[0] = 0.0  # the onset's jump is free (VarianceTerms)
            mu = np.hstack([mu, nu])
        theta = np.hstack([s, r, ts0, mu])  # (S, n_theta): column-major (n_theta x S) when ravelled
        lam = v.get("time_weight", 0.0) * t_ref  # deg^2/s * T -> VARIANCE_REF units at Ts = T / T_REF
        return np.concatenate([[lam, v.get("discount_rate", 0.0) * t_ref, v.get("time_exponent", 1.0)],
                               theta.ravel()])


@dataclass(frozen=True)
class MinVarianceTimeCost(MinVarianceCost):
    name: ClassVar[str] = "min-variance+time"
    summary: ClassVar[str] = ("min-variance plus a motor cost mu_F int sum F^2 dt + mu int sum N^2 dt on the "
                              "muscles' active forces and drives and a cost of time lambda T^e / (1 + beta T) "
                              "(Shadmehr et al. 2010); free duration")
    citation: ClassVar[str] = ("Harris & Wolpert 1998, Nature 394:780; motor cost and cost of time: Shadmehr et al. "
                               "2010, J. Neurosci. 30:10507, the force term as in Pedotti et al. 1978, Math. "
                               "Biosci. 38:57; the convex power of time is fitted to the human main "
                               "sequence, unlike the concave cost of time Berret & Jean 2016 (J. Neurosci. "
                               "36:1056) inferred from saccades")
    free_time: ClassVar[bool] = True
    parameters: ClassVar[tuple[Parameter, ...]] = (
        _NOISE, _FIXATION,
        Parameter("time_weight", TIME_WEIGHT_DEG2_S, "deg^2/s", "variance_time_weight",
                  "lambda: the scale of the cost of time lambda T_REF (T / T_REF)^e / (1 + beta T), in deg^2 of "
                  "variance (with e = 1, beta = 0: the variance that a second of flight is worth)"),
        Parameter("discount_rate", DISCOUNT_RATE_1_S, "1/s", "discount_rate",
                  "beta: the hyperbolic discount rate (with e = 1, of the reward lambda / beta; 0: no discount)"),
        Parameter("time_exponent", TIME_EXPONENT, "", "time_exponent",
                  "e of lambda T_REF (T / T_REF)^e / (1 + beta T), T_REF = 0.1 s"),
        Parameter("effort_weight", EFFORT_WEIGHT, "deg^2/N^2", "variance_effort_weight",
                  "mu: the motor cost mu int sum N^2 dt / 0.1 s beside the variance [deg^2]"),
        Parameter("force_weight", FORCE_WEIGHT, "deg^2/N^2", "variance_force_weight",
                  "mu_F: the motor cost mu_F int sum F^2 dt / 0.1 s on the muscles' active forces F beside "
                  "the variance [deg^2]"),
        Parameter("jerk_weight", 0.0, "deg^2", "variance_jerk_weight",
                  "nu: nu int |d^2 omega/dt^2|^2 dt over the minimum-jerk value 720 A^2 / T_h^5 at the human "
                  "duration T_h = 2.2 A + 21 ms, beside the variance [deg^2]; 0 (default): none"),
    )

    def terms(self) -> CostTerms:
        return VarianceTerms(jerk=self.values.get("jerk_weight", 0.0) > 0)


@dataclass(frozen=True)
class MinJerkCost(SaccadeCost):
    name: ClassVar[str] = "min-jerk"
    summary: ClassVar[str] = ("angular jerk int |d^2 omega/dt^2|^2 dt (plus a small effort term); fixed "
                              "duration (2.2 A + 21 ms unless given)")
    citation: ClassVar[str] = "Flash & Hogan 1985, J. Neurosci. 5:1688"
    terms_class: ClassVar[type[CostTerms]] = JerkTerms
    free_time: ClassVar[bool] = False
    parameters: ClassVar[tuple[Parameter, ...]] = (
        Parameter("effort_weight", 1.0, "", "effort_weight",
                  "weight of the effort int sum N^2 dt / 0.1 s [N^2] against the normalised jerk"),
    )

    def nlp_parameters(self, amplitude: float, duration: float, t_ref: float, noise=None) -> np.ndarray:
        # normalised by the minimum-jerk value 720 A^2 / T^5 of a point-to-point rotation
        return np.array([_per_min_jerk(amplitude, duration), self.values["effort_weight"]])


COSTS: dict[str, type[SaccadeCost]] = {c.name: c for c in (EffortCost, MinVarianceCost, MinVarianceTimeCost,
                                                             MinJerkCost)}


def get_cost(cost: str | SaccadeCost = DEFAULT_COST, weights: Mapping[str, float] | None = None) -> SaccadeCost:
    """The cost named ``cost`` (one of :data:`COSTS`) with its parameters ``weights`` validated.

    A :class:`SaccadeCost` is returned as it is when no ``weights`` are given,
    else with them applied over its values.  The names in ``weights`` are recorded as the
    cost's ``given`` parameters.

    Raises
    ------
    InvalidInput
        An unknown name (the message lists the names), an unknown parameter
        or a value outside its range (e.g. a negative noise constant).
    """
    if isinstance(cost, SaccadeCost):
        if not weights:
            return cost
        values = type(cost).validated({**cost.values, **weights})
        return type(cost)(values, given=cost.given | frozenset(weights))
    if not isinstance(cost, str) or cost not in COSTS:
        raise InvalidInput(f"unknown cost {cost!r}; expected one of {', '.join(COSTS)}")
    cls = COSTS[cost]
    values = cls.validated(weights)
    return cls(values, given=frozenset(weights or ()))
