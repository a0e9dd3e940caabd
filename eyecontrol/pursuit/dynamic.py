"""The dynamic inverse problem: the tensions, active states and drives that move the eye along a path.

At each instant the torque ``tau = J w' + B w + K u`` of eq. (10)
(:mod:`.kinematics`) must come from the four muscles.  The split among them
is the least-effort one *in active states*, the per-instant problem of
:func:`eyecontrol.saccade.holding.least_effort_state`::

    min 1/2 sum (F_i - tone)^2   s.t.   sum_i f_i r m_i = tau (in the half-angle plane),
    f_i = a_i F_i + c_i,   F_i >= floor,   fmin <= f_i <= fmax,

where the muscle's passive length and velocity terms sit in ``c_i`` (linear
muscle ``f = F - K_LT s - B sdot``; Hill: ``f = F f_l f_v + F_pe - B_m sdot``).
Least-effort *tensions* with ``f >= 0`` are not enough: a stretched antagonist
carries passive tension, so its active state, and its drive, would go
negative.  The problem is solved exactly for all samples at once.  With
Listing's law and the mirror pulleys the torque lies in the muscles'
half-angle plane (:mod:`.kinematics`), so its two in-plane rows are the whole
equilibrium; the three-row residual with the pulley geometry of eq. (5) is
reported (``torque_residual``), and the component out of the plane
(``out_of_plane_torque``).  Under L2 on active pulleys the path is the turned
frame's and its torque includes the frame torque (:mod:`.l2`), whose
component out of the plane no tensions produce: it is the one part of the
torque exempt from the residual check, and it is reported.

The drives invert eq. (15) (:mod:`.activation`), which needs ``dF/dt``.  The
optimum ``F(t)`` is the solution of a parametric QP; on each face (which
muscles sit at a bound) it is a smooth function of the data ``A(t), b(t)``
and the bounds, so ``dF/dt`` follows exactly from the data's time
derivatives (CasADi forward AD along the path's jet) by differentiating the
face's optimality conditions ``F_free = tone + A_free^T lam``, ``A F = b``::

    lam' = G^+ (b' - A' F - A_fixed F_fixed' - A_free A_free'^T lam),   G = A_free A_free^T,
    F_free' = A_free'^T lam + A_free^T lam',   F_fixed' = (bound)'.

``F(t)`` is continuous; ``dF/dt``, and so the drive, jumps where a muscle
reaches or leaves its floor.  The rows here are written in a basis of the
half-angle plane that turns smoothly with the orientation (``e1`` the
projection of ``h1``), so that they can be differentiated through primary
position, where ``alpha`` is undefined; the optimum does not depend on the basis.

The Hill muscle is invertible where its force-velocity factor is positive:
a rectus that shortens faster than ``v_max l_opt`` (0.4 m/s, about 2000 deg/s
of rotation) produces no active tension, so no drive gives it its share.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from ..binocular.head import rotvec_to_head_frame
from ..errors import Infeasible, InvalidInput
from ..geometry import MUSCLES, casadi_geometry, moment_arms, quat_to_rotvec, rotvec_to_quat
from ..limits import check
from ..muscles import MUSCLE_MODELS
from ..names import labels
from ..params import PlantParams
from ..plant import Plant, build_plant
from ..results import SolveResult, to_jsonable
from ..saccade.holding import REST_TONE_N, least_effort_state
from ..saccade.ocp import N_MAX
from .activation import drive_for_rate
from .kinematics import EyeKinematics, evaluate
from .l2 import compose_turn, turn_vectors
from .paths import when

if TYPE_CHECKING:
    from .verify import Tracking

__all__ = ["PursuitResult", "dynamic_inverse", "raise_if_saturated", "DRIVE_MAX_N",
           "TORQUE_RESIDUAL_REL"]

DRIVE_MAX_N = N_MAX  # the drive bounds 0 <= N <= N_max, as in the saccade OCP
# The tensions must give the path's torque on all three rows (eq. 5) to round-off: relative to the largest torque.
TORQUE_RESIDUAL_REL = 1e-9
_CHUNK = 8192  # samples per least-effort call: the face enumeration holds (samples x faces x 2 x 4) arrays
_BOUND_TOL = 1e-12  # a muscle this close to a bound [N, relative to 1 + |F|] sits on it
_A_MIN = 1e-9  # active-tension factor below which the active state no longer moves the tension


@dataclass(kw_only=True)
class PursuitResult(SolveResult):
    """The dynamic inverse of one eye's path (SI units, the eye's model frame).

    Attributes
    ----------
    t : (T,) [s].
    rotation_vector, angular_velocity, angular_acceleration, torque : (T, 3) the path's
        ``u`` [rad], ``w`` [rad/s], ``w'`` [rad/s^2] and eq. (10)'s ``tau`` [N m].
    forces : (T, N) tensions [N]; active_state : (T, N) ``F`` [N]; active_state_rate : (T, N) [N/s].
    drive : (T, N) the neural drives [N] to command: ``required_drive``, clipped into its bounds when
        saturation is allowed; between samples the plant is driven by their linear interpolation.
    required_drive : (T, N) the drives eq. (15) needs to follow the path [N], unclipped.
    torque_residual : (T,) ``|sum f_i r m_i(u) - tau|`` with eq. (5)'s directions [N m].
    out_of_plane_torque : (T,) ``|n . tau|``, the torque out of the half-angle plane [N m].
    velocity_plane_angle : (T,) the angle of ``w`` to the half-angle plane [rad] (0 where ``w = 0``).
    face : (T, N) int8, where each muscle's active state sits: 0 free, 1 at its lower bound (the floor,
        or ``fmin`` of its tension), 2 at its upper bound; the drive jumps where this changes.
    feasible : the drives lie within ``[0, drive_max]``; violation : what broke them first, and
        violation_time : when [s], else None.
    muscle, eye, floor, tone, fmin, fmax, drive_max : the problem solved (``eye`` None for one eye).
    tracking : the forward simulation, once verified.
    residual : the largest ``torque_residual`` [N m].
    frame_torque : (T, 3) under L2 on active pulleys (:mod:`.l2`), the torque of carrying the globe
        round with the turning pulleys, included in ``torque`` [N m]; else None.  The path's vectors
        (``rotation_vector`` etc.) are then the turned frame's.
    frame_torque_out_of_plane : (T,) ``|n . frame_torque|``, which no tensions produce [N m]; else None.
    primary_turn, primary_turn_rate : (T,) the pulleys' turn ``psi`` [rad] and ``psi'`` [rad/s]; else None.
    """

    t: np.ndarray
    rotation_vector: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    torque: np.ndarray
    forces: np.ndarray
    active_state: np.ndarray
    active_state_rate: np.ndarray
    drive: np.ndarray
    required_drive: np.ndarray
    torque_residual: np.ndarray
    out_of_plane_torque: np.ndarray
    velocity_plane_angle: np.ndarray
    face: np.ndarray
    feasible: bool
    violation: str | None
    violation_time: float | None
    muscle: str
    eye: str | None
    floor: float
    tone: float
    fmin: float
    fmax: float
    drive_max: float
    params: PlantParams = field(repr=False)
    tracking: Tracking | None = None
    frame_torque: np.ndarray | None = None
    frame_torque_out_of_plane: np.ndarray | None = None
    primary_turn: np.ndarray | None = None
    primary_turn_rate: np.ndarray | None = None

    @property
    def turning(self) -> bool:
        """The pulleys turn during the movement (L2 on active pulleys)."""
        return self.primary_turn is not None

    def eye_frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The path's ``u``, ``omega`` and the muscles' torque in the eye's model frame (head-fixed axes).

        The path's own vectors, unless the pulleys turn: then ``R = Q R'``,
        ``omega = psi' h2 + Q omega'`` and ``Q tau'`` (:mod:`.l2`).
        """
        if not self.turning:
            return self.rotation_vector, self.angular_velocity, self.torque
        psi = self.primary_turn
        u = quat_to_rotvec(compose_turn(psi, rotvec_to_quat(self.rotation_vector)))
        w = turn_vectors(psi, self.angular_velocity)
        w[:, 1] += self.primary_turn_rate
        return u, w, turn_vectors(psi, self.torque)

    @property
    def max_drive(self) -> float:
        """The largest drive the path needs [N] (before any clipping)."""
        return float(np.max(self.required_drive))

    @property
    def min_drive(self) -> float:
        """The least drive the path needs [N] (negative: a muscle would have to relax faster than it can)."""
        return float(np.min(self.required_drive))

    @property
    def max_force(self) -> float:
        return float(np.max(self.forces))

    def to_dict(self) -> dict[str, Any]:
        out = super().to_dict()
        out.pop("params", None)
        return out

    def summary(self) -> dict[str, Any]:
        """The command line's JSON for this eye: degrees, newtons, the time series and the verdicts.

        Vectors are in the head frame: the right eye's model frame is mirrored back
        (:func:`eyecontrol.binocular.head.rotvec_to_head_frame`); torsion is the
        model frame's, positive for intorsion in either eye.
        """
        deg = np.degrees
        tr = self.tracking
        head = (lambda v: v) if self.eye is None else (lambda v: rotvec_to_head_frame(self.eye, v))
        u, w, tau = self.eye_frame()
        out = {
            "t": self.t,
            "muscles": labels(self.params.muscles),
            "rotation_vector_deg": deg(head(u)),
            "angular_velocity_deg_s": deg(head(w)),
            "torque_Nm": head(tau),
            "forces_N": self.forces,
            "active_state_N": self.active_state,
            "drive": self.drive,
            "max_tracking_error_deg": None if tr is None else deg(tr.max_error),
            "max_drive_N": self.max_drive,
            "min_drive_N": self.min_drive,
            "max_force_N": self.max_force,
            "max_torsion_deg": deg(float(np.max(np.abs(u[:, 2])))) if tr is None
            else deg(tr.max_torsion),
            "max_torque_residual_Nm": float(np.max(self.torque_residual)),
            "max_out_of_plane_torque_Nm": float(np.max(self.out_of_plane_torque)),
            "max_velocity_plane_angle_rad": float(np.max(self.velocity_plane_angle)),
            "feasible": self.feasible,
            "violation": self.violation,
            "status": self.status,
            "converged": self.converged,
            "muscle": self.muscle,
            "solve_time_s": self.solve_time_s,
        }
        if self.turning:
            out["primary_turn_deg"] = deg(self.primary_turn)
            out["frame_torque_Nm"] = np.linalg.norm(self.frame_torque, axis=-1)
            out["max_frame_torque_Nm"] = float(np.max(out["frame_torque_Nm"]))
            out["max_frame_torque_out_of_plane_Nm"] = float(np.max(self.frame_torque_out_of_plane))
        if not self.feasible:
            out["required_drive_N"] = self.required_drive
        if tr is not None and tr.target_error is not None:
            out["target_error_deg"] = deg(tr.target_error)
            out["max_target_error_settled_deg"] = deg(tr.max_target_error_settled)
        return to_jsonable(out)


