"""Binocular saccades as the cases of a sweep (:mod:`eyecontrol.sweep`): the depth sequence.

A case is one target, keyed by its label and its point::

    {"version_amplitude_deg": A, "vergence_change_deg": dV, "x_m": x, "y_m": y, "z_m": z}

(:func:`depth_cases`); each is one free-time
:func:`~eyecontrol.saccade.solve_binocular_saccade` from the settings' start,
solved on its own (no warm start from a neighbour), so that its row does not
depend on which worker ran it nor on what ran before.  As for the single eye
(:mod:`eyecontrol.saccade.sweep`), the two-eye NLP depends on the movement
only through its substep count, set by the larger eye's rotation: cases are
grouped by it, and a worker builds each group's problem once (:func:`prepare`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..binocular.head import Head
from ..binocular.rules import L2_GAIN_DEFAULT, check_rule
from ..binocular.targets import check_targets
from ..errors import NotConverged
from ..limits import check, check_int
from ..plant import PLANT_MUSCLES
from ..sweep import SweepTask
from ..validation import check_choice
from .binocular import _moves, _pulleys, binocular_endpoints, check_eyes, solve_binocular_saccade
from .depth_sequence import COLUMNS, LABELS, row_of
from .ocp import SaccadeProblem, build_problem, default_substeps
from .solve import SUCCESS, free_duration_bounds

__all__ = ["DepthSweep", "KEYS", "depth_cases", "depth_task"]

KEYS = LABELS + ("x_m", "y_m", "z_m")  # what names a case: its label and its target


@dataclass(frozen=True)
class DepthSweep:
    """What every saccade of a depth sweep shares: the start [m], the head, the rule, the grid, the muscle."""

    start: tuple[float, float, float]
    head: Head = field(default_factory=Head)
    rule: str = "listing"
    pulleys: str | None = None
    l2_gain: float = L2_GAIN_DEFAULT
    intervals: int = 100
    muscle: str = "linear"

    def __post_init__(self) -> None:  # checked here, before any worker builds anything
        check_rule(self.rule)
        object.__setattr__(self, "pulleys", _pulleys(self.rule, self.pulleys))
        check_eyes(self.head, self.rule, self.pulleys)  # a Head; another muscle set: not L2 on fixed pulleys
        object.__setattr__(self, "start", tuple(float(x) for x in check_targets(self.head, self.start, name="start")))
        check("l2_gain", self.l2_gain, "l2_gain")
        check_int("intervals", self.intervals, "intervals")
        check_choice("muscle model", self.muscle, PLANT_MUSCLES)

    def endpoints(self, target: ArrayLike) -> Any:
        """:func:`~eyecontrol.saccade.binocular.binocular_endpoints` from the start to ``target``."""
        return binocular_endpoints(self.head, self.start, target, self.rule, self.pulleys, self.l2_gain)


def depth_cases(targets: ArrayLike, labels: ArrayLike) -> list[dict[str, float]]:
    """The cases of targets (n, 3) [m] labelled (n, 2) [rad] (version amplitude, vergence change)."""
    pts = np.asarray(targets, dtype=float).reshape(-1, 3)
    lab = np.degrees(np.asarray(labels, dtype=float).reshape(len(pts), 2))
    return [dict(zip(KEYS, (float(a), float(v), *(float(x) for x in p)))) for (a, v), p in zip(lab, pts)]


def _target(case: Mapping[str, Any]) -> np.ndarray:
    return np.array([float(case[k]) for k in KEYS[2:]])


def _group(settings: DepthSweep, case: Mapping[str, Any]) -> int:
    """The substep count :func:`~eyecontrol.saccade.solve.solve_eyes` uses for the case (free time).

    Were it to differ from the solver's own choice, a worker would build one more problem, and the
    rows would stay the same.
    """
    _, _, ends = settings.endpoints(_target(case))
    return default_substeps(settings.intervals, free_duration_bounds(max(_moves(ends).values()))[1])


def prepare(settings: DepthSweep, substeps: int) -> tuple[DepthSweep, SaccadeProblem]:
    """Build (or find in this process's cache) the two-eye free-time NLP of one substep count.

    The guarded first attempt's build, as :func:`~eyecontrol.saccade.binocular.solve_binocular_saccade` makes it.
    """
    params = (settings.head.left, settings.head.right)
    return settings, build_problem(params, settings.muscle, settings.intervals, substeps, mode="free", quick=True)


def solve(context: tuple[DepthSweep, SaccadeProblem], case: Mapping[str, Any]) -> dict[str, Any]:
    """One depth-sequence row (:data:`~eyecontrol.saccade.depth_sequence.COLUMNS`) for the case's target.

    Raises
    ------
    NotConverged, Infeasible
        As :func:`~eyecontrol.saccade.solve_binocular_saccade`; also a solution with a non-finite measure.
    """
    settings, _ = context
    r = solve_binocular_saccade(settings.start, _target(case), settings.head, rule=settings.rule,
                                pulleys=settings.pulleys, l2_gain=settings.l2_gain, intervals=settings.intervals,
                                muscle=settings.muscle)
    label = np.radians([float(case[k]) for k in LABELS])
    row = {k: v for k, v in zip(COLUMNS, row_of(r, label)) if k not in KEYS}
    if not all(math.isfinite(v) for v in row.values() if isinstance(v, float)):
        raise NotConverged(f"the saccade to {_target(case).tolist()} m has a non-finite measure; no trustworthy "
                           "result", status="non_finite")
    return row


def depth_task(settings: DepthSweep) -> SweepTask:
    """The depth sweep: :data:`~eyecontrol.saccade.depth_sequence.COLUMNS`, keyed by :data:`KEYS`.

    One saccade per chunk: a two-eye solve takes about a second, far above any engine's overhead.
    """
    return SweepTask("depth-sequence", COLUMNS, KEYS, solve, settings, prepare, _group, chunk_size=1,
                     ok_statuses=SUCCESS)
