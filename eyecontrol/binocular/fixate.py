"""Both eyes fixating a 3-D target: the orientations and the muscle forces that hold them.

Each eye's statics runs in its own model frame with its own
:class:`~eyecontrol.params.PlantParams` (:mod:`eyecontrol.binocular.head`), and
which single-eye problem it is depends on the torsion rule and the pulleys:

``rule="listing"`` (L1)
    Each eye's orientation is a Listing orientation ``(alpha, theta)`` (eq. 41):
    the single-eye inverse of Section 4.2 (closed form, QP, exact QP).  Fixed
    and active pulleys are the same thing here (the primary position does not turn).
``rule="l2"``, ``pulleys="active"`` (the default under L2)
    After Demer's active-pulley hypothesis: each eye's pulley array *and* the
    orbit's elastic rest orientation turn with its primary direction,
    ``Q = Rot_h2(psi)``, ``psi = l2_gain * vergence``.  In the turned frame the
    mechanics is the single-eye problem: with ``R' = Q^T R`` the torque
    directions are ``Q m_i'(R')`` and the elastic torque ``K Q rotvec(R')``, so
    the eye holds its L2 orientation exactly with the L1 forces at the
    ``(alpha, theta)`` of its :class:`~eyecontrol.binocular.rules.EyeOrientation`.
``rule="l2"``, ``pulleys="fixed"``
    The pulleys and the rest orientation stay fixed in the head: the L2
    orientation, with its torsion, must be held through the full 3-D pulley
    model, eq. (5) (:func:`eyecontrol.inverse.pulley_forces`).  The four recti
    cannot hold it with ``f >= 0`` except in the horizontal plane of regard
    (no torsion there): :class:`NotHoldable`, with the residual torque.

An eye whose pulleys are moved from the mirror positions (``PlantParams.pulleys``
or ``pulley_shift``) is solved through the 3-D pulley model under every rule
(``method="qp"`` only): the half-angle model (eq. 7) behind the closed form and
the two-row QP assumes mirror pulleys.

Every eye's ``residual_torque_Nm`` is recomputed from its forces through the
3-D pulley model (eq. 5) in the frame its pulleys live in: an independent
check of every method.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..direct._result import pulley_torque
from ..errors import Infeasible, InvalidInput, NotConverged
from ..geometry import listing_from_rotvec, listing_rotvec
from ..inverse import closed_form_forces, qp_forces, resolve_qp_solver, solve_box_qp
from ..inverse.equilibrium import equilibrium_matrix
from ..inverse.exact import check_qp_settings
from ..inverse.pulley import holding_tolerance, least_residual_forces, pulley_forces
from ..inverse.torsion import COUNTER_ROLL_GAIN, torsion_rotvec
from ..names import RECTI, labels
from ..paths import elastic_torque
from ..limits import THETA_MAX_DEG, check
from ..params import PlantParams
from ..results import SolveResult, to_jsonable
from .head import EYES, Head, check_eye
from .rules import L2_GAIN_DEFAULT, BinocularOrientation, EyeOrientation, check_rule, fixation_orientations

__all__ = ["PULLEYS", "METHODS", "NotHoldable", "EyeStatics", "BinocularFixation", "fixate"]

PULLEYS = ("fixed", "active")
METHODS = ("closed-form", "qp")


class NotHoldable(Infeasible):
    """An eye cannot hold its fixation orientation within the force bounds.

    Attributes
    ----------
    eye : ``"left"`` or ``"right"``.
    residual_torque_Nm : the torque [N m] the least-residual forces leave over.
    residual_share : that residual over the needed torque ``|K u|``.
    status : ``"not holdable"`` (no forces ``f >= 0`` can: the recti only pull) or
        ``"infeasible"`` (the bounds ``[fmin, fmax]`` prevent it).
    """

    def __init__(self, message: str, *, eye: str, residual_torque_Nm: float, residual_share: float,
                 status: str = "not holdable", result: Any = None) -> None:
        super().__init__(message, status=status, result=result)
        self.eye = eye
        self.residual_torque_Nm = residual_torque_Nm
        self.residual_share = residual_share


@dataclass(frozen=True)
class EyeStatics:
    """One eye's fixation statics.

    Attributes
    ----------
    eye : ``"left"`` or ``"right"``.
    orientation : its :class:`~eyecontrol.binocular.rules.EyeOrientation`.
    forces : (..., N) [N], one per muscle of the eye's plant, in its order.
    residual_torque_Nm : (...) ``|sum_i f_i r m_i - K u|`` through eq. (5), in the
        frame of the eye's pulleys (turned by ``Q`` on active pulleys) [N m].
    inverse : the single-eye result (:class:`~eyecontrol.inverse.InverseResult`,
        or :class:`~eyecontrol.inverse.PulleyInverseResult` on fixed pulleys under L2).
    """

    eye: str
    orientation: EyeOrientation
    forces: np.ndarray
    residual_torque_Nm: np.ndarray
    inverse: Any

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, in degrees, head-frame vectors (the command line's keys)."""
        o = self.orientation
        return to_jsonable({
            "rotation_vector_deg": np.degrees(o.rotation_vector), "gaze": o.gaze,
            "alpha_deg": np.degrees(o.alpha), "theta_deg": np.degrees(o.theta),
            "torsion_deg": np.degrees(o.torsion), "primary_turn_deg": np.degrees(o.primary_turn),
            "forces_N": self.forces, "residual_torque_Nm": self.residual_torque_Nm,
        })


