"""The result of a binocular saccade: both eyes in the head frame, version and vergence.

Each eye is planned in its own model frame (:mod:`eyecontrol.binocular.head`),
turned by ``Q = Rot_h2(psi)`` on active pulleys (:mod:`.binocular`).  This
module maps the plans back: ``R = Q(psi) R'``, ``omega = Q omega' + dpsi/dt h2``
(eye frame, then mirrored to the head frame for the right eye), with the turn
``psi(t) = l2_gain * V(t)`` following the vergence ``V`` of the lines of sight
that the turned plans give.  ``V`` depends on ``psi`` itself (turning both eyes
temporally by ``psi`` diverges them by ``2 psi``), so ``psi`` is the fixed point
``psi = gain V(psi)`` at every node (solved by Newton's method), and
``dpsi/dt = gain dV/dt`` follows from the rates, which are linear in ``dpsi/dt``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..binocular.head import EYES, Head, rotvec_to_head_frame, to_head_frame
from ..binocular.motion import binocular_motion
from ..binocular.rules import BinocularOrientation, orient_eye
from ..geometry import quat_multiply, quat_to_matrix, quat_to_rotvec, rotvec_to_quat
from ..limits import THETA_MAX_LIMIT_DEG
from ..names import labels
from ..results import SolveResult, to_jsonable
from .result import SaccadeResult, peak_of
from .solve import _angle_between

__all__ = ["EyeSaccade", "BinocularSaccadeResult", "assemble"]

_H2 = np.array([0.0, 1.0, 0.0])


@dataclass(kw_only=True)
class EyeSaccade(SolveResult):
    """One eye of a binocular saccade, in the head frame, on the binocular time grid (SI units).

    Attributes
    ----------
    eye : ``"left"`` or ``"right"``.
    plan : the eye's single-eye solution (:class:`SaccadeResult`) on its own node grid, in its
        model frame (turned by ``Q(psi(t))`` on active pulleys).
    duration_s : the eye's duration [s] (the shared one, or its own under independent timing).
    amplitude : angle between the start and the target orientation [rad].
    start_rotation_vector, target_rotation_vector : (3,) the rule's orientations, head frame [rad].
    rotation_vector : (n, 3) head frame [rad]; angular_velocity : (n, 3) head frame [rad/s];
    speed : (n,) [rad/s]; gaze : (n, 3) unit lines of sight, head frame.
    forces, drive, active_state : (n, N) tensions, neural drives and active states [N], one column per
        muscle of ``plan.muscles``.
    torsion : (n,) eye-frame ``u3`` [rad], positive for intorsion in either eye.
    rule_torsion : (n,) the rule's torsion for the same line of sight and vergence [rad].
    peak_velocity [rad/s], peak_time_s [s]; final_error : angle from the target orientation [rad];
    max_torsion : largest ``|torsion|`` [rad]; max_torsion_error : largest ``|torsion - rule_torsion|`` [rad].
    residual : the plan's (:class:`SaccadeResult`).
    """

    eye: str
    plan: SaccadeResult = field(repr=False)
    duration_s: float
    amplitude: float
    start_rotation_vector: np.ndarray
    target_rotation_vector: np.ndarray
    rotation_vector: np.ndarray
    angular_velocity: np.ndarray
    speed: np.ndarray
    gaze: np.ndarray
    forces: np.ndarray
    drive: np.ndarray
    active_state: np.ndarray
    torsion: np.ndarray
    rule_torsion: np.ndarray
    peak_velocity: float
    peak_time_s: float
    final_error: float
    max_torsion: float
    max_torsion_error: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields, the plan by its own ``to_dict``."""
        return _fields(self, plan=self.plan.to_dict())

    def summary(self) -> dict[str, Any]:
        """The command line's JSON of this eye: degrees, newtons."""
        deg = np.degrees
        return to_jsonable({
            "duration_s": self.duration_s,
            "amplitude_deg": deg(self.amplitude),
            "final_error_deg": deg(self.final_error),
            "max_torsion_deg": deg(self.max_torsion),
            "max_torsion_from_rule_deg": deg(self.max_torsion_error),
            "peak_velocity_deg_s": deg(self.peak_velocity),
            "peak_time_s": self.peak_time_s,
            "start_rotation_vector_deg": deg(self.start_rotation_vector),
            "target_rotation_vector_deg": deg(self.target_rotation_vector),
            "rotation_vector_deg": deg(self.rotation_vector),
            "angular_velocity_deg_s": deg(self.angular_velocity),
            "torsion_deg": deg(self.torsion),
            "rule_torsion_deg": deg(self.rule_torsion),
            "muscles": labels(self.plan.muscles),
            "forces_N": self.forces,
            "drive": self.drive,
            "status": self.status,
            "iterations": self.iterations,
        })


