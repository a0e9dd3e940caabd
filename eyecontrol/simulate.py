"""Dynamic response of the plant: a CasADi integrator over :mod:`eyecontrol.plant`.

Inputs (tensions or neural drives) are either constant or samples at given
times.  Samples are interpolated **piecewise linearly in time**: on
``[t_k, t_k+1]`` the input is ``u_k + (t - t_k) (u_k+1 - u_k) / (t_k+1 - t_k)``.
The integrator carries each interval's value and slope as a control that is
constant on the interval, so CVODES restarts at every sample time and never
steps across a kink of the input.
"""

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


def _sample_times(times: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    """Validated sample times (T,) for inputs (..., T, 4): finite, strictly increasing, within 60 s."""
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise InvalidInput(f"times must be a 1-D array of at least 2 sample times [s], got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise InvalidInput("times must be finite [s]; got NaN or infinity")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0)) + 1
        raise InvalidInput(f"times must be strictly increasing; sample {k} (t = {float(t[k])!r} s) does not "
                           f"follow sample {k - 1} (t = {float(t[k - 1])!r} s)")
    if not t[-1] - t[0] <= MAX_DURATION_S:
        raise InvalidInput(f"the samples span {t[-1] - t[0]:g} s; at most {MAX_DURATION_S:g} s can be simulated")
    if inputs.ndim < 2 or inputs.shape[-2] != t.size:
        raise InvalidInput(f"sampled inputs must have shape (..., {t.size}, 4), one row per sample time, "
                           f"got {inputs.shape}")
    return t


def _interval_controls(U: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Per-interval controls ``[u_k, slope_k, t_k]`` (9, n (T - 1)), case-major, of inputs U (n, T, 4)."""
    n = U.shape[0]
    slope = np.diff(U, axis=1) / np.diff(t)[None, :, None]
    start = np.broadcast_to(t[None, :-1, None], (n, t.size - 1, 1))
    return np.concatenate([U[:, :-1], slope, start], axis=-1).reshape(-1, 9).T


def _start(values: np.ndarray | None, n: int, name: str, unit: str) -> np.ndarray:
    """A start vector (3,) or (n..., 3) as (n, 3); zeros when None."""
    if values is None:
        return np.zeros((n, 3))
    v = np.asarray(values, dtype=float)
    if v.ndim == 0 or v.shape[-1] != 3 or not np.all(np.isfinite(v)):
        raise InvalidInput(f"{name} must be 3 finite numbers [{unit}], got {v.tolist()}")
    if v.ndim == 1:
        return np.broadcast_to(v, (n, 3)).copy()
    if v.size != 3 * n:
        raise InvalidInput(f"{name} must be (3,) or one (3,) per case ({n}), got shape {v.shape}")
    return v.reshape(n, 3)


def simulate(
    forces: np.ndarray | None = None,
    *,
    drives: np.ndarray | None = None,
    duration: float = 3.0,
    params: PlantParams | None = None,
    muscle: str = "linear",
    initial_rotation_vector: np.ndarray | None = None,
    initial_angular_velocity: np.ndarray | None = None,
    initial_active_state: np.ndarray | None = None,
    times: np.ndarray | None = None,
    n_points: int = 501,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> SimulationResult:
    """Integrate eq. (10) under constant or sampled inputs (CVODES, BDF).

    Parameters
    ----------
    forces : (..., 4) constant muscle tensions [N], or (..., T, 4) samples at
        ``times``; the plant has no muscle dynamics then.  Exactly one of
        ``forces`` and ``drives`` is given.
    drives : (..., 4) constant neural drives [N] through ``muscle``, or
        (..., T, 4) samples at ``times``.
    duration : simulated time [s], in (0, 60] (constant inputs; with
        ``times`` the samples set it).
    muscle : "linear" or "hill", with ``drives``.
    initial_rotation_vector : (3,) or (..., 3) start orientation [rad];
        primary position by default.
    initial_angular_velocity : (3,) or (..., 3) start angular velocity in the
        head frame [rad/s]; at rest by default.
    initial_active_state : (..., 4) active-state tensions at the start [N]; by
        default equal to the first drives (muscles already activated).
    times : (T,) strictly increasing sample times [s] of sampled inputs,
        interpolated piecewise linearly (module docstring); the output grid is
        then ``times`` and the run starts at ``times[0]``.
    n_points : samples of the output grid (>= 2), constant inputs.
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
    inputs = _inputs(forces if forces is not None else drives, "forces" if forces is not None else "drives")
    if times is None:
        if not (np.isfinite(duration) and 0 < duration <= MAX_DURATION_S):
            raise InvalidInput(f"duration must be in (0, {MAX_DURATION_S:g}] s, got {duration!r}")
        if int(n_points) < 2:
            raise InvalidInput(f"n_points must be at least 2, got {n_points!r}")
        t = np.linspace(0.0, float(duration), int(n_points))
        batch = inputs.shape[:-1]
    else:
        t = _sample_times(times, inputs)
        batch = inputs.shape[:-2]
    plant = build_plant(params or PlantParams.paper(), None if forces is not None else muscle)

    U = inputs.reshape(-1, 4) if times is None else inputs.reshape(-1, t.size, 4)
    n = U.shape[0]
    first = U if times is None else U[:, 0]
    q0 = rotvec_to_quat(_start(initial_rotation_vector, n, "initial_rotation_vector", "rad"))
    w0 = _start(initial_angular_velocity, n, "initial_angular_velocity", "rad/s")
    X0 = np.concatenate([q0, w0], axis=1)
    if plant.muscle is not None:
        F0 = first if initial_active_state is None else np.broadcast_to(
            _inputs(initial_active_state, "initial_active_state"), first.shape)
        X0 = np.concatenate([X0, F0], axis=1)

    t0 = time.perf_counter()
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000, "disable_internal_warnings": True}
    if times is None:
        x, p = ca.MX.sym("x", plant.nx), ca.MX.sym("p", 4)
        integ = ca.integrator("plant", "cvodes", {"x": x, "p": p, "ode": plant.ode(x, p)}, 0.0, t[1:], opts)
        controls = {"p": U.T}
    else:
        # the input on [t_k, t_k+1] is u_k + slope_k (t - t_k): value, slope and t_k are the interval's control
        x, w, tt = ca.SX.sym("x", plant.nx), ca.SX.sym("w", 9), ca.SX.sym("t")
        dae = {"x": x, "u": w, "t": tt, "ode": plant.ode(x, w[0:4] + w[4:8] * (tt - w[8]))}
        integ = ca.integrator("plant", "cvodes", dae, float(t[0]), t[1:], opts)
        controls = {"u": _interval_controls(U, t)}
    mapped = integ.map(n) if n > 1 else integ
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        out = mapped(x0=X0.T, **controls)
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
    U_t = np.repeat(U, len(t), axis=0) if times is None else U.reshape(-1, 4)  # the input at each output time
    tension = np.array(plant.tension.map(n * len(t))(X.reshape(-1, plant.nx).T, U_t.T)).T.reshape(n, len(t), 4)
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
