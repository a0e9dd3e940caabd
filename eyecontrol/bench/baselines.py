"""Straightforward formulations that the benchmarks measure the project against.

:func:`blended_plant_saccade` is the plant of the OpenSim Moco peer
(:mod:`eyecontrol.opensim.moco`) solved with exact derivatives: the same
reference the Moco rows are judged against, but on the study's own plant, whose
activation blends ``tau_act`` and ``tau_deact`` (DeGroote et al. 2016) where
eq. (15) switches them.

:func:`opti_saccade` is the saccade of :func:`eyecontrol.saccade.solve_saccade`,
at a fixed duration or with free time, written the plain way with :class:`casadi.Opti`: MX
symbols, multiple shooting unrolled in Python (``M`` substeps inside each
interval, not lifted), no ``map``, no compiled code, no warm start, and
classical RK4 substeps, as a plain formulation would have them.  With
``integrator="rk4"`` it is the same discrete NLP as
:func:`eyecontrol.saccade.solve_saccade` with that integrator (same dynamics,
grid, cost and boundary conditions, the same IPOPT tolerances), so their optima
agree to the solvers' tolerance; ``integrator="etd4"`` steps with the OCP's
default exponential RK4 instead (:mod:`eyecontrol.saccade.integrator`).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ..errors import NotConverged
from ..geometry import quat_to_rotvec, rotvec_to_quat
from ..params import PlantParams
from ..plant import build_plant
from ..saccade.holding import holding_state
from ..saccade.integrator import etdrk4_step, rk4_step
from ..saccade.ocp import N_MAX, NU, T_REF_S, _ipopt_options, _scale, _split_dynamics, _viscous_linear
from ..saccade.result import peak_of
from ..saccade.solve import (DEFAULT_WEIGHTS, free_duration_bounds, guess_trajectory, reference_duration,
                             saccade_endpoints)

__all__ = ["opti_saccade", "blended_plant_saccade", "BLENDED_RESIDUAL"]

# The re-integrated end of the blended-plant reference: quaternion components, and the speed times T_REF
# [rad]; observed 2e-8 to 7e-8 at 100-200 intervals (IPOPT's defects, summed over the sweep).
BLENDED_RESIDUAL = 1e-6


def _ends(params: PlantParams, amplitude: float, direction: float) -> tuple:
    """The linear plant, the OCP's state scale, and the start and target with their least-effort active states."""
    plant = build_plant(params, "linear")
    ends = [(u, holding_state(plant, u)[1]) for u in saccade_endpoints(amplitude, direction)]
    return plant, _scale(plant.nx), ends[0], ends[1]


def _duration(opti: ca.Opti, amplitude: float, duration: float | None) -> tuple:
    """``(T, guess)``: the fixed duration, or a variable ``T_REF Ts`` within the OCP's free-time bounds."""
    if duration is not None:
        return duration, duration
    Ts = opti.variable()  # T / T_REF, as in the OCP
    guess = float(reference_duration(amplitude))
    lo, hi = free_duration_bounds(amplitude)
    opti.subject_to(opti.bounded(lo / T_REF_S, Ts, hi / T_REF_S))
    opti.set_initial(Ts, guess / T_REF_S)
    return T_REF_S * Ts, guess


def _solve(opti: ca.Opti, plugin: dict, what: str) -> tuple:
    """``(solution, seconds)`` of IPOPT with ``plugin`` options; a failure is :class:`NotConverged`."""
    opti.solver("ipopt", {"print_time": False}, plugin)
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
    except RuntimeError as exc:
        status = str(opti.stats().get("return_status"))
        raise NotConverged(f"{what} failed: {status}", status=status) from exc
    return sol, time.perf_counter() - t0