@lru_cache(maxsize=16)
def _problem_data(plant: Plant) -> ca.Function:
    """``(q, w, tau, q', w', tau') -> (A, b, a, c, A', b', a', c')``: the per-instant QP and its time derivative.

    ``f = a F + c`` (both muscle models are affine in ``F``); ``A F = b`` are the
    two rows of the torque balance in the half-angle plane, in the basis
    ``e1 = h1 - (h1 . n) n`` (normalised), ``e2 = n x e1``; ``A`` is flattened
    column by column.
    """
    q, w, tau = ca.SX.sym("q", 4), ca.SX.sym("w", 3), ca.SX.sym("tau", 3)
    dq, dw, dtau = ca.SX.sym("dq", 4), ca.SX.sym("dw", 3), ca.SX.sym("dtau", 3)
    r = plant.params.radius
    m = plant.nu
    rest = ca.DM.zeros(plant.nx - 7 - m)
    c = plant.tension(ca.vertcat(q, w, ca.DM.zeros(m), rest), ca.DM.zeros(m))
    a = plant.tension(ca.vertcat(q, w, ca.DM.ones(m), rest), ca.DM.zeros(m)) - c
    if plant.params.is_paper_set:
        M = r * casadi_geometry(plant.params).torque_directions(q / ca.norm_2(q))  # 3 x 4, eq. (5)
        h1, h3 = ca.DM([1.0, 0.0, 0.0]), ca.DM([0.0, 0.0, 1.0])
        n = q[0] * h3 - ca.cross(h3, q[1:4])
        n = n / ca.norm_2(n)
        e1 = h1 - n[0] * n
        e1 = e1 / ca.norm_2(e1)
        E = ca.horzcat(e1, ca.cross(n, e1)).T  # 2 x 3
    else:  # the obliques hold the torsion too: all three rows of eq. (5), with the paths' moment arms
        M = casadi_geometry(plant.params).moment_arms(q / ca.norm_2(q))  # 3 x N
        E = ca.DM.eye(3)
    A = (E @ M) @ ca.diag(a)
    b = E @ (tau - M @ c)
    values = ca.vertcat(ca.vec(A), b, a, c)
    rates = ca.jtimes(values, ca.vertcat(q, w, tau), ca.vertcat(dq, dw, dtau))
    # common subexpressions eliminated: the derivative repeats much of the value (2629 -> 1141 operations)
    return ca.Function("pursuit_qp_data", [q, w, tau, dq, dw, dtau], [values, rates], {"cse": True})


