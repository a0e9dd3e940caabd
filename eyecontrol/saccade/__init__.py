"""Optimal saccades: a multiple-shooting optimal control problem on the plant, and the main sequence."""

from .ocp import N_MAX, SaccadeProblem, build_problem
from .result import MainSequenceResult, SaccadeResult
from .solve import DEFAULT_WEIGHTS, reference_duration, saccade_endpoints, solve_saccade

__all__ = [
    "N_MAX",
    "SaccadeProblem",
    "build_problem",
    "SaccadeResult",
    "MainSequenceResult",
    "DEFAULT_WEIGHTS",
    "reference_duration",
    "saccade_endpoints",
    "solve_saccade",
]