def opti_saccade(amplitude: float, direction: float, duration: float | None, intervals: int, substeps: int,
                 params: PlantParams | None = None, integrator: str = "rk4") -> dict:
    """Solve the saccade with a plain Opti formulation: at ``duration`` [s], or with free time (``None``).

    Free time is the OCP's: the duration a variable within :func:`free_duration_bounds`,
    the default linear cost of time added, the guess at the human duration.

    Returns a dict with ``rotation_vector`` ((K+1, 3) at the interval
    boundaries [rad]), ``duration_s``, ``status``, ``iterations``, ``cost``,
    ``build_time_s`` and ``solve_time_s``.
    """
    params = params or PlantParams.paper()
    t0 = time.perf_counter()
    K, M = int(intervals), int(substeps)
    plant, scale, (u0, F0), (u1, F1) = _ends(params, amplitude, direction)
    rate, drive = _split_dynamics(plant)
    linear = _viscous_linear(plant, rate) if integrator == "etd4" else None
    x0 = np.concatenate([rotvec_to_quat(u0), np.zeros(3), F0])
    q1 = rotvec_to_quat(u1)

    opti = ca.Opti()
    Xs = opti.variable(plant.nx, K + 1)
    X = Xs * ca.repmat(ca.DM(scale), 1, K + 1)  # the same scaling as the OCP (omega / 10)
    U = opti.variable(NU, K)  # the split controls (P+, P-) of eq. (15), as in the OCP
    T, T_guess = _duration(opti, amplitude, duration)
    h = T / (K * M)
    c = DEFAULT_WEIGHTS["late_growth"]
    wk = np.exp(c * (np.arange(K) + 0.5) / K)
    wk = wk / wk.mean()
    cost = 0
    for k in range(K):
        x, u = X[:, k], U[:, k]
        for _ in range(M):
            x_next = rk4_step(rate, x, u, h) if linear is None else etdrk4_step(rate, linear, x, u, h)
            n0, n1 = drive(x, u), drive(x_next, u)
            cost += wk[k] * h / (3 * T_REF_S) * ca.sum1(n0 * n0 + n0 * n1 + n1 * n1)
            x = x_next
        opti.subject_to(X[:, k + 1] == x)
        opti.subject_to(X[7:, k + 1] - u[4:] >= 0)  # 0 <= N <= N_max on the whole interval
        opti.subject_to(X[7:, k + 1] + u[:4] <= N_MAX)
    if duration is None:
        cost += DEFAULT_WEIGHTS["time_weight"] * (T / T_REF_S) ** DEFAULT_WEIGHTS["time_exponent"]
    opti.minimize(cost)
    opti.subject_to(X[:, 0] == x0)
    opti.subject_to(X[1:4, K] == q1[1:])
    opti.subject_to(X[4:7, K] == 0)
    opti.subject_to(X[7:, K] == F1)
    opti.subject_to(opti.bounded(0, U, N_MAX))
    Xg, Ug = guess_trajectory(plant, K, M, u0, u1, T_guess)
    opti.set_initial(Xs, (Xg[::M] / scale).T)
    opti.set_initial(U, Ug.T)
    # the OCP's IPOPT settings with MUMPS's default pivot tolerance (with the OCP's 1e-10 it can fail with
    # Error_In_Step_Computation); at a fixed duration IPOPT's default monotone barrier update (with the
    # OCP's adaptive one this plain formulation stalls 0.7 deg away, dual infeasibility 1e11), with free
    # time the OCP's adaptive one (with the monotone one it ends in Restoration_Failed)
    opts = _ipopt_options(False, robust=True)
    if duration is not None:
        opts.pop("ipopt.adaptive_mu_globalization")
        opts["ipopt.mu_strategy"] = "monotone"
    plugin = {k.removeprefix("ipopt."): v for k, v in opts.items() if k.startswith("ipopt.")}
    plugin["acceptable_iter"] = 0  # converge to tol, as the reference does
    build = time.perf_counter() - t0
    sol, solve = _solve(opti, plugin, "the Opti baseline")
    Xv = np.array(sol.value(X)).T
    stats = opti.stats()
    return {"rotation_vector": quat_to_rotvec(Xv[:, :4] / np.linalg.norm(Xv[:, :4], axis=1, keepdims=True)),
            "duration_s": float(sol.value(T)),
            "status": str(stats.get("return_status")), "iterations": int(stats.get("iter_count", 0)),
            "cost": float(sol.value(cost)), "build_time_s": build, "solve_time_s": solve}