def _split(values: np.ndarray, m: int = 4, rows: int = 2) -> tuple[np.ndarray, ...]:
    """(T, rows m + rows + 2 m) -> A (T, rows, m), b (T, rows), a (T, m), c (T, m); ``A`` was stored column by
    column."""
    k = rows * m
    return (values[:, :k].reshape(-1, m, rows).transpose(0, 2, 1), values[:, k:k + rows],
            values[:, k + rows:k + rows + m], values[:, k + rows + m:k + rows + 2 * m])


def _at(t: np.ndarray, k: int, eye: str | None) -> str:
    """``"at t = 0.941 s the left eye's"``: the start of a message about sample ``k``."""
    return f"{when(t[k])} the {'' if eye is None else eye + ' '}eye's"


def _first_infeasible(plant: Plant, kin: EyeKinematics, sl: slice, floor: float, tone: float, fmin: float,
                      fmax: float) -> int:
    """The first sample of ``sl`` whose least-effort problem has no solution (bisection on prefixes)."""
    lo, hi = sl.start, sl.stop  # the prefix [sl.start, hi) is infeasible
    while hi - lo > 1:
        mid = (lo + hi) // 2
        try:
            least_effort_state(plant, kin.rotation_vector[lo:mid], kin.angular_velocity[lo:mid], kin.torque[lo:mid],
                               floor, tone=tone, fmin=fmin, fmax=fmax, rows=_rows(plant))
            lo = mid
        except Infeasible:
            hi = mid
    return lo