@dataclass(kw_only=True)
class BinocularSaccadeResult(SolveResult):
    """Both eyes moving from fixating ``start`` to fixating ``target`` (SI units, head frame).

    Attributes
    ----------
    start, target : (3,) the fixation points [m].
    rule, pulleys, l2_gain, timing : the torsion rule, the pulley model, the L2 gain, "shared"
        or "independent".
    duration_s : the movement's duration [s] (the longer eye's under independent timing).
    amplitude : the largest eye rotation in its model frame [rad] (what free time is scaled by).
    t : (n,) node times [s]; shared timing: the plan's nodes; independent: the union of both.
    version : (n, 2) azimuth and elevation of the bisector of the lines of sight [rad]
        (:mod:`eyecontrol.binocular.motion`); vergence : (n,) [rad].
    version_velocity : (n, 2) [rad/s]; version_speed : (n,) angular speed of the version
        direction [rad/s]; vergence_velocity : (n,) [rad/s].
    peak_version_velocity, peak_version_time_s, peak_vergence_velocity, peak_vergence_time_s :
        the peaks of ``version_speed`` and ``|vergence_velocity|`` [rad/s] and their times [s].
    primary_turn : (n,) ``psi``, the pulleys' temporal turn [rad] (0 unless L2 on active pulleys).
    frame_torque_Nm : the largest torque ``J |d2psi/dt2 h2 + dpsi/dt h2 x omega'|`` of carrying the
        globe round with its turning pulleys, which the model leaves out (:mod:`.binocular`).
    left, right : :class:`EyeSaccade`.
    cost : the optimal objective (sum of the eyes'); weights, intervals, muscle, mode : as solved.
    residual : the larger of the eyes' residuals.
    """

    start: np.ndarray
    target: np.ndarray
    rule: str
    pulleys: str
    l2_gain: float
    timing: str
    duration_s: float
    amplitude: float
    t: np.ndarray
    version: np.ndarray
    vergence: np.ndarray
    version_velocity: np.ndarray
    version_speed: np.ndarray
    vergence_velocity: np.ndarray
    peak_version_velocity: float
    peak_version_time_s: float
    peak_vergence_velocity: float
    peak_vergence_time_s: float
    primary_turn: np.ndarray
    frame_torque_Nm: float
    left: EyeSaccade
    right: EyeSaccade
    cost: float
    weights: dict[str, float]
    intervals: int
    muscle: str
    mode: str

    def eye(self, name: str) -> EyeSaccade:
        """The result of ``"left"`` or ``"right"``."""
        return self.left if name == "left" else self.right

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields, each eye by its own ``to_dict``."""
        return _fields(self, left=self.left.to_dict(), right=self.right.to_dict())

    def summary(self) -> dict[str, Any]:
        """The command line's JSON: degrees, newtons, the time series, and each eye under its name."""
        deg = np.degrees
        out = to_jsonable({
            "start_m": self.start, "target_m": self.target, "rule": self.rule, "pulleys": self.pulleys,
            "l2_gain": self.l2_gain, "timing": self.timing, "duration_s": self.duration_s,
            "status": self.status, "converged": self.converged, "iterations": self.iterations,
            "build_time_s": self.build_time_s, "solve_time_s": self.solve_time_s, "cost": self.cost,
            "intervals": self.intervals, "muscle": self.muscle, "mode": self.mode, "t": self.t,
            "version_deg": deg(self.version), "vergence_deg": deg(self.vergence),
            "version_velocity_deg_s": deg(self.version_velocity), "version_speed_deg_s": deg(self.version_speed),
            "vergence_velocity_deg_s": deg(self.vergence_velocity),
            "peak_version_velocity_deg_s": deg(self.peak_version_velocity),
            "peak_version_time_s": self.peak_version_time_s,
            "peak_vergence_velocity_deg_s": deg(self.peak_vergence_velocity),
            "peak_vergence_time_s": self.peak_vergence_time_s,
            "primary_turn_deg": deg(self.primary_turn), "frame_torque_Nm": self.frame_torque_Nm,
        })
        out.update({name: self.eye(name).summary() for name in EYES})
        return out


