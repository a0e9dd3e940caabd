"""Solving one optimal saccade: endpoints, holding forces, initial guess, IPOPT.

The cost is one of :mod:`eyecontrol.saccade.costs` (``cost=``); the variance
costs are solved as a fixed point of their noise weights (see
:func:`solve_saccade` and :mod:`eyecontrol.saccade.variance`).

The default cost and its weights
--------------------------------
The default cost, ``effort``, is effort plus a cost of time (Harris & Wolpert 2006; Shadmehr et
al. 2010), with free final time::

    J = int_0^T w(t) sum_i N_i(t)^2 dt / T_REF  +  lambda (T / T_REF)^p,
    w(t) = exp(c t / T) / mean(exp(c t / T)).

- Effort ``sum N_i^2`` [N^2] is the neural drive of all the plant's muscles
  (the paper's four recti, or any set, e.g. the six of ``preset("upat")``), tonic
  part included.  The saccade starts and ends holding the *least-effort*
  drives (:mod:`.holding`), so at rest the effort is nearly the least the
  plant allows.  With the paper's closed-form forces instead (0.73 N of
  co-contraction per muscle), flight is cheaper than holding: the optimum
  drops the co-contraction, runs as long as the time cost lets it, and
  needs no agonist burst.
- ``lambda`` (``time_weight``, default 0.24) with ``p`` (``time_exponent``,
  default 1): a linear cost of time, as if each second of flight cost the
  effort of a 0.49 N drive (0.24 N^2) held for that second.  The value was
  fitted to the human main sequence ``D = 2.2 A + 21`` ms: at the human
  durations the marginal effort saving ``-dE/dT`` of 5-30 deg saccades lies
  between 1.8 and 2.9 (in ``J`` per second), and one constant cost of time
  places all of them within about 12 % of the human duration.
- ``c`` (``late_growth``, default 0.5) makes late drive dearer, a stand-in
  for signal-dependent noise (late drive costs endpoint accuracy).  It
  skews the velocity profile the human way: the peak comes at 37-43 % of
  the saccade (pure effort, ``c = 0``, peaks near the middle).

What the defaults give (linear muscles, 50 intervals, horizontal from
primary): 5 deg in 29 ms at 240 deg/s, 10 deg 44 ms / 310 deg/s, 20 deg
66 ms / 405 deg/s, 30 deg 80 ms / 480 deg/s, 40 deg 90 ms / 555 deg/s
(-18 %: the main sequence's saturation is not reproduced beyond 30 deg);
landing to 1e-9 deg, torsion below 1e-8 deg, the agonist's tendon force
peaking 1.3-1.8x its holding force while the antagonist falls silent.

Amplitude from an eccentric start
---------------------------------
From primary position the target of amplitude ``A`` and direction ``alpha``
is the Listing orientation ``A v(alpha)`` (eq. 41).  From a start ``u0`` in
Listing's plane the target is ``u0 + s v(alpha)`` (a step along ``v(alpha)``
within Listing's plane), with ``s > 0`` chosen so that the angular distance
between the start and the target orientation (the angle of ``R1 R0^T``)
equals ``A``.  From primary ``s = A``.

Any muscle set
--------------
The plant's muscles are ``params.muscles``; for the paper's four recti every
step below is the four-recti toolkit's.  For any other plant (six muscles, say)
the ends rest at the Listing orientations with the least-effort drives of all
three torque rows of eq. (5) (:func:`eyecontrol.saccade.ocp.end_holding_state`),
the initial guess splits the three-component torque likewise, and the OCP holds
Listing's law at every interval's end (:meth:`eyecontrol.saccade.ocp.SaccadeProblem.bounds`),
since with obliques the torsion is the controls' to set.

The effort's cost of time, ``time_weight = 0.24``, is the paper plant's fit: it
is worth what flight saves that plant in effort at the human durations.  Another
plant saves another amount: UPAT's orbit is 5.3 times as viscous as the paper's
(0.002 against 3.75e-4 N m s/rad), and a millisecond more of its 20 deg
saccade saves about ten times the paper's effort (2.6 against 0.25 N^2 per
0.1 s), so with 0.24 its optimum would run to about three times the human
duration (past the free duration's bound).  For a plant other than the paper's
the default ``time_weight`` is therefore calibrated the way the paper's was
fitted (:func:`plant_time_weight`): it equals that plant's marginal effort
saving at the human duration of a 20 deg horizontal saccade, which puts that
saccade on the human main sequence.  A ``time_weight`` that is given is used
as it is; the result's ``weights`` show the value used.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping, Sequence
from functools import lru_cache

import numpy as np

from ..errors import EyeControlError, Infeasible, InvalidInput, NotConverged
from ..geometry import listing_axis, quat_multiply, quat_to_rotvec, rotvec_to_quat
from ..paths import elastic_torque
from ..limits import MAX_ECCENTRICITY_DEG, RANGES, check, check_int, fmt
from ..params import PlantParams
from ..plant import Plant, build_plant
from ..validation import check_angle, check_choice, check_finite, check_params, float_array
from .costs import DEFAULT_WEIGHTS, SaccadeCost, get_cost
from .holding import HOLDING_MODELS, least_effort_state
from .mesh import interval_fractions, node_fractions
from .ocp import (DEFECT_TOL, FREE_DURATION_BOUNDS_S, FREE_DURATION_SPAN, INTEGRATORS, MAX_DURATION_S, N_MAX,
                  T_REF_S, SaccadeProblem, build_problem, default_substeps, end_holding_state, muscle_params,
                  step_scale)
from .result import SaccadeResult, peak_of
from .variance import drive_squares, noise_weights

__all__ = [
    "DEFAULT_WEIGHTS",
    "FIXED_POINT_TOL",
    "FIXED_POINT_MAX_ITER",
    "saccade_endpoints",
    "reference_duration",
    "plant_time_weight",
    "free_duration_bounds",
    "solve_saccade",
    "continuity_defect",
    "solve_eyes",
]

# IPOPT's "Solved_To_Acceptable_Level" can stop a crawl far from the optimum (seen: 30 deg in 66 ms
# instead of 80 ms), so only a full solve counts; anything else goes to the retry, then fails.
SUCCESS = ("Solve_Succeeded",)
# IPOPT statuses of a solve stopped from outside.  CasADi catches the exception that a Python signal
# handler raises inside IPOPT's callbacks (Ctrl-C's KeyboardInterrupt, or a handler's own exception),
# warns "KeyboardInterruptException" and returns one of these instead; every evaluation error of this
# NLP is caught as an evaluation failure, so nothing else gets here.  Retrying would swallow the
# interrupt, so it is raised again as KeyboardInterrupt.
INTERRUPTED = ("NonIpopt_Exception_Thrown", "User_Requested_Stop")
# A free duration this close to its upper bound (relative) is at the bound: an interior-point solve stops a
# hair inside an active bound (seen: 9e-6 of the duration), never on it.
AT_BOUND_REL = 1e-4
# The fixed point of the noise weights: stop when the weights of a solution differ from those it
# was solved with by at most this, relative to the largest weight (and their duration slopes
# likewise).  IPOPT's tol 1e-6 leaves weight changes of ~5e-5 between successive solves.
FIXED_POINT_TOL = 1e-4
FIXED_POINT_MAX_ITER = 30
# The landing tolerance, the project's 0.01 deg acceptance: the end orientation's Listing
# components are fixed by bounds (met to IPOPT's ~1e-10 deg) and its torsion is left to the
# mechanics (SaccadeProblem.bounds, fix_torsion=False): it lands within 1e-6 deg from primary,
# ~5e-4 deg for oblique saccades from eccentric starts (observed over 5-25 deg from 20-40 deg
# eccentric).  Pulleys that do not keep Listing's law leave the torsion off (0.25 deg for a 1 mm
# shift) and the target, whose holding drives balance only the two torques in Listing's half-angle
# plane (eq. 24), unheld at rest: reported as "Target_Missed", never returned (with the torsion
# fixed instead, IPOPT finds such a problem infeasible).
LANDING_TOL_RAD = math.radians(0.01)
# The saccade whose marginal effort saving calibrates another plant's default cost of time (plant_time_weight):
# 20 deg horizontal (alpha = 90 deg, towards the lateral rectus) from primary, on 50 intervals, at the human
# duration -5 % and +5 %.
CALIBRATION_AMPLITUDE = math.radians(20.0)
CALIBRATION_DIRECTION = math.radians(90.0)
CALIBRATION_INTERVALS = 50


def plant_time_weight(params: PlantParams, muscle: str = "linear", late_growth: float = DEFAULT_WEIGHTS["late_growth"],
                      time_exponent: float = DEFAULT_WEIGHTS["time_exponent"]) -> float:
    """The effort cost's default ``time_weight`` for ``params`` (see the module docstring), 2 significant digits.

    The weight ``lambda`` at which the free-time optimum of the calibration saccade
    (``CALIBRATION_AMPLITUDE`` along ``CALIBRATION_DIRECTION`` from primary) lies at the
    human duration ``T_h = 2.2 A + 21`` ms: there the cost of time's slope,
    ``lambda p (T_h / T_REF)^(p - 1) / T_REF``, balances the effort's, ``-dE/dT``, found
    by central differences of two fixed-duration optima at ``0.95 T_h`` and
    ``1.05 T_h`` without a cost of time.  For the paper's plant this rule gives 0.26
    (its fitted 0.24 stays its default).  Computed once per plant, muscle model and
    weights in a process (two solves of about 0.3 s, after the build).

    Raises
    ------
    InvalidInput
        Bad parameters (as :func:`solve_saccade`).
    NotConverged
        A calibration solve failed, or the effort does not fall with the duration there.
    """
    params = check_params(params)
    return _plant_time_weight(params, muscle, float(late_growth), float(time_exponent))


@lru_cache(maxsize=16)
def _plant_time_weight(params: PlantParams, muscle: str, late_growth: float, time_exponent: float) -> float:
    T_h = float(reference_duration(CALIBRATION_AMPLITUDE))
    efforts = [solve_saccade(CALIBRATION_AMPLITUDE, CALIBRATION_DIRECTION, duration=f * T_h,
                             intervals=CALIBRATION_INTERVALS, muscle=muscle, params=params,
                             weights={"late_growth": late_growth, "time_weight": 0.0,
                                      "time_exponent": time_exponent}).cost for f in (0.95, 1.05)]
    saving = -(efforts[1] - efforts[0]) / (0.1 * T_h)  # -dE/dT [per s]
    slope = time_exponent * (T_h / T_REF_S) ** (time_exponent - 1.0) / T_REF_S  # d (T / T_REF)^p / dT
    if not saving > 0:
        raise NotConverged(f"the effort of this plant's 20 deg saccade does not fall with its duration (dE/dT = "
                           f"{-saving:.3g} per s): no cost of time to calibrate; give a time_weight",
                           status="not_calibrated")
    value = saving / slope
    return float(f"{value:.2g}")


def _plant_cost(cost: SaccadeCost, eyes: Sequence[PlantParams], muscle: str) -> SaccadeCost:
    """``cost`` with, for a plant other than the paper's, the effort's default time weight calibrated to it
    (:func:`plant_time_weight`); given weights, other costs and the paper's plant are left as they are."""
    if cost.name != "effort" or "time_weight" in cost.given or all(e.is_paper_set for e in eyes):
        return cost
    try:
        weight = check("time_weight", plant_time_weight(eyes[0], muscle, cost.values["late_growth"],
                                                        cost.values["time_exponent"]))
    except (NotConverged, Infeasible, InvalidInput) as exc:
        warnings.warn(f"the cost of time was not calibrated to this plant ({exc}); using the paper plant's "
                      f"time_weight = {cost.values['time_weight']:g}", RuntimeWarning, stacklevel=3)
        return cost
    return type(cost)({**cost.values, "time_weight": weight}, given=cost.given)