def blended_plant_saccade(amplitude: float, direction: float, duration: float | None, intervals: int, *,
                          blend: float, f_max: float, time_weight: float = 0.0, substeps: int = 2,
                          params: PlantParams | None = None) -> dict:
    """The saccade on the Moco study's plant, with exact derivatives (a plain :class:`casadi.Opti` transcription).

    The plant is :func:`eyecontrol.plant.build_plant`'s mechanics with the
    DeGrooteFregly2016Muscle activation of the ``degroote`` export
    (:mod:`eyecontrol.opensim.model`): with ``a = F / f_max`` and
    ``f = (1 + tanh((N - F) / blend)) / 2``,
    ``dF/dt = (N - F) (f / (2 tau_act (0.5 + 1.5 a)) + (1 - f) (0.5 + 1.5 a) / (tau_deact / 2))``,
    which is eq. (15) as ``blend`` and ``F / f_max`` go to 0.  The drive ``N``
    is the control, constant over each of ``intervals`` intervals, integrated
    by ``substeps`` classical RK4 steps.  ``blend`` [N] and ``f_max`` [N] are the
    study's (``MOCO_ACTIVATION_BLEND_N``, ``DEGROOTE_MAX_FORCE_N``).  The cost is the Moco peer's:
    ``int sum N^2 dt / T_REF + time_weight T / T_REF``; the end conditions,
    drive bounds and free-time bounds are the OCP's.

    Returns a dict with ``duration_s``, ``peak_velocity`` [rad/s], ``cost``,
    ``status``, ``iterations``, ``solve_time_s`` and ``residual``: the end's
    miss when the drives are re-integrated from the start in one sweep.

    Raises
    ------
    NotConverged
        IPOPT did not solve it, or the re-integrated end misses the target by more
        than ``BLENDED_RESIDUAL``.
    """
    params = params or PlantParams.paper()
    lin = params.linear
    K, M = int(intervals), int(substeps)
    plant, scale, (u0, F0), (u1, F1) = _ends(params, amplitude, direction)
    x, N = ca.SX.sym("x", plant.nx), ca.SX.sym("N", 4)
    F = x[7:]
    z = 0.5 + 1.5 * F / f_max
    f = 0.5 + 0.5 * ca.tanh((N - F) / blend)
    Fdot = (N - F) * (f / (2 * lin.tau_act * z) + (1 - f) * z / (0.5 * lin.tau_deact))
    rate = ca.Function("blended_rate", [x, N], [ca.vertcat(plant.ode(x, F)[:7], Fdot)])
    _, split_drive = _split_dynamics(plant)

    opti = ca.Opti()
    Xs = opti.variable(plant.nx, K + 1)
    X = Xs * ca.repmat(ca.DM(scale), 1, K + 1)
    U = opti.variable(4, K)
    T, T_guess = _duration(opti, amplitude, duration)
    h = T / (K * M)
    cost = time_weight * T / T_REF_S
    for k in range(K):
        xk = X[:, k]
        for _ in range(M):
            xk = rk4_step(rate, xk, U[:, k], h)
        cost += T / K / T_REF_S * ca.sumsqr(U[:, k])
        opti.subject_to(X[:, k + 1] == xk)
    opti.minimize(cost)
    x0, q1 = np.concatenate([rotvec_to_quat(u0), np.zeros(3), F0]), rotvec_to_quat(u1)
    opti.subject_to(X[:, 0] == x0)
    opti.subject_to(X[1:4, K] == q1[1:])
    opti.subject_to(X[4:7, K] == 0)
    opti.subject_to(X[7:, K] == F1)
    opti.subject_to(opti.bounded(0, U, N_MAX))
    Xg, Ug = guess_trajectory(plant, K, M, u0, u1, T_guess)  # the OCP's guess, its drives as the controls
    opti.set_initial(Xs, (Xg[::M] / scale).T)
    opti.set_initial(U, np.array([np.asarray(split_drive(Xg[k * M], Ug[k])).ravel() for k in range(K)]).T)
    # the barrier update as in opti_saccade: monotone at a fixed duration, the OCP's adaptive one with free time.
    # With the adaptive one the 0.05 N blend (eq. 15's switch, nearly a kink) cycles between full steps at
    # mu = 1e-9 (inf_pr ~0.1 after 300 iterations with casadi 3.8.2's IPOPT 3.14.19 and MUMPS 5.8.2; 3.7.2's
    # 3.14.11 and 5.4.1 got out of the same cycle after 78); with the monotone one it takes 23.
    opts = _ipopt_options(False, robust=True)
    if duration is not None:
        opts.pop("ipopt.adaptive_mu_globalization")
        opts["ipopt.mu_strategy"] = "monotone"
    plugin = {k.removeprefix("ipopt."): v for k, v in opts.items() if k.startswith("ipopt.")}
    plugin["acceptable_iter"] = 0
    sol, solve = _solve(opti, plugin, "the blended-plant reference")
    Xv, Uv, T_opt = np.array(sol.value(X)).T, np.atleast_2d(sol.value(U)), float(sol.value(T))
    # independent of IPOPT's own check: the drives re-integrated from the start in one sweep land on the target
    xk, h_opt = x0, T_opt / (K * M)
    for k in range(K):
        for _ in range(M):
            xk = rk4_step(rate, xk, Uv[:, k], h_opt)
    xk = np.asarray(xk).ravel()
    residual = float(np.max(np.r_[np.abs(xk[1:4] - q1[1:]), np.abs(xk[4:7]) * T_REF_S]))  # NaN if any is
    if not residual <= BLENDED_RESIDUAL:  # a NaN (a sweep that overflowed) misses too
        raise NotConverged(f"the blended-plant reference misses the target by {residual:.2g} when re-integrated",
                           status="residual")
    _, peak = peak_of(np.linspace(0.0, T_opt, K + 1), np.linalg.norm(Xv[:, 4:7], axis=1))
    stats = opti.stats()
    return {"duration_s": T_opt, "peak_velocity": peak, "cost": float(sol.value(cost)),
            "status": str(stats.get("return_status")), "iterations": int(stats.get("iter_count", 0)),
            "solve_time_s": solve, "residual": residual}
