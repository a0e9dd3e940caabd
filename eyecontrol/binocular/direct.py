"""The binocular direct problem: where do both eyes' muscle forces (eight for the four recti) point them?

Each eye's equilibrium is the single-eye 3-D pulley model, eq. (5):
``sum_i f_i r m_i(u) = K u`` (:func:`eyecontrol.direct.direct_newton` with
``model="pulley"``), solved in the eye's model frame with its own
:class:`PlantParams` (:mod:`eyecontrol.binocular.head`) and mapped to the head.

Pulleys
-------
``"fixed"``
    Pulleys and the orbit's elastic rest orientation are fixed in the head: the
    two eyes are two independent single-eye problems.
``"active"``
    Demer's active-pulley hypothesis, as in the L2 rule
    (:mod:`eyecontrol.binocular.rules`): each eye's pulley array and rest
    orientation turn temporally with its primary direction, ``Q = Rot_h2(psi)``
    in the eye frame, ``psi = l2_gain * vergence``.  In the turned frame
    ``R' = Q^T R`` the torque directions are ``Q m_i(R')`` and the elastic torque
    ``K Q rotvec(R')``, so ``R'`` solves the single-eye pulley problem.  The
    vergence is an output, so the two eyes are solved **jointly**, as one CasADi
    rootfinder in 6 unknowns (both eye-frame rotation vectors) whose pulleys
    turn with the vergence of its own solution.  The pulleys follow the
    horizontal vergence of :mod:`eyecontrol.binocular.alignment`, which equals
    the full angle between the lines of sight whenever they meet (every fixated
    target) and, unlike it, is smooth through zero vergence (no kink at
    parallel lines; diverging lines give a negative vergence, a nasal turn).

    The answer is checked independently: the turned-frame equilibrium does not
    depend on ``psi``, so ``R'`` is the single-eye pulley solution of each eye's
    forces, and ``psi`` solves the scalar fixed point
    ``psi = l2_gain * vergence(Q(psi) R'_L, Q(psi) R'_R)`` (solved here by
    Newton's method in numpy).  The result is "converged" only when the joint
    solution and this decoupled one agree.

    ``vergence=`` sets the pulleys for a given vergence instead; the eyes then
    decouple again.

Fixation
--------
The fixation point is the point nearest both lines of sight, the midpoint of
their shortest connecting segment
(:func:`~eyecontrol.binocular.targets.closest_approach`).  Lines that are
parallel to round-off (closest approach beyond the supported distance,
``limits.RANGES["distance"]``) have no finite fixation point, nor have lines that
pass closest behind an eye (they diverge): ``fixation_point`` is then NaN,
``fixation_distance`` infinite and ``fixation_status`` says which; the version is
then the direction of ``gL + gR``, the limit of a receding fixation point.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..direct import THETA_MAX_DEFAULT, DirectResult, direct_newton
from ..direct._result import pulley_torque
from ..direct.newton import _mapped, _residual  # the single-eye pulley residual, and its cached map
from ..errors import EyeControlError, Infeasible, InvalidInput, NotConverged
from ..geometry import casadi_geometry, listing_from_gaze, matrix_to_rotvec, rotvec_to_matrix
from ..limits import RANGES, check, check_int, fmt
from ..validation import check_forces
from ..params import PlantParams
from ..paths import elastic_torque
from ..results import NOT_REPORTED, SolveResult
from .alignment import casadi_horizontal_vergence, horizontal_vergence, vertical_misalignment
from .head import EYES, MIRROR, Head, rotvec_to_head_frame, to_head_frame
from .rules import L2_GAIN_DEFAULT, EyeOrientation, primary_turn
from .targets import closest_approach, vergence_angle, version_of

__all__ = ["PULLEYS", "FIXATION_STATUSES", "EyeEquilibrium", "BinocularDirectResult", "direct_binocular"]

PULLEYS = ("fixed", "active")
FIXATION_STATUSES = ("finite", "parallel", "divergent")
_SLACK = 1 + 1e-6  # tol plus a few ulps: numpy and CasADi round the same residual differently
# The joint solution and the decoupled fixed point each stop within tol of their roots, and
# the Jacobians are near the identity: they agree to a small multiple of tol [rad].
_AGREE_FACTOR = 100.0


@dataclass(frozen=True)
class EyeEquilibrium:
    """One eye's equilibrium in a binocular direct solve.

    Attributes
    ----------
    eye : ``"left"`` or ``"right"``.
    forces : (..., 4) the eye's muscle forces [N], lateral, superior, medial, inferior.
    orientation : the :class:`EyeOrientation` held: head- and eye-frame rotation
        vectors, the head-frame line of sight, ``(alpha, theta)`` of the line of
        sight about the eye's own (turned) primary position, ``torsion`` (eye-frame
        ``u3``, positive for intorsion in either eye) and ``primary_turn``.
    direct : the single-eye :class:`DirectResult` of the pulley model in the eye's
        model frame, turned by ``primary_turn`` (``R'``; ``R`` itself for fixed pulleys).
    """

    eye: str
    forces: np.ndarray
    orientation: EyeOrientation
    direct: DirectResult

    @property
    def rotation_vector(self) -> np.ndarray:
        """(..., 3) head-frame rotation vector [rad]."""
        return self.orientation.rotation_vector

    @property
    def gaze(self) -> np.ndarray:
        """(..., 3) head-frame unit line of sight."""
        return self.orientation.gaze

    @property
    def torsion(self) -> np.ndarray:
        """(...) eye-frame torsion [rad], positive for intorsion."""
        return self.orientation.torsion


@dataclass(kw_only=True)
class BinocularDirectResult(SolveResult):
    """Both eyes' equilibria under eight forces, and where they look (module docstring).

    Angles are radians, lengths metres, vectors in the head frame; array fields have
    the batch shape ``...`` of the forces.

    Attributes
    ----------
    pulleys : ``"fixed"`` or ``"active"``; l2_gain : the gain of the active pulleys (0 when fixed).
    left, right : the :class:`EyeEquilibrium` of each eye.
    primary_turn : (...) ``psi``, the temporal turn of both eyes' pulleys and rest orientation.
    fixation_point : (..., 3) the point nearest both lines of sight; NaN without a finite one.
    fixation_status : (...) ``"finite"``, ``"parallel"`` (parallel to round-off) or
        ``"divergent"`` (the lines pass closest behind an eye).
    fixation_distance : (...) distance of the fixation point from the head origin; inf without one.
    fixation_gap : (...) length of the shortest segment between the lines; NaN without a fixation point.
    vergence : (...) horizontal vergence, Helmholtz azimuth right minus left
        (:mod:`.alignment`), positive converging; the full angle when the lines meet.
    vertical_misalignment : (...) Helmholtz elevation left minus right: zero when the
        lines meet, positive when the left eye looks higher.
    misalignment : (...) the full angle between the lines of sight,
        ``atan2(|gL x gR|, gL . gR)``; its horizontal part is ``vergence``, its
        vertical part ``vertical_misalignment``.
    version : (..., 2) azimuth (towards ``+h1``) and elevation of the direction from
        the head origin to the fixation point (of ``gL + gR`` without one).
    cyclovergence : (...) left intorsion plus right intorsion.
    vergence_residual : (...) ``|psi - l2_gain * vergence|`` of the active pulleys [rad]; 0 otherwise.
    check_difference : the largest difference [rad] between the joint solution and the
        decoupled fixed point (rotation vectors and ``psi``); 0 when the eyes decouple.
    residual : the largest equilibrium residual of the two eyes, ``|K u' - tau(u')|``
        [N m] with eq. (5) evaluated in numpy in each eye's (turned) frame.
    iterations : Newton steps of the joint solve (active pulleys), else the larger of the
        two eyes'; ``None`` for a batch.
    """

    pulleys: str
    l2_gain: float
    left: EyeEquilibrium
    right: EyeEquilibrium
    primary_turn: np.ndarray
    fixation_point: np.ndarray
    fixation_status: np.ndarray
    fixation_distance: np.ndarray
    fixation_gap: np.ndarray
    vergence: np.ndarray
    vertical_misalignment: np.ndarray
    misalignment: np.ndarray
    version: np.ndarray
    cyclovergence: np.ndarray
    vergence_residual: np.ndarray
    check_difference: float = 0.0

    def eye(self, name: str) -> EyeEquilibrium:
        """The equilibrium of ``"left"`` or ``"right"``."""
        return self.left if name == "left" else self.right if name == "right" else _bad_eye(name)


def _bad_eye(name: str) -> EyeEquilibrium:
    raise InvalidInput(f"eye must be 'left' or 'right', got {name!r}")


# --------------------------------------------------------------------------- inputs
def _check_forces(forces_left: object, forces_right: object, head: Head) -> dict[str, np.ndarray]:
    """Each eye's forces, one per muscle of its plant (eight for the paper's four recti)."""
    out = {}
    for eye, f in zip(EYES, (forces_left, forces_right)):
        p = head.params(eye)
        try:
            out[eye] = check_forces(f, params=None if p.is_paper_set else p)
        except InvalidInput as exc:
            raise InvalidInput(f"forces_{eye}: {exc}") from None
        if np.any(out[eye] > RANGES["force"].hi):
            raise InvalidInput(f"forces_{eye}: {fmt(float(out[eye].max()))} N is outside the supported range "
                               f"{RANGES['force'].describe()} ({RANGES['force'].why})")
    try:
        left, right = np.broadcast_arrays(out["left"], out["right"])
    except ValueError:
        raise InvalidInput(f"forces_left {out['left'].shape} and forces_right {out['right'].shape} do not "
                           "broadcast together") from None
    return {"left": np.array(left), "right": np.array(right)}


def _radians(name: str, value: object, what: str) -> float:
    """An angle given in radians, checked against ``RANGES[name]`` (in degrees), in radians."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidInput(f"{what} must be a number [rad], got {value!r}")
    return math.radians(check(name, math.degrees(float(value)), f"{what} (in degrees)"))