def _rows(plant: Plant) -> str:
    """The torque rows of the per-instant problem: the half-angle plane's two for the paper's recti, else eq. (5)'s."""
    return "half-angle" if plant.params.is_paper_set else "pulley"


def _muscle(params: PlantParams, i: int) -> str:
    """``lateral rectus``, ``superior oblique``: muscle ``i`` of the plant, for messages."""
    name = params.muscles[i]
    return f"{MUSCLES[i]} rectus" if params.is_paper_set else name.replace("_", " ")


def _least_effort(plant: Plant, kin: EyeKinematics, floor: float, tone: float, fmin: float, fmax: float,
                  eye: str | None) -> tuple[np.ndarray, np.ndarray]:
    n, m, rows = kin.t.size, plant.nu, _rows(plant)
    f, F = np.empty((n, m)), np.empty((n, m))
    for start in range(0, n, _CHUNK):
        sl = slice(start, min(start + _CHUNK, n))
        try:
            f[sl], F[sl] = least_effort_state(plant, kin.rotation_vector[sl], kin.angular_velocity[sl],
                                              kin.torque[sl], floor, tone=tone, fmin=fmin, fmax=fmax, rows=rows)
        except Infeasible:
            k = _first_infeasible(plant, kin, sl, floor, tone, fmin, fmax)
            # fmin alone never binds (co-contraction lifts every muscle); name the muscle that fmax stops
            free, _ = least_effort_state(plant, kin.rotation_vector[k:k + 1], kin.angular_velocity[k:k + 1],
                                         kin.torque[k:k + 1], floor, tone=tone, fmin=fmin, rows=rows)
            i = int(np.argmax(free[0]))
            raise Infeasible(f"{_at(kin.t, k, eye)} {_muscle(plant.params, i)} needs a tension of {free[0, i]:.4g} N, "
                             f"above fmax = {fmax:g} N: no tensions within [fmin, fmax] produce the path's torque; "
                             "raise fmax or slow the path", status="infeasible") from None
    return f, F


