"""Saccades between depth planes: both eyes in one optimal control problem.

Both eyes move from rest fixating a point ``A`` to rest fixating a point ``B``
(head frame, :mod:`eyecontrol.binocular.head`), turning together (version) and
towards or away from each other (vergence).

The problem
-----------
Each eye is the single-eye plant of :mod:`eyecontrol.saccade.ocp` in its own
model frame (identity for the left eye, the mirror ``S`` for the right) with
its own :class:`PlantParams`; :func:`eyecontrol.saccade.ocp.build_problem`
with two parameter sets stacks the two plants into one multiple-shooting NLP
with one duration, free by default or fixed.  Each eye starts and ends at rest
in the orientation its torsion rule gives
(:func:`eyecontrol.binocular.fixation_orientations`), its muscles' active
states at the least-effort holding drives (:mod:`.holding`).  The cost is the
sum of the two eyes' single-eye costs with the same weights
(:data:`eyecontrol.saccade.DEFAULT_WEIGHTS`), the cost of time included for
each eye: ``J = J_left + J_right``.  So when the two eyes make mirror-image
movements (pure version between far targets, pure vergence on the midline)
each eye's optimum is its single-eye optimum, and what a shared duration costs
shows where they differ.  ``timing="independent"`` solves each eye alone (two
single-eye problems, each its own duration) for that comparison.

Torsion rules and pulleys
-------------------------
- ``rule="listing"`` (L1): each eye obeys Listing's law; fixed and active
  pulleys are the same thing.
- ``rule="l2"`` on active pulleys (the default under L2): each eye's pulleys
  and the passive orbital tissue (its elastic rest orientation and its
  viscosity) turn with the eye's primary direction, ``Q = Rot_h2(psi)``.  At
  rest the eye is then the single-eye plant in the turned frame
  (``R' = Q^T R``) at the Listing orientation ``(alpha, theta)`` of its
  :class:`~eyecontrol.binocular.EyeOrientation`.  **In flight the pulleys follow
  the instantaneous vergence**, ``psi(t) = l2_gain V(t)`` with ``V`` the
  vergence of the eyes' actual lines of sight.  In the turned frame the plant
  is still the single-eye plant, except for the torque of carrying the globe's
  inertia round with the turning frame, ``J (d2psi/dt2 h2 + dpsi/dt h2 x
  omega')``, which is left out: it is reported as ``frame_torque_Nm`` (3e-5 N m
  from (0, 0, 1) to (0.10, 0.05, 0.30) m, where the pulleys turn by 1.6 deg: about
  1 % of the elastic torque at the target and a tenth of the globe's own peak
  inertial torque).
  Without that term the eyes' dynamics do not depend on ``psi``: each eye
  moves optimally in its turned frame from ``R'_A`` to ``R'_B``, the two are
  coupled only by the shared duration, and ``psi(t)`` is recovered after the
  solve from the turned paths (:mod:`.binocular_result`).  The torsion in
  flight is then the L2 rule's torsion at every instant, to the single-eye
  plant's Listing accuracy (~1e-8 deg).  The alternatives were pulleys that
  follow the vergence through the rate function (which couples the two eyes'
  dynamics, needs one compiled 22-state step and gains only the inertial term
  above), or pulleys held at the start's or the target's setting (which cannot
  end at rest at the other end's orientation).
- ``rule="l2"`` on fixed pulleys: the four recti on head-fixed pulleys hold
  only orientations of zero torsion here (an L2 orientation with torsion needs
  negative forces; with forces >= 0, 0.7-4 % of its torque is left over at 5-20 deg
  of elevation), so a saccade whose ends
  have L2 torsion is refused as :class:`~eyecontrol.errors.Infeasible` with
  status ``"not holdable"`` (exit 3).  In the horizontal plane L2 and L1
  coincide and the saccade is planned as under L1.

Version of two moving lines of sight: :mod:`eyecontrol.binocular.motion`.

Muscle sets
-----------
Any muscle set plans under Listing's law (L1), and under L2 on active pulleys:
each eye is the single-eye OCP of its plant (in its turned frame under L2),
which for a plant with obliques (``preset("upat")``'s six muscles) holds
Listing's law at every interval's end
(:meth:`eyecontrol.saccade.ocp.SaccadeProblem.bounds`); under L2 that is the
L2 torsion at every instant, as above (UPAT, (0, 0, 1) to (0.09, 0.05, 0.30)
m: within 6e-5 deg of the rule).  Turning the pulleys with the primary
direction turns the oblique's effective origins (the trochlea included) too:
the same model choice as for the recti, which the fixed-pulley fixation
(:func:`eyecontrol.binocular.fixate`) does not need.  L2 on fixed pulleys with
such a plant is refused with an :class:`~eyecontrol.errors.InvalidInput` that
says why (:func:`check_eyes`): its ends are holdable, but in flight its
torsion depends on the vergence of both eyes, and the OCP would have to hold
that coupling of the two eyes as a constraint.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

from ..binocular.head import EYES, Head
from ..binocular.rules import L2_GAIN_DEFAULT, BinocularOrientation, check_rule, fixation_orientations
from ..errors import EyeControlError, Infeasible, InvalidInput
from ..geometry import listing_axis, listing_from_rotvec, rotvec_to_quat
from ..limits import check_int, fmt
from .binocular_result import BinocularSaccadeResult, assemble
from .result import SaccadeResult
from ..limits import MAX_AMPLITUDE_DEG, MAX_ECCENTRICITY_DEG
from .costs import SaccadeCost
from .solve import _angle_between, solve_eyes

__all__ = ["PULLEYS", "TIMINGS", "NOTHING_TO_PLAN_RAD", "binocular_endpoints", "check_eyes",
           "solve_binocular_saccade"]

PULLEYS = ("fixed", "active")
TIMINGS = ("shared", "independent")
# Both eyes turning less than this [rad] (6e-8 deg) is no movement: the same fixation point,
# or two points so far away that their lines of sight coincide to round-off.
NOTHING_TO_PLAN_RAD = 1e-9
# Torsion [rad] below which an L2 orientation is a Listing orientation (round-off of the rule).
_NO_TORSION_RAD = 1e-12


def _pulleys(rule: str, pulleys: str | None) -> str:
    if pulleys is None:
        return "active" if rule == "l2" else "fixed"
    if pulleys not in PULLEYS:
        raise InvalidInput(f"unknown pulley model {pulleys!r}; expected one of {', '.join(PULLEYS)}")
    return pulleys


def check_eyes(head: Head, rule: str = "listing", pulleys: str | None = None) -> Head:
    """``head``, when its eyes can be planned under ``rule`` on ``pulleys`` (see the module docstring): the paper's
    four recti under any rule, another muscle set under L1 or under L2 on active pulleys; else an
    :class:`InvalidInput` naming the muscle set."""
    if not isinstance(head, Head):
        raise InvalidInput(f"head must be a Head, got {type(head).__name__}")
    for e in EYES:
        p = head.params(e)
        if not p.is_paper_set and rule == "l2" and _pulleys(rule, pulleys) == "fixed":
            raise InvalidInput(f"binocular and depth saccades under l2 on fixed pulleys are the paper's four "
                               f"recti's; the {e} eye has {p.n_muscles} muscles ({', '.join(p.muscles)}), whose L2 "
                               "torsion in flight would have to follow the vergence of both eyes: plan on active "
                               "pulleys (the default under l2) or under the listing rule")
    return head


def _moves(ends: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, float]:
    """Each eye's rotation [rad] from its start to its target orientation."""
    return {e: float(_angle_between(rotvec_to_quat(u0), rotvec_to_quat(u1))) for e, (u0, u1) in ends.items()}


