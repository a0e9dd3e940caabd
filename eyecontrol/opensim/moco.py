"""The saccade OCP's peer in OpenSim Moco: the same plant, end conditions and cost, solved by MocoCasADiSolver.

The model is the ``degroote`` export (:mod:`.model`): eq. (10) with the orbit's
exact ``K u`` and ``B omega``, recti wrapped with moment arm ``r``, and the
linear muscle of eqs. (13) and (15), whose activation follows eq. (15) within
``3 F / f_max`` in its time constants (0.3 % per newton).  What Moco is
given is what :func:`eyecontrol.saccade.solve_saccade` is given:

- the start and the target from :func:`eyecontrol.saccade.saccade_endpoints`,
  at rest, each held by its least-effort active states
  (:func:`eyecontrol.saccade.holding.holding_state`), as activations
  ``F / f_max``;
- drives in ``[0, N_MAX]``, as excitations in ``[0, N_MAX / f_max]``;
- eq. (15)'s switch between ``tau_act`` and ``tau_deact`` blended over
  ``MOCO_ACTIVATION_BLEND_N`` (the OCP's switch is exact; a sharper blend stalls
  Moco's IPOPT);
- the cost ``int sum N^2 dt / T_REF + lambda T / T_REF`` (no late-effort
  growth, ``c = 0``, and a linear cost of time, ``p = 1``): a MocoControlGoal of
  weight ``f_max^2 / T_REF`` and, when ``lambda > 0``, a MocoFinalTimeGoal of
  weight ``lambda / T_REF``.  Pure effort is ``lambda = 0``;
- a fixed duration, or free time within the same bounds.

Moco transcribes with Hermite-Simpson collocation on ``intervals`` mesh
intervals and solves with IPOPT, derivatives by finite differences and a
limited-memory Hessian (its defaults), first on ``MOCO_COARSE_INTERVALS``
intervals, whose solution is the guess on ``intervals`` (mesh continuation);
eyecontrol uses lifted RK4 multiple
shooting with exact derivatives and Hessian.  The two discretisations differ,
and so do the activation switches: the study's wider blend is a slightly cheaper
plant (``MOCO_ACTIVATION_BLEND_N``), so the optima agree to that and to the
discretisation error, not to round-off.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput, NotConverged
from ..geometry import matrix_to_quat, quat_multiply, quat_to_rotvec, rotvec_to_matrix, rotvec_to_quat
from ..limits import check, check_int
from ..params import PlantParams
from ..plant import build_plant
from ..results import SolveResult
from ..saccade.holding import holding_state
from ..saccade.ocp import N_MAX, OMEGA_REF, T_REF_S
from ..saccade.result import peak_of
from ..saccade.solve import free_duration_bounds, saccade_endpoints
from .model import COORDINATE_RANGE_RAD, DEGROOTE_MAX_FORCE_N, model_spec
from .orbit import gimbal_angles, gimbal_matrix, gimbal_rates
from .runtime import run_worker

__all__ = ["MocoSaccadeResult", "moco_saccade", "MOCO_SOLVER", "MOCO_COARSE_INTERVALS"]

MOCO_SOLVER = "moco-casadi"
# The width [N] of the activation/deactivation switch in the Moco study.  The plant's 0.05 N
# (ACTIVATION_BLEND_N, which the exported model keeps) ended both 50-interval solves in IPOPT's
# Error_In_Step_Computation after ~500 iterations; eyecontrol's OCP has an exact switch (its split
# controls), so either width is an approximation of the same eq. (15).  The wider blend is a cheaper
# plant: at the fixed 65 ms Moco's cost lies 5 % below the OCP's mesh-converged optimum (0.403
# against 0.424 at 400 intervals), and 0.3 % above the blended plant's own (0.4019, a plain
# transcription at 400 intervals); with free time the blend moves the optimum from 71.25 to
# 69.71 ms.  With 0.05 N on the 50-interval solve, started from the 0.5 N 10-interval solution,
# Moco's IPOPT ran 3000 iterations (47 min) without converging: fixed time at cost 0.436, free time
# at 82.6 ms and still moving (2026-12-24).  OpenSim 4.6 evaluates every
# DeGrooteFregly2016Muscle of a process with the activation_dynamics_smoothing of the first one it
# evaluated (measured: a second model's property is set but not used), so a solve with another
# blend needs a worker process of its own; each Moco solve here is one.
MOCO_ACTIVATION_BLEND_N = 0.5
# Mesh continuation: Moco first solves on this many intervals from its default guess, then on the
# requested mesh from that solution.  From the default guess on 50 intervals its IPOPT (finite
# differences, L-BFGS) took 1632 iterations to a point 17.5 % above the optimum, with a +45 % peak
# velocity; on 10 intervals it converges in about 200, and 50 intervals from there in about 300.
MOCO_COARSE_INTERVALS = 10
SPEED_BOUND_RAD_S = 5.0 * OMEGA_REF  # ~2900 deg/s: never active in a saccade below 40 deg


@dataclass(kw_only=True)
class MocoSaccadeResult(SolveResult):
    """A saccade solved by Moco, in eyecontrol's units and names.

    Attributes
    ----------
    duration_s : the saccade's duration [s].
    t : (T,) Moco's time points (mesh points and interval midpoints) [s].
    rotation_vector : (T, 3) [rad]; speed : (T,) angular speed [rad/s].
    drive : (T, 4) neural drives ``N`` [N]; active_state : (T, 4) ``F`` [N].
    peak_velocity : [rad/s], refined by a parabola as :func:`eyecontrol.saccade.result.peak_of` does.
    peak_time_s, final_error (rad), max_torsion (rad), cost (Moco's objective, in eyecontrol's units).
    mode : "fixed" or "free"; intervals : mesh intervals.
    coarse_iterations : the iterations of the coarse solve of the mesh continuation (included in
        ``iterations``, and its time in ``solve_time_s``); 0 without one.
    residual : the largest violation of the end conditions (orientation [rad], speed [rad/s]).
    """

    duration_s: float
    t: np.ndarray
    rotation_vector: np.ndarray
    speed: np.ndarray
    drive: np.ndarray
    active_state: np.ndarray
    peak_velocity: float
    peak_time_s: float
    final_error: float
    max_torsion: float
    cost: float
    mode: str
    intervals: int
    coarse_iterations: int = 0


def _time_weight(weights: Mapping[str, float] | None) -> float:
    w = {"late_growth": 0.0, "time_weight": 0.0, "time_exponent": 1.0, **(weights or {})}
    unknown = set(w) - {"late_growth", "time_weight", "time_exponent"}
    if unknown:
        raise InvalidInput(f"unknown cost weight(s) {sorted(unknown)}; expected late_growth, time_weight, "
                           "time_exponent")
    if w["late_growth"] != 0.0 or w["time_exponent"] != 1.0:
        raise InvalidInput("the Moco peer has effort and a linear cost of time only: late_growth must be 0 and "
                           f"time_exponent 1, got {w['late_growth']!r} and {w['time_exponent']!r}")
    return check("time_weight", w["time_weight"])


def moco_saccade(amplitude: float, direction: float = 0.0, *, duration: float | None = None,
                 duration_bounds: tuple[float, float] | None = None, intervals: int = 50,
                 params: PlantParams | None = None, weights: Mapping[str, float] | None = None,
                 tolerance: float = 1e-4, constraint_tolerance: float = 1e-6, max_iterations: int = 3000,
                 parallel: int = 0, coarse_intervals: int | None = MOCO_COARSE_INTERVALS,
                 timeout_s: float | None = None) -> MocoSaccadeResult:
    """Solve the saccade from primary position with OpenSim Moco (see the module docstring).

    Parameters
    ----------
    amplitude, direction : as :func:`eyecontrol.saccade.solve_saccade` [rad].
    duration : fixed duration [s]; ``None`` leaves it free within ``duration_bounds``
        (by default the bounds :func:`eyecontrol.saccade.solve_saccade` uses).
    intervals : Moco's mesh intervals.
    weights : ``{"time_weight": lambda}`` (default 0: pure effort); ``late_growth`` must be 0.
    tolerance, constraint_tolerance : IPOPT's ``tol`` and ``constr_viol_tol``.  With finite-difference
        derivatives IPOPT cannot certify much below ``tol = 1e-4`` (at 1e-6 it reaches the optimum,
        then ends in Error_In_Step_Computation), and a ``constr_viol_tol`` of 1e-8 slows it further;
        the defects come out near 1e-11 all the same.  On 100 intervals 1e-4 stops near the coarse
        solve's guess (5 % above the optimum at fixed time); with the goals weighted 100 times (a
        100 times tighter stop on the gradient) it ends in Error_In_Step_Computation
        (``benchmarks/README.md``, the Moco peer).
    parallel : Moco's ``parallel`` setting: 0 one thread (default, as eyecontrol), 1 every core, n > 1 n jobs.
    coarse_intervals : the coarse mesh of the mesh continuation (``MOCO_COARSE_INTERVALS``); ``None``, or
        as many intervals as ``intervals`` or more, solves on ``intervals`` from Moco's default guess alone.

    Raises
    ------
    SolverNotFound
        OpenSim is not installed.
    NotConverged
        Moco did not solve the problem (``.result`` holds its last iterate).
    """
    params = params or PlantParams.paper()
    lam = _time_weight(weights)
    K = check_int("intervals", intervals, "intervals")
    check("tol", tolerance, "tolerance")
    check("tol", constraint_tolerance, "constraint_tolerance")
    check_int("max_iter", max_iterations, "max_iterations")
    if coarse_intervals is not None:
        coarse_intervals = check_int("intervals", coarse_intervals, "coarse_intervals")
        if coarse_intervals >= K:
            coarse_intervals = None
    u0, u1 = saccade_endpoints(amplitude, direction)
    if duration is not None:
        T_bounds = (check("saccade_duration", duration, "duration"),) * 2
    else:
        T_bounds = free_duration_bounds(amplitude, duration_bounds)
    plant = build_plant(params, "linear")
    F0, F1 = holding_state(plant, u0)[1], holding_state(plant, u1)[1]
    q0, q1 = (gimbal_angles(rotvec_to_matrix(u)) for u in (u0, u1))
    f_max = DEGROOTE_MAX_FORCE_N
    spec = model_spec(params, actuator="degroote")
    spec["actuator"]["properties"]["activation_dynamics_smoothing"] = f_max / MOCO_ACTIVATION_BLEND_N
    task = {
        "task": "moco",
        "spec": spec,
        "duration": duration,
        "time_bounds": list(T_bounds),
        "q0": q0.tolist(), "q1": q1.tolist(),
        "a0": (F0 / f_max).tolist(), "a1": (F1 / f_max).tolist(),
        "coordinate_bound": COORDINATE_RANGE_RAD,
        "speed_bound": SPEED_BOUND_RAD_S,
        "control_bound": N_MAX / f_max,
        "effort_weight": f_max**2 / T_REF_S,
        "time_weight": lam / T_REF_S,
        "intervals": K,
        "tolerance": tolerance,
        "constraint_tolerance": constraint_tolerance,
        "max_iterations": int(max_iterations),
        "parallel": int(parallel),
        "scale_variables": True,
        "coarse_intervals": coarse_intervals,
    }
    t0 = time.perf_counter()
    out = run_worker(task, timeout_s=timeout_s)
    wall = time.perf_counter() - t0
    result = _result(out, u1, f_max, "fixed" if duration is not None else "free", K, wall)
    if not result.converged:
        raise NotConverged(f"Moco did not solve the saccade: status {result.status} after {result.iterations} "
                           "iterations", status=result.status, result=result)
    return result


def _result(out: dict, u1: np.ndarray, f_max: float, mode: str, K: int, wall: float) -> MocoSaccadeResult:
    names, X = out["state_names"], np.array(out["states"])
    t = np.array(out["time"])

    def columns(suffix: str) -> np.ndarray:
        return np.stack([X[:, i] for i, n in enumerate(names) if n.endswith(suffix)], axis=1)

    q, qdot, a = columns("/value"), columns("/speed"), columns("/activation")
    omega = np.einsum("tij,tj->ti", gimbal_rates(q), qdot)
    speed = np.linalg.norm(omega, axis=1)
    rv = quat_to_rotvec(matrix_to_quat(gimbal_matrix(q)))
    t_peak, v_peak = peak_of(t, speed)
    q_end = rotvec_to_quat(u1)
    final = float(2 * math.asin(min(1.0, float(np.linalg.norm(_quat_error(q_end, rotvec_to_quat(rv[-1])))))))
    return MocoSaccadeResult(
        status=str(out["status"]),
        converged=bool(out["success"]),
        solver=MOCO_SOLVER,
        iterations=int(out["iterations"]),
        build_time_s=max(0.0, wall - float(out["solver_duration_s"])),
        solve_time_s=float(out["solver_duration_s"]),
        residual=float(max(final, speed[-1])),
        duration_s=float(t[-1] - t[0]),
        t=t - t[0],
        rotation_vector=rv,
        speed=speed,
        drive=np.array(out["controls"]) * f_max,
        active_state=a * f_max,
        peak_velocity=v_peak,
        peak_time_s=t_peak,
        final_error=final,
        max_torsion=float(np.max(np.abs(rv[:, 2]))),
        cost=float(out["objective"]),
        mode=mode,
        intervals=K,
        coarse_iterations=int(out.get("coarse_iterations", 0)),
    )


def _quat_error(q_ref: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Vector part of ``q q_ref^*``: ``sin(angle / 2)`` times the axis of the remaining rotation."""
    return quat_multiply(q, q_ref * np.array([1.0, -1.0, -1.0, -1.0]))[1:]
