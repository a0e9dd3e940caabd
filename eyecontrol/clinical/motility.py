"""The motility field: the lines of sight each eye can hold within its drive bounds.

A line of sight is *holdable* when some drives within each muscle's
``[floor, nmax]`` hold an orientation along it at rest, with taut tendons, and
hold it stably: the feasibility of the least-effort problem of
:func:`~eyecontrol.clinical.fixation.fixation_drives` (exact for mirror
pulleys; with a recession or a displaced pulley, torsion about the line of
sight is free), and a positive definite stiffness there.  A line of sight
that the drives hold only at a saddle is marked ``unstable`` in
``case_status`` and counts as not holdable.  The field is a polar map: directions ``phi`` in the head
frame (0 deg towards the subject's left, ``+h1``; 90 deg up; the same for
both eyes, so that 0 deg is abduction for the left eye and adduction for the
right), and eccentricities ``epsilon`` from primary position up to the
supported 50 deg: the line of sight ``(sin e cos phi, sin e sin phi, cos e)``.
For each direction the largest holdable eccentricity is refined between the
last holdable grid point and the next one: by bisection on the exact
feasibility (to ``REFINE_DEG``) with mirror pulleys, and otherwise by one NLP
that maximises the eccentricity from the last holdable grid point's drives and
torsion (IPOPT, accepted when the independent equilibrium check passes and the
end is stable, else the grid point stands).  It is 50 deg where the whole ray is holdable, NaN
where none of it is.  A palsy shrinks the field on the side of the paretic
muscle.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..binocular.head import EYES, Head, to_eye_frame
from ..errors import InvalidInput
from ..geometry import quat_multiply, quat_to_rotvec
from ..inverse.torsion import COUNTER_ROLL_GAIN
from ..limits import THETA_MAX_DEG, check, check_int
from ..params import PlantParams
from ..results import SolveResult
from .fixation import IPOPT_OPTIONS, TORSION_SEARCH_DEG, certify, equilibrium_constraints, fixation_drives, pinned, \
    twisted
from .pathology import Pathology, affected_eyes, apply_pathologies, normalise
from .statics import STIFFNESS_TOL_NM_PER_RAD, DriveBounds, _min_stiffness, drive_bounds

__all__ = ["MotilityField", "Motility", "motility_field", "motility", "REFINE_DEG", "DIRECTIONS_DEFAULT",
           "STEP_DEG_DEFAULT"]

DIRECTIONS_DEFAULT = 36  # every 10 deg
STEP_DEG_DEFAULT = 5.0  # eccentricities 0, 5, ..., 50 deg
REFINE_DEG = 0.01  # the largest holdable eccentricity is bracketed this finely


@dataclass(kw_only=True)
class MotilityField(SolveResult):
    """One eye's motility field (:func:`motility_field`).

    Attributes
    ----------
    eye : ``"left"`` or ``"right"``.
    directions : (D,) [rad] head-frame directions (0 towards the subject's left, pi/2 up).
    eccentricities : (E,) [rad] from primary position.
    holdable : (D, E) True where the line of sight is holdable (stably).
    case_status : (D, E) the fixations' status (:class:`~eyecontrol.clinical.fixation.Fixation`): "holdable",
        "unstable" (held only at a saddle), "not holdable" or "not converged".
    largest : (D,) [rad] the largest holdable eccentricity per direction (NaN: none).
    method : "listing" (mirror pulleys, exact) or "nlp" (torsion free).
    """

    eye: str
    directions: np.ndarray
    eccentricities: np.ndarray
    holdable: np.ndarray
    case_status: np.ndarray
    largest: np.ndarray
    method: str


@dataclass(kw_only=True)
class Motility(SolveResult):
    """Both eyes' motility fields for a pathology (:func:`motility`): ``left``, ``right``, ``pathology``."""

    left: MotilityField
    right: MotilityField
    pathology: tuple[Pathology, ...]
    paretic: tuple[str, ...]
    bounds: DriveBounds


def _gaze(eye: str, phi: np.ndarray, eps: np.ndarray) -> np.ndarray:
    head = np.stack([np.sin(eps) * np.cos(phi), np.sin(eps) * np.sin(phi), np.cos(eps)], -1)
    return to_eye_frame(eye, head)


@lru_cache(maxsize=16)
def _reach_nlp(params: PlantParams, muscle: str) -> ca.Function:
    """max epsilon over ``x = (N (n), tau, epsilon)``, ``p = (cos phi, sin phi, pinned (n))`` (model-frame phi)."""
    n = params.n_muscles
    N, tau, eps = ca.SX.sym("N", n), ca.SX.sym("tau"), ca.SX.sym("eps")
    c, s, pin = ca.SX.sym("c"), ca.SX.sym("s"), ca.SX.sym("pin", n)
    g = ca.vertcat(ca.sin(eps) * c, ca.sin(eps) * s, ca.cos(eps))
    qL = ca.vertcat(ca.cos(eps / 2), ca.sin(eps / 2) * ca.vertcat(-s, c, 0))  # the Listing turn h3 -> g
    eq, taut = equilibrium_constraints(params, muscle, twisted(g, tau, qL), N, pin)
    return ca.nlpsol("motility_reach", "ipopt", {"x": ca.vertcat(N, tau, eps), "p": ca.vertcat(c, s, pin),
                                                  "f": -eps, "g": ca.vertcat(eq, taut)}, IPOPT_OPTIONS)


def _reach(params: PlantParams, eye: str, phi: float, lo: float, hi: float, start: np.ndarray,
           bounds: DriveBounds) -> float:
    """The largest holdable eccentricity in [lo, hi] [rad] along ``phi``, climbing from ``start`` (N, tau) at lo."""
    d = to_eye_frame(eye, np.array([math.cos(phi), math.sin(phi), 0.0]))  # the direction in the model frame
    cp, sp = float(d[0]), float(d[1])
    uL = np.array([-sp, cp, 0.0]) * lo
    pin = pinned(params, uL, bounds)
    lim = math.radians(TORSION_SEARCH_DEG)
    floor, nmax = np.array(bounds.floor), np.array(bounds.nmax)
    lbx = np.concatenate([floor, [-lim, lo]])
    ubx = np.concatenate([np.where(pin > 0, floor, nmax), [lim, hi]])
    nlp = _reach_nlp(params, bounds.muscle)
    n = params.n_muscles
    sol = nlp(x0=np.clip(np.append(start, lo), lbx, ubx), p=np.concatenate([[cp, sp], pin]), lbx=lbx, ubx=ubx,
              lbg=np.zeros(3 + n), ubg=np.concatenate([np.zeros(3), np.full(n, np.inf)]))
    x = np.array(sol["x"]).ravel()
    N, tau, e = x[:n], x[n], x[n + 1]
    g = np.array([math.sin(e) * cp, math.sin(e) * sp, math.cos(e)])
    qL = np.concatenate([[math.cos(e / 2)], math.sin(e / 2) * np.array([-sp, cp, 0.0])])
    u = quat_to_rotvec(quat_multiply(np.concatenate([[math.cos(tau / 2)], math.sin(tau / 2) * g]), qL))
    # the climb is trusted only where the independent check of its end (equilibrium, bounds) passes
    if nlp.stats().get("return_status") in ("Solve_Succeeded", "Solved_To_Acceptable_Level") and \
            certify(params, u, N, bounds)[0] and \
            _min_stiffness(params, bounds.muscle, u[None], np.maximum(N, 0.0)[None])[0] > STIFFNESS_TOL_NM_PER_RAD:
        return float(e)
    return lo


def motility_field(params: PlantParams, eye: str = "left", *, bounds: DriveBounds | None = None,
                   directions: int = DIRECTIONS_DEFAULT, step_deg: float = STEP_DEG_DEFAULT,
                   torsion: float = 0.0) -> MotilityField:
    """The motility field of the eye ``params`` (its model frame) seated as ``eye`` (module docstring).

    ``torsion`` [rad] (positive intorsion) is added to Listing's at every line of sight: the counter-roll
    of a head tilt.
    """
    if eye not in EYES:
        raise InvalidInput(f"eye must be 'left' or 'right', got {eye!r}")
    bounds = bounds or drive_bounds(params=params)
    n_dir = check_int("directions", directions, "directions")
    step = check("motility_step", step_deg, "step_deg")
    t0 = time.perf_counter()
    phi = np.linspace(0.0, 2 * math.pi, n_dir, endpoint=False)
    eps = np.radians(np.append(np.arange(0.0, THETA_MAX_DEG, step), THETA_MAX_DEG))
    P, E = np.meshgrid(phi, eps, indexing="ij")

    def holdable(p: np.ndarray, e: np.ndarray) -> np.ndarray:
        return fixation_drives(params, _gaze(eye, p, e), bounds=bounds, least_effort=False, torsion=torsion).stable

    method = "listing" if params.is_mirror and torsion == 0.0 else "nlp"
    fix = fixation_drives(params, _gaze(eye, P, E), bounds=bounds, least_effort=False, torsion=torsion)
    grid = fix.stable
    largest = np.full(n_dir, np.nan)
    any_held = grid.any(1)
    last = np.where(any_held, eps.size - 1 - np.argmax(grid[:, ::-1], axis=1), -1)
    full = any_held & (last == eps.size - 1)
    largest[full] = eps[-1]
    rays = np.flatnonzero(any_held & ~full)
    if rays.size and method == "listing":  # bisection between the last holdable grid point and the next
        lo, hi = eps[last[rays]], eps[last[rays] + 1]
        while np.max(hi - lo) > math.radians(REFINE_DEG):
            mid = 0.5 * (lo + hi)
            ok = holdable(phi[rays], mid)
            lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        largest[rays] = lo
    for j in rays if method == "nlp" else ():
        k = last[j]
        largest[j] = _reach(params, eye, phi[j], eps[k], eps[k + 1], np.append(fix.drives[j, k], fix.torsion[j, k]),
                            bounds)
    return MotilityField(eye=eye, directions=phi, eccentricities=eps, holdable=grid, case_status=fix.case_status,
                         largest=largest, method=method,
                         status="ok", converged=True, solver="face enumeration" if method == "listing" else
                         "ipopt (CasADi nlpsol)", solve_time_s=time.perf_counter() - t0)


def motility(pathology: Iterable[Pathology] = (), *, head: Head | None = None, bounds: DriveBounds | None = None,
             directions: int = DIRECTIONS_DEFAULT, step_deg: float = STEP_DEG_DEFAULT, head_tilt: float = 0.0,
             counter_roll_gain: float = COUNTER_ROLL_GAIN) -> Motility:
    """Both eyes' motility fields with ``pathology`` applied to the healthy ``head`` (the paper's by default).

    A ``head_tilt`` [rad] (positive right ear down) makes each eye hold its counter-roll,
    ``counter_roll_gain * head_tilt`` against the tilt (:func:`eyecontrol.binocular.rules.fixation_orientations`).
    """
    pathology = normalise(pathology)
    head = head or Head()
    bounds = bounds or drive_bounds(params=head.left)
    sick = apply_pathologies(head, pathology)
    tilt = math.radians(check("head_tilt", math.degrees(float(head_tilt)), "head_tilt"))
    roll = check("counter_roll_gain", counter_roll_gain, "counter_roll_gain") * tilt
    t0 = time.perf_counter()
    fields = {eye: motility_field(sick.params(eye), eye, bounds=bounds, directions=directions, step_deg=step_deg,
                                  torsion=-roll if eye == "left" else roll)
              for eye in EYES}
    return Motility(left=fields["left"], right=fields["right"], pathology=pathology, paretic=affected_eyes(pathology),
                    bounds=bounds, status="ok", converged=True, solver=", ".join(f.solver for f in fields.values()),
                    solve_time_s=time.perf_counter() - t0)
