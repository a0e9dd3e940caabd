"""Every saccade cost side by side over a range of amplitudes (``eyecontrol compare-costs``).

For each cost of :data:`eyecontrol.saccade.costs.COSTS`, a main sequence
(:func:`eyecontrol.saccade.main_sequence`), and per saccade: duration against
the human ``2.2 A + 21`` ms, peak velocity against :data:`HUMAN_PEAK_VELOCITY`,
the acceleration fraction, the velocity profile's smoothness and the drive
pattern (:mod:`eyecontrol.saccade.measures`), and the endpoint SD that the
plan would have under one common noise model (:mod:`eyecontrol.saccade.variance`,
the variance costs' defaults unless given), so that the costs are compared on
the same scale.  Each row also samples the normalised velocity profile
(``speed_profile``: speed over peak speed at ``PROFILE_POINTS`` even steps of
``t / T``), so that a figure can be drawn from the rows alone.

:func:`compare_costs` solves each cost's main sequence in this process and
keeps the saccades; :func:`compare_costs_task` is the same comparison as the
cases of a sweep (:mod:`eyecontrol.sweep`), one per cost and amplitude, as
``eyecontrol compare-costs`` runs it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import EyeControlError, InvalidInput
from ..limits import check
from ..params import PlantParams
from ..results import SolveResult, to_jsonable
from ..sweep import SweepTask
from .costs import COSTS, FIXATION_S, NOISE_CONSTANT
from .main_sequence import main_sequence
from .measures import profile_measures
from .ocp import build_problem
from .result import MainSequenceResult, SaccadeResult
from .solve import SUCCESS, reference_duration, solve_saccade
from .sweep import SaccadeSweep, case_group, prepare
from .variance import endpoint_variance

__all__ = ["HUMAN_PEAK_VELOCITY", "COMPARE_COLUMNS", "PROFILE_POINTS", "CostComparison", "compare_costs",
           "compare_costs_task", "noise_model", "parse_profile"]

# Horizontal reflexive saccades of 100 healthy subjects, mean and SD of the peak velocity [deg/s]
# for target steps of 5, 15 and 30 deg: Hopf, Liesenfeld, Schmidtmann, Ashayer & Pitz 2018, "Age
# dependent normative data of vertical and horizontal reflexive saccades", PLoS ONE 13(9)
# (PMC6143243).  The targets' amplitudes; the saccades were mostly isometric or slightly hypometric.
HUMAN_PEAK_VELOCITY: tuple[tuple[float, float, float], ...] = ((5.0, 213.0, 29.0), (15.0, 352.0, 50.0),
                                                              (30.0, 455.0, 67.0))

COMPARE_COLUMNS = ("cost", "amplitude_deg", "duration_s", "reference_duration_s", "duration_error",
                   "peak_velocity_deg_s", "acceleration_fraction", "n_peaks", "accel_jump_deg_s2", "jerk_index",
                   "arrival_deceleration", "landing_speed", "agonist", "pulse_ratio", "pulse_peak_fraction",
                   "pulse_end_fraction", "antagonist_pulse_ratio", "braking_ratio", "zigzag", "drive_ramp",
                   "endpoint_sd_deg", "status", "iterations", "solve_time_s", "speed_profile")
PROFILE_POINTS = 41  # samples of the normalised velocity profile in a row (t / T = 0, 0.025, ..., 1)


@dataclass(kw_only=True)
class CostComparison(SolveResult):
    """The costs' main sequences and their measures.

    Attributes
    ----------
    costs : the cost names, in order; amplitudes : (n,) [rad]; direction : [rad].
    noise_constant, fixation_s : the common noise model of ``endpoint_sd_deg``.
    sequences : the main sequence of each cost.
    """

    costs: list[str]
    amplitudes: np.ndarray
    direction: float
    noise_constant: float
    fixation_s: float
    sequences: dict[str, MainSequenceResult] = field(repr=False)
    table: list[dict[str, Any]] = field(default_factory=list)

    def rows(self) -> list[dict[str, Any]]:
        """One row per cost and amplitude (:data:`COMPARE_COLUMNS`), degrees and seconds."""
        return self.table

    def to_dict(self) -> dict[str, Any]:
        out = to_jsonable({k: getattr(self, k) for k in ("status", "converged", "solver", "iterations",
                                                          "build_time_s", "solve_time_s", "residual", "costs",
                                                          "direction", "noise_constant", "fixation_s")})
        out["amplitudes_deg"] = to_jsonable(np.degrees(self.amplitudes))
        out["rows"] = to_jsonable(self.table)
        return out


def noise_model(noise_constant: float, fixation_s: float) -> dict[str, float]:
    """The common noise model, checked: the variance costs' parameters and every row's ``endpoint_sd_deg``."""
    return {"noise_constant": check("noise_constant", noise_constant, "noise_constant"),
            "fixation_s": check("fixation_period", fixation_s, "fixation_s")}


def _profile(r: SaccadeResult) -> str:
    """Speed over peak speed at ``PROFILE_POINTS`` even steps of ``t / T``, as one CSV cell."""
    tau = np.linspace(0.0, 1.0, PROFILE_POINTS)
    return " ".join(f"{v:.4g}" for v in np.interp(tau, r.t / r.duration_s, r.speed / r.peak_velocity))


def parse_profile(cell: str) -> np.ndarray:
    """A row's ``speed_profile`` as an array (``PROFILE_POINTS`` values)."""
    return np.array([float(v) for v in str(cell).split()])