def binocular_endpoints(head: Head, start: ArrayLike, target: ArrayLike, rule: str = "listing",
                        pulleys: str | None = None, l2_gain: float = L2_GAIN_DEFAULT
                        ) -> tuple[BinocularOrientation, BinocularOrientation, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Both fixations and each eye's start and target Listing rotation vectors in its (turned) model frame.

    Returns
    -------
    A, B : the :class:`BinocularOrientation` at the start and at the target.
    ends : per eye ``(u0, u1)`` [rad]: the single-eye problem's endpoints (module docstring).

    Raises
    ------
    InvalidInput
        A bad rule, pulley model or target (named ``start`` or ``target``, and the
        eye when it is beyond its range), the same point twice, an eye turning
        more than 40 deg, eyes other than the paper's four recti under L2 on fixed pulleys (:func:`check_eyes`).
    Infeasible
        L2 orientations with torsion on fixed pulleys (status ``"not holdable"``).
    """
    check_rule(rule)
    pulleys = _pulleys(rule, pulleys)
    check_eyes(head, rule, pulleys)
    fix = {}
    for name, point in (("start", start), ("target", target)):
        try:
            p = np.asarray(point, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInput(f"{name} must be 3 numbers (x, y, z) in metres, got {point!r}") from None
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidInput(f"{name} must be 3 finite coordinates (x, y, z) in metres, got {p.tolist()}")
        for e in EYES:  # name the globe (fixation_orientations refuses the point too, without naming it)
            if np.linalg.norm(p - head.centre(e)) <= head.params(e).radius:
                raise InvalidInput(f"{name} {p.tolist()} m lies inside the {e} globe (centre "
                                   f"{head.centre(e).tolist()} m, radius {head.params(e).radius:g} m)")
        try:
            fix[name] = fixation_orientations(head, point, rule, l2_gain=l2_gain,
                                              theta_max=math.radians(MAX_ECCENTRICITY_DEG))
        except InvalidInput as exc:
            message = str(exc) if str(exc).startswith(name) else f"{name}: {exc}"
            raise InvalidInput(message) from None
    A, B = fix["start"], fix["target"]
    if rule == "l2" and pulleys == "fixed":
        for name, o in (("start", A), ("target", B)):
            for e in EYES:
                if abs(float(o.eye(e).torsion)) > _NO_TORSION_RAD:
                    raise Infeasible(f"the {e} eye's L2 orientation at the {name} has "
                                     f"{fmt(round(math.degrees(float(o.eye(e).torsion)), 4))} deg of torsion, which "
                                     "the four recti on fixed pulleys cannot hold with non-negative forces; use "
                                     "pulleys='active' (--pulleys active) or the listing rule", status="not holdable")
    turned = rule == "l2" and pulleys == "active"
    ends = {}
    for e in EYES:
        a, b = A.eye(e), B.eye(e)
        u = [np.asarray(listing_axis(o.alpha) * o.theta if turned else o.rotation_vector_eye, dtype=float)
             for o in (a, b)]
        ends[e] = (u[0], u[1])
    moves = _moves(ends)
    if max(moves.values()) < NOTHING_TO_PLAN_RAD:
        raise InvalidInput(f"the start {np.round(A.target, 12).tolist()} m and the target "
                           f"{np.round(B.target, 12).tolist()} m are the same fixation (both eyes would turn less "
                           f"than {math.degrees(NOTHING_TO_PLAN_RAD):.1g} deg): nothing to plan")
    for e, m in moves.items():
        if m > math.radians(MAX_AMPLITUDE_DEG) + 1e-12:
            raise InvalidInput(f"the {e} eye would turn {math.degrees(m):.4g} deg, beyond the largest saccade of "
                               f"{MAX_AMPLITUDE_DEG:g} deg; plan it as two saccades")
    return A, B, ends


def solve_binocular_saccade(
    start: ArrayLike,
    target: ArrayLike,
    head: Head | None = None,
    *,
    rule: str = "listing",
    pulleys: str | None = None,
    l2_gain: float = L2_GAIN_DEFAULT,
    duration: float | None = None,
    intervals: int = 100,
    timing: str = "shared",
    muscle: str = "linear",
    weights: Mapping[str, float] | None = None,
    warm_start: BinocularSaccadeResult | None = None,
    compile_steps: bool = True,
    verbose: bool = False,
    cost: str | SaccadeCost = "effort",
) -> BinocularSaccadeResult:
    """Plan the optimal movement of both eyes from fixating ``start`` to fixating ``target``.

    Parameters
    ----------
    start, target : (3,) fixation points in the head frame [m].
    head : the two eyes and the IPD; two of the paper's eyes 63 mm apart by default.
    rule : "listing" (L1, default) or "l2".
    pulleys : "fixed" or "active"; ``None`` gives "active" under L2 and "fixed" under L1.
    l2_gain : the L2 gain (primary-position turn per radian of vergence).
    duration : a fixed duration [s] for both eyes; ``None`` (default) leaves it free.
    intervals : shooting intervals ``K`` in [5, 1000].
    timing : "shared" (one duration, default) or "independent" (each eye alone, its own duration).
    muscle, weights, compile_steps, verbose, cost : as :func:`eyecontrol.saccade.solve_saccade`;
        the cost is the sum of the eyes' costs (:mod:`.costs`).
    warm_start : an earlier binocular result (same intervals and muscle): free time starts at its
        duration scaled along the human main sequence.

    Returns
    -------
    BinocularSaccadeResult

    Raises
    ------
    InvalidInput
        Bad points (see :func:`binocular_endpoints`), rule, pulleys, timing, intervals or duration;
        eyes other than the paper's four recti under L2 on fixed pulleys (:func:`check_eyes`).
    Infeasible
        L2 torsion on fixed pulleys; a duration too short for the drive bounds.
    NotConverged
        IPOPT failed; ``.result`` holds the binocular last iterate.
    """
    head = head if head is not None else Head()  # checked by binocular_endpoints (check_eyes)
    if timing not in TIMINGS:
        raise InvalidInput(f"unknown timing {timing!r}; expected one of {', '.join(TIMINGS)}")
    check_int("intervals", intervals)
    pulleys = _pulleys(check_rule(rule), pulleys)
    A, B, ends = binocular_endpoints(head, start, target, rule, pulleys, l2_gain)
    moves = _moves(ends)
    eyes = {e: (head.params(e), *ends[e]) for e in EYES}
    directions = {e: float(listing_from_rotvec(ends[e][1] - ends[e][0])[0]) for e in EYES}
    options = dict(duration=duration, intervals=intervals, muscle=muscle, weights=weights,
                   compile_steps=compile_steps, verbose=verbose, guarded=True, cost=cost)
    plans: dict[str, SaccadeResult] = {}
    try:
        if timing == "shared":
            out = solve_eyes([eyes[e] for e in EYES], max(moves.values()), [directions[e] for e in EYES],
                             warm_start=warm_start, **options)
            plans = dict(zip(EYES, out))
        else:
            for e in EYES:
                plans[e] = solve_eyes([eyes[e]], max(moves[e], NOTHING_TO_PLAN_RAD), [directions[e]], **options)[0]
    except EyeControlError as exc:
        partial = exc.result
        if isinstance(partial, list):
            plans = dict(zip(EYES, partial))
        elif isinstance(partial, SaccadeResult):
            failed = next(e for e in EYES if e not in plans)
            plans[failed] = partial
            exc = type(exc)(f"the {failed} eye: {exc}", status=exc.status, result=partial)
        if set(plans) == set(EYES):
            try:
                exc.result = _assemble(head, A, B, plans, pulleys, timing, moves)
            except (EyeControlError, ValueError, FloatingPointError):  # a last iterate too broken to map
                pass
        raise exc from None
    return _assemble(head, A, B, plans, pulleys, timing, moves)


def _assemble(head: Head, A: BinocularOrientation, B: BinocularOrientation, plans: dict[str, SaccadeResult],
              pulleys: str, timing: str, moves: dict[str, float]) -> BinocularSaccadeResult:
    shared = timing == "shared"
    statuses = [plans[e].status for e in EYES]
    return assemble(head, A, B, plans, pulleys=pulleys, timing=timing,
                    amplitude=max(moves.values()),
                    cost=plans["left"].cost if shared else sum(plans[e].cost for e in EYES),
                    status=statuses[0] if len(set(statuses)) == 1 else " / ".join(statuses),
                    converged=all(plans[e].converged for e in EYES),
                    iterations=plans["left"].iterations if shared else sum(plans[e].iterations for e in EYES),
                    build_time_s=max(plans[e].build_time_s for e in EYES),
                    solve_time_s=plans["left"].solve_time_s if shared else sum(plans[e].solve_time_s for e in EYES))
