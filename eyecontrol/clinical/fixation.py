"""Fixation at least effort: the drives with which an eye looks along a line of sight.

A line of sight fixes two of the eye's three rotational degrees of freedom;
the third, torsion about the line of sight, is left to the mechanics.  The
fixing eye's drives are the least-effort ones (``min 1/2 sum N_i^2`` within
each muscle's ``[floor, nmax]``, taut tendons) over every orientation that
looks along the line of sight:

- **mirror pulleys** (``PlantParams.is_mirror``: a healthy or paretic eye, whose
  insertions and pulleys are the paper's): the only orientation the four
  recti can hold along a line of sight is its Listing orientation (eq. 41), as
  the tension-level direct problem shows (every force set holds a Listing
  orientation) and the tests check (no torsion off Listing's plane is
  holdable).  The drives are then :func:`~eyecontrol.clinical.statics.hold_drives`
  at that orientation, exact.
- **other geometry** (a recession or a displaced pulley): the muscles span all
  three torque directions and a small range of torsions is holdable; insisting
  on zero torsion there would force one particular co-contraction (or nothing
  at all: 20 deg up is not holdable at zero torsion after a 3 mm medial
  recession, but is a few tenths of a degree away).  The drives and the torsion
  ``tau`` about the line of sight, ``R = Rot(g, tau) R_L(g)``, are then one small
  NLP (IPOPT), started from the Listing drives when those hold, else from a
  feasibility NLP (least squared equilibrium residual within the bounds).  Its
  answer is accepted only when an independent check on the numpy geometry
  confirms the equilibrium and the bounds.

- **the obliques** (any plant but the paper's four recti: six muscles span
  all three torque directions, and the brain holds the fixing eye's torsion by
  Listing's law): the Listing orientation's drives, exact, wherever they hold
  it; where they cannot (a palsy), the NLP above with the torsion free.

A muscle that no drive within its bounds can pull taut at the Listing
orientation (a paralysed or very weak, shortened muscle) rests slack at its
floor, as in :func:`~eyecontrol.saccade.holding.least_effort_state`.

**Stability.**  Drives that hold a line of sight in equilibrium need not hold
it stably: the equilibrium is physical only where the potential's Hessian
(:func:`~eyecontrol.clinical.statics.stiffness`) is positive definite, as for
the drive-level direct problem.  With a paralysed muscle the other three's
least-effort drives can hold an orientation only at a saddle (a total lateral
rectus palsy with ``nmax`` = 3 N: 10 of the 20 points of the 25-point Hess
chart that the paretic eye holds, all in abduction, least eigenvalue -1e-4 to
-2e-3 N m/rad; none with the default ``nmax``).  Such a point is reported
``unstable``: the eye would drift off it.  Only the least-effort drives are
tested (on the NLP path, the feasibility test's first drives, and the
least-effort ones when those are a saddle); a costlier co-contraction that
holds the point stably is not searched for.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..direct._result import pulley_torque
from ..errors import InvalidInput
from ..geometry import (
    casadi_geometry,
    listing_from_gaze,
    listing_rotvec,
    quat_multiply,
    quat_to_rotvec,
    rotvec_to_quat,
)
from ..inverse.torsion import torsion_rotvec
from ..names import RECTI
from ..params import PlantParams
from ..paths import ca_elastic_torque, elastic_torque
from ..plant import build_plant
from ..results import SolveResult
from ..saccade.holding import _affine_tension
from .statics import STIFFNESS_TOL_NM_PER_RAD, DriveBounds, _min_stiffness, check_angles, drive_bounds, hold_drives, \
    rest_tension

__all__ = ["Fixation", "fixation_drives", "TORSION_SEARCH_DEG", "IPOPT_OPTIONS", "twisted",
           "equilibrium_constraints", "pinned", "certify"]

# Torsions searched about the line of sight [deg]: far beyond the fraction of a degree that recessions and
# displaced pulleys of a few mm make holdable, and small enough to keep the NLP away from other branches.
TORSION_SEARCH_DEG = 10.0
_TORQUE_TOL_NM = 1e-12  # as the drive-level statics: nine orders below the ~1e-3 N m torques
_BOUND_TOL_N = 1e-9  # IPOPT keeps bounds to about its tolerance
IPOPT_OPTIONS = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-12,
          "ipopt.constr_viol_tol": 1e-13, "ipopt.max_iter": 300}


@dataclass(kw_only=True)
class Fixation(SolveResult):
    """An eye's drives and orientation looking along lines of sight (:func:`fixation_drives`).

    Attributes
    ----------
    gaze : (..., 3) unit lines of sight, model frame.
    rotation_vector : (..., 3) the held orientations [rad], model frame (NaN where not holdable).
    torsion : (...) the rotation about the line of sight from the Listing orientation [rad].
    drives, forces : (..., N) [N] (NaN where not holdable).
    holdable : (...) True where drives within the bounds hold the eye in equilibrium along the line of sight.
    stable : (...) holdable, and the equilibrium is stable (:func:`~eyecontrol.clinical.statics.stiffness`
        positive definite): the eye fixes the line of sight.
    min_stiffness : (...) the stiffness's least eigenvalue [N m/rad] (NaN where not holdable).
    case_status : (...) "holdable" (and stable), "unstable" (held only at a saddle, module docstring),
        "not holdable" or "not converged" (an NLP that found a holdable point but no least-effort optimum).
    residuals : (...) equilibrium torque residual [N m]; residual : the largest.
    method : "listing" (mirror pulleys, exact) or "nlp" (torsion free, IPOPT).
    """

    gaze: np.ndarray
    rotation_vector: np.ndarray
    torsion: np.ndarray
    drives: np.ndarray
    forces: np.ndarray
    holdable: np.ndarray
    stable: np.ndarray
    min_stiffness: np.ndarray
    case_status: np.ndarray
    residuals: np.ndarray
    method: str
    bounds: DriveBounds


def _angle_from_primary(g: np.ndarray) -> np.ndarray:
    return np.arctan2(np.hypot(g[..., 0], g[..., 1]), g[..., 2])


def _check_gaze(gaze: ArrayLike) -> np.ndarray:
    g = check_angles(gaze, "gaze", _angle_from_primary)
    norm = np.linalg.norm(g, axis=-1, keepdims=True)
    if np.any(norm == 0):
        raise InvalidInput("gaze must be non-zero directions")
    return g / norm


def _qmul(p: ca.SX, q: ca.SX) -> ca.SX:
    """Hamilton product of two quaternions, scalar first."""
    return ca.vertcat(p[0] * q[0] - ca.dot(p[1:4], q[1:4]), p[0] * q[1:4] + q[0] * p[1:4] + ca.cross(p[1:4], q[1:4]))


def twisted(g: ca.SX, tau: ca.SX, qL: ca.SX) -> ca.SX:
    """The quaternion of ``R = Rot(g, tau) R_L``: the Listing orientation turned by ``tau`` about the line of sight."""
    return _qmul(ca.vertcat(ca.cos(tau / 2), ca.sin(tau / 2) * g), qL)


def equilibrium_constraints(params: PlantParams, muscle: str, q: ca.SX, N: ca.SX,
                            pin: ca.SX) -> tuple[ca.SX, ca.SX]:
    """``(eq, taut)``: the rest equilibrium of eq. (5) [rad] (zero) and the taut tendons' tensions (>= 0) at ``q``.

    ``pin`` marks the muscles that rest slack at their floor (tension ``max(f, 0)``).
    """
    plant = build_plant(params, muscle)
    geo = casadi_geometry(params)
    T = plant.tension(ca.vertcat(q, ca.DM.zeros(3), N), ca.DM.zeros(plant.nu))  # a N + c(u) at rest
    f = (1 - pin) * T + pin * ca.fmax(T, 0.0)
    if params.path == "arc" and params.K3 == 0.0:
        eq = geo.quat_to_rotvec(q) - (params.radius / params.K) * (geo.torque_directions(q) @ f)
    else:
        eq = (ca_elastic_torque(geo.quat_to_rotvec(q), params) - geo.moment_arms(q) @ f) / params.K
    return eq, (1 - pin) * T


def pinned(params: PlantParams, u: np.ndarray, bounds: DriveBounds) -> np.ndarray:
    """1.0 for the muscles that no drive within the bounds pulls taut at ``u`` (3,), else 0.0."""
    a, c = _affine_tension(build_plant(params, bounds.muscle), rotvec_to_quat(u)[None], np.zeros((1, 3)))
    return ((a[0] == 0) | (a[0] * np.array(bounds.nmax) + c[0] <= 0)).astype(float)


@lru_cache(maxsize=16)
def _nlps(params: PlantParams, muscle: str) -> tuple[ca.Function, ca.Function]:
    """The least-effort and the feasibility NLPs in ``x = (N (n), tau)``, ``p = (q_L (4), g (3), pinned (n))``."""
    n = params.n_muscles
    N, tau = ca.SX.sym("N", n), ca.SX.sym("tau")
    qL, g, pin = ca.SX.sym("qL", 4), ca.SX.sym("g", 3), ca.SX.sym("pin", n)
    eq, taut = equilibrium_constraints(params, muscle, twisted(g, tau, qL), N, pin)
    x, p = ca.vertcat(N, tau), ca.vertcat(qL, g, pin)
    effort = ca.nlpsol("fixation_effort", "ipopt", {"x": x, "p": p, "f": 0.5 * ca.sumsqr(N),
                                                    "g": ca.vertcat(eq, taut)}, IPOPT_OPTIONS)
    # the residual in units of 1e-4 rad keeps the objective O(1) where it matters
    feasible = ca.nlpsol("fixation_feasible", "ipopt", {"x": x, "p": p, "f": 0.5 * ca.sumsqr(eq * 1e4),
                                                        "g": taut}, IPOPT_OPTIONS)
    return effort, feasible


def certify(params: PlantParams, u: np.ndarray, N: np.ndarray, bounds: DriveBounds) -> tuple[bool, float]:
    """An independent check of drives ``N`` at ``u``: within the bounds, and their tensions hold ``u`` (numpy geometry).

    Returns whether they pass and the torque residual [N m].
    """
    f = rest_tension(build_plant(params, bounds.muscle), u, N)
    gap = float(np.linalg.norm(pulley_torque(u, f, params) - elastic_torque(u, params)))
    inside = bool(np.all(N >= np.array(bounds.floor) - _BOUND_TOL_N)
                  and np.all(N <= np.array(bounds.nmax) + _BOUND_TOL_N))
    return inside and gap <= _TORQUE_TOL_NM and bool(np.all(np.isfinite(u))), gap


def _nlp_case(params: PlantParams, g: np.ndarray, uL: np.ndarray, listing: tuple[bool, np.ndarray],
              bounds: DriveBounds, least_effort: bool,
              start: np.ndarray | None = None) -> tuple[str, np.ndarray, float, np.ndarray, float]:
    """One line of sight by NLP: (status, drives, tau, rotation vector, residual).

    ``listing`` says whether the Listing drives hold the line of sight, and gives them;
    ``start`` (N (n), tau) seeds the feasibility search (a neighbouring solution).
    """
    effort, feasible = _nlps(params, bounds.muscle)
    n = params.n_muscles
    floor, nmax = np.array(bounds.floor), np.array(bounds.nmax)
    pin = pinned(params, uL, bounds)
    qL = rotvec_to_quat(uL)
    p = np.concatenate([qL, g, pin])
    lim = math.radians(TORSION_SEARCH_DEG)
    lbx = np.concatenate([floor, [-lim]])
    ubx = np.concatenate([np.where(pin > 0, floor, nmax), [lim]])

    def orientation(tau: float) -> np.ndarray:
        return quat_to_rotvec(quat_multiply(np.concatenate([[math.cos(tau / 2)], math.sin(tau / 2) * g]), qL))

    held, N_listing = listing
    x0 = np.concatenate([N_listing, [0.0]]) if held else None
    if held and not least_effort:
        return "holdable", N_listing, 0.0, uL, certify(params, uL, N_listing, bounds)[1]
    if x0 is None:  # no drives hold the Listing orientation: look for any holdable torsion first
        seed = np.concatenate([floor + 0.1, [0.0]]) if start is None else np.asarray(start, dtype=float)
        sol = feasible(x0=np.clip(seed, lbx, ubx), p=p, lbx=lbx, ubx=ubx, lbg=0.0, ubg=np.inf)
        x = np.array(sol["x"]).ravel()
        ok, gap = certify(params, orientation(x[n]), x[:n], bounds)
        if not ok:
            return "not holdable", x[:n], x[n], orientation(x[n]), gap
        x0 = x
        if not least_effort:
            return "holdable", x[:n], x[n], orientation(x[n]), gap
    sol = effort(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=np.concatenate([np.zeros(3), np.zeros(n)]),
                 ubg=np.concatenate([np.zeros(3), np.full(n, np.inf)]))
    x = np.array(sol["x"]).ravel()
    stats = effort.stats()
    ok, gap = certify(params, orientation(x[n]), x[:n], bounds)
    if ok and stats.get("return_status") in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        return "holdable", x[:n], x[n], orientation(x[n]), gap
    return "not converged", x0[:n], x0[n], orientation(x0[n]), certify(params, orientation(x0[n]), x0[:n],
                                                                        bounds)[1]


def _least_stiffness(params: PlantParams, muscle: str, u: np.ndarray, N: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """The stiffness's least eigenvalue [N m/rad] where ``ok`` (n,) holds ``u`` (n, 3) with ``N`` (n, m), else NaN."""
    least = _min_stiffness(params, muscle, np.where(ok[:, None], u, 0.0),
                           np.where(ok[:, None], np.maximum(N, 0.0), 0.0))  # IPOPT may undershoot a 0 floor by 1e-9
    return np.where(ok, least, np.nan)


