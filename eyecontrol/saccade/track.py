"""The planner in a closed loop: a control loop at a fixed rate on a simulated plant that is not the model.

The loop (:func:`track`) runs at ``rate_hz`` (500 Hz by default) on a
simulated plant whose orbital stiffness is ``1 + mismatch`` times the
planner's and whose muscles' strengths are ``1 - mismatch`` times it (both
make a planned saccade fall short), and measures the eye's orientation with
Gaussian noise of ``noise_deg`` per component.  Each control step:

1. **Measure** the orientation (a non-finite sample is dropped with a warning:
   in flight the estimate then runs on the model alone; at rest the estimate and
   the command are held, since the model alone would drift by the mismatch).
2. **Estimate** the state with an observer: the planner's model integrated over
   the period under the drive last commanded, its orientation pulled towards
   the measurement by ``OBSERVER_GAIN`` and its angular velocity by
   ``OBSERVER_VELOCITY_GAIN`` times the innovation per period.
3. **Command** the current plan's drive (its feedforward, the holding drive after
   it lands) plus a PID correction of the estimate's departure from the plan
   (after it lands: from the target), as a torque mapped to drives through the
   pseudo-inverse of the torque the active states exert at the plan's target.
   The drives are clipped to ``[0, N_MAX]``; a non-finite one falls back to the
   feedforward, with a warning.  The loop never commands a NaN or a negative drive.

**The planner runs beside the loop.**  A plan of this OCP takes tenths of a
second here (:mod:`.planner`), a hundred or more periods, so it cannot run
inside a 2 ms step.  The loop asks for a plan when the target has moved (by
more than ``REPLAN_TARGET_DEG``) and no plan is under way; the plan starts from
the state that the current reference predicts for the moment it is expected to
be ready (the planner's latency so far, with a margin) and towards the target's
position extrapolated to its landing.  The planner's wall-clock latency, measured
on each plan, delays the plan by that many periods of simulated time: the loop
keeps running on the old plan meanwhile (as in a real system, where the planner
has its own core).  A plan that comes late is entered at its own clock when it replans
in flight, and starts when it is ready when it plans from rest (the eye has
not moved meanwhile); one that fails leaves the old reference in place, with
a warning.  So this is
receding-horizon control at the planner's rate, with feedback at the loop's.

``step_latency_s`` times each control step's own work (steps 1-3 and the
bookkeeping), not the simulated plant's integration nor the planner's.
``overruns`` counts the steps that took longer than the period.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np

from ..errors import EyeControlError, InvalidInput
from ..geometry import quat_to_rotvec, rotvec_to_quat
from ..limits import check
from ..plant import build_plant
from ..results import SolveResult, to_jsonable
from .ocp import N_MAX
from .planner import Plan, Planner
from .solve import _angle_between

__all__ = ["TrackResult", "TargetPath", "track", "step_target", "ramp_target", "trace_target",
           "OBSERVER_GAIN", "REPLAN_TARGET_DEG", "SETTLED_DEG"]

OBSERVER_GAIN = 0.05  # orientation pulled towards the measurement per step: at 500 Hz a 10 ms time constant
OBSERVER_VELOCITY_GAIN = 0.5  # angular velocity corrected by this times the innovation per period
REPLAN_TARGET_DEG = 0.05  # the target moved by more than this since the plan's: replan
SETTLED_DEG = 0.1  # the real-time goal's landing tolerance
MAX_PURSUIT_DEG_S = 100.0  # a target faster than this jumped: it is not extrapolated, nor followed by feedback
LATENCY_MARGIN = 1.25  # a plan is expected this much later than the planner's slowest so far
# RK4 steps: the plant's fastest mode (inertia over viscosity) is ~0.3 ms, RK4 is stable up to 2.8 times that.
# The simulated plant takes 0.25 ms (that mode integrated to 1e-3); the observer, inside the 2 ms step,
# 0.5 ms (the mode damped, if less exactly; the driven motion's time scales are > 5 ms).
SIM_STEP_S, OBSERVER_STEP_S = 0.25e-3, 0.5e-3
# The PID's gains on the orientation error, relative to the orbit's stiffness K [N m/rad]: proportional 5 K,
# integral 5 K / 50 ms, derivative 5 K x 4 ms.  Tried on the 20 deg step with 10 % mismatch and 0.05 deg
# noise (the plan's latency fixed at 0.1 s; the saccade lands ~2.5 deg short): an integral time of 20-30 ms
# overshoots, out of the 0.1 deg band again by 0.16-0.47 deg after first entering it; 50-100 ms approach
# the target monotonically and stay in the band from their first entry on (150 ms after the saccade at
# 50 ms, 290 ms at 100 ms); a conditional integral (only within 0.2-0.5 deg) never removes the offset.
KP_REL, KI_REL_PER_S, KD_REL_S = 5.0, 5.0 / 0.05, 5.0 * 4e-3


@dataclass(frozen=True)
class TargetPath:
    """A target's Listing rotation vector [rad] against time: ``times`` (n,) [s] and ``rotation_vectors`` (n, 3),
    linear in between, constant before the first sample and after the last; ``kind`` names it."""

    times: np.ndarray
    rotation_vectors: np.ndarray
    kind: str = "trace"

    def at(self, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.times, self.rotation_vectors[:, i]) for i in range(3)])


def step_target(target: np.ndarray, at_s: float = 0.02) -> TargetPath:
    """A step from primary to ``target`` (rotation vector [rad]) at ``at_s`` [s]."""
    u = np.asarray(target, dtype=float)
    return TargetPath(np.array([0.0, at_s, at_s + 1e-9]), np.array([np.zeros(3), np.zeros(3), u]), "step")


def ramp_target(direction: np.ndarray, speed_deg_s: float, onset_s: float = 0.02, duration_s: float = 1.0,
                sample_s: float = 1e-3) -> TargetPath:
    """A ramp of the gaze from primary along ``direction`` (horizontal, vertical Fick angles, any length) at
    ``speed_deg_s`` from ``onset_s`` to ``duration_s``, as Listing orientations sampled every ``sample_s``."""
    from .double_step import gaze_target

    d = np.asarray(direction, dtype=float)
    if d.shape != (2,) or not np.linalg.norm(d) > 0 or not np.all(np.isfinite(d)):
        raise InvalidInput(f"a ramp's direction must be two finite gaze angles, not both 0, got {d.tolist()}")
    d = d / np.linalg.norm(d)
    t = np.arange(0.0, duration_s + sample_s, sample_s)
    s = speed_deg_s * np.clip(t - onset_s, 0.0, None)
    return TargetPath(t, np.array([gaze_target(*(d * x)) for x in s]), "ramp")


def trace_target(times: np.ndarray, rotation_vectors: np.ndarray) -> TargetPath:
    """A recorded trace: strictly increasing ``times`` [s] and Listing rotation vectors (n, 3) [rad]."""
    t = np.asarray(times, dtype=float)
    u = np.asarray(rotation_vectors, dtype=float)
    if t.ndim != 1 or t.size < 1 or u.shape != (t.size, 3) or not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))):
        raise InvalidInput("a target trace needs finite times (n,) and rotation vectors (n, 3)")
    if np.any(np.diff(t) <= 0):
        raise InvalidInput(f"a target trace's times must increase strictly (row {int(np.argmax(np.diff(t) <= 0)) + 2})")
    return TargetPath(t, u, "trace")


@dataclass(kw_only=True)
class TrackResult(SolveResult):
    """One closed-loop run (module docstring), SI units; ``residual`` is the largest error after landing [rad].

    Attributes
    ----------
    t : (n,) the control steps' times [s]; target, rotation_vector, measured : (n, 3) the target's, the
        simulated eye's and the measured rotation vectors [rad]; error_deg : (n,) the angle from the eye's
        orientation to the target's [deg]; drive : (n, N) the commanded drives [N].
    step_latency_s : (n,) each control step's own work [s]; period_s : the loop's period; overruns : steps
        longer than the period.
    replans : one record per plan (requested and ready time, latency, method, status).
    landed : the error entered the ``SETTLED_DEG`` band after the target's last move (a ramp: its onset)
    and never left it again; landing_time_s : its first entry (NaN if never); max_error_after_landing_deg :
    the largest error from then on (above ``SETTLED_DEG`` when it overshot out of the band).
    fallbacks : steps that dropped a measurement or fell back to the feedforward; warnings : their messages.
    """

    t: np.ndarray
    target: np.ndarray
    rotation_vector: np.ndarray
    measured: np.ndarray
    error_deg: np.ndarray
    drive: np.ndarray
    step_latency_s: np.ndarray
    period_s: float
    rate_hz: float
    noise_deg: float
    mismatch: float
    overruns: int
    replans: list[dict[str, Any]]
    landed: bool
    landing_time_s: float
    max_error_after_landing_deg: float
    fallbacks: int = 0
    warnings: list[str] = field(default_factory=list)
    muscles: tuple[str, ...] = ()

    @property
    def replan_times_s(self) -> list[float]:
        return [r["ready_s"] for r in self.replans if r["status"] == "ok"]

    def summary(self) -> dict[str, Any]:
        lat = self.step_latency_s
        planner = [r["latency_s"] for r in self.replans]
        return to_jsonable({
            "status": self.status, "converged": self.converged, "t": self.t, "error_deg": self.error_deg,
            "rotation_vector_deg": np.degrees(self.rotation_vector), "target_rotation_vector_deg": np.degrees(self.target),
            "measured_rotation_vector_deg": np.degrees(self.measured), "drive": self.drive, "muscles": list(self.muscles),
            "step_latency_s": lat, "step_latency_p50_s": float(np.percentile(lat, 50)),
            "step_latency_p99_s": float(np.percentile(lat, 99)), "step_latency_max_s": float(np.max(lat)),
            "period_s": self.period_s, "rate_hz": self.rate_hz, "overruns": self.overruns,
            "noise_deg": self.noise_deg, "mismatch": self.mismatch, "replans": self.replans,
            "planner_latency_max_s": max(planner) if planner else math.nan,
            "landed": self.landed, "landing_time_s": self.landing_time_s, "final_error_deg": float(self.error_deg[-1]),
            "rms_error_last_half_deg": float(np.sqrt(np.mean(self.error_deg[len(self.error_deg) // 2:] ** 2))),
            "max_error_after_landing_deg": self.max_error_after_landing_deg,
            "fallbacks": self.fallbacks, "warnings": self.warnings})


def _rk4(plant, dt: float, step: float) -> ca.Function:
    """``(x, N) -> x(dt)``: classical RK4 of the plant's ODE under constant drives ``N``, in substeps of at most
    ``step`` [s], the quaternion renormalised."""
    n_sub = max(1, math.ceil(dt / step - 1e-9))
    h = dt / n_sub
    x, N = ca.SX.sym("x", plant.nx), ca.SX.sym("N", plant.nu)
    y = x
    for _ in range(n_sub):
        k1 = plant.ode(y, N)
        k2 = plant.ode(y + h / 2 * k1, N)
        k3 = plant.ode(y + h / 2 * k2, N)
        k4 = plant.ode(y + h * k3, N)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    y = ca.vertcat(y[:4] / ca.norm_2(y[:4]), y[4:])
    return _native(ca.Function("track_rk4", [x, N], [y], {"cse": True}))


def _native(f: ca.Function) -> ca.Function:
    """``f`` compiled (cached on disk, :mod:`eyecontrol.compiled`): interpreted, the observer's RK4 alone takes
    about 1 ms of a 2 ms step.  ``f`` itself without a working compiler."""
    from ..compiled import compile_function, compiler_available

    if not compiler_available():
        return f
    try:
        return compile_function(f)
    except EyeControlError as exc:
        warnings.warn(f"the loop's integrator runs interpreted ({exc})", RuntimeWarning, stacklevel=3)
        return f


def _torque_gain(plant) -> ca.Function:
    """``x -> d(torque)/dF`` (3, N) [N m/N]: the torque the active states exert, as ``J d(omega dot)/dF``."""
    x = ca.SX.sym("x", plant.nx)
    n = plant.nu
    acc = plant.ode(x, x[7:7 + n])[4:7]
    return ca.Function("track_gain", [x], [plant.params.J * ca.jacobian(acc, x[7:7 + n])])


def _rotvec(q: np.ndarray) -> np.ndarray:
    """:func:`eyecontrol.geometry.quat_to_rotvec` of one unit quaternion, without its checks (the loop's own)."""
    s = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if s < 1e-300:
        return 2.0 * q[1:4]
    angle = 2.0 * math.atan2(s, abs(q[0]))
    return (angle / s if q[0] >= 0 else -angle / s) * q[1:4]


def _quat(u: np.ndarray) -> np.ndarray:
    """:func:`eyecontrol.geometry.rotvec_to_quat` of one rotation vector, without its checks."""
    a = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    k = 0.5 if a < 1e-12 else math.sin(a / 2) / a
    return np.array([math.cos(a / 2), k * u[0], k * u[1], k * u[2]])


def _pinv(gain) -> np.ndarray:
    """The torque-to-drive map: the pseudo-inverse of ``gain`` (3, N) without its directions of less than
    ``1e-3`` of its largest singular value.  The four recti exert no torsion at Listing orientations (eq. 7):
    that direction's tiny singular value would turn the measured torsion's noise into drives of 5 N."""
    return np.linalg.pinv(np.array(gain), rcond=1e-3)


def mismatched(params, mismatch: float):
    """The simulated plant: orbit stiffness ``1 + mismatch`` and strengths ``1 - mismatch`` times ``params``'."""
    strength = params.strength if params.strength is not None else (1.0,) * params.n_muscles
    return replace(params, Kp=params.Kp * (1.0 + mismatch), strength=tuple(s * (1.0 - mismatch) for s in strength))


def track(planner: Planner, target: TargetPath, *, rate_hz: float = 500.0, noise_deg: float = 0.05,
          mismatch: float = 0.1, duration_s: float = 1.0, seed: int = 0,
          dropout_s: tuple[float, float] | None = None) -> TrackResult:
    """Run the closed loop (module docstring) for ``duration_s`` of simulated time.

    ``dropout_s = (start, end)`` [s] makes the sensor return NaN over that window (a blink, a lost
    track): the loop drops those samples; in flight its estimate runs on the model, at rest it holds
    the estimate and the command (``fallbacks``, ``warnings``).  A replan that fails (a target beyond
    the planner's reach from where the eye is) leaves the old reference, with a warning, until the
    target moves again.  Steps that overran their period are counted (``overruns``); more than 1 % of
    them adds a warning that the loop did not hold its rate.

    Raises
    ------
    InvalidInput
        A rate, noise, mismatch or duration outside its range (``RANGES``), a target beyond the planner's reach.
    """
    rate = check("loop_rate", rate_hz, "the loop rate [Hz]")
    sigma = math.radians(check("sensor_noise_deg", noise_deg, "the sensor noise [deg]"))
    mis = check("plant_mismatch", mismatch, "the plant mismatch")
    T_end = check("track_duration", duration_s, "the duration [s]")
    for u in target.rotation_vectors:
        planner._orientation("the target", u)
    if dropout_s is not None:
        lo, hi = (float(v) for v in dropout_s)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
            raise InvalidInput(f"dropout_s must be (start, end) [s] with 0 <= start <= end, got {dropout_s!r}")
    dt = 1.0 / rate
    n_steps = int(round(T_end * rate))
    model = planner.plant
    true_plant = build_plant(mismatched(model.params, mis), model.muscle)
    sim, predict = _rk4(true_plant, dt, SIM_STEP_S), _rk4(model, dt, OBSERVER_STEP_S)
    gain_fn = _torque_gain(model)
    K = model.params.K
    kp, ki, kd = KP_REL * K, KI_REL_PER_S * K, KD_REL_S * K
    rng = np.random.default_rng(seed)
    n = model.nu

    x_true = planner.rest_state(np.zeros(3))  # at rest at primary, held by the model's drives
    x_hat = x_true.copy()
    N_cmd = x_true[7:7 + n].copy()
    plan: Plan | None = None
    plan_start = 0.0
    hold = N_cmd.copy()
    ref_u = ref_w = ref_N = np.zeros((0, 3))
    plan_requested = 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        seg_speed = np.degrees(np.linalg.norm(np.diff(target.rotation_vectors, axis=0), axis=1) / np.diff(target.times))
    jumps = target.times[1:][seg_speed > MAX_PURSUIT_DEG_S]  # when the target jumped rather than moved
    gain_pinv = _pinv(gain_fn(x_true))
    integral = np.zeros(3)
    latency_est = 0.0
    pending: dict[str, Any] | None = None  # a plan computed, waiting for its ready time
    planned_target = np.zeros(3)
    replans: list[dict[str, Any]] = []
    log: list[str] = []
    fallbacks = 0
    rec = {k: [] for k in ("t", "target", "true", "meas", "drive", "lat")}

    def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The orientation, angular velocity and feedforward drive that the loop aims at, at time ``t``."""
        if plan is None:  # still at rest where the run started, until the first plan is ready
            return np.zeros(3), np.zeros(3), hold
        if t - plan_start < plan.saccade.duration_s:
            i = min(int(round((t - plan_start) / dt)), len(ref_u) - 1)
            return ref_u[i], ref_w[i], ref_N[i]
        if np.any((jumps > plan_requested) & (jumps <= t)):  # it jumped since: hold the plan's, until a new plan
            return plan.saccade.target_rotation_vector, np.zeros(3), hold
        goal_t = target.at(t)
        return goal_t, (target.at(t + dt) - goal_t) / dt, hold  # landed: on the target, as it moves

    for k in range(n_steps):
        t = k * dt
        goal = target.at(t)
        # --- the planner beside the loop: a ready plan takes over; a new one is asked for when the target moved
        if pending is not None and t >= pending["ready_s"] - 1e-12:
            # in flight a late plan is entered at its own clock; from rest the eye is still where it started
            at_rest = plan is None or pending["start_s"] - plan_start >= plan.saccade.duration_s
            plan, plan_start = pending["plan"], (t if at_rest else pending["start_s"])
            plan_requested = pending["requested_s"]
            # the reference at the loop's clock, sampled once (the planner's work, not the loop's)
            X_ref, ref_N = plan.sample(np.arange(0.0, plan.saccade.duration_s + dt, dt))
            ref_u = quat_to_rotvec(X_ref[:, :4])
            ref_w = X_ref[:, 4:7]
            hold = plan.saccade.drive[-1].copy()
            gain_pinv = _pinv(gain_fn(plan.states[-1]))
            integral[:] = 0.0
            pending = None
        if pending is None and math.degrees(np.linalg.norm(goal - planned_target)) > REPLAN_TARGET_DEG:
            pending = _replan(planner, reference, x_hat, t, goal, target, latency_est, dt, replans, log)
            planned_target = goal.copy()  # a failed replan is not retried until the target moves again
            if pending is not None:
                latency_est = max(latency_est, pending["latency_s"])
        # --- one control step: measure, estimate, command (timed)
        t0 = time.perf_counter()
        y = _rotvec(x_true[:4]) + rng.normal(0.0, sigma, 3) if sigma > 0 else _rotvec(x_true[:4])
        if dropout_s is not None and dropout_s[0] <= t < dropout_s[1]:
            y = np.full(3, np.nan)
        seen = bool(np.all(np.isfinite(y)))
        settled = plan is None or t - plan_start >= plan.saccade.duration_s
        if seen or not settled:  # a dropout at rest holds the estimate and the command (below)
            x_hat = np.array(predict(x_hat, N_cmd)).ravel()
        if seen:
            u_hat = _rotvec(x_hat[:4])
            innovation = y - u_hat
            x_hat[:4] = _quat(u_hat + OBSERVER_GAIN * innovation)
            x_hat[4:7] += OBSERVER_VELOCITY_GAIN * OBSERVER_GAIN * innovation / dt
        else:
            fallbacks += 1
            log.append(f"t = {t:.4f} s: a non-finite measurement was dropped; " +
                       ("the command was held" if settled else "the estimate ran on the model"))
        u_ref, w_ref, N_ff = reference(t)
        e = u_ref - _rotvec(x_hat[:4])
        if settled and seen:
            # on the measurement, not the estimate: the model's bias (the mismatch) is what it must remove
            integral = np.clip(integral + (u_ref - y) * dt, -0.05, 0.05)  # anti-windup: 3 deg s
        torque = kp * e + ki * integral + kd * (w_ref - x_hat[4:7])
        N_new = N_ff + gain_pinv @ torque if seen or not settled else N_cmd
        if not np.all(np.isfinite(N_new)):
            fallbacks += 1
            log.append(f"t = {t:.4f} s: a non-finite drive was replaced by the plan's feedforward")
            N_new = N_ff
        N_cmd = np.clip(N_new, 0.0, N_MAX)
        lat = time.perf_counter() - t0
        # --- the simulated plant over the period
        rec["t"].append(t)
        rec["target"].append(goal)
        rec["true"].append(quat_to_rotvec(x_true[:4]))
        rec["meas"].append(y)
        rec["drive"].append(N_cmd.copy())
        rec["lat"].append(lat)
        x_true = np.array(sim(x_true, N_cmd)).ravel()

    t_arr = np.array(rec["t"])
    tgt, true = np.array(rec["target"]), np.array(rec["true"])
    err = np.degrees(_angle_between(rotvec_to_quat(tgt), rotvec_to_quat(true)))
    moved = np.flatnonzero(np.any(np.diff(target.rotation_vectors, axis=0) != 0, axis=1))
    # from the target's last move (a ramp: from its onset, since it keeps moving)
    last_jump = 0.0 if moved.size == 0 else float(target.times[moved[0] if target.kind == "ramp" else moved[-1] + 1])
    after = t_arr >= last_jump
    inside = np.flatnonzero(after & (err <= SETTLED_DEG))
    t_land = float(t_arr[inside[0]]) if inside.size else math.nan  # first entry into the band
    max_after = float(np.max(err[t_arr >= t_land])) if inside.size else math.nan
    landed = bool(inside.size) and max_after <= SETTLED_DEG  # and it never left it again
    lat_arr = np.array(rec["lat"])
    overruns = int(np.sum(lat_arr > dt))
    if overruns > 0.01 * len(lat_arr):
        log.insert(0, f"the loop did not hold {rate:g} Hz: {overruns} of {len(lat_arr)} steps overran the period "
                   f"{1e6 * dt:.0f} us (p99 {1e6 * np.percentile(lat_arr, 99):.0f} us); lower --rate")
    for msg in log[:5]:
        warnings.warn(msg, RuntimeWarning, stacklevel=2)
    return TrackResult(status="landed" if landed else "not_landed", converged=landed, solver="planner+pid",
                       iterations=len(replans), build_time_s=planner.build_time_s,
                       solve_time_s=float(np.sum(lat_arr)), residual=math.radians(max_after) if landed else math.inf,
                       t=t_arr, target=tgt, rotation_vector=true, measured=np.array(rec["meas"]), error_deg=err,
                       drive=np.array(rec["drive"]), step_latency_s=lat_arr, period_s=dt, rate_hz=rate,
                       noise_deg=noise_deg, mismatch=mis, overruns=overruns, replans=replans,
                       landed=landed, landing_time_s=t_land, max_error_after_landing_deg=max_after,
                       fallbacks=fallbacks, warnings=log, muscles=tuple(model.params.muscles))


def _replan(planner: Planner, reference, x_hat: np.ndarray, t: float, goal: np.ndarray, target: TargetPath,
            latency_est: float, dt: float, replans: list, log: list) -> dict[str, Any] | None:
    """Plan from the state the reference predicts for when the plan is expected, towards the target extrapolated
    to its landing; the plan is ready after its measured latency (in periods of simulated time)."""
    lead = math.ceil(LATENCY_MARGIN * latency_est / dt) * dt
    u_ref, w_ref, _ = reference(t + lead)
    x0 = x_hat.copy()
    x0[:4], x0[4:7] = rotvec_to_quat(u_ref), w_ref
    velocity = (target.at(t) - target.at(t - 0.01)) / 0.01  # the target's, from its last 10 ms
    if math.degrees(np.linalg.norm(velocity)) > MAX_PURSUIT_DEG_S:
        velocity[:] = 0.0  # a jump, not a motion to follow
    aim = goal + velocity * (lead + 0.06)  # where it will be as a ~60 ms saccade lands
    aim[2] = 0.0
    record = {"requested_s": t, "start_s": t + lead, "target_rotation_vector_deg": np.degrees(aim)}
    try:
        plan = planner.plan(x0, aim)
    except EyeControlError as exc:
        record.update({"ready_s": math.nan, "latency_s": math.nan, "method": "", "status": f"failed: {exc}"})
        replans.append(record)
        log.append(f"t = {t:.4f} s: the replan failed ({exc}); the old reference stays")
        return None
    ready = t + math.ceil(plan.latency_s / dt) * dt
    record.update({"ready_s": max(ready, t + lead), "latency_s": plan.latency_s, "method": plan.method,
                   "status": "ok", "late_s": max(0.0, ready - (t + lead))})
    replans.append(record)
    return {"plan": plan, "ready_s": max(ready, t + lead), "start_s": t + lead, "latency_s": plan.latency_s,
            "requested_s": t}