def _pinv2(G: np.ndarray) -> np.ndarray:
    """Moore-Penrose inverses of symmetric positive semidefinite 2 x 2 matrices (T, 2, 2).

    Full rank: the inverse; rank one (``det <= 1e-14 tr^2``, e.g. a face with one free muscle):
    ``G / tr^2``; zero: zero.  As :mod:`eyecontrol.inverse.exact` does, in closed form.
    """
    g00, g01, g11 = G[:, 0, 0], G[:, 0, 1], G[:, 1, 1]
    tr, det = g00 + g11, g00 * g11 - g01 * g01
    full = det > 1e-14 * tr * tr
    inv_det = 1.0 / np.where(full, det, 1.0)
    inv_tr2 = np.where(tr > 0, 1.0 / np.where(tr > 0, tr * tr, 1.0), 0.0)
    adj = np.stack([np.stack([g11, -g01], -1), np.stack([-g01, g00], -1)], -2)
    return np.where(full[:, None, None], adj * inv_det[:, None, None], G * inv_tr2[:, None, None])


def _rate_of_optimum(A: np.ndarray, b_rate: np.ndarray, A_rate: np.ndarray, F: np.ndarray, F_fixed_rate: np.ndarray,
                     free: np.ndarray, tone: float) -> np.ndarray:
    """``dF/dt`` of the least-effort optimum on its face (module docstring), vectorised over samples."""
    Af = A * free[:, None, :]
    dAf = A_rate * free[:, None, :]
    G = Af @ np.swapaxes(Af, -1, -2)
    # two rows: the closed form; three (the obliques' plant): numpy's pseudo-inverse, same rank rule
    Gi = _pinv2(G) if G.shape[-1] == 2 else np.linalg.pinv(G, rcond=1e-7, hermitian=True)
    lam = np.einsum("tij,tj->ti", Gi, np.einsum("tij,tj->ti", Af, F - tone))
    fixed_rate = F_fixed_rate * (1.0 - free)
    rhs = (b_rate - np.einsum("tij,tj->ti", A_rate, F) - np.einsum("tij,tj->ti", A, fixed_rate)
           - np.einsum("tij,tj->ti", Af, np.einsum("tij,ti->tj", dAf, lam)))
    lam_rate = np.einsum("tij,tj->ti", Gi, rhs)
    return fixed_rate + free * (np.einsum("tij,ti->tj", dAf, lam) + np.einsum("tij,ti->tj", Af, lam_rate))