def _check_settings(head: Head | None, pulleys: str, l2_gain: float, vergence: float | None, tol: float,
                    max_iter: int, theta_max: float) -> tuple[Head, float, float | None]:
    head = Head() if head is None else head
    if not isinstance(head, Head):
        raise InvalidInput(f"head must be a Head, got {type(head).__name__}")
    if head.left.n_muscles != head.right.n_muscles:
        raise InvalidInput(f"both eyes must have the same muscles, got {head.left.n_muscles} and "
                           f"{head.right.n_muscles}")
    if pulleys not in PULLEYS:
        raise InvalidInput(f"unknown pulleys {pulleys!r}; expected one of {', '.join(PULLEYS)}")
    gain = check("l2_gain", l2_gain, "l2_gain")
    if vergence is not None:
        if pulleys != "active":
            raise InvalidInput("vergence= sets the turn of active pulleys; fixed pulleys do not turn "
                               "(use pulleys='active')")
        vergence = _radians("vergence", vergence, "vergence")
    check("tol", tol, "tol")
    check_int("max_iter", max_iter, "max_iter")
    _radians("theta_max", theta_max, "theta_max")
    return head, gain if pulleys == "active" else 0.0, vergence


# --------------------------------------------------------------------------- errors
def _named(exc: EyeControlError, eye: str) -> EyeControlError:
    """The same error, its message naming the eye (``.eye`` holds it too: ``"left"``, ``"right"`` or ``"both"``)."""
    named = type(exc)(f"{'both eyes' if eye == 'both' else f'the {eye} eye'}: {exc}", status=exc.status,
                      result=exc.result)
    named.eye = eye  # type: ignore[attr-defined]
    return named


