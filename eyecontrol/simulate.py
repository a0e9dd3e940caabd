"""Dynamic response of the plant: a CasADi integrator over :mod:`eyecontrol.plant`.

Inputs (tensions or neural drives) are either constant or samples at given
times.  Samples are interpolated **piecewise linearly in time**: on
``[t_k, t_k+1]`` the input is ``u_k + (t - t_k) (u_k+1 - u_k) / (t_k+1 - t_k)``.
The integrator carries each interval's value and slope as a control that is
constant on the interval, so CVODES restarts at every sample time and never
steps across a kink of the input.

**A turning frame.**  With ``frame_velocity`` samples the pulleys, the elastic
rest orientation and the viscosity's reference turn together relative to the
head with that angular velocity ``Omega(t)`` (expressed in the turned frame),
interpolated piecewise linearly like the inputs, so ``dOmega/dt`` is each
interval's slope.  The plant is then integrated relative to that frame
(:mod:`eyecontrol.plant`, ``frame_ode``): the orientations and angular
velocities in and out are the globe's relative to the frame.  The caller
composes them with the frame's own turn, which it knows (it chose ``Omega``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .errors import Infeasible, InvalidInput, NotConverged
from .geometry import quat_to_rotvec, rotvec_to_quat
from .limits import GEOMETRY_THETA_MAX_DEG, RANGES, check, check_int
from .muscles import MUSCLE_MODELS
from .params import PlantParams
from .plant import build_plant
from .results import NOT_REPORTED, SolveResult
from .validation import check_choice, check_forces, check_params, check_vectors, deg_text

__all__ = ["SimulationResult", "simulate", "MAX_DURATION_S", "DRIFT_TOL_PER_RTOL"]

MAX_DURATION_S = RANGES["sim_duration"].hi
MAX_THETA = np.deg2rad(GEOMETRY_THETA_MAX_DEG)  # past this an insertion nears its pulley and eq. (5) degenerates
# |q| drifts from 1 by about rtol / 2 over a run (5e-11 at 1e-10, 4e-5 at 1e-3): a drift beyond 100 rtol
# (and beyond DRIFT_FLOOR, the round-off of a long run) means the integration went wrong.
DRIFT_TOL_PER_RTOL = 100.0
DRIFT_FLOOR = 1e-10


@dataclass(kw_only=True)
class SimulationResult(SolveResult):
    """Time series of one simulation (or a batch: leading dimension per case).

    Attributes
    ----------
    t : (T,) time [s].
    quaternion : (..., T, 4); rotation_vector : (..., T, 3) [rad];
    angular_velocity : (..., T, 3) [rad/s]; forces : (..., T, N) muscle tensions [N];
    active_state : (..., T, N) [N] with a muscle model, else None.
    final_rotation_vector : (..., 3) [rad]; max_torsion : (...,) [rad], the
        largest |u_z| over the run, the departure from Listing's plane.
    muscle : the muscle model, or None for tension inputs.
    residual : the largest drift of the integrated quaternion's norm from 1 [dimensionless];
        converged means it is at most ``DRIFT_TOL_PER_RTOL * rtol`` (and ``DRIFT_FLOOR``).
    iterations : CVODES steps of one simulation; ``NOT_REPORTED`` (-1) per case for a batch.
    """

    t: np.ndarray
    quaternion: np.ndarray
    rotation_vector: np.ndarray
    angular_velocity: np.ndarray
    forces: np.ndarray
    active_state: np.ndarray | None
    final_rotation_vector: np.ndarray
    max_torsion: np.ndarray
    muscle: str | None = None


def _start(u0: object, n: int) -> np.ndarray:
    """Start rotation vectors (n, 3) [rad] within the pulley geometry's reach."""
    if u0 is None:
        return np.zeros((n, 3))
    u = check_vectors("initial_rotation_vector", u0, 3, " [rad]")
    if u.ndim > 1 and u.reshape(-1, 3).shape[0] != n:
        raise InvalidInput(f"initial_rotation_vector must be one (3,) vector or one per case ({n}), got shape "
                           f"{u.shape}")
    u = np.broadcast_to(u.reshape(-1, 3), (n, 3))
    theta = np.degrees(np.linalg.norm(u, axis=-1))
    r = RANGES["start_theta"]
    if np.any(theta > r.hi):
        raise InvalidInput(f"initial_rotation_vector is {deg_text(float(theta.max()))} deg from primary, outside "
                           f"the supported range {r.describe()} ({r.why}); start from a smaller rotation")
    return u


def _sample_times(times: object, inputs: np.ndarray) -> np.ndarray:
    """Validated sample times (T,) for inputs (..., T, N): finite, strictly increasing, within 60 s."""
    try:
        t = np.asarray(times, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"times must be numbers [s], got {times!r}") from None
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
        raise InvalidInput(f"sampled inputs must have shape (..., {t.size}, {inputs.shape[-1]}), one row per sample "
                           "time, "
                           f"got {inputs.shape}")
    return t


