"""Dynamic response of the plant: a CasADi integrator over :mod:`eyecontrol.plant`."""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .errors import Infeasible, InvalidInput, NotConverged
from .geometry import quat_to_rotvec, rotvec_to_quat
from .params import PlantParams
from .plant import build_plant
from .results import SolveResult

__all__ = ["SimulationResult", "simulate", "MAX_DURATION_S"]

MAX_DURATION_S = 60.0
MAX_THETA = np.deg2rad(80.0)  # past this an insertion nears its pulley and eq. (5) degenerates


@dataclass(kw_only=True)
class SimulationResult(SolveResult):
    """Time series of one simulation (or a batch: leading dimension per case).

    Attributes
    ----------
    t : (T,) time [s].
    quaternion : (..., T, 4); rotation_vector : (..., T, 3) [rad];
    angular_velocity : (..., T, 3) [rad/s]; tension : (..., T, 4) [N];
    active_state : (..., T, 4) [N] with a muscle model, else None.
    final_rotation_vector : (..., 3) [rad]; max_torsion : (...,) [rad], the
        largest |u_z| over the run, the departure from Listing's plane.
    muscle : the muscle model, or None for tension inputs.
    residual : the largest drift of |q| from 1.
    """

    t: np.ndarray
    quaternion: np.ndarray
    rotation_vector: np.ndarray
    angular_velocity: np.ndarray
    tension: np.ndarray
    active_state: np.ndarray | None
    final_rotation_vector: np.ndarray
    max_torsion: np.ndarray
    muscle: str | None = None


