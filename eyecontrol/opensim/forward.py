"""Forward simulation of an exported model in OpenSim under constant controls (see eyecontrol.simulate)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput
from ..limits import check, check_int
from ..geometry import rotvec_to_matrix
from .analysis import muscles_per_eye, rotation_vectors_of
from .orbit import gimbal_angles, gimbal_rates
from .runtime import run_worker

__all__ = ["ModelSimulation", "simulate_model", "INTEGRATORS"]

INTEGRATORS = ("RungeKuttaMerson", "CPodes")


@dataclass
class ModelSimulation:
    """An OpenSim forward simulation sampled on a uniform grid.

    Attributes
    ----------
    t : (T,) time [s].
    rotation_vector : (T, E, 3) orientation of each eye [rad].
    angular_velocity : (T, E, 3) head-frame angular velocity [rad/s].
    activation : (T, N E) DeGroote activations (``drive / f_max``), or None for path actuators.
    wall_time_s : seconds the worker took, OpenSim's start-up included.
    """

    t: np.ndarray
    rotation_vector: np.ndarray
    angular_velocity: np.ndarray
    activation: np.ndarray | None
    wall_time_s: float


def simulate_model(spec: dict, controls: np.ndarray, duration: float, *, n_points: int = 301,
                   initial_rotation_vector: np.ndarray | None = None, initial_activation: np.ndarray | None = None,
                   accuracy: float = 1e-10, integrator: str = "RungeKuttaMerson") -> ModelSimulation:
    """Integrate ``spec``'s model from rest under constant controls, with OpenSim's Manager.

    Parameters
    ----------
    controls : (N E,) one control per muscle (``N`` per eye), eye by eye: tensions [N] for path
        actuators, ``N / f_max`` for DeGroote muscles.
    duration : simulated time [s], in ``limits.RANGES["sim_duration"]``.
    initial_rotation_vector : (E, 3) (or (3,) for one eye) start orientations [rad]; primary by default.
    initial_activation : (N E,) start activations (DeGroote); the model's defaults otherwise.
    accuracy : the integrator's relative accuracy.
    """
    n_eyes = len(spec["eyes"])
    n_controls = muscles_per_eye(spec) * n_eyes
    u = np.asarray(controls, dtype=float).ravel()
    if u.shape != (n_controls,) or not np.all(np.isfinite(u)):
        raise InvalidInput(f"controls must be {n_controls} finite numbers, one per muscle, got {np.shape(controls)}")
    if initial_activation is not None:
        a0 = np.asarray(initial_activation, dtype=float).ravel()
        if a0.shape != (n_controls,) or not np.all(np.isfinite(a0)) or np.any((a0 < 0) | (a0 > 1)):
            raise InvalidInput(f"initial_activation must be {n_controls} numbers in [0, 1], one per muscle, got "
                               f"{np.asarray(initial_activation).tolist()}")
    T = check("sim_duration", duration, "duration")
    n_points = check_int("points", n_points, "n_points")
    check("tol", accuracy, "accuracy")
    if integrator not in INTEGRATORS:
        raise InvalidInput(f"unknown integrator {integrator!r}; expected one of {', '.join(INTEGRATORS)}")
    u0 = np.zeros((n_eyes, 3)) if initial_rotation_vector is None else np.asarray(initial_rotation_vector, float)
    q0 = gimbal_angles(rotvec_to_matrix(u0.reshape(n_eyes, 3))).ravel()
    t = np.linspace(0.0, T, n_points)
    task = {"task": "simulate", "spec": spec, "controls": u.tolist(), "q0": q0.tolist(), "t": t.tolist(),
            "accuracy": accuracy, "integrator": integrator,
            "activation0": None if initial_activation is None else np.asarray(initial_activation, float).tolist()}
    t0 = time.perf_counter()
    out = run_worker(task)
    wall = time.perf_counter() - t0
    q, qdot = np.array(out["q"]), np.array(out["qdot"])
    angles = q.reshape(n_points, n_eyes, 3)
    omega = np.einsum("teij,tej->tei", gimbal_rates(angles), qdot.reshape(n_points, n_eyes, 3))
    activation = None if out["activation"] is None else np.array(out["activation"])
    return ModelSimulation(t=t, rotation_vector=rotation_vectors_of(q), angular_velocity=omega,
                           activation=activation, wall_time_s=wall)