@dataclass(kw_only=True)
class BinocularFixation(SolveResult):
    """Both eyes fixating a target: orientations, forces and the binocular angles.

    Attributes
    ----------
    target : (..., 3) [m], head frame.
    rule, l2_gain, pulleys, method : how it was solved (``solver`` names the backend).
    orientation : the :class:`~eyecontrol.binocular.rules.BinocularOrientation`.
    left, right : each eye's :class:`EyeStatics`.
    residual : the largest torque residual of either eye [N m] (eq. 5).
    """

    target: np.ndarray
    rule: str
    l2_gain: float
    pulleys: str
    method: str
    orientation: BinocularOrientation
    left: EyeStatics
    right: EyeStatics
    muscles: tuple[str, ...] = RECTI

    @property
    def vergence(self) -> np.ndarray:
        """The angle between the lines of sight [rad]."""
        return self.orientation.vergence

    @property
    def version(self) -> np.ndarray:
        """(..., 2) azimuth (towards ``+h1``) and elevation of the target from the head origin [rad]."""
        return self.orientation.version

    @property
    def cyclovergence(self) -> np.ndarray:
        """Left intorsion plus right intorsion [rad]."""
        return self.orientation.cyclovergence

    def eye(self, name: str) -> EyeStatics:
        """The statics of ``"left"`` or ``"right"``."""
        return getattr(self, check_eye(name))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: degrees, newtons, head-frame vectors; per eye under ``left``/``right``."""
        o = self.orientation
        return to_jsonable({
            "target_m": self.target, "distance_m": o.distance, "vergence_deg": np.degrees(o.vergence),
            "version_deg": np.degrees(o.version), "cyclovergence_deg": np.degrees(o.cyclovergence),
            "rule": self.rule, "l2_gain": self.l2_gain, "pulleys": self.pulleys, "method": self.method,
            "solver": self.solver, "status": self.status, "converged": self.converged,
            "iterations": self.iterations, "residual_torque_Nm": self.residual,
            "muscles": labels(self.muscles),
            "timings": {"build_time_s": self.build_time_s, "solve_time_s": self.solve_time_s},
            "left": self.left.to_dict(), "right": self.right.to_dict(),
        })


def _settings(method: str, solver: str | None, tone: float, fmin: float, fmax: float) -> tuple[str, dict]:
    if method not in METHODS:
        raise InvalidInput(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    if method == "closed-form":
        extra = [n for n, v, d in (("solver", solver, None), ("tone", tone, 0.0), ("fmin", fmin, 0.0),
                                   ("fmax", fmax, math.inf)) if v != d]
        if extra:
            raise InvalidInput(f"{', '.join(extra)} apply only to method='qp'; the closed form has no bounds "
                               "or solver")
        return "closed-form", {}
    for name, value in (("tone", tone), ("fmin", fmin), ("fmax", fmax)):
        check(name, value, name)
    tone, fmin, fmax = check_qp_settings(tone, fmin, fmax)
    return resolve_qp_solver(solver or "osqp"), {"tone": tone, "fmin": fmin, "fmax": fmax}


def _first(mask: np.ndarray) -> int:
    return int(np.flatnonzero(~np.asarray(mask).ravel())[0])


def _listing_statics(params: PlantParams, o: EyeOrientation, method: str, solver: str, opts: dict,
                     theta_max: float) -> Any:
    """The single-eye inverse at the eye's own Listing coordinates (L1, or L2 on active pulleys)."""
    if method == "closed-form":
        return closed_form_forces(o.alpha, o.theta, params, theta_max=theta_max)
    try:
        return qp_forces(o.alpha, o.theta, params, solver=solver, theta_max=theta_max, **opts)
    except Infeasible as exc:
        A, b = equilibrium_matrix(o.alpha, o.theta, params)
        k = _first(solve_box_qp(A / params.radius, b / params.radius, opts["tone"], opts["fmin"],
                                opts["fmax"]).feasible)
        u = listing_rotvec(o.alpha.ravel()[k], o.theta.ravel()[k])
        best = least_residual_forces(u, params, fmin=opts["fmin"], fmax=opts["fmax"])
        raise _wrap(exc, o.eye, best, k if o.alpha.ndim else None) from exc