def fixation_drives(params: PlantParams, gaze: ArrayLike, *, bounds: DriveBounds | None = None,
                    least_effort: bool = True, torsion: ArrayLike = 0.0) -> Fixation:
    """The least-effort drives with which the eye of ``params`` looks along ``gaze`` (..., 3) (model frame).

    Parameters
    ----------
    params : the eye, pathologies included, in its model frame.
    gaze : lines of sight, need not be unit; at most 50 deg from primary.
    bounds : the drive bounds (:func:`~eyecontrol.clinical.statics.drive_bounds`).
    least_effort : False stops at the first holdable drives found (a feasibility
        test, for the motility field) unless they are a saddle; the Listing path
        is exact either way.
    torsion : a torsion about the line of sight [rad], positive intorsion, added to
        Listing's (the ocular counter-roll of a head tilt); its orientation takes the
        Listing orientation's place above.

    Only ``stable`` points are fixed; ``holdable`` but not stable ones are reported
    ``unstable`` (module docstring), with their drives and orientation.
    """
    bounds = bounds or drive_bounds(params=params)
    g = _check_gaze(gaze)
    t0 = time.perf_counter()
    shape = g.shape[:-1]
    g2 = g.reshape(-1, 3)
    alpha, theta = listing_from_gaze(g2)
    T = np.broadcast_to(np.asarray(torsion, dtype=float), shape).reshape(-1)
    uL = listing_rotvec(alpha, theta) if not np.any(T) else torsion_rotvec(alpha, theta, T)
    hold = hold_drives(params, uL, bounds=bounds, strict=False)
    n = g2.shape[0]
    u, N, tau = uL.copy(), hold.drives.copy(), np.zeros(n)
    status = np.where(hold.holdable, "holdable", "not holdable").astype(object)
    gaps = hold.residuals.copy()
    method = "listing" if params.is_mirror and not np.any(T) else "nlp"
    # with the obliques the torsion is controlled: Listing's law wherever the Listing drives hold (docstring)
    obliques = params.muscles != RECTI
    if method == "nlp":
        start = None
        for k in range(n):  # consecutive lines of sight (a ray of the motility grid) seed each other
            if obliques and hold.holdable[k]:
                start = np.append(N[k], 0.0)
                continue
            listing = (bool(hold.holdable[k]), hold.drives[k])
            s, N[k], tau[k], u[k], gaps[k] = _nlp_case(params, g2[k], uL[k], listing, bounds, least_effort, start)
            if s == "holdable" and not least_effort and not _least_stiffness(
                    params, bounds.muscle, u[k:k + 1], N[k:k + 1], np.ones(1, bool))[0] > STIFFNESS_TOL_NM_PER_RAD:
                # the first drives found hold a saddle: the least-effort ones may hold the line of sight stably
                s, N[k], tau[k], u[k], gaps[k] = _nlp_case(params, g2[k], uL[k], listing, bounds, True, start)
            status[k] = s
            start = np.append(N[k], tau[k]) if s == "holdable" else None
    ok = status == "holdable"
    m = params.n_muscles
    u = np.where(ok[:, None], u, np.nan)
    N = np.where(ok[:, None], N, np.nan)
    f = np.where(ok[:, None], rest_tension(build_plant(params, bounds.muscle), np.nan_to_num(u), np.nan_to_num(N)),
                 np.nan)
    gaps = np.where(ok, gaps, np.nan)
    least = _least_stiffness(params, bounds.muscle, u, N, ok)
    with np.errstate(invalid="ignore"):
        stable = ok & (least > STIFFNESS_TOL_NM_PER_RAD)
    status[ok & ~stable] = "unstable"
    bad = [x for x in ("not converged", "not holdable", "unstable") if np.any(status == x)]
    overall = bad[0] if bad else "holdable"
    return Fixation(gaze=g, rotation_vector=u.reshape(shape + (3,)), torsion=np.where(ok, tau + T, np.nan).reshape(shape),
                    drives=N.reshape(shape + (m,)), forces=f.reshape(shape + (m,)), holdable=ok.reshape(shape),
                    stable=stable.reshape(shape), min_stiffness=least.reshape(shape),
                    case_status=status.astype(str).reshape(shape), residuals=gaps.reshape(shape),
                    residual=float(np.nanmax(gaps, initial=0.0)) if ok.any() else math.nan, method=method,
                    bounds=bounds, status=overall, converged=bool(stable.all()),
                    solver="face enumeration" if method == "listing" else "ipopt (CasADi nlpsol)",
                    solve_time_s=time.perf_counter() - t0)