def _inputs(values: np.ndarray | None, name: str, nonneg: bool = True) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 4:
        raise InvalidInput(f"{name} must have 4 values (lateral, superior, medial, inferior) in N, "
                           f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInput(f"{name} must be finite, got {arr.tolist()}")
    if nonneg and np.any(arr < 0):
        raise InvalidInput(f"{name} must be non-negative (muscles only pull), got {arr.tolist()}")
    return arr


def simulate(
    forces: np.ndarray | None = None,
    *,
    drives: np.ndarray | None = None,
    duration: float = 3.0,
    params: PlantParams | None = None,
    muscle: str = "linear",
    initial_rotation_vector: np.ndarray | None = None,
    initial_active_state: np.ndarray | None = None,
    n_points: int = 501,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> SimulationResult:
    """Integrate eq. (10) from rest under constant inputs (CVODES, BDF).

    Parameters
    ----------
    forces : (..., 4) constant muscle tensions [N]; the plant has no muscle
        dynamics then.  Exactly one of ``forces`` and ``drives`` is given.
    drives : (..., 4) constant neural drives [N] through ``muscle``.
    duration : simulated time [s], in (0, 60].
    muscle : "linear" or "hill", with ``drives``.
    initial_rotation_vector : (3,) or (..., 3) start orientation [rad], at rest;
        primary position by default.
    initial_active_state : (..., 4) active-state tensions at t = 0 [N]; by
        default equal to the drives (muscles already activated).
    n_points : samples of the output grid (>= 2).
    rtol, atol : integrator tolerances.

    Returns
    -------
    SimulationResult
        A batch of inputs is solved in one mapped integrator call.

    Raises
    ------
    InvalidInput
        Negative, non-finite or wrongly sized inputs; a bad duration.
    NotConverged
        The integrator failed.
    Infeasible
        The eye left the range of the geometry (80 deg).
    """
    if (forces is None) == (drives is None):
        raise InvalidInput("give exactly one of forces (tensions) or drives (neural drives)")
    if not (np.isfinite(duration) and 0 < duration <= MAX_DURATION_S):
        raise InvalidInput(f"duration must be in (0, {MAX_DURATION_S:g}] s, got {duration!r}")
    if int(n_points) < 2:
        raise InvalidInput(f"n_points must be at least 2, got {n_points!r}")
    inputs = _inputs(forces if forces is not None else drives, "forces" if forces is not None else "drives")
    plant = build_plant(params or PlantParams.paper(), None if forces is not None else muscle)

    batch = inputs.shape[:-1]
    U = inputs.reshape(-1, 4)
    n = U.shape[0]
    u0 = np.zeros(3) if initial_rotation_vector is None else np.asarray(initial_rotation_vector, dtype=float)
    if u0.shape[-1] != 3 or not np.all(np.isfinite(u0)):
        raise InvalidInput(f"initial_rotation_vector must be 3 finite numbers [rad], got {u0.tolist()}")
    q0 = np.broadcast_to(rotvec_to_quat(u0), (n, 4)) if u0.ndim == 1 else rotvec_to_quat(u0).reshape(n, 4)
    X0 = np.concatenate([q0, np.zeros((n, 3))], axis=1)
    if plant.muscle is not None:
        F0 = U if initial_active_state is None else np.broadcast_to(
            _inputs(initial_active_state, "initial_active_state"), U.shape)
        X0 = np.concatenate([X0, F0], axis=1)

    t = np.linspace(0.0, float(duration), int(n_points))
    x, p = ca.MX.sym("x", plant.nx), ca.MX.sym("p", 4)
    dae = {"x": x, "p": p, "ode": plant.ode(x, p)}
    t0 = time.perf_counter()
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000, "disable_internal_warnings": True}
    integ = ca.integrator("plant", "cvodes", dae, 0.0, t[1:], opts)
    mapped = integ.map(n) if n > 1 else integ
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        out = mapped(x0=X0.T, p=U.T)
    except RuntimeError as exc:
        raise NotConverged(
            "the integrator (CVODES) failed: inputs this large drive the eye beyond the 80 deg where the "
            "pulley geometry holds; reduce the forces",
            status="integrator_failed",
        ) from exc
    solve = time.perf_counter() - t0
    # xf: nx x ((T-1) n), case-major
    xf = np.array(out["xf"]).T.reshape(n, len(t) - 1, plant.nx)
    X = np.concatenate([X0[:, None, :], xf], axis=1)  # (n, T, nx)
    if not np.all(np.isfinite(X)):
        raise NotConverged("the integrator returned non-finite states", status="non_finite")

    quat = X[..., :4] / np.linalg.norm(X[..., :4], axis=-1, keepdims=True)
    rv = quat_to_rotvec(quat)
    theta_max = float(np.max(np.linalg.norm(rv, axis=-1)))
    if theta_max > MAX_THETA:
        raise Infeasible(
            f"the eye rotated {np.rad2deg(theta_max):.1f} deg, beyond the {np.rad2deg(MAX_THETA):.0f} deg "
            "where the pulley geometry holds; reduce the forces",
            status="out_of_range",
        )
    tension = np.array(plant.tension.map(n * len(t))(X.reshape(-1, plant.nx).T,
                                                       np.repeat(U, len(t), axis=0).T)).T.reshape(n, len(t), 4)
    shape = batch + (len(t),)
    result = SimulationResult(
        status="ok",
        converged=True,
        solver="cvodes",
        build_time_s=build,
        solve_time_s=solve,
        residual=float(np.max(np.abs(np.linalg.norm(X[..., :4], axis=-1) - 1.0))),
        t=t,
        quaternion=quat.reshape(shape + (4,)),
        rotation_vector=rv.reshape(shape + (3,)),
        angular_velocity=X[..., 4:7].reshape(shape + (3,)),
        tension=tension.reshape(shape + (4,)),
        active_state=None if plant.muscle is None else X[..., 7:11].reshape(shape + (4,)),
        final_rotation_vector=rv[:, -1].reshape(batch + (3,)),
        max_torsion=np.max(np.abs(rv[..., 2]), axis=-1).reshape(batch),
        muscle=plant.muscle,
    )
    return result