def _pulley_statics(params: PlantParams, o: EyeOrientation, u: np.ndarray, method: str, solver: str, opts: dict,
                    theta_max: float, hint: str) -> Any:
    """The orientation ``u`` (frame of the eye's pulleys) through the 3-D pulley model (eq. 5)."""
    try:
        held = pulley_forces(u, params, solver="exact" if method == "closed-form" else solver,
                             theta_max=theta_max, **opts)
    except Infeasible as exc:  # its message names the orientation (= target) index of a batch
        raise _wrap(exc, o.eye, exc.result, None, hint if exc.status == "not holdable" else "") from exc
    if method == "qp":
        return held
    if np.any(held.torque_rank == 3):
        k = _first(held.torque_rank != 3)
        raise InvalidInput(f"the closed form (Section 4.2) holds torsion-free orientations only; the {o.eye} "
                           f"eye's L2 orientation on fixed pulleys has {math.degrees(u.reshape(-1, 3)[k, 2]):.4g} "
                           "deg of torsion: use method='qp'")
    alpha, theta, _ = listing_from_rotvec(u)
    return closed_form_forces(alpha, theta, params, theta_max=theta_max)


def _wrap(exc: Infeasible, eye: str, best: Any, index: int | None, hint: str = "") -> NotHoldable:
    where = f" (target {index})" if index is not None else ""
    return NotHoldable(f"the {eye} eye{where}: {exc}{hint}", eye=eye,
                       residual_torque_Nm=float(np.ravel(best.residual_torque_Nm)[0]),
                       residual_share=float(np.ravel(best.residual_share)[0]), status=exc.status or "infeasible",
                       result=best)


def _check_residual(eye: str, residual: np.ndarray, params: PlantParams) -> None:
    tol = holding_tolerance(params)
    if np.any(residual > tol):
        raise NotConverged(f"the {eye} eye's forces leave {float(residual.max()):.3e} N m of torque in the 3-D "
                           f"pulley model (eq. 5), above the {tol:.1e} N m a held orientation allows",
                           status="residual check")