def _fields(result: SolveResult, **done: Any) -> dict[str, Any]:
    """``to_jsonable`` of a result's fields, with the ones in ``done`` already converted."""
    return {f.name: done[f.name] if f.name in done else to_jsonable(getattr(result, f.name))
            for f in dataclasses.fields(result)}


def _on_grid(plan: SaccadeResult, t: np.ndarray | None) -> dict[str, np.ndarray]:
    """The plan's node series at times ``t`` (its own nodes: ``None``); after its end the eye rests."""
    series = {"quaternion": plan.quaternion, "angular_velocity": plan.angular_velocity, "forces": plan.forces,
              "drive": plan.drive, "active_state": plan.active_state}
    if t is None:
        return dict(series)
    tt = np.minimum(t, plan.t[-1])
    out = {k: np.stack([np.interp(tt, plan.t, v[:, j]) for j in range(v.shape[1])], -1) for k, v in series.items()}
    out["quaternion"] /= np.linalg.norm(out["quaternion"], axis=-1, keepdims=True)
    return out


def _turn(psi: np.ndarray) -> np.ndarray:
    """Quaternions (n, 4) of ``Q = Rot_h2(psi)``."""
    return np.stack([np.cos(psi / 2), np.zeros_like(psi), np.sin(psi / 2), np.zeros_like(psi)], -1)


def _gazes(q_turned: dict[str, np.ndarray], psi: np.ndarray) -> dict[str, np.ndarray]:
    Q = _turn(psi)
    return {e: to_head_frame(e, quat_to_matrix(quat_multiply(Q, q))[..., :, 2]) for e, q in q_turned.items()}


def _primary_turn(q_turned: dict[str, np.ndarray], gain: float) -> np.ndarray:
    """``psi = gain V(psi)`` at every node (module docstring), by Newton's method.

    ``dV/dpsi`` is about -2, so the plain iteration ``psi <- gain V(psi)`` would diverge for
    gains above 1/2; Newton's step takes the derivative from a central difference.
    """
    def residual(psi: np.ndarray) -> np.ndarray:
        g = _gazes(q_turned, psi)
        return psi - gain * binocular_motion(g["left"], g["right"]).vergence

    psi, h = np.zeros(len(q_turned["left"])), 1e-7
    for _ in range(30):
        f = residual(psi)
        if np.max(np.abs(f)) <= 1e-15:
            break
        psi = psi - f * 2 * h / (residual(psi + h) - residual(psi - h))
    return psi


