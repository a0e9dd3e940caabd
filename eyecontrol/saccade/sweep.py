"""Saccades as the cases of a sweep (:mod:`eyecontrol.sweep`): the main sequence and its relatives.

A case is ``{"amplitude_deg": A}`` (direction from the settings) or
``{"amplitude_deg": A, "direction_deg": alpha}``, and may name its cost
(``"cost"``, :mod:`.costs`; the settings' by default); each is one
:func:`~eyecontrol.saccade.solve_saccade` from primary position (free time,
unless the cost has none), solved on its own, so that its row does not depend on which worker ran it nor on
what ran before.  The saccade NLP depends on the amplitude only through its
substep count (:func:`~eyecontrol.saccade.ocp.default_substeps` of the
longest duration allowed) and the kind of cost, so cases are grouped by them: a worker builds each
group's problem once (:func:`prepare`), and every solve of the group finds
it in :func:`~eyecontrol.saccade.ocp.build_problem`'s cache.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidInput, NotConverged
from ..limits import check, check_int
from ..params import PlantParams
from ..plant import PLANT_MUSCLES
from ..sweep import SweepTask
from ..validation import check_choice
from .costs import COSTS, DEFAULT_COST, SaccadeCost, get_cost
from .ocp import FREE_DURATION_BOUNDS_S, FREE_DURATION_SPAN, SaccadeProblem, build_problem, default_substeps
from .solve import SUCCESS, reference_duration, solve_saccade

__all__ = ["SaccadeSweep", "MAIN_SEQUENCE_COLUMNS", "saccade_task", "substeps_for", "case_group", "prepare"]

# The main-sequence table: one row per saccade.
MAIN_SEQUENCE_COLUMNS = ("amplitude_deg", "duration_s", "peak_velocity_deg_s", "acceleration_fraction", "status",
                         "iterations", "solve_time_s", "reference_duration_s")


@dataclass(frozen=True)
class SaccadeSweep:
    """What every saccade of a sweep shares: the plant (any muscle set), the muscle model, the grid, the default
    direction, the default cost and the cost parameters (``(name, value)`` pairs; each cost takes those it has,
    as given parameters: the others keep their defaults, and a default calibrated per plant, the effort's
    ``time_weight`` for a plant other than the paper's, is calibrated in the worker,
    :func:`~eyecontrol.saccade.solve.plant_time_weight`)."""

    params: PlantParams
    muscle: str = "linear"
    intervals: int = 100
    direction_deg: float = 0.0
    cost: str = DEFAULT_COST
    cost_weights: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:  # checked here, before any worker builds anything
        if not isinstance(self.params, PlantParams):
            raise InvalidInput(f"params must be a PlantParams, got {type(self.params).__name__}")
        check_choice("muscle model", self.muscle, PLANT_MUSCLES)
        check_int("intervals", self.intervals, "intervals")
        check("alpha", self.direction_deg, "direction_deg")
        self.cost_of({})

    def cost_of(self, case: Mapping[str, Any]) -> SaccadeCost:
        """The case's cost (the settings' by default) with the parameters of :attr:`cost_weights` it has."""
        name = case.get("cost", self.cost)
        own = {p.name for p in COSTS[name].parameters} if name in COSTS else set()
        return get_cost(name, {k: v for k, v in self.cost_weights if k in own})


def substeps_for(settings: SaccadeSweep, amplitude_deg: float, cost: SaccadeCost | None = None) -> int:
    """The substep count :func:`solve_saccade` uses for this amplitude and cost (its default).

    Only the grouping of cases depends on it: were it to differ from the solver's own choice, a worker
    would build one more problem, and the rows would stay the same.
    """
    human = float(reference_duration(math.radians(amplitude_deg)))
    free = cost is None or cost.free_time
    longest = min(FREE_DURATION_BOUNDS_S[1], FREE_DURATION_SPAN * human) if free else human
    return default_substeps(settings.intervals, longest, mesh=cost.terms().mesh if cost is not None else "uniform")


def case_group(settings: SaccadeSweep, case: Mapping[str, Any]) -> tuple[str, int]:
    cost = settings.cost_of(case)
    return cost.name, substeps_for(settings, float(case["amplitude_deg"]), cost)


def prepare(settings: SaccadeSweep, group: tuple[str, int]) -> tuple[SaccadeSweep, SaccadeProblem]:
    """Build (or find in this process's cache) the saccade NLP of one cost and substep count."""
    name, substeps = group
    cost = settings.cost_of({"cost": name})
    return settings, build_problem(settings.params, settings.muscle, settings.intervals, substeps,
                                   mode="free" if cost.free_time else "fixed", cost=cost)


def solve(context: tuple[SaccadeSweep, SaccadeProblem], case: Mapping[str, Any]) -> dict[str, Any]:
    """One main-sequence row: the saccade from primary position of the case's amplitude and cost.

    Raises
    ------
    NotConverged, Infeasible
        As :func:`solve_saccade`; also a solution with a non-finite measure.
    """
    settings, _ = context
    amplitude_deg = float(case["amplitude_deg"])
    direction_deg = float(case.get("direction_deg", settings.direction_deg))
    res = solve_saccade(math.radians(amplitude_deg), math.radians(direction_deg), intervals=settings.intervals,
                        muscle=settings.muscle, params=settings.params, cost=settings.cost_of(case))
    row = {"duration_s": float(res.duration_s), "peak_velocity_deg_s": float(np.degrees(res.peak_velocity)),
           "acceleration_fraction": float(res.acceleration_fraction), "status": res.status,
           "iterations": int(res.iterations), "solve_time_s": float(res.solve_time_s),
           "reference_duration_s": float(reference_duration(math.radians(amplitude_deg)))}
    if not all(math.isfinite(row[k]) for k in ("duration_s", "peak_velocity_deg_s", "acceleration_fraction")):
        raise NotConverged(f"the saccade of {amplitude_deg:g} deg has a non-finite measure; no trustworthy result",
                           status="non_finite")
    return row


def saccade_task(settings: SaccadeSweep, *, with_direction: bool = False) -> SweepTask:
    """The sweep of saccades: the main-sequence columns, keyed by amplitude (and direction, with ``with_direction``).

    One saccade per chunk: a solve takes a large fraction of a second, far above any engine's overhead.
    """
    keys = ("amplitude_deg", "direction_deg") if with_direction else ("amplitude_deg",)
    columns = keys + MAIN_SEQUENCE_COLUMNS[1:]
    return SweepTask("saccade", columns, keys, solve, settings, prepare, case_group, chunk_size=1, ok_statuses=SUCCESS)
