"""Straightforward formulations that the benchmarks measure the project against.

:func:`opti_saccade` is the saccade of :func:`eyecontrol.saccade.solve_saccade`
at a fixed duration, written the plain way with :class:`casadi.Opti`: MX
symbols, RK4 multiple shooting unrolled in Python (``M`` substeps inside each
interval, not lifted), no ``map``, no compiled code, no warm start.  It is the
same discrete NLP (same dynamics, grid, cost and boundary conditions) with
the same IPOPT settings, so its optimum agrees with the project's to the
solvers' tolerance.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ..errors import NotConverged
from ..geometry import quat_to_rotvec, rotvec_to_quat
from ..params import PlantParams
from ..plant import build_plant
from ..saccade.ocp import N_MAX, T_REF_S, _ipopt_options, build_problem
from ..saccade.solve import DEFAULT_WEIGHTS, _rest, initial_guess, saccade_endpoints

__all__ = ["opti_saccade"]


def opti_saccade(amplitude: float, direction: float, duration: float, intervals: int, substeps: int,
                 params: PlantParams | None = None) -> dict:
    """Solve the fixed-duration saccade with a plain Opti formulation.

    Returns a dict with ``rotation_vector`` ((K+1, 3) at the interval
    boundaries [rad]), ``status``, ``iterations``, ``build_time_s`` and
    ``solve_time_s``.
    """
    params = params or PlantParams.paper()
    t0 = time.perf_counter()
    K, M = int(intervals), int(substeps)
    plant = build_plant(params, "linear")
    ref = build_problem(params, "linear", K, M, mode="fixed")  # for the endpoints and the guess only
    u0, u1 = saccade_endpoints(amplitude, direction)
    _, F0 = _rest(ref, u0, params)
    _, F1 = _rest(ref, u1, params)
    x0 = np.concatenate([rotvec_to_quat(u0), np.zeros(3), F0])
    q1 = rotvec_to_quat(u1)

    opti = ca.Opti()
    Xs = opti.variable(plant.nx, K + 1)
    X = Xs * ca.repmat(ca.DM(ref.state_scale), 1, K + 1)  # the same scaling as the OCP (omega / 10)
    U = opti.variable(4, K)
    h = duration / (K * M)
    c = DEFAULT_WEIGHTS["late_growth"]
    wk = np.exp(c * (np.arange(K) + 0.5) / K)
    wk = wk / wk.mean()
    cost = 0
    for k in range(K):
        x = X[:, k]
        for _ in range(M):
            k1 = plant.ode(x, U[:, k])
            k2 = plant.ode(x + h / 2 * k1, U[:, k])
            k3 = plant.ode(x + h / 2 * k2, U[:, k])
            k4 = plant.ode(x + h * k3, U[:, k])
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        opti.subject_to(X[:, k + 1] == x)
        cost += duration / K * wk[k] * ca.sumsqr(U[:, k]) / T_REF_S
    opti.minimize(cost)
    opti.subject_to(X[:, 0] == x0)
    opti.subject_to(X[1:4, K] == q1[1:])
    opti.subject_to(X[4:7, K] == 0)
    opti.subject_to(X[7:, K] == F1)
    opti.subject_to(opti.bounded(0, U, N_MAX))
    Xg, Ug, _ = ref.unpack(initial_guess(ref, u0, u1, duration, params))
    opti.set_initial(Xs, (Xg[::M] / ref.state_scale).T)
    opti.set_initial(U, Ug.T)
    # the same IPOPT settings as the OCP: the comparison is about the formulation
    opts = _ipopt_options(False)
    plugin = {k.removeprefix("ipopt."): v for k, v in opts.items() if k.startswith("ipopt.")}
    plugin["acceptable_iter"] = 0  # converge to tol, as the reference does
    opti.solver("ipopt", {"print_time": False}, plugin)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
    except RuntimeError as exc:
        raise NotConverged(f"the Opti baseline failed: {opti.stats().get('return_status')}",
                           status=str(opti.stats().get("return_status"))) from exc
    solve = time.perf_counter() - t0
    Xv = np.array(sol.value(X)).T
    stats = opti.stats()
    return {"rotation_vector": quat_to_rotvec(Xv[:, :4] / np.linalg.norm(Xv[:, :4], axis=1, keepdims=True)),
            "status": str(stats.get("return_status")), "iterations": int(stats.get("iter_count", 0)),
            "cost": float(sol.value(cost)), "build_time_s": build, "solve_time_s": solve}