def _row(name: str, r: SaccadeResult, params: PlantParams | None, noise_constant: float,
         fixation_s: float) -> dict[str, Any]:
    m = profile_measures(r)
    problem = build_problem(params, r.muscle, r.intervals, r.substeps, mode=r.mode, cost=name)
    X, U, T = problem.unpack(r.w)
    V, _ = endpoint_variance(problem.plant, X, U, T, r.substeps, noise_constant, fixation_s,
                             fractions=problem.step_fractions)
    ref = float(reference_duration(r.amplitude))
    return to_jsonable({
        "cost": name, "amplitude_deg": math.degrees(r.amplitude), "duration_s": r.duration_s,
        "reference_duration_s": ref, "duration_error": r.duration_s / ref - 1.0,
        "peak_velocity_deg_s": math.degrees(r.peak_velocity), "acceleration_fraction": r.acceleration_fraction,
        "n_peaks": m.n_peaks, "accel_jump_deg_s2": math.degrees(m.accel_jump), "jerk_index": m.jerk_index,
        "arrival_deceleration": m.arrival_deceleration, "landing_speed": m.landing_speed, "agonist": m.agonist,
        "pulse_ratio": m.pulse_ratio,
        "pulse_peak_fraction": m.pulse_peak_fraction, "pulse_end_fraction": m.pulse_end_fraction,
        "antagonist_pulse_ratio": m.antagonist_pulse_ratio, "braking_ratio": m.braking_ratio,
        "zigzag": m.zigzag, "drive_ramp": m.drive_ramp, "endpoint_sd_deg": math.degrees(math.sqrt(V)),
        "status": r.status, "iterations": r.iterations, "solve_time_s": r.solve_time_s,
        "speed_profile": _profile(r),
    })


def compare_costs(
    amplitudes: Sequence[float] | np.ndarray,
    direction: float = math.radians(90.0),
    *,
    costs: Sequence[str] | None = None,
    intervals: int = 50,
    muscle: str = "linear",
    params: PlantParams | None = None,
    noise_constant: float = NOISE_CONSTANT,
    fixation_s: float = FIXATION_S,
    progress: Callable[[str, int, SaccadeResult], None] | None = None,
) -> CostComparison:
    """Solve the main sequence of every cost and measure each saccade (see the module docstring).

    Parameters
    ----------
    amplitudes : (n,) [rad]; direction : the Listing-plane direction alpha [rad] (default
        90 deg: horizontal, towards the lateral rectus, as the human data).
    costs : names from :data:`COSTS` (default: all, in their order).
    intervals, muscle, params : as in :func:`eyecontrol.saccade.solve_saccade`.
    noise_constant, fixation_s : the noise model of the variance costs and of every row's
        ``endpoint_sd_deg``.
    progress : called as ``progress(cost, i, result)`` after each saccade.

    Raises
    ------
    InvalidInput
        An unknown cost, bad amplitudes or a bad noise model (before any solve).
    NotConverged, Infeasible
        A saccade failed; the message names the cost.
    """
    names = list(COSTS) if costs is None else list(costs)
    settings = SaccadeSweep(params if params is not None else PlantParams.paper(), muscle, intervals,
                            cost_weights=tuple(noise_model(noise_constant, fixation_s).items()))
    chosen = {n: settings.cost_of({"cost": n}) for n in names}
    t0 = time.perf_counter()
    sequences: dict[str, MainSequenceResult] = {}
    table: list[dict[str, Any]] = []
    for name, cost in chosen.items():
        def report(i: int, res: SaccadeResult, name: str = name) -> None:
            if progress is not None:
                progress(name, i, res)
        try:
            ms = main_sequence(amplitudes, direction, intervals=intervals, muscle=muscle, params=params,
                               cost=cost, progress=report)
        except EyeControlError as exc:
            raise type(exc)(f"the {name} cost: {exc}", status=exc.status, result=exc.result) from exc
        sequences[name] = ms
        table.extend(_row(name, r, params, noise_constant, fixation_s) for r in ms.saccades)
    return CostComparison(
        status="ok", converged=True, solver="ipopt",
        iterations=int(sum(np.sum(ms.iterations) for ms in sequences.values())),
        build_time_s=float(sum(ms.build_time_s for ms in sequences.values())),
        solve_time_s=time.perf_counter() - t0,
        residual=float(max(ms.residual for ms in sequences.values())),
        costs=names, amplitudes=np.atleast_1d(np.asarray(amplitudes, dtype=float)), direction=float(direction),
        noise_constant=float(noise_constant), fixation_s=float(fixation_s), sequences=sequences, table=table,
    )


def _solve_case(context: tuple[SaccadeSweep, Any], case: dict[str, Any]) -> dict[str, Any]:
    """One row: the case's cost and amplitude, solved from primary position and measured."""
    settings, _ = context
    noise = dict(settings.cost_weights)
    r = solve_saccade(math.radians(float(case["amplitude_deg"])), math.radians(settings.direction_deg),
                      intervals=settings.intervals, muscle=settings.muscle, params=settings.params,
                      cost=settings.cost_of(case))
    row = _row(case["cost"], r, settings.params, noise["noise_constant"], noise["fixation_s"])
    return {k: v for k, v in row.items() if k not in ("cost", "amplitude_deg")}


def compare_costs_task(settings: SaccadeSweep) -> SweepTask:
    """The comparison as a sweep: cases ``{"cost": name, "amplitude_deg": A}``, rows of :data:`COMPARE_COLUMNS`.

    ``settings.cost_weights`` must hold the noise model (:func:`noise_model`); the
    cases of one cost and substep count share a worker's built problem.
    """
    missing = {"noise_constant", "fixation_s"} - {k for k, _ in settings.cost_weights}
    if missing:
        raise InvalidInput(f"the comparison's settings lack the noise model's {', '.join(sorted(missing))}")
    return SweepTask("compare-costs", COMPARE_COLUMNS, ("cost", "amplitude_deg"), _solve_case, settings, prepare,
                     case_group, chunk_size=1, ok_statuses=SUCCESS)