def reference_duration(amplitude: float | np.ndarray) -> float | np.ndarray:
    """The human main sequence, ``D = 2.2 A + 21`` ms with ``A`` in degrees; amplitude [rad] (finite, >= 0), in s."""
    a = float_array("amplitude", amplitude, " [rad]")
    if not (np.all(np.isfinite(a)) and np.all(a >= 0)):
        raise InvalidInput(f"amplitude must be finite and non-negative [rad], got {amplitude!r}")
    return (2.2 * np.degrees(a) + 21.0) * 1e-3


def _angle_between(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Rotation angle of ``q1 q0^*`` [rad]."""
    conj = q0 * np.array([1.0, -1.0, -1.0, -1.0])
    d = quat_multiply(q1, conj)
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def saccade_endpoints(amplitude: float, direction: float, from_alpha: float = 0.0,
                      from_theta: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Start and target rotation vectors [rad] of a saccade (see the module docstring).

    Raises
    ------
    InvalidInput
        Non-finite values, ``amplitude`` outside ``RANGES["amplitude"]`` (0, 40] deg, or a
        start or target beyond ``RANGES["eccentricity"]`` (45 deg).
    """
    A = check_angle("amplitude", amplitude)
    alpha, a0, t0 = (check_finite(n, v) for n, v in (("direction", direction), ("from_alpha", from_alpha),
                                                     ("from_theta", from_theta)))
    check_angle("eccentricity", abs(t0), "the start's theta (|from_theta|)")
    u0 = listing_axis(a0) * t0
    e = listing_axis(alpha)
    if t0 == 0.0:
        u1 = A * e  # from primary the angle of R(s e) is s itself
    else:
        q0 = rotvec_to_quat(u0)
        lo, hi = 0.0, 2.0 * A + 1e-9  # the angle grows monotonically with s from 0 past A by 2A
        for _ in range(80):  # bisection: s -> angle(R(u0 + s e) R0^T) is increasing
            mid = 0.5 * (lo + hi)
            if _angle_between(q0, rotvec_to_quat(u0 + mid * e)) < A:
                lo = mid
            else:
                hi = mid
        u1 = u0 + 0.5 * (lo + hi) * e
    if np.linalg.norm(u1) > math.radians(MAX_ECCENTRICITY_DEG) + 1e-12:
        raise InvalidInput(f"the target lies {math.degrees(np.linalg.norm(u1)):.3g} deg from primary, beyond "
                           f"the supported {fmt(MAX_ECCENTRICITY_DEG)} deg ({RANGES['eccentricity'].why}); use a "
                           "smaller amplitude or another start")
    return u0, u1


def free_duration_bounds(amplitude: float, bounds: tuple[float, float] | None = None) -> tuple[float, float]:
    """The bounds [s] of a free duration: ``bounds`` if given, else ``FREE_DURATION_BOUNDS_S`` capped at
    ``FREE_DURATION_SPAN`` times the human duration of ``amplitude`` [rad].

    Raises
    ------
    InvalidInput
        ``bounds`` not two finite numbers with ``5 ms <= lo < hi <= MAX_DURATION_S``.
    """
    if bounds is None:
        return (FREE_DURATION_BOUNDS_S[0],
                min(FREE_DURATION_BOUNDS_S[1], FREE_DURATION_SPAN * float(reference_duration(amplitude))))
    try:
        lo, hi = (check_finite("duration_bounds", b) for b in bounds)
    except TypeError:
        raise InvalidInput(f"duration_bounds must be two durations (lo, hi) in s, got {bounds!r}") from None
    if not FREE_DURATION_BOUNDS_S[0] <= lo < hi <= MAX_DURATION_S:
        raise InvalidInput(f"duration_bounds must satisfy {FREE_DURATION_BOUNDS_S[0]:g} <= lo < hi <= "
                           f"{MAX_DURATION_S:g} s, got ({lo:g}, {hi:g})")
    return lo, hi


def _min_jerk(tau: np.ndarray) -> np.ndarray:
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


def _omega_from_quats(q: np.ndarray, dt: float | np.ndarray) -> np.ndarray:
    """Head-frame angular velocity ``2 (dq/dt) q^*`` from quaternion samples (central differences)."""
    dq = np.gradient(q, dt, axis=0)
    conj = q * np.array([1.0, -1.0, -1.0, -1.0])
    return 2.0 * quat_multiply(dq, conj)[:, 1:]


def guess_trajectory(plant: Plant, intervals: int, substeps: int, u0: np.ndarray, u1: np.ndarray,
                     T: float, mesh: str = "uniform") -> tuple[np.ndarray, np.ndarray]:
    """A minimum-jerk path in Listing's plane with the drives that move the plant along it.

    Inverse dynamics: the torque ``J domega/dt + B omega + K u`` (eq. 10) is
    split among the muscles by least active state (:func:`.least_effort_state`),
    and the split controls follow from eq. (15) (:func:`_controls`).  The guess
    is nearly dynamically consistent and already has the pulse-step shape,
    so IPOPT starts close to feasibility.  For the paper's four recti the
    torque is matched in the half-angle plane (eq. 24); for any other plant all
    three of its components (eq. 5), with the plant's elastic torque (a cubic
    orbit's included, :func:`eyecontrol.paths.elastic_torque`).  Nodes where no
    drives give the torque (some instant of the pulse beyond reach) take the
    drives of their nearest neighbours in time that do.

    Returns
    -------
    X, U : node states (K M + 1, nx) at the nodes of ``mesh`` (:mod:`.mesh`) and split controls (K, 2 N)
        of the plant's N muscles.

    Raises
    ------
    Infeasible
        (any plant but the paper's) no node of the path can be driven.
    """
    S, prm = intervals * substeps, plant.params
    tau = node_fractions(mesh, intervals, substeps)
    dt = T / S if mesh == "uniform" else T * tau  # a spacing, or the node times, for np.gradient
    u = u0 + np.outer(_min_jerk(tau), u1 - u0)
    q = rotvec_to_quat(u)
    omega = _omega_from_quats(q, dt)
    if prm.is_paper_set:
        torque = prm.J * np.gradient(omega, dt, axis=0) + prm.B * omega + prm.K * u
        _, F = least_effort_state(plant, u, omega, torque)
    else:
        torque = prm.J * np.gradient(omega, dt, axis=0) + prm.B * omega + elastic_torque(u, prm)
        _, F = least_effort_state(plant, u, omega, torque, rows="pulley", strict=False)
        F = _fill_gaps(F, tau)
    X = np.concatenate([q, omega, F], axis=1)
    if plant.series_rest is not None:  # the contractile elements where the drives would hold them at rest
        X = np.concatenate([X, np.array(plant.series_rest.map(X.shape[0])(q.T, F.T)).T], axis=1)
    lengths = substeps * dt if mesh == "uniform" else T * interval_fractions(mesh, intervals)[:, None]
    return X, _controls(plant, F, lengths, substeps, intervals)


def _fill_gaps(F: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """The drives ``F`` (n, N) with their NaN rows (no drives hold that node) interpolated in time ``tau`` (n,)
    from the rows that have drives, constant beyond the first and last."""
    bad = np.isnan(F).any(axis=1)
    if not bad.any():
        return F
    if bad.all():
        raise Infeasible("no non-negative drives move the eye along the guessed path (taut tendons, N >= 0)",
                         status="not holdable")
    F = F.copy()
    for i in range(F.shape[1]):
        F[bad, i] = np.interp(tau[bad], tau[~bad], F[~bad, i])
    return F


def _controls(plant: Plant, F: np.ndarray, lengths: float | np.ndarray, M: int, K: int) -> np.ndarray:
    """Split controls (K, 2 N) whose ``dF/dt`` follows the active states ``F`` (S + 1, N) on average,
    over intervals of ``lengths`` [s] (one, or (K, 1)).

    ``P+ = tau_act max(dF/dt, 0)``, ``P- = tau_deact max(-dF/dt, 0)`` (eq. 15),
    kept inside the path constraints ``P- <= F``, ``F + P+ <= N_max``.
    """
    mp = muscle_params(plant)
    F_dot = (F[M::M] - F[:-1:M]) / lengths  # (K, N): mean rate over each interval
    lo = np.minimum(F[:-1:M], F[M::M])
    hi = np.maximum(F[:-1:M], F[M::M])
    up = np.clip(mp.tau_act * np.maximum(F_dot, 0.0), 0.0, np.maximum(N_MAX - hi, 0.0))
    down = np.clip(mp.tau_deact * np.maximum(-F_dot, 0.0), 0.0, np.maximum(lo, 0.0))
    return np.concatenate([up, down], axis=1).reshape(K, 2 * F.shape[1])


def solve_saccade(
    amplitude: float,
    direction: float = 0.0,
    *,
    from_alpha: float = 0.0,
    from_theta: float = 0.0,
    duration: float | None = None,
    duration_bounds: tuple[float, float] | None = None,
    intervals: int = 100,
    substeps: int | None = None,
    muscle: str = "linear",
    params: PlantParams | None = None,
    weights: Mapping[str, float] | None = None,
    holding: str = "least_effort",
    warm_start: SaccadeResult | None = None,
    compile_steps: bool = True,
    integrator: str = "etd4",
    threads: int = 1,
    verbose: bool = False,
    cost: str | SaccadeCost = "effort",
) -> SaccadeResult:
    """Plan the optimal saccade from rest at the start to rest at the target.

    Parameters
    ----------
    amplitude : angular distance from start to target [rad], in (0, 40 deg].
    direction : angle alpha [rad] of the Listing-plane direction ``v(alpha)``
        (eq. 41) along which the eye moves.
    from_alpha, from_theta : the start's Listing orientation [rad]; primary by default.
    duration : fixed duration [s]; ``None`` (default) leaves it free, or, for a cost
        without a free-time optimum (``min-variance``, ``min-jerk``), fixes it at the
        human ``2.2 A + 21`` ms.
    duration_bounds : ``(lo, hi)`` [s] of a free duration (:func:`free_duration_bounds`); by
        default ``FREE_DURATION_SPAN`` times the human duration, at most 150 ms.  A pure-effort
        cost (``time_weight = 0``) has its optimum beyond that (about 170 ms at 20 deg).
    intervals : shooting intervals ``K >= 5``.
    substeps : lifted integration substeps per interval; by default enough for steps of
        at most ``MAX_STEP_S[integrator]`` up to the longest duration allowed.
    muscle : "linear" (Section 3.4, default) or "hill" (Section 3.3).
    params : plant parameters; the paper's preset by default.  Any muscle set: a plant other
        than the paper's four recti (``preset("upat")``'s six muscles) rests at the ends with
        the least-effort drives of all three torque rows and holds Listing's law at every
        node (:mod:`eyecontrol.saccade.ocp`); its results have one column per muscle
        (``muscles``).
    weights : the cost's parameters overriding its defaults (for ``effort``,
        :data:`DEFAULT_WEIGHTS`; the others: :mod:`eyecontrol.saccade.costs`).  For a plant
        other than the paper's, the effort's default ``time_weight`` is calibrated to the
        plant (:func:`plant_time_weight`, the module docstring) unless given.
    warm_start : an earlier result (same ``intervals`` and muscle): with free time
        the first attempt starts at its duration, scaled along the human main
        sequence to this amplitude.  Should an attempt fail, the solve retries
        from the cold guess and then (free time) from the optimum at the
        guessed duration; ``iterations`` counts them all.
    compile_steps : run the per-step Functions as native code (compiled once,
        cached on disk; see :func:`eyecontrol.saccade.ocp.build_problem`).
    integrator : "etd4" (default) or "rk4" (see :mod:`eyecontrol.saccade.integrator`).
    threads : threads for the step derivatives (see :func:`eyecontrol.saccade.ocp.build_problem`).
    verbose : IPOPT's log on stdout.
    cost : a name of :data:`eyecontrol.saccade.costs.COSTS` (default ``effort``) or a cost.
        A variance cost is solved as a fixed point: its noise weights come from the
        initial guess (should that NLP fail, from the guess's weights evened out over
        the saccade), then from each solution, which is solved again, warm-started,
        until its weights change by less than :data:`FIXED_POINT_TOL`;
        ``fixed_point`` records the iterations.  Should every attempt of a cost other
        than ``effort`` fail, it starts from the effort optimum at the guessed duration.

    Returns
    -------
    SaccadeResult

    Raises
    ------
    InvalidInput
        Bad amplitude, direction, start, duration or intervals; ``holding="closed_form"`` or a
        minimum-variance cost for a plant other than the paper's.
    Infeasible
        IPOPT found the problem infeasible, e.g. a duration too short for the
        drive bounds ``0 <= N <= N_MAX``; or (status ``"not holdable"``) no non-negative
        drives of the plant hold the start or the target at rest.
    NotConverged
        Any other IPOPT failure, noise weights that do not settle, or a landing more than
        ``LANDING_TOL_RAD`` off the target (status ``"Target_Missed"``); ``.result`` holds the
        last iterate.
    KeyboardInterrupt
        A signal handler raised during IPOPT (Ctrl-C): the solve stops, with no retry.
    """
    params = check_params(params)
    if warm_start is not None and not isinstance(warm_start, SaccadeResult):
        raise InvalidInput(f"warm_start must be a SaccadeResult or None, got {type(warm_start).__name__}")
    u0, u1 = saccade_endpoints(amplitude, direction, from_alpha, from_theta)
    return solve_eyes([(params, u0, u1)], amplitude, [direction], duration=duration,
                      duration_bounds=duration_bounds, intervals=intervals, substeps=substeps, muscle=muscle,
                      weights=weights, holding=holding, warm_start=warm_start, compile_steps=compile_steps,
                      integrator=integrator, threads=threads, verbose=verbose, cost=cost)[0]


def solve_eyes(
    eyes: Sequence[tuple[PlantParams, np.ndarray, np.ndarray]],
    amplitude: float,
    directions: Sequence[float],
    *,
    duration: float | None = None,
    duration_bounds: tuple[float, float] | None = None,
    intervals: int = 100,
    substeps: int | None = None,
    muscle: str = "linear",
    weights: Mapping[str, float] | None = None,
    holding: str = "least_effort",
    warm_start: SaccadeResult | None = None,
    compile_steps: bool = True,
    integrator: str = "etd4",
    threads: int = 1,
    verbose: bool = False,
    guarded: bool = False,
    cost: str | SaccadeCost = "effort",
) -> list[SaccadeResult]:
    """One optimal movement of one or more eyes sharing its duration, from rest to rest.

    ``eyes`` holds ``(params, u0, u1)`` per eye: its plant and its start and
    target Listing orientations [rad] in its own model frame.  ``amplitude``
    [rad] (the largest eye's rotation) sets the free duration's bounds and the
    guessed duration; ``directions`` label each eye's result.  The other
    arguments and the errors are those of :func:`solve_saccade`; with several
    eyes an error's ``.result`` is the list of the eyes' results.  The cost is
    the sum of the eyes' costs (:mod:`.costs`); a variance cost's fixed point
    runs over all the eyes' noise weights at once.

    ``guarded`` (free time) solves on the quick build (see
    :func:`eyecontrol.saccade.ocp.build_problem`): one attempt from the guess
    at the warm start's or the guessed duration, then straight to the free
    solve from the optimum at the guessed duration.  A start from which IPOPT
    crawls then costs seconds, not minutes.

    Returns
    -------
    list[SaccadeResult]
        One per eye, each from its own block of the joint NLP (see
        :func:`eyecontrol.saccade.ocp.build_problem`).
    """
    the_cost = get_cost(cost, weights)
    others = [e[0] for e in eyes if not e[0].is_paper_set]
    if the_cost.terms().kind == "variance" and others:
        # seen with UPAT: IPOPT at its iteration limit at 10 and 20 deg horizontally, and an endpoint SD of 1e27 deg
        raise InvalidInput(f"the {the_cost.name} cost is validated for the paper's four recti only; this plant has "
                           f"{others[0].n_muscles} muscles ({', '.join(others[0].muscles)}), for which its noise "
                           "propagation is not: use the effort or the min-jerk cost")
    if duration is None and not the_cost.free_time:
        duration = float(reference_duration(amplitude))
    if duration is not None:
        duration = check("saccade_duration", duration, "duration")
    check_choice("holding model", holding, HOLDING_MODELS)
    if duration is None:
        T_bounds = free_duration_bounds(amplitude, duration_bounds)
    else:
        T_bounds = (duration, duration)
    intervals = check_int("intervals", intervals)
    check_choice("integrator", integrator, INTEGRATORS)
    if substeps is None:
        substeps = default_substeps(intervals, T_bounds[1], integrator, the_cost.terms().mesh)
    params = tuple(e[0] for e in eyes)
    guarded = guarded and duration is None

    ends = []  # per eye: u0, u1, f0, f1, x_start, x_end; before the build, whose compile is the slow part
    for (prm, u0, u1) in eyes:
        plant = build_plant(prm, muscle)
        f0, F0 = _holding(plant, u0, holding, "start")
        f1, F1 = _holding(plant, u1, holding, "target")
        q0, q1 = rotvec_to_quat(u0), rotvec_to_quat(u1)
        if np.any(F0 < 0) or np.any(F1 < 0) or np.any(F0 > N_MAX) or np.any(F1 > N_MAX):
            raise InvalidInput(f"the holding drives {F0.round(4).tolist()} -> {F1.round(4).tolist()} N fall "
                               f"outside [0, {N_MAX:g}] N; choose a less eccentric start or target")
        ends.append((u0, u1, f0, f1, plant.rest_state(q0, F0), plant.rest_state(q1, F1)))
    x_start = np.concatenate([e[4] for e in ends])
    x_end = np.concatenate([e[5] for e in ends])
    problem = build_problem(params, muscle, intervals, substeps, mode="free" if duration is None else "fixed",
                            compile_steps=compile_steps, verbose=bool(verbose), quick=guarded,
                            integrator=integrator, threads=threads, cost=the_cost)
    build_time = problem.build_time_s
    if duration is None:  # (a fixed duration's cost of time is a constant)
        t_calibration = time.perf_counter()
        the_cost = _plant_cost(the_cost, params, muscle)
        build_time += time.perf_counter() - t_calibration  # preparation, not the solve: 0 but once per plant
    T_guess = duration if duration is not None else float(np.clip(reference_duration(amplitude), *T_bounds))
    # each eye's torsion is left to land by the mechanics (SaccadeProblem.bounds); the landing is checked below
    lbx, ubx = problem.bounds(x_start, x_end, T_bounds, fix_torsion=False)

    t0 = time.perf_counter()
    lbg, ubg = problem.constraint_bounds()
    runs = [0]  # IPOPT runs, the results' ``attempts``

    @lru_cache(maxsize=None)
    def guess(T: float) -> np.ndarray:
        parts = [guess_trajectory(plant, problem.intervals, problem.substeps, e[0], e[1], T, problem.mesh)
                 for plant, e in zip(problem.plants, ends)]
        return problem.pack(np.hstack([X for X, _ in parts]), np.hstack([U for _, U in parts]), T)

    def nlp_parameters(w: np.ndarray, noise: list | None = None) -> tuple[np.ndarray, list | None]:
        """The cost's ``p`` and (variance costs) each eye's noise weights of the trajectory ``w``
        (or ``noise`` as given)."""
        if the_cost.fixed_point and noise is None:
            v = the_cost.values
            noise = [noise_weights(view.plant, *view.unpack(w_e), problem.substeps, v["noise_constant"],
                                   v["fixation_s"], fractions=problem.step_fractions)
                     for view, w_e in problem.eye_vectors(w)]
        per_eye = [the_cost.nlp_parameters(amplitude, T_guess, T_REF_S, n)
                   for n in (noise or [None] * len(problem.plants))]
        return problem.terms.join_params(per_eye), noise

    p, noise = nlp_parameters(guess(T_guess))

    def run(w0: np.ndarray, solver=problem.solver, p_nlp: np.ndarray | None = None,
            duals: dict | None = None) -> tuple[dict, str, dict]:
        runs[0] += 1
        try:
            sol = solver(x0=np.clip(w0, lbx, ubx), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                         p=p if p_nlp is None else p_nlp, **(duals or {}))
        except RuntimeError as exc:
            if "KeyboardInterrupt" in str(exc):
                raise KeyboardInterrupt("the saccade's solve was interrupted") from exc
            raise NotConverged(f"IPOPT raised an error: {exc}".splitlines()[0], status="error") from exc
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        if status in INTERRUPTED:
            raise KeyboardInterrupt(f"the saccade's solve was interrupted (IPOPT status {status})")
        return sol, status, stats

    # Attempts, until one solves, each from the inverse-dynamics guess at a duration: a warm
    # start's duration scaled along the human main sequence (free time; transporting the earlier
    # path itself was tried and is a worse start, the pulse does not scale with amplitude), the
    # guessed duration, and (free time) 0.8 of it, since IPOPT's path is sensitive to the start.
    # Then (free time) the free solve from the optimum at the guessed duration, a
    # better-conditioned NLP, and last MUMPS's default pivot tolerance.
    durations = [T_guess]
    if duration is None:
        if warm_start is not None and warm_start.intervals == problem.intervals and warm_start.muscle == muscle:
            durations.insert(0, float(np.clip(warm_start.duration_s * reference_duration(amplitude)
                                              / reference_duration(warm_start.amplitude), *T_bounds)))
        durations.append(float(np.clip(0.8 * T_guess, *T_bounds)))
    if guarded:
        durations = durations[:1]
    iterations = 0
    for T in dict.fromkeys(durations):
        sol, status, stats = run(guess(T))
        if status in SUCCESS:
            break
        iterations += int(stats.get("iter_count", 0))
    if status not in SUCCESS and duration is None:
        try:
            seed = solve_eyes(eyes, amplitude, directions, duration=T_guess, intervals=intervals,
                              substeps=problem.substeps, muscle=muscle, holding=holding,
                              compile_steps=compile_steps, integrator=integrator, threads=threads, verbose=verbose,
                              cost=the_cost)
            iterations += seed[0].iterations
            runs[0] += seed[0].attempts
            # the same variables: only the duration's bounds differ
            sol, status, stats = run(problem.join([r.w for r in seed]))
            if status not in SUCCESS:
                iterations += int(stats.get("iter_count", 0))
        except EyeControlError as exc:
            if exc.result is not None:
                failed = exc.result if isinstance(exc.result, SaccadeResult) else exc.result[0]
                iterations += failed.iterations
                runs[0] += failed.attempts
    if status not in SUCCESS:  # last: MUMPS's default pivot tolerance, from the cold guess
        steady = build_problem(params, muscle, intervals, problem.substeps, mode=problem.mode,
                               compile_steps=compile_steps, verbose=bool(verbose), robust=True,
                               integrator=integrator, threads=threads, cost=the_cost)
        sol, status, stats = run(guess(T_guess), steady.solver)
    extra_iterations = iterations  # of the attempts before the last, whose count the result carries
    if the_cost.fixed_point and status not in SUCCESS:
        # the guess's noise weights evened out over the saccade: an effort-like NLP, to start the fixed point from
        extra_iterations += int(stats.get("iter_count", 0))
        p_even, even = nlp_parameters(guess(T_guess), [n.evened() for n in noise])
        sol, status, stats = run(guess(T_guess), p_nlp=p_even)
        if status in SUCCESS:
            p, noise = p_even, even
    if status not in SUCCESS and the_cost.name != "effort":
        # from the effort optimum on the same grid at the guessed duration (the best-conditioned of these NLPs;
        # the same variables), with a variance cost's weights taken from it
        extra_iterations += int(stats.get("iter_count", 0))
        try:
            seed = solve_eyes(eyes, amplitude, directions, duration=T_guess, intervals=intervals,
                              substeps=problem.substeps, muscle=muscle, holding=holding,
                              compile_steps=compile_steps, integrator=integrator, threads=threads, verbose=verbose)
            extra_iterations += seed[0].iterations
            runs[0] += seed[0].attempts
            w_seed = problem.join([r.w for r in seed])
            p_seed, noise_seed = nlp_parameters(w_seed)
            steady = build_problem(params, muscle, intervals, problem.substeps, mode=problem.mode,
                                   compile_steps=compile_steps, verbose=bool(verbose), robust=True,
                                   integrator=integrator, threads=threads, cost=the_cost)
            sol, status, stats = run(w_seed, p_nlp=p_seed)
            if status not in SUCCESS:  # min-jerk at 40 deg needs MUMPS's default pivoting here
                extra_iterations += int(stats.get("iter_count", 0))
                sol, status, stats = run(w_seed, steady.solver, p_nlp=p_seed)
            if status in SUCCESS:
                p, noise = p_seed, noise_seed
        except EyeControlError as exc:
            if exc.result is not None:
                failed = exc.result if isinstance(exc.result, SaccadeResult) else exc.result[0]
                extra_iterations += failed.iterations
                runs[0] += failed.attempts
    history: list[dict] = []
    if the_cost.fixed_point and status in SUCCESS:
        sol, status, stats, p, noise, history = _fixed_point(problem, sol, stats, p, noise, nlp_parameters, run,
                                                             guess)
        extra_iterations += sum(h["ipopt_iterations"] for h in history[:-1])
    solve_time = time.perf_counter() - t0

    results = []
    for e, (u0, u1, f0, f1, _, _) in enumerate(ends):
        view, sol_e = problem.eye(e, sol)
        A = amplitude if len(eyes) == 1 else float(_angle_between(rotvec_to_quat(u0), rotvec_to_quat(u1)))
        result = _result(view, sol_e, status, stats, u0, u1, f0, f1, A, directions[e], dict(the_cost.values),
                         "fixed" if duration is not None else "free", build_time, solve_time)
        result.iterations += extra_iterations
        result.cost_name, result.fixed_point = the_cost.name, history
        if noise is not None:
            result.variance = _variance(view, noise[e], result.w)
        result.attempts = runs[0]
        results.append(result)
    result = max(results, key=lambda r: r.residual if np.isfinite(r.residual) else np.inf)
    if status in SUCCESS and duration is None and result.duration_s >= T_bounds[1] * (1 - AT_BOUND_REL):
        status = "Duration_At_Bound"
    if status in SUCCESS and not all(r.residual <= DEFECT_TOL for r in results):  # the independent check (NaN too)
        status = "Defect_Above_Tolerance"
    missed = max(results, key=lambda r: r.final_error if np.isfinite(r.final_error) else np.inf)
    if status in SUCCESS and not missed.final_error <= LANDING_TOL_RAD:
        status = "Target_Missed"
    for r in results:
        r.status = status
    if status not in SUCCESS or not all(np.all(np.isfinite(r.w)) for r in results):
        for r in results:
            r.converged = False
        cls = Infeasible if "Infeasible" in status else NotConverged
        hint = (" the duration may be too short for the drive bounds 0 <= N <= "
                f"{N_MAX:g} N; leave it free or make it longer" if cls is Infeasible else
                f" the free duration reached its bound {T_bounds[1] * 1e3:.1f} ms (FREE_DURATION_SPAN times the "
                "human duration); raise the time_weight" if status == "Duration_At_Bound" else
                f" the continuity defect recomputed from the solution is {result.residual:.3g}, above "
                f"{DEFECT_TOL:g}" if status == "Defect_Above_Tolerance" else
                f" it lands {math.degrees(missed.final_error):.3g} deg from the target, whose torsion this plant's "
                "pulleys do not hold (they do not keep Listing's law)" if status == "Target_Missed" else
                f" the noise weights still changed by {history[-1]['weight_change']:.2g} after "
                f"{len(history)} solves" if status == "Fixed_Point_Not_Converged" else
                " try more intervals, another start or the default weights")
        own = ("Duration_At_Bound", "Defect_Above_Tolerance", "Target_Missed", "Fixed_Point_Not_Converged")
        source = "IPOPT status" if status not in own else "status"
        raise cls(f"the saccade's NLP was not solved: {source} {status} after {result.iterations} "
                  f"iterations;{hint}", status=status, result=result if len(eyes) == 1 else results)
    return results


def _holding(plant: Plant, u: np.ndarray, holding: str, which: str) -> tuple[np.ndarray, np.ndarray]:
    """The forces and drives that hold the saccade's ``which`` end ``u`` at rest (:func:`.ocp.end_holding_state`);
    for a plant other than the paper's an unholdable end is an :class:`Infeasible` that names it."""
    try:
        return end_holding_state(plant, u, holding)
    except Infeasible as exc:
        p = plant.params
        if p.is_paper_set:
            raise
        raise Infeasible(f"the saccade's {which}, the Listing orientation {np.degrees(u).round(4).tolist()} deg "
                         f"(rotation vector), cannot be held at rest by this plant's {p.n_muscles} muscles "
                         f"({', '.join(p.muscles)}): {exc}", status="not holdable") from None


def _variance(view: SaccadeProblem, noise, w: np.ndarray) -> float:
    """One eye's fixation-period variance [rad^2] of its decision vector ``w`` under the noise weights ``noise``."""
    X, U, T = view.unpack(w)
    return noise.variance(drive_squares(X, U, view.substeps, T * view.step_fractions))


def _weight_change(new: list, old: list) -> float:
    """Largest change of the eyes' noise weights and of their duration slopes, each relative to its largest."""
    def rel(a: np.ndarray, b: np.ndarray) -> float:
        scale = np.max(np.abs(b))
        return float(np.max(np.abs(a - b)) / scale) if scale > 0 else 0.0
    return max(max(rel(n.weights, o.weights), rel(n.d_weights_dT, o.d_weights_dT)) for n, o in zip(new, old))


def _fixed_point(problem: SaccadeProblem, sol: dict, stats: dict, p: np.ndarray, noise: list, nlp_parameters, run,
                 guess) -> tuple[dict, str, dict, np.ndarray, list, list[dict]]:
    """Solve again with the noise weights of each solution until they are its own (solve -> weights -> solve).

    ``sol`` solved the NLP with parameters ``p`` (each eye's noise weights
    ``noise``).  Each round computes the weights of the solution; if they
    differ from those it was solved with by at most :data:`FIXED_POINT_TOL`,
    the solution is the fixed point; else the NLP is solved again with the new
    weights, from the solution and its multipliers (IPOPT warm-started), then,
    should that fail, from the solution alone, then from the cold guess at its
    duration.  Returns the last solve, its status, stats and parameters, the
    weights of its trajectory (at the fixed point) or those it was solved with
    (otherwise), and one record per solve (the eyes' summed variance under
    their own weights).
    """
    history: list[dict] = []
    status = "Solve_Succeeded"
    for _ in range(FIXED_POINT_MAX_ITER):
        w = np.array(sol["x"]).ravel()
        p_next, noise_next = nlp_parameters(w)
        change = _weight_change(noise_next, noise)
        variance = sum(_variance(view, n, w_e) for n, (view, w_e) in zip(noise_next, problem.eye_vectors(w)))
        T = problem.unpack(w)[2]
        history.append({"duration_s": T, "ipopt_iterations": int(stats.get("iter_count", 0)),
                        "variance_rad2": variance, "weight_change": change})
        if change <= FIXED_POINT_TOL:  # the plan's own weights: its variance is theirs
            return sol, status, stats, p, noise_next, history
        p, noise = p_next, noise_next
        duals = {"lam_x0": np.array(sol["lam_x"]), "lam_g0": np.array(sol["lam_g"])}
        spent = 0
        for attempt in ((w, problem.warm_solver, duals), (w, problem.solver, None), (guess(T), problem.solver, None)):
            sol, status, stats = run(attempt[0], attempt[1] or problem.solver, p_nlp=p, duals=attempt[2])
            if status in SUCCESS:
                break
            spent += int(stats.get("iter_count", 0))
        stats = {**stats, "iter_count": int(stats.get("iter_count", 0)) + spent}
        if status not in SUCCESS:
            return sol, status, stats, p, noise, history
    return sol, "Fixed_Point_Not_Converged", stats, p, noise, history


def continuity_defect(problem: SaccadeProblem, w: np.ndarray) -> float:
    """The largest multiple-shooting defect ``|phi(x_j, u_k(j), T) - x_{j+1}|`` of a decision vector ``w``.

    Recomputed from ``w`` with the NLP's own integration step, apart from IPOPT's
    constraint values.  In the NLP's scaled state: quaternion components [1],
    angular velocity in units of ``OMEGA_REF`` (10 rad/s) [1], active states in
    newtons (per 1 N) [1]; so the defect is dimensionless.  NaN if ``w`` is not finite.
    """
    w = np.asarray(w, dtype=float).ravel()
    nx, S, K, M, nu = problem.nx, problem.n_steps, problem.intervals, problem.substeps, problem.nu
    nX = nx * (S + 1)
    Xs = w[:nX].reshape(S + 1, nx)
    U = w[nX:nX + nu * K].reshape(K, nu)
    k = np.repeat(np.arange(K), M)
    c = step_scale(problem.mesh, K, M)
    nxt = np.array(problem.steps.step.map(S)(Xs[:-1].T, U[k].T, w[-K:][k][None], c))
    return float(np.max(np.abs(nxt - Xs[1:].T))) if np.all(np.isfinite(nxt)) else math.nan


def _result(problem: SaccadeProblem, sol: dict, status: str, stats: dict, u0: np.ndarray, u1: np.ndarray,
            f0: np.ndarray, f1: np.ndarray, amplitude: float, direction: float, weights: dict[str, float],
            mode: str, build_time: float, solve_time: float) -> SaccadeResult:
    w = np.array(sol["x"]).ravel()
    X, U, T = problem.unpack(w)
    K, S = problem.intervals, problem.n_steps
    t = problem.node_times(T)
    quat = X[:, :4] / np.linalg.norm(X[:, :4], axis=1, keepdims=True)
    rv = quat_to_rotvec(quat)
    omega = X[:, 4:7]
    speed = np.linalg.norm(omega, axis=1)
    # N = F + P+ - P- at each node, with the controls of the step that starts there;
    # after the saccade the drive steps to the holding level.  IPOPT relaxes bounds by ~1e-8.
    P = np.repeat(U, problem.substeps, axis=0)
    n = problem.plant.nu
    F = X[:, 7:7 + n]  # the active states of the n muscles
    drive = np.clip(np.vstack([F[:-1] + P[:, :n] - P[:, n:], F[-1]]), 0.0, N_MAX)
    forces = np.array(problem.plant.tension.map(S + 1)(X.T, drive.T)).T
    t_peak, v_peak = peak_of(t, speed)
    q1 = rotvec_to_quat(u1)
    return SaccadeResult(
        status=status,
        converged=status in SUCCESS,
        solver="ipopt",
        iterations=int(stats.get("iter_count", 0)),
        build_time_s=build_time,
        solve_time_s=solve_time,
        residual=continuity_defect(problem, w),
        amplitude=float(amplitude),
        direction=float(direction),
        start_rotation_vector=u0,
        target_rotation_vector=u1,
        duration_s=T,
        t=t,
        quaternion=quat,
        rotation_vector=rv,
        angular_velocity=omega,
        speed=speed,
        forces=forces,
        active_state=F,
        drive=drive,
        holding_forces_start=f0,
        holding_forces_target=f1,
        peak_velocity=v_peak,
        peak_time_s=t_peak,
        acceleration_fraction=t_peak / T if T > 0 else float("nan"),
        final_error=float(_angle_between(q1, quat[-1])),
        max_torsion=float(np.max(np.abs(rv[:, 2]))),
        cost=float(sol["f"]),
        weights=weights,
        muscle=problem.plant.muscle or "",
        muscles=tuple(problem.plant.params.muscles),
        intervals=K,
        substeps=problem.substeps,
        mode=mode,
        mesh=problem.mesh,
        w=w,
        lam_x=np.array(sol["lam_x"]).ravel(),
        lam_g=np.array(sol["lam_g"]).ravel(),
    )