def fixate(
    target: ArrayLike,
    head: Head | None = None,
    *,
    rule: str = "listing",
    l2_gain: float = L2_GAIN_DEFAULT,
    pulleys: str | None = None,
    method: str = "closed-form",
    solver: str | None = None,
    tone: float = 0.0,
    fmin: float = 0.0,
    fmax: float = math.inf,
    theta_max: float = math.radians(THETA_MAX_DEG),
    head_tilt: float = 0.0,
    counter_roll_gain: float = COUNTER_ROLL_GAIN,
) -> BinocularFixation:
    """The orientations of both eyes fixating ``target``, and the muscle forces that hold them.

    Parameters
    ----------
    target : (..., 3) points in the head frame [m]; a batch is solved as one batch per eye.
    head : the two eyes and the IPD; ``Head()`` (the paper's eye twice, 63 mm) by default.
    rule : ``"listing"`` (L1) or ``"l2"`` (:mod:`eyecontrol.binocular.rules`).
    l2_gain : the L2 gain, ``psi = l2_gain * vergence`` (0.23 by default; ignored under L1).
    pulleys : ``"fixed"`` or ``"active"`` (module docstring); None: active under L2,
        fixed under L1 (the two are the same there).
    method : ``"closed-form"`` (Section 4.2) or ``"qp"`` (least effort about ``tone``).
    solver : with ``method="qp"``, any installed qpsolvers backend (OSQP by default) or
        ``"exact"``, the batched exact solver.
    tone, fmin, fmax : the QP's tonic level and force bounds [N].
    theta_max : the supported rotation of either eye [rad].
    head_tilt : head tilt [rad], positive right ear down: both eyes counter-roll against it by
        ``counter_roll_gain * head_tilt`` about their lines of sight
        (:func:`eyecontrol.binocular.rules.fixation_orientations`), held through the 3-D pulley model.
    counter_roll_gain : ocular counter-roll per unit of tilt (0.1 by default, Collewijn et al. 1985).

    Returns
    -------
    BinocularFixation

    Raises
    ------
    InvalidInput
        A bad target (behind the eyes, inside a globe, nearer than the near point,
        beyond either eye's range), rule, method, pulley setting or bound; the
        closed form for an eye with moved pulleys.
    NotHoldable
        An eye cannot hold its orientation: not at all with ``f >= 0`` (status
        ``"not holdable"``, L2 on fixed pulleys) or not within ``[fmin, fmax]``
        (``"infeasible"``).  It names the eye and carries the residual torque.
    NotConverged
        A backend failed, or the forces fail the independent residual check.
    """
    head = Head() if head is None else head
    if not isinstance(head, Head):
        raise InvalidInput(f"head must be a Head, got {type(head).__name__}")
    check_rule(rule)
    if pulleys is not None and pulleys not in PULLEYS:
        raise InvalidInput(f"unknown pulley setting {pulleys!r}; expected one of {', '.join(PULLEYS)}")
    pulleys = pulleys or ("active" if rule == "l2" else "fixed")
    backend, opts = _settings(method, solver, tone, fmin, fmax)
    if head.left.muscles != head.right.muscles:
        raise InvalidInput(f"both eyes need the same muscles; the left has {', '.join(head.left.muscles)} and the "
                           f"right {', '.join(head.right.muscles)}")
    moved = [eye for eye in EYES if not head.params(eye).is_mirror]
    if method == "closed-form" and moved:
        raise InvalidInput(f"the closed form (Section 4.2) assumes mirror pulleys, and the {' and '.join(moved)} "
                           f"eye's are moved: use method='qp' (the 3-D pulley model, eq. 5)")
    t0 = time.perf_counter()
    orientation = fixation_orientations(head, target, rule, l2_gain=l2_gain, theta_max=theta_max,
                                        head_tilt=head_tilt, counter_roll_gain=counter_roll_gain)
    t1 = time.perf_counter()
    eyes, iterations, build, solve = {}, 0, t1 - t0, 0.0
    for eye in EYES:
        params, o = head.params(eye), orientation.eye(eye)
        # the orientation in the frame of the eye's pulleys: head-fixed, or turned by Q when they are active
        fixed = rule == "l2" and pulleys == "fixed"
        rolled = bool(np.any(np.asarray(o.counter_roll) != 0))
        if fixed:
            u = o.rotation_vector_eye
        elif rolled:  # the counter-roll about the line of sight, in the frame of the (turned) pulleys
            u = torsion_rotvec(o.alpha, o.theta, o.counter_roll)
        else:
            u = listing_rotvec(o.alpha, o.theta)
        if fixed or rolled or not params.is_mirror:
            # torsion, or moved pulleys (any plant but the paper's): the half-angle model (eq. 7) does not apply
            hint = "; on active pulleys (pulleys='active') the eye holds it" if fixed and params.is_mirror else ""
            inv = _pulley_statics(params, o, u, method, backend, opts, theta_max, hint)
        else:
            inv = _listing_statics(params, o, method, backend, opts, theta_max)
        # the independent check of every method: eq. (5)
        residual = np.linalg.norm(pulley_torque(u, inv.forces, params) - elastic_torque(u, params), axis=-1)
        _check_residual(eye, residual, params)
        eyes[eye] = EyeStatics(eye=eye, orientation=o, forces=inv.forces, residual_torque_Nm=residual, inverse=inv)
        iterations = np.maximum(iterations, inv.iterations)
        build, solve = build + inv.build_time_s, solve + inv.solve_time_s
    statuses = sorted({eyes[e].inverse.status for e in EYES})
    return BinocularFixation(
        target=orientation.target, rule=rule, l2_gain=orientation.l2_gain, pulleys=pulleys, method=method,
        orientation=orientation, left=eyes["left"], right=eyes["right"], muscles=head.left.muscles,
        status=", ".join(statuses),
        converged=True, solver=backend,
        iterations=int(iterations) if np.ndim(iterations) == 0 else iterations, build_time_s=build, solve_time_s=solve,
        residual=float(max(np.max(eyes[e].residual_torque_Nm, initial=0.0) for e in EYES)))