def _interval_controls(U: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Per-interval controls ``[u_k, slope_k, t_k]`` (2 m + 1, n (T - 1)), case-major, of samples U (n, T, m)."""
    n, m = U.shape[0], U.shape[-1]
    slope = np.diff(U, axis=1) / np.diff(t)[None, :, None]
    start = np.broadcast_to(t[None, :-1, None], (n, t.size - 1, 1))
    return np.concatenate([U[:, :-1], slope, start], axis=-1).reshape(-1, 2 * m + 1).T


def _frame_velocity(frame_velocity: object, t: np.ndarray | None, n: int) -> np.ndarray:
    """The turning frame's angular velocity samples (n, T, 3) [rad/s] (module docstring)."""
    if t is None:
        raise InvalidInput("frame_velocity needs times: it is sampled, like the inputs")
    Om = check_vectors("frame_velocity", frame_velocity, 3, " [rad/s]")
    if Om.ndim < 2 or Om.shape[-2] != t.size:
        raise InvalidInput(f"frame_velocity must have shape (..., {t.size}, 3), one row per sample time, "
                           f"got {Om.shape}")
    try:
        return np.broadcast_to(Om.reshape(-1, t.size, 3), (n, t.size, 3))
    except ValueError:
        raise InvalidInput(f"frame_velocity must be one (T, 3) series or one per case ({n}), got shape "
                           f"{Om.shape}") from None


def _velocity(w0: object, n: int) -> np.ndarray:
    """Start angular velocities (n, 3) [rad/s]; zeros when None."""
    if w0 is None:
        return np.zeros((n, 3))
    w = check_vectors("initial_angular_velocity", w0, 3, " [rad/s]")
    if w.ndim > 1 and w.reshape(-1, 3).shape[0] != n:
        raise InvalidInput(f"initial_angular_velocity must be one (3,) vector or one per case ({n}), got shape "
                           f"{w.shape}")
    return np.broadcast_to(w.reshape(-1, 3), (n, 3)).copy()


def simulate(
    forces: np.ndarray | None = None,
    *,
    drive: np.ndarray | None = None,
    duration: float = 3.0,
    params: PlantParams | None = None,
    muscle: str = "linear",
    initial_rotation_vector: np.ndarray | None = None,
    initial_angular_velocity: np.ndarray | None = None,
    initial_active_state: np.ndarray | None = None,
    times: np.ndarray | None = None,
    frame_velocity: np.ndarray | None = None,
    n_points: int = 501,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> SimulationResult:
    """Integrate eq. (10) under constant or sampled inputs (CVODES, BDF).

    Parameters
    ----------
    forces : (..., N) constant muscle tensions [N], one per muscle of ``params``, or (..., T, N) samples at
        ``times``; the plant has no muscle dynamics then.  Exactly one of
        ``forces`` and ``drive`` is given.
    drive : (..., N) constant neural drives [N] through ``muscle``, or
        (..., T, N) samples at ``times``.
    duration : simulated time [s], in ``RANGES["sim_duration"]`` (0, 60] (constant
        inputs; with ``times`` the samples set it).
    muscle : "linear" or "hill", with ``drive``.
    initial_rotation_vector : (3,) or (..., 3) start orientation [rad], at rest, within
        80 deg of primary (``RANGES["start_theta"]``); primary position by default.
    initial_angular_velocity : (3,) or (..., 3) start angular velocity in the
        head frame [rad/s]; at rest by default.
    initial_active_state : (..., N) active-state tensions at the start [N]; by
        default equal to the first drive (muscles already activated).
    times : (T,) strictly increasing sample times [s] of sampled inputs,
        interpolated piecewise linearly (module docstring); the output grid is
        then ``times`` and the run starts at ``times[0]``.
    frame_velocity : (T, 3) or (..., T, 3) samples at ``times`` of the angular velocity [rad/s] of
        the frame the pulleys and the orbital tissue turn with (module docstring); the
        orientations and angular velocities, in and out, are then relative to that frame.
    n_points : samples of the output grid, in ``RANGES["points"]`` (constant inputs).
    rtol, atol : integrator tolerances, in ``RANGES["tol"]``.

    Returns
    -------
    SimulationResult
        A batch of inputs is solved in one mapped integrator call.

    Raises
    ------
    InvalidInput
        Negative, non-finite, too large or wrongly sized inputs, an empty batch, a start
        orientation beyond the geometry's reach, settings outside ``RANGES``.
    NotConverged
        The integrator failed, or the quaternion's norm drifted beyond ``DRIFT_TOL_PER_RTOL * rtol``.
    Infeasible
        The eye left the range of the geometry (80 deg).
    """
    if (forces is None) == (drive is None):
        raise InvalidInput("give exactly one of forces (tensions) or drive (neural drives)")
    duration = check("sim_duration", duration, "duration")
    n_points = check_int("points", n_points, "n_points")
    rtol, atol = check("tol", rtol, "rtol"), check("tol", atol, "atol")
    params = check_params(params)
    m = params.n_muscles
    inputs = check_forces(forces if forces is not None else drive, "forces" if forces is not None else "drive",
                          params)
    if inputs.size == 0:
        raise InvalidInput("forces or drive must hold at least one case, got an empty batch")
    if drive is not None:
        check_choice("muscle model", muscle, MUSCLE_MODELS)
    plant = build_plant(params, None if forces is not None else muscle)

    if times is None:
        t = np.linspace(0.0, float(duration), int(n_points))
        batch = inputs.shape[:-1]
        U = inputs.reshape(-1, m)
        first = U
    else:
        t = _sample_times(times, inputs)
        batch = inputs.shape[:-2]
        U = inputs.reshape(-1, t.size, m)
        first = U[:, 0]
    n = U.shape[0]
    Om = None if frame_velocity is None else _frame_velocity(frame_velocity, None if times is None else t, n)
    q0 = rotvec_to_quat(_start(initial_rotation_vector, n))
    X0 = np.concatenate([q0, _velocity(initial_angular_velocity, n)], axis=1)
    if plant.muscle is not None:
        if initial_active_state is None:
            F0 = first
        else:
            F0 = check_forces(initial_active_state, "initial_active_state", params)
            try:
                F0 = np.broadcast_to(F0.reshape(-1, m) if F0.ndim > 1 else F0, first.shape)
            except ValueError:
                raise InvalidInput(f"initial_active_state must be one ({m},) set or one per case ({n}), got shape "
                                   f"{F0.shape}") from None
        X0 = np.concatenate([X0, F0], axis=1)
    elif initial_active_state is not None:
        raise InvalidInput("initial_active_state needs drive (a muscle model); forces drive the plant directly")

    t0 = time.perf_counter()
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000, "disable_internal_warnings": True}
    if times is None:
        x, p = ca.MX.sym("x", plant.nx), ca.MX.sym("p", m)
        integ = ca.integrator("plant", "cvodes", {"x": x, "p": p, "ode": plant.ode(x, p)}, 0.0, t[1:], opts)
        controls = {"p": U.T}
    elif Om is None:
        # the input on [t_k, t_k+1] is u_k + slope_k (t - t_k): value, slope and t_k are the interval's control
        x, w, tt = ca.SX.sym("x", plant.nx), ca.SX.sym("w", 2 * m + 1), ca.SX.sym("t")
        dae = {"x": x, "u": w, "t": tt, "ode": plant.ode(x, w[0:m] + w[m:2 * m] * (tt - w[2 * m]))}
        integ = ca.integrator("plant", "cvodes", dae, float(t[0]), t[1:], opts)
        controls = {"u": _interval_controls(U, t)}
    else:
        # inputs and the frame's angular velocity side by side: [u_k, Omega_k, their slopes, t_k]
        k = m + 3
        x, w, tt = ca.SX.sym("x", plant.nx), ca.SX.sym("w", 2 * k + 1), ca.SX.sym("t")
        value = w[0:k] + w[k:2 * k] * (tt - w[2 * k])
        dae = {"x": x, "u": w, "t": tt, "ode": plant.frame_ode(x, value[0:m], value[m:k], w[k + m:2 * k])}
        integ = ca.integrator("plant", "cvodes", dae, float(t[0]), t[1:], opts)
        controls = {"u": _interval_controls(np.concatenate([U, Om], axis=-1), t)}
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
    U_t = np.repeat(U, len(t), axis=0) if times is None else U.reshape(-1, m)  # the input at each output time
    tension = np.array(plant.tension.map(n * len(t))(X.reshape(-1, plant.nx).T, U_t.T)).T.reshape(n, len(t), m)
    shape = batch + (len(t),)
    # the independent check: the integrated quaternion keeps its unit norm to the integrator's accuracy
    drift = float(np.max(np.abs(np.linalg.norm(X[..., :4], axis=-1) - 1.0)))
    drift_tol = max(DRIFT_TOL_PER_RTOL * rtol, DRIFT_FLOOR)
    result = SimulationResult(
        status="ok" if drift <= drift_tol else "not_converged",
        converged=drift <= drift_tol,
        solver="cvodes",
        iterations=int(integ.stats().get("nsteps", NOT_REPORTED)) if n == 1 else np.full(batch, NOT_REPORTED),
        build_time_s=build,
        solve_time_s=solve,
        residual=drift,
        t=t,
        quaternion=quat.reshape(shape + (4,)),
        rotation_vector=rv.reshape(shape + (3,)),
        angular_velocity=X[..., 4:7].reshape(shape + (3,)),
        forces=tension.reshape(shape + (m,)),
        active_state=None if plant.muscle is None else X[..., 7:7 + m].reshape(shape + (m,)),
        final_rotation_vector=rv[:, -1].reshape(batch + (3,)),
        max_torsion=np.max(np.abs(rv[..., 2]), axis=-1).reshape(batch),
        muscle=plant.muscle,
    )
    if not result.converged:
        raise NotConverged(f"the integrated quaternion's norm drifted by {drift:.3g} from 1, more than "
                           f"{drift_tol:.3g} ({DRIFT_TOL_PER_RTOL:g} rtol); tighten rtol", status="not_converged",
                           result=result)
    return result