def _direct_eye(eye: str, forces: np.ndarray, params: PlantParams, tol: float, max_iter: int,
                theta_max: float) -> DirectResult:
    """The single-eye pulley equilibrium (eq. 5) in the eye's (turned) model frame, errors naming the eye."""
    try:
        return direct_newton(forces, params, model="pulley", tol=tol, max_iter=max_iter, theta_max=theta_max)
    except (NotConverged, Infeasible) as exc:
        raise _named(exc, eye) from exc


# --------------------------------------------------------------------------- the joint rootfinder
def _ca_quat_multiply(p: ca.SX, q: ca.SX) -> ca.SX:
    """Hamilton product ``p q`` of CasADi quaternions, scalar first."""
    return ca.vertcat(p[0] * q[0] - ca.dot(p[1:4], q[1:4]), p[0] * q[1:4] + q[0] * p[1:4] + ca.cross(p[1:4], q[1:4]))


@lru_cache(maxsize=16)
def _joint_rootfinder(left: PlantParams, right: PlantParams, gain: float, tol: float,
                      max_iter: int) -> ca.Function:
    """``(x0 (6), f (8)) -> (x, psi, gap (6))``: both eyes on active pulleys, solved at once.

    ``x`` holds the eye-frame rotation vectors of the left and the right eye; the
    residual of each eye is the single-eye pulley residual [rad] (:mod:`eyecontrol.direct.newton`)
    at ``u' = rotvec(Q(psi)^T R(u))``, with ``psi = gain * vergence`` of the two lines of sight.
    ``gap`` is each eye's ``K u' - tau(u')`` [N m].
    """
    params = (left, right)
    n = left.n_muscles  # the same in both eyes (direct_binocular checks)
    x, f = ca.SX.sym("x", 6), ca.SX.sym("f", 2 * n)
    quats, gazes = [], []
    for k, eye in enumerate(EYES):
        G = casadi_geometry(params[k])
        q = G.rotvec_to_quat(x[3 * k:3 * k + 3])
        g = G.quat_to_matrix(q)[:, 2]  # R h3, the line of sight in the eye frame
        quats.append(q)
        gazes.append(g if eye == "left" else ca.DM(MIRROR) @ g)
    psi = gain * casadi_horizontal_vergence(*gazes)
    back = ca.vertcat(ca.cos(psi / 2), 0, -ca.sin(psi / 2), 0)  # the quaternion of Q^T = Rot_h2(-psi)
    res, gaps = [], []
    for k in range(2):
        u_turned = casadi_geometry(params[k]).quat_to_rotvec(_ca_quat_multiply(back, quats[k]))
        g_k, gap_k = _residual(params[k], "pulley")(u_turned, f[n * k:n * k + n])
        res.append(g_k)
        gaps.append(gap_k)
    fn = ca.Function("binocular_residual", [x, f], [ca.vertcat(*res), psi, ca.vertcat(*gaps)], ["x", "f"],
                     ["g", "psi", "gap"])
    # sparse LU, a step criterion well below tol: as the single-eye "newton" rootfinder
    opts = {"abstol": tol, "abstolStep": tol * 1e-3, "max_iter": max_iter, "error_on_fail": False,
            "linear_solver": "csparse"}
    return ca.rootfinder("binocular_direct", "newton", fn, opts)


