"""The paper's recursive algorithm for the static direct problem (Section 4.1).

Eqs. (17)-(21): starting from ``n_omega^R[0] = h3`` (eq. 21), each step
scales the forces by ``D[K]`` (eq. 17), takes the axis (eq. 18) and the
angle (eq. 19) of the torque ``n_omega^R[K-1] x sum_i gamma_i c_i``, and
tilts ``n_omega^R`` to the new half-angle plane (eq. 20).  It converges
linearly, roughly halving the error per step: about 40 steps to 1e-12.

Two corrections to the printed paper (see SEED-NOTES): eq. (20) prints a
minus sign, but ``n_omega^R = R^T n_omega`` needs the PLUS sign that the
MATLAB code uses; and the code's stopping test ``temp - nw_r < 1e-12``
compares signs element by element, so this implementation stops on the
norm of the change of ``n_omega^R`` instead.  Eq. (19) divides by ``Kp``
in the code's per-degree units; here ``K = Kp r^2`` in N m/rad.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..geometry import insertion_points, n_omega_R_parts
from ..params import PlantParams
from ..validation import check_forces, require_paper_muscles
from ._result import THETA_MAX_DEFAULT, DirectResult, check_settings, cross, finish, gamma_scale, listing_torque

__all__ = ["direct_recursive"]


def direct_recursive(forces: object, params: PlantParams | None = None, *, tol: float = 1e-12,
                     max_iter: int = 500, theta_max: float = THETA_MAX_DEFAULT) -> DirectResult:
    """Orientation held by the forces, by the paper's recursive algorithm, eqs. (17)-(21).

    Parameters
    ----------
    forces
        (..., 4) muscle forces [N], lateral, superior, medial, inferior.
        A batch is iterated at once in numpy; each case stops when it converges.
    params
        Plant parameters (default ``PlantParams()``, r = 11 mm).
    tol
        Stop when ``|n_omega^R[K] - n_omega^R[K-1]| < tol``; in ``RANGES["tol"]``.
    max_iter
        Largest number of steps, in ``RANGES["max_iter"]``.
    theta_max
        Supported range [rad], at most 90 deg; a larger equilibrium raises :class:`Infeasible`.

    Returns
    -------
    DirectResult
        With ``trace_theta`` (theta after every step) and ``iterations``.
        The rotation vector is ``theta[K] v[K]`` of the last step; its torsion
        is of the order of ``tol`` (v[K] is orthogonal to n_omega^R[K-1]).
        ``residual_torque_Nm`` is eq. (16)'s residual recomputed from it in numpy;
        converged means at most ``RESIDUAL_TOL_FACTOR * K * tol``.  An empty batch
        gives an empty result.

    Raises
    ------
    InvalidInput
        Bad forces, parameters or settings.
    NotConverged
        The residual is not within tolerance (``max_iter`` reached), or the
        iteration left the sphere of rotations (theta > pi: "diverged").
        ``result=`` holds the last iterate.
    Infeasible
        The last iterate has theta > ``theta_max`` ("out_of_range").
    """
    params = require_paper_muscles(params, "the paper's recursive direct algorithm (Section 4.2)")
    f = check_forces(forces)
    tol, max_iter, theta_max = check_settings(tol, max_iter, theta_max)
    t0 = time.perf_counter()
    shape = f.shape[:-1]
    flat = f.reshape(-1, 4)
    n = flat.shape[0]
    C = insertion_points(params)
    scale = params.radius / params.K

    u = np.zeros((n, 3))
    iterations = np.zeros(n, dtype=int)
    diverged = np.zeros(n, dtype=bool)
    # the working arrays hold the active cases only; they shrink as cases finish
    idx = np.arange(n)
    nr = np.tile([0.0, 0.0, 1.0], (n, 1))  # eq. (21)
    fa = flat * scale  # eq. (17)'s f r, divided by K for eq. (19)
    steps: list[tuple[np.ndarray, np.ndarray]] = []  # (indices, theta) of every step, for the trace
    for k in range(1, max_iter + 1):
        if idx.size == 0:  # every case has stopped (or the batch is empty)
            break
        w = cross(nr, (fa * gamma_scale(nr, C)) @ C)  # eqs. (17)-(18)
        theta = np.sqrt(np.einsum("ij,ij->i", w, w))  # eq. (19), in rad
        # zero torque (zero forces) stays at primary, with the conventional axis h1
        v = w / np.where(theta > 0, theta, 1.0)[:, None]
        v[theta == 0] = (1.0, 0.0, 0.0)
        s, c = np.sin(theta / 2), np.cos(theta / 2)
        new = np.stack(n_omega_R_parts(v[:, 0] * s, v[:, 1] * s, c), -1)  # eq. (20) with the plus sign
        d = new - nr
        done = np.einsum("ij,ij->i", d, d) < tol * tol
        bad = ~(theta <= math.pi)  # also NaN: the iteration left the rotations
        nr = new
        steps.append((idx, theta))
        stop = done | bad
        if k == max_iter:
            stop[:] = True
        if stop.any():
            fin = idx[stop]
            u[fin] = theta[stop, None] * v[stop]
            iterations[fin] = k
            diverged[fin] = bad[stop]
            keep = ~stop
            idx, nr, fa = idx[keep], nr[keep], fa[keep]

    trace = np.empty((len(steps), n))
    last = np.zeros(n)
    for row, (i, th) in zip(trace, steps):
        last[i] = th
        row[:] = last
    residuals = np.linalg.norm(params.K * u - listing_torque(u, flat, params), axis=-1)
    trace_arr = np.moveaxis(trace, 0, -1).reshape(shape + (len(steps),))
    return finish(
        u=u.reshape(shape + (3,)), forces=f, diverged=diverged.reshape(shape),
        residuals=residuals.reshape(shape), theta_max=theta_max, tol=tol, params=params,
        method="recursive", model="listing", solver="recursive (eqs. 17-21)",
        trace_theta=trace_arr, iterations=int(iterations[0]) if not shape else iterations.reshape(shape),
        solve_time_s=time.perf_counter() - t0,
    )