def assemble(head: Head, start_orientation: BinocularOrientation, target_orientation: BinocularOrientation,
             plans: dict[str, SaccadeResult], *, pulleys: str, timing: str, amplitude: float, cost: float, status: str, converged: bool, iterations: int,
             build_time_s: float, solve_time_s: float) -> BinocularSaccadeResult:
    """The binocular result from the eyes' model-frame plans (module docstring)."""
    rule, gain = target_orientation.rule, target_orientation.l2_gain
    turning = rule == "l2" and pulleys == "active"
    shared = timing == "shared"
    # shared: one grid (the eyes' duration copies agree to IPOPT's tolerance); else the union of both
    t = plans["left"].t if shared else np.union1d(plans["left"].t, plans["right"].t)
    grid = {e: _on_grid(plans[e], None if shared else t) for e in EYES}
    q_turned = {e: grid[e]["quaternion"] for e in EYES}
    psi = _primary_turn(q_turned, gain) if turning else np.zeros(len(t))
    Q, gaze = _turn(psi), _gazes(q_turned, psi)

    def head_omega(e: str, turned: np.ndarray, dpsi: np.ndarray | float) -> np.ndarray:
        R_Q = quat_to_matrix(Q)
        return rotvec_to_head_frame(e, np.einsum("nij,nj->ni", R_Q, turned) + np.multiply.outer(dpsi, _H2))

    zero = np.zeros(len(t))
    if turning:  # dV/dt is linear in dpsi/dt: V' = V'_0 + dpsi/dt V'_1
        v0 = binocular_motion(gaze["left"], gaze["right"], *(head_omega(e, grid[e]["angular_velocity"], zero)
                                                             for e in EYES)).vergence_velocity
        v1 = binocular_motion(gaze["left"], gaze["right"], *(head_omega(e, 0 * grid[e]["angular_velocity"], 1.0)
                                                             for e in EYES)).vergence_velocity
        dpsi = gain * v0 / (1.0 - gain * v1)
    else:
        dpsi = zero
    omega = {e: head_omega(e, grid[e]["angular_velocity"], dpsi) for e in EYES}
    motion = binocular_motion(gaze["left"], gaze["right"], omega["left"], omega["right"])
    frame_torque = 0.0
    if turning and len(t) > 2:
        ddpsi = np.gradient(dpsi, t)
        for e in EYES:
            w = grid[e]["angular_velocity"]
            extra = np.multiply.outer(ddpsi, _H2) + dpsi[:, None] * np.cross(_H2, w)
            frame_torque = max(frame_torque, float(head.params(e).J * np.max(np.linalg.norm(extra, axis=-1))))
    psi_rule = gain * motion.vergence if rule == "l2" else zero
    peak = (lambda y: peak_of(t, y)) if shared else (lambda y: (float(t[np.argmax(y)]), float(np.max(y))))
    eyes = {}
    for e in EYES:
        plan = plans[e]
        q = quat_multiply(Q, grid[e]["quaternion"])
        u_eye = quat_to_rotvec(q)
        start_u, target_u = (o.eye(e).rotation_vector_eye for o in (start_orientation, target_orientation))
        rule_torsion = orient_eye(head, e, gaze[e], rule, psi_rule,
                                  theta_max=math.radians(THETA_MAX_LIMIT_DEG)).torsion
        speed = np.linalg.norm(omega[e], axis=-1)
        own = np.arange(len(t)) if shared else np.searchsorted(t, plan.t)  # the eye's own (uniform) nodes
        t_peak, v_peak = peak_of(plan.t, speed[own])
        eyes[e] = EyeSaccade(
            status=plan.status, converged=plan.converged, solver=plan.solver, iterations=plan.iterations,
            build_time_s=plan.build_time_s, solve_time_s=plan.solve_time_s, residual=plan.residual,
            eye=e, plan=plan, duration_s=plan.duration_s,
            amplitude=float(_angle_between(rotvec_to_quat(start_u), rotvec_to_quat(target_u))),
            start_rotation_vector=rotvec_to_head_frame(e, start_u),
            target_rotation_vector=rotvec_to_head_frame(e, target_u),
            rotation_vector=rotvec_to_head_frame(e, u_eye), angular_velocity=omega[e], speed=speed, gaze=gaze[e],
            forces=grid[e]["forces"], drive=grid[e]["drive"], active_state=grid[e]["active_state"],
            torsion=u_eye[:, 2].copy(), rule_torsion=rule_torsion, peak_velocity=v_peak, peak_time_s=t_peak,
            final_error=float(_angle_between(rotvec_to_quat(target_u), q[-1])),
            max_torsion=float(np.max(np.abs(u_eye[:, 2]))),
            max_torsion_error=float(np.max(np.abs(u_eye[:, 2] - rule_torsion))))
    t_version, v_version = peak(motion.version_speed)
    t_vergence, v_vergence = peak(np.abs(motion.vergence_velocity))
    first = plans["left"]
    return BinocularSaccadeResult(
        status=status, converged=converged, solver="ipopt", iterations=iterations, build_time_s=build_time_s,
        solve_time_s=solve_time_s, residual=max(eyes[e].residual for e in EYES),
        start=start_orientation.target, target=target_orientation.target, rule=rule, pulleys=pulleys,
        l2_gain=gain, timing=timing, duration_s=float(t[-1]), amplitude=float(amplitude), t=t,
        version=motion.version, vergence=motion.vergence, version_velocity=motion.version_velocity,
        version_speed=motion.version_speed, vergence_velocity=motion.vergence_velocity,
        peak_version_velocity=v_version, peak_version_time_s=t_version, peak_vergence_velocity=v_vergence,
        peak_vergence_time_s=t_vergence, primary_turn=psi, frame_torque_Nm=frame_torque,
        left=eyes["left"], right=eyes["right"], cost=float(cost), weights=first.weights,
        intervals=first.intervals, muscle=first.muscle, mode=first.mode)
