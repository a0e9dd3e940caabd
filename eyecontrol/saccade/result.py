"""The result of a saccade solve, and the measures of its main-sequence row."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..names import RECTI, labels
from ..results import SolveResult, to_jsonable

__all__ = ["SaccadeResult", "MainSequenceResult", "peak_of"]


def peak_of(t: np.ndarray, speed: np.ndarray) -> tuple[float, float]:
    """Peak ``(time, value)`` of a sampled curve, refined by a parabola through the top three nodes."""
    k = int(np.argmax(speed))
    if k == 0 or k == len(speed) - 1:
        return float(t[k]), float(speed[k])
    y0, y1, y2 = speed[k - 1], speed[k], speed[k + 1]
    den = y0 - 2 * y1 + y2
    if den >= 0:  # flat top: no refinement
        return float(t[k]), float(y1)
    d = 0.5 * (y0 - y2) / den  # vertex offset in node spacings, in [-1/2, 1/2]
    dt = 0.5 * (t[k + 1] - t[k - 1])
    return float(t[k] + d * dt), float(y1 - 0.25 * (y0 - y2) * d)


@dataclass(kw_only=True)
class SaccadeResult(SolveResult):
    """One optimal saccade: the trajectory and its summary measures (SI units).

    Attributes
    ----------
    amplitude, direction : the requested saccade [rad] (angular distance from
        start to target, and the angle alpha of the Listing-plane direction).
    start_rotation_vector, target_rotation_vector : (3,) [rad].
    duration_s : the saccade's duration ``T`` [s] (free or fixed).
    t : (K+1,) node times [s].
    quaternion : (K+1, 4); rotation_vector : (K+1, 3) [rad];
    angular_velocity : (K+1, 3) head-frame [rad/s]; speed : (K+1,) |omega| [rad/s].
    forces : (K+1, N) muscle tensions [N]; active_state : (K+1, N) [N], one column per
        muscle of ``muscles`` (N = 4 for the paper's recti).
    drive : (K+1, N) neural drives [N]: ``drive[k]`` acts on ``[t_k, t_k+1)``;
        the last row is the holding drive that keeps the eye at the target.
    holding_forces_start, holding_forces_target : (N,) static forces [N].
    muscles : the plant's muscle names (``PlantParams.muscles``), the columns' order; the JSON
        key ``muscles`` labels them (:func:`eyecontrol.names.labels`: the paper's short names
        ``lateral``, ... for its four recti).
    peak_velocity : [rad/s]; peak_time_s : [s].
    acceleration_fraction : time of peak velocity / duration.
    final_error : angle between the reached and the target orientation [rad].
    max_torsion : largest |u_z| along the trajectory [rad] (Listing's law in flight; for a plant
        other than the paper's the OCP holds it at every node, :mod:`eyecontrol.saccade.ocp`).
    cost : the optimal objective; weights : the cost's parameters used.
    cost_name : the cost (:data:`eyecontrol.saccade.costs.COSTS`).
    variance : the fixation-period variance of the orientation [rad^2] under the
        cost's noise model (variance costs only, else NaN).
    fixed_point : one record per solve of a variance cost's fixed point: ``duration_s``,
        ``variance_rad2``, ``ipopt_iterations`` and ``weight_change`` (the relative change
        of the noise weights computed from that solve; the last is below the tolerance).
    muscle, intervals, substeps, mode : the problem solved ("free" or "fixed" time).
    mesh : where the intervals lie in the duration (:mod:`eyecontrol.saccade.mesh`): "uniform", or
        "landing" (the variance costs'), whose node times ``t`` are finer at the end.
    attempts : IPOPT runs until this result (1: the first attempt solved it; more
        when the solve fell back to its later attempts, :func:`.solve.solve_eyes`).
    lam_g, lam_x, w : IPOPT's solution and multipliers (for warm starts).
    residual : the largest multiple-shooting continuity defect
        ``|phi(x_j, u_k(j), T) - x_{j+1}|`` over every integration step, recomputed from
        ``w`` (:func:`eyecontrol.saccade.solve.continuity_defect`), in the NLP's
        scaled state (quaternion [1], angular velocity per 10 rad/s, active states
        per 1 N), so dimensionless; converged means at most ``DEFECT_TOL`` (1e-6).
        The JSON key is ``continuity_defect``.
    iterations : IPOPT's iterations over every attempt (int).
    """

    amplitude: float
    direction: float
    start_rotation_vector: np.ndarray
    target_rotation_vector: np.ndarray
    duration_s: float
    t: np.ndarray
    quaternion: np.ndarray
    rotation_vector: np.ndarray
    angular_velocity: np.ndarray
    speed: np.ndarray
    forces: np.ndarray
    active_state: np.ndarray
    drive: np.ndarray
    holding_forces_start: np.ndarray
    holding_forces_target: np.ndarray
    peak_velocity: float
    peak_time_s: float
    acceleration_fraction: float
    final_error: float
    max_torsion: float
    cost: float
    weights: dict[str, float]
    muscle: str
    intervals: int
    substeps: int
    mode: str
    attempts: int = 1
    w: np.ndarray = field(repr=False)
    lam_x: np.ndarray = field(repr=False)
    lam_g: np.ndarray = field(repr=False)
    cost_name: str = "effort"
    variance: float = float("nan")
    fixed_point: list[dict[str, float]] = field(default_factory=list)
    mesh: str = "uniform"
    muscles: tuple[str, ...] = RECTI

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields, without the raw NLP vectors."""
        out = super().to_dict()
        for key in ("w", "lam_x", "lam_g"):
            out.pop(key, None)
        return out

    def summary(self) -> dict[str, Any]:
        """The command line's JSON: degrees, newtons, and the time series."""
        deg = np.degrees
        return to_jsonable({
            "amplitude_deg": deg(self.amplitude),
            "direction_deg": deg(self.direction),
            "duration_s": self.duration_s,
            "peak_velocity_deg_s": deg(self.peak_velocity),
            "acceleration_fraction": self.acceleration_fraction,
            "final_error_deg": deg(self.final_error),
            "max_torsion_deg": deg(self.max_torsion),
            "status": self.status,
            "converged": self.converged,
            "iterations": self.iterations,
            "attempts": self.attempts,
            "continuity_defect": self.residual,
            "cost": self.cost_name,
            "variance_deg2": deg(deg(self.variance)),
            "endpoint_sd_deg": deg(np.sqrt(self.variance)),
            "fixed_point": self.fixed_point,
            "build_time_s": self.build_time_s,
            "solve_time_s": self.solve_time_s,
            "muscle": self.muscle,
            "mode": self.mode,
            "intervals": self.intervals,
            "mesh": self.mesh,
            "weights": self.weights,
            "start_rotation_vector_deg": deg(self.start_rotation_vector),
            "target_rotation_vector_deg": deg(self.target_rotation_vector),
            "muscles": labels(self.muscles),
            "holding_forces_start_N": self.holding_forces_start,
            "holding_forces_target_N": self.holding_forces_target,
            "t": self.t,
            "rotation_vector_deg": deg(self.rotation_vector),
            "angular_velocity_deg_s": deg(self.angular_velocity),
            "forces_N": self.forces,
            "drive": self.drive,
        })


@dataclass(kw_only=True)
class MainSequenceResult(SolveResult):
    """Saccades over a range of amplitudes (one direction), warm-started in turn.

    Attributes
    ----------
    amplitudes : (n,) [rad]; duration_s, peak_velocity [rad/s],
    acceleration_fraction : (n,) per amplitude; statuses : IPOPT's status per saccade.
    iterations : (n,) int, IPOPT's iterations per saccade.
    residual : the largest continuity defect of the saccades (as :class:`SaccadeResult`'s).
    saccades : the individual :class:`SaccadeResult` objects.
    """

    amplitudes: np.ndarray
    direction: float
    duration_s: np.ndarray
    peak_velocity: np.ndarray
    acceleration_fraction: np.ndarray
    statuses: list[str]
    saccades: list[SaccadeResult] = field(repr=False)

    def rows(self) -> list[dict[str, Any]]:
        """One row per amplitude, in degrees: the command line's JSON and CSV."""
        return [to_jsonable({
            "amplitude_deg": np.degrees(a), "duration_s": d, "peak_velocity_deg_s": np.degrees(v),
            "acceleration_fraction": f, "status": s, "iterations": r.iterations,
            "solve_time_s": r.solve_time_s, "continuity_defect": r.residual,
        }) for a, d, v, f, s, r in zip(self.amplitudes, self.duration_s, self.peak_velocity,
                                        self.acceleration_fraction, self.statuses, self.saccades)]

    def to_dict(self) -> dict[str, Any]:
        out = super().to_dict()
        out.pop("saccades", None)
        return out