def _solve_joint(forces: dict[str, np.ndarray], head: Head, gain: float, tol: float,
                 max_iter: int) -> tuple[dict[str, np.ndarray], np.ndarray, dict[str, np.ndarray], int | np.ndarray, float]:
    """Run the joint rootfinder from primary: (u by eye, psi, scaled residual by eye [rad], iterations, build s)."""
    t0 = time.perf_counter()
    rf = _joint_rootfinder(head.left, head.right, gain, tol, max_iter)
    build = time.perf_counter() - t0
    shape = forces["left"].shape[:-1]
    p = np.concatenate([forces["left"], forces["right"]], -1)
    p = p.reshape(-1, p.shape[-1])
    n = p.shape[0]
    x, psi, gap = (np.array(a).T for a in _mapped(rf, n, 2)(ca.DM.zeros(6, n), ca.DM(p.T)))
    # newton counts its last check; a mapped batch does not report its iterations
    iterations = int(rf.stats()["iter_count"]) - 1 if n == 1 else np.full(shape, NOT_REPORTED)
    u = {eye: x[:, 3 * k:3 * k + 3].reshape(shape + (3,)) for k, eye in enumerate(EYES)}
    scaled = {eye: (np.max(np.abs(gap[:, 3 * k:3 * k + 3]), -1) / head.params(eye).K).reshape(shape)
              for k, eye in enumerate(EYES)}
    return u, psi.reshape(shape), scaled, iterations, build