def _bounds(a: np.ndarray, c: np.ndarray, a_rate: np.ndarray, c_rate: np.ndarray, floor: float, fmin: float,
            fmax: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-muscle bounds on ``F`` and their rates: ``max(floor, (fmin - c)/a)`` and ``(fmax - c)/a``."""
    def ratio(level: float) -> tuple[np.ndarray, np.ndarray]:
        value = (level - c) / a
        return value, (-c_rate * a - (level - c) * a_rate) / a**2

    lo_f, lo_f_rate = ratio(fmin)
    lo = np.maximum(lo_f, floor)
    lo_rate = np.where(lo_f > floor, lo_f_rate, 0.0)
    if math.isinf(fmax):
        return lo, lo_rate, np.full_like(lo, np.inf), np.zeros_like(lo)
    hi, hi_rate = ratio(fmax)
    return lo, lo_rate, hi, hi_rate


def _first_violation(t: np.ndarray, N: np.ndarray, drive_max: float, eye: str | None,
                     params: PlantParams) -> tuple[str | None, float | None]:
    below, above = N < 0.0, N > drive_max
    bad = below | above
    if not np.any(bad):
        return None, None
    k, i = (int(x) for x in np.argwhere(bad)[0])
    if below[k, i]:
        why = ("below 0 N: its active state would have to fall faster than a silent muscle lets it "
               "(eq. 15)")
    else:
        why = f"above the {drive_max:g} N bound"
    return f"{_at(t, k, eye)} {_muscle(params, i)} needs a drive of {N[k, i]:.4g} N, {why}", float(t[k])


def dynamic_inverse(kin: EyeKinematics, *, muscle: str = "linear", floor: float = REST_TONE_N, tone: float = 0.0,
                    fmin: float = 0.0, fmax: float = math.inf, drive_max: float = DRIVE_MAX_N,
                    allow_saturation: bool = False, eye: str | None = None,
                    frame_torque: np.ndarray | None = None) -> PursuitResult:
    """Tensions, active states and drives that move the plant along ``kin`` (module docstring).

    Parameters
    ----------
    kin : the path's exact kinematics (:func:`eyecontrol.pursuit.listing_kinematics`), in the eye's model frame.
    muscle : "linear" or "hill".
    floor : least active state of every muscle [N]; the saccade module's resting tone by default,
        so that a held target gets the saccade's least-effort holding drives.
    tone : the level the effort ``sum (F_i - tone)^2`` is measured from [N].
    fmin, fmax : bounds on the tensions [N] (``fmin = 0``: taut tendons).
    drive_max : upper bound of the drives [N]; the lower bound is 0.
    allow_saturation : clip drives outside ``[0, drive_max]`` into it and report, instead of raising.
    eye : "left" or "right" for messages of a binocular pursuit.
    frame_torque : (T, 3) the frame torque included in ``kin.torque`` when the pulleys turn
        (:mod:`.l2`); its part out of the half-angle plane is exempt from the residual check.

    Raises
    ------
    Infeasible
        No tensions within ``[fmin, fmax]`` produce the torque, a Hill muscle shortens too fast to be
        driven, the torque leaves the muscles' plane, or (without ``allow_saturation``) the drives leave
        their bounds; the message names the first time and muscle, and ``result`` holds the solution.
    """
    if muscle not in MUSCLE_MODELS:
        raise InvalidInput(f"unknown muscle model {muscle!r}; expected one of {', '.join(MUSCLE_MODELS)}")
    t0 = time.perf_counter()
    floor = check("tone", floor, "floor")
    drive_max = check("force", drive_max, "drive_max")
    params = kin.params
    plant = build_plant(params, muscle)
    mp = params.linear if muscle == "linear" else params.hill
    values, rates = evaluate(_problem_data(plant), kin.quaternion, kin.angular_velocity, kin.torque,
                             kin.quaternion_rate, kin.angular_acceleration, kin.torque_rate)
    layout = (plant.nu, 2 if params.is_paper_set else 3)
    A, b, a, c = _split(values, *layout)
    A_rate, b_rate, a_rate, c_rate = _split(rates, *layout)
    weak = a <= _A_MIN
    if np.any(weak):
        k, i = (int(x) for x in np.argwhere(weak)[0])
        raise Infeasible(f"{_at(kin.t, k, eye)} {_muscle(params, i)} shortens faster than the Hill muscle's "
                         f"maximum speed v_max l_opt = {mp.v_max * mp.l_opt:g} m/s: its tension no longer depends on "
                         "its active state, so no drive produces it", status="infeasible")
    f, F = _least_effort(plant, kin, floor, tone, fmin, fmax, eye)
    lo, lo_rate, hi, hi_rate = _bounds(a, c, a_rate, c_rate, floor, fmin, fmax)
    at_lo = F <= lo + _BOUND_TOL * (1.0 + np.abs(F))
    at_hi = F >= hi - _BOUND_TOL * (1.0 + np.abs(F))
    free = (~(at_lo | at_hi)).astype(float)
    F_rate = _rate_of_optimum(A, b_rate, A_rate, F, np.where(at_hi, hi_rate, lo_rate), free, tone)
    N = drive_for_rate(F, F_rate, mp.tau_act, mp.tau_deact)

    M = moment_arms(kin.rotation_vector, params)  # (T, N, 3), eq. (5) (r m_i on arcs): an independent path
    normal = kin.half_angle_normal
    producible = kin.torque
    frame_out = None
    if frame_torque is not None:
        along = np.sum(normal * frame_torque, -1)
        frame_out = np.abs(along)
        producible = kin.torque - along[:, None] * normal  # the recti cannot supply the rest (module docstring)
    residual = np.linalg.norm(np.einsum("ti,tij->tj", f, M) - producible, axis=-1)
    out_of_plane = np.abs(np.sum(normal * kin.torque, -1))
    speed = np.linalg.norm(kin.angular_velocity, axis=-1)
    plane_angle = np.where(speed > 0, np.arcsin(np.minimum(
        np.abs(np.sum(normal * kin.angular_velocity, -1)) / np.where(speed > 0, speed, 1.0), 1.0)), 0.0)
    violation, violation_time = _first_violation(kin.t, N, drive_max, eye, params)
    result = PursuitResult(
        status="ok" if violation is None else "saturated", converged=violation is None, solver="exact",
        solve_time_s=time.perf_counter() - t0, residual=float(np.max(residual)),
        t=kin.t, rotation_vector=kin.rotation_vector, angular_velocity=kin.angular_velocity,
        angular_acceleration=kin.angular_acceleration, torque=kin.torque, forces=f, active_state=F,
        active_state_rate=F_rate, drive=np.clip(N, 0.0, drive_max) if violation and allow_saturation else N,
        required_drive=N,
        torque_residual=residual, out_of_plane_torque=out_of_plane, velocity_plane_angle=plane_angle,
        face=np.where(at_hi, 2, np.where(at_lo, 1, 0)).astype(np.int8), feasible=violation is None,
        violation=violation, violation_time=violation_time, muscle=muscle, eye=eye, floor=floor, tone=tone, fmin=fmin, fmax=fmax,
        drive_max=drive_max, params=params, frame_torque=frame_torque, frame_torque_out_of_plane=frame_out)
    scale = float(np.max(np.linalg.norm(kin.torque, axis=-1))) + params.K * 1e-3
    if result.residual > TORQUE_RESIDUAL_REL * scale:
        k = int(np.argmax(residual))
        raise Infeasible(f"{_at(kin.t, k, eye)} muscles leave {residual[k]:.3g} N m of the path's torque "
                         "unproduced: it does not lie in the muscles' half-angle plane (the path is not Listing's, "
                         "or the pulleys are not at their mirror positions)", status="not_holdable", result=result)
    if not allow_saturation:
        raise_if_saturated(result)
    return result


def raise_if_saturated(result: PursuitResult) -> None:
    """:class:`Infeasible` (status "saturated", with ``result``) when the drives left their bounds."""
    if result.violation is not None:
        raise Infeasible(f"{result.violation}; lower the frequency or the amplitude, or allow saturation",
                         status="saturated", result=result)