# --------------------------------------------------------------------------- the decoupled check
def _turn(u_turned: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """``rotvec(Q(psi) R(u'))``: an eye-frame rotation vector from its turned-frame one."""
    return matrix_to_rotvec(primary_turn(psi) @ rotvec_to_matrix(u_turned))


def _vergence_of_turn(g_turned: dict[str, np.ndarray], psi: np.ndarray) -> np.ndarray:
    """Horizontal vergence of the turned-frame lines of sight ``g'`` once turned by ``Q(psi)``."""
    gl, gr = (to_head_frame(eye, np.einsum("...ij,...j->...i", primary_turn(psi), g_turned[eye])) for eye in EYES)
    return horizontal_vergence(gl, gr)


def _decoupled_turn(u_turned: dict[str, np.ndarray], gain: float) -> tuple[np.ndarray, np.ndarray]:
    """``psi`` solving ``psi = gain * vergence(Q(psi) R'_L, Q(psi) R'_R)``, and its residual [rad].

    Newton's method with a central-difference slope: turning both eyes temporally by
    ``psi`` lowers the vergence by about ``2 psi``, so the slope ``1 + 2 gain`` is
    bounded away from zero and the root is unique.
    """
    g_turned = {eye: rotvec_to_matrix(u)[..., :, 2] for eye, u in u_turned.items()}
    psi = gain * _vergence_of_turn(g_turned, np.zeros(u_turned["left"].shape[:-1])) / (1 + 2 * gain)
    h = 1e-6
    for _ in range(20):
        r = psi - gain * _vergence_of_turn(g_turned, psi)
        slope = 1 - gain * (_vergence_of_turn(g_turned, psi + h) - _vergence_of_turn(g_turned, psi - h)) / (2 * h)
        step = r / slope
        psi = psi - step
        if np.all(np.abs(step) <= 1e-17 + 1e-15 * np.abs(psi)):
            break
    return psi, np.abs(psi - gain * _vergence_of_turn(g_turned, psi))


# --------------------------------------------------------------------------- assembly
def _orientation(eye: str, u_eye: np.ndarray, u_turned: np.ndarray, psi: np.ndarray) -> EyeOrientation:
    gaze = rotvec_to_matrix(u_turned)[..., :, 2]
    ok = np.all(np.isfinite(gaze), axis=-1)
    # a failed solve's NaN iterate stays NaN (it is reported, never returned as converged)
    alpha, theta = listing_from_gaze(np.where(ok[..., None], gaze, [0.0, 0.0, 1.0]))
    alpha, theta = np.where(ok, alpha, np.nan), np.where(ok, theta, np.nan)
    return EyeOrientation(eye=eye, rotation_vector=rotvec_to_head_frame(eye, u_eye), rotation_vector_eye=u_eye,
                          gaze=to_head_frame(eye, rotvec_to_matrix(u_eye)[..., :, 2]), alpha=alpha, theta=theta,
                          torsion=u_eye[..., 2].copy(), primary_turn=psi)


def _fixation(head: Head, gl: np.ndarray, gr: np.ndarray) -> dict[str, np.ndarray]:
    """The fixation point of two lines of sight, its status, distance, gap and version (module docstring)."""
    point, gap, s_l, s_r = closest_approach(head.centre("left"), gl, head.centre("right"), gr)
    with np.errstate(invalid="ignore"):
        dist = np.linalg.norm(point, axis=-1)
        parallel = ~(np.isfinite(s_l) & np.isfinite(s_r) & (dist <= RANGES["distance"].hi))
        divergent = ~parallel & ((s_l <= 0) | (s_r <= 0))
    ok = ~parallel & ~divergent
    status = np.where(parallel, "parallel", np.where(divergent, "divergent", "finite"))
    aim = np.where(ok[..., None], point, gl + gr)
    known = np.all(np.isfinite(aim), -1)  # not so only for the last iterate of a failed solve
    az, el, _ = version_of(np.where(known[..., None], aim, [0.0, 0.0, 1.0]))
    return {"fixation_point": np.where(ok[..., None], point, np.nan), "fixation_status": status,
            "fixation_distance": np.where(ok, dist, np.inf), "fixation_gap": np.where(ok, gap, np.nan),
            "version": np.where(known[..., None], np.stack([az, el], -1), np.nan)}


def _scaled_residual(u_turned: np.ndarray, forces: np.ndarray, params: PlantParams) -> np.ndarray:
    """``|u' - tau(u')/K|_inf`` [rad] with eq. (5) in numpy: the independent equilibrium check (NaN for NaN);
    with a cubic orbit ``|(K + K3 |u'|^2) u' - tau(u')| / K``."""
    ok = np.all(np.isfinite(u_turned), axis=-1)
    u = np.where(ok[..., None], u_turned, 0.0)
    held = u if params.K3 == 0.0 else elastic_torque(u, params) / params.K  # the paper's, to the digit
    return np.where(ok, np.max(np.abs(held - pulley_torque(u, forces, params) / params.K), axis=-1), np.nan)


def _first(mask: np.ndarray) -> str:
    """`` (case i)`` for the first True of a batch mask, empty for one case."""
    return "" if mask.ndim == 0 else f" (case {tuple(int(i) for i in np.argwhere(mask)[0])})"


def direct_binocular(forces_left: object, forces_right: object, head: Head | None = None, *,
                     pulleys: str = "fixed", l2_gain: float = L2_GAIN_DEFAULT, vergence: float | None = None,
                     tol: float = 1e-12, max_iter: int = 50,
                     theta_max: float = THETA_MAX_DEFAULT) -> BinocularDirectResult:
    """Both eyes' equilibria under their forces (N per eye), their lines of sight and where they meet.

    Parameters
    ----------
    forces_left, forces_right
        (..., N) each eye's muscle forces [N], in its plant's order (the paper's: lateral, superior,
        medial, inferior; anatomical names: the right eye's lateral rectus is on its right).  They
        broadcast together.  Any muscle set, the same in both eyes.
    head
        The :class:`Head` (each eye's :class:`PlantParams` and the IPD); ``Head()`` by default.
    pulleys
        ``"fixed"`` (head-fixed pulleys and rest orientation: the eyes decouple) or
        ``"active"`` (they turn temporally by ``psi = l2_gain * vergence``; module docstring).
    l2_gain
        The gain of the active pulleys (``limits.RANGES["l2_gain"]``); unused when fixed.
    vergence
        With active pulleys only: the vergence [rad] that sets the pulleys, instead of the
        solution's own (the eyes decouple).
    tol, max_iter
        Newton tolerance on each eye's scaled residual [rad] and step limit.
    theta_max
        Supported range [rad] of each eye's rotation, about the head's straight ahead and about
        its own turned primary position; beyond it :class:`Infeasible`.

    Returns
    -------
    BinocularDirectResult

    Raises
    ------
    InvalidInput
        Bad forces (naming ``forces_left``/``forces_right``) or settings.
    NotConverged, Infeasible
        A solve that did not converge, an equilibrium beyond ``theta_max``, or a joint solution
        that the decoupled check does not confirm; the message names the eye (``.eye``).
    """
    head, gain, vergence = _check_settings(head, pulleys, l2_gain, vergence, tol, max_iter, theta_max)
    forces = _check_forces(forces_left, forces_right, head)
    shape = forces["left"].shape[:-1]
    t0 = time.perf_counter()
    joint = pulleys == "active" and vergence is None
    build, iterations, check_difference = 0.0, None, 0.0
    if joint:
        u_eye, psi, joint_res, iterations, build = _solve_joint(forces, head, gain, tol, max_iter)
    # each eye alone in its (turned) frame: the answer when the eyes decouple, the check when they do not
    single = {eye: _direct_eye(eye, forces[eye], head.params(eye), tol, max_iter, theta_max) for eye in EYES}
    u_turned = {eye: single[eye].rotation_vector for eye in EYES}
    vergence_residual = np.zeros(shape)
    if joint:
        psi_check, vergence_residual = _decoupled_turn(u_turned, gain)
        check_difference = max(float(np.max(np.abs(psi - psi_check))),
                               *(float(np.max(np.abs(u_eye[e] - _turn(u_turned[e], psi_check)))) for e in EYES))
        # the joint answer's own turned frame, in numpy: where its independent residual is taken
        u_turned = {eye: _turn(u_eye[eye], -psi) for eye in EYES}
    else:
        psi = np.full(shape, gain * vergence if vergence is not None else 0.0)
        u_eye = {eye: _turn(u_turned[eye], psi) if vergence is not None else u_turned[eye] for eye in EYES}
        its = [single[e].iterations for e in EYES]
        iterations = np.maximum(*its)
        iterations = int(iterations) if np.ndim(iterations) == 0 else iterations
    build += sum(single[e].build_time_s for e in EYES)

    eyes = {eye: EyeEquilibrium(eye=eye, forces=forces[eye], orientation=_orientation(eye, u_eye[eye],
                                                                                      u_turned[eye], psi),
                                direct=single[eye]) for eye in EYES}
    gl, gr = eyes["left"].gaze, eyes["right"].gaze
    residuals = {eye: _scaled_residual(u_turned[eye], forces[eye], head.params(eye)) for eye in EYES}
    result = BinocularDirectResult(
        pulleys=pulleys, l2_gain=gain, left=eyes["left"], right=eyes["right"], primary_turn=psi,
        **_fixation(head, gl, gr), vergence=horizontal_vergence(gl, gr),
        vertical_misalignment=vertical_misalignment(gl, gr), misalignment=vergence_angle(gl, gr),
        cyclovergence=eyes["left"].torsion + eyes["right"].torsion, vergence_residual=vergence_residual,
        check_difference=check_difference, status="converged", converged=True,
        solver="casadi newton, both eyes jointly (6 unknowns)" if joint else "casadi auto, each eye alone",
        iterations=iterations, build_time_s=build, solve_time_s=time.perf_counter() - t0 - build,
        residual=float(max(np.max(residuals[e] * head.params(e).K) for e in EYES)),
    )
    _raise_if_failed(result, residuals, joint_res if joint else None, theta_max, tol)
    return result


def _failure(o: EyeOrientation, residual: np.ndarray, joint_res: np.ndarray | None, theta_max: float,
             tol: float) -> EyeControlError | None:
    """What is wrong with one eye's answer, or None."""
    limit = tol * _SLACK + 1e-15
    reach = np.maximum(np.linalg.norm(o.rotation_vector_eye, axis=-1), o.theta)
    if joint_res is not None:
        bad = ~(joint_res <= limit) | ~np.isfinite(reach)
        if np.any(bad):
            return NotConverged(f"the joint solve did not converge{_first(bad)}: this eye's scaled residual is "
                                f"{fmt(float(np.max(np.where(bad, joint_res, 0))))} rad, above tol {fmt(tol)}; "
                                "try more iterations or a looser tol", status="not_converged")
    if np.any(reach > theta_max):
        return Infeasible(f"the equilibrium lies outside the supported range{_first(reach > theta_max)}: "
                          f"{fmt(round(math.degrees(float(np.max(reach))), 6))} deg > "
                          f"{fmt(math.degrees(theta_max))} deg; lower the forces' imbalance", status="out_of_range")
    bad = ~(residual <= limit)
    if np.any(bad):
        return NotConverged(f"the equilibrium residual (eq. 5 in numpy) is {fmt(float(np.max(residual)))} rad"
                            f"{_first(bad)}, above tol {fmt(tol)}", status="not_converged")
    return None


def _raise_if_failed(result: BinocularDirectResult, residuals: dict[str, np.ndarray],
                     joint_res: dict[str, np.ndarray] | None, theta_max: float, tol: float) -> None:
    """Mark ``result`` failed and raise, naming the eye, unless every check passed."""
    for eye in EYES:
        failure = _failure(result.eye(eye).orientation, residuals[eye],
                           None if joint_res is None else joint_res[eye], theta_max, tol)
        if failure is not None:
            break
    else:
        allowed = _AGREE_FACTOR * tol + 1e-15
        if result.check_difference <= allowed and np.all(result.vergence_residual <= allowed):
            return
        eye = "both"
        failure = NotConverged(f"the joint solution differs from the decoupled fixed point by "
                               f"{fmt(result.check_difference)} rad (allowed {fmt(allowed)})", status="check_failed")
    result.converged, result.status = False, str(failure.status)
    failure.result = result
    raise _named(failure, eye)
