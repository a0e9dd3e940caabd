"""Timing primitives and the fixed row schema of every benchmark.

Method (after qpbenchmark, without its shifted geometric mean, which hides
microsecond solves): time in-process with ``time.perf_counter``, warm up
first, repeat until a time budget is used, report the median and the 95th
percentile.  Each timed result is checked against a reference by the
suite; failures are counted in ``found`` and never averaged in.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import numpy as np

__all__ = ["BenchRow", "Ratio", "Suite", "time_call", "machine_info", "ROW_FIELDS"]

ROW_FIELDS = ("suite", "case", "solver", "settings", "n", "median_s", "p95_s",
              "total_s", "build_s", "found", "max_error")


@dataclass
class BenchRow:
    """One timed case.  The schema is fixed: see ``ROW_FIELDS``.

    ``n`` is the number of problems in one timed call (1 for single solves,
    the batch size for batches); ``median_s`` and ``p95_s`` are per call;
    ``total_s`` is the whole timed span; ``build_s`` the one-off set-up.
    ``found`` is the number of the ``n`` answers that matched the reference
    within tolerance, ``max_error`` the largest deviation seen.
    """

    suite: str
    case: str
    solver: str
    settings: str
    n: int
    median_s: float
    p95_s: float
    total_s: float
    build_s: float
    found: int
    max_error: float

    def as_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in ROW_FIELDS}


@dataclass
class Ratio:
    """A speed ratio measured side by side in one run: ``slow / fast``."""

    name: str
    numerator: str
    denominator: str
    value: float
    goal: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "slow": self.numerator, "fast": self.denominator,
                "ratio": self.value, "goal": self.goal,
                "met": None if self.goal is None else bool(self.value >= self.goal)}


@dataclass
class Suite:
    """Rows, ratios and notes (e.g. skipped backends) of one suite."""

    name: str
    rows: list[BenchRow] = field(default_factory=list)
    ratios: list[Ratio] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def row(self, case: str, solver: str) -> BenchRow:
        for r in self.rows:
            if r.case == case and r.solver == solver:
                return r
        raise KeyError((case, solver))


def time_call(fn: Callable[[], Any], *, budget_s: float = 0.5, warmup: int = 1,
              min_reps: int = 3, max_reps: int = 10_000) -> tuple[np.ndarray, Any]:
    """Time ``fn()`` repeatedly; return (per-call seconds, last result).

    Runs ``warmup`` untimed calls, then at least ``min_reps`` timed calls
    and more until ``budget_s`` is used or ``max_reps`` is reached.
    """
    out = None
    for _ in range(warmup):
        out = fn()
    times = []
    start = time.perf_counter()
    while len(times) < max_reps:
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        if len(times) >= min_reps and time.perf_counter() - start >= budget_s:
            break
    return np.array(times), out


def summarize(times: np.ndarray) -> tuple[float, float, float]:
    """(median, p95, total) of per-call times."""
    return float(np.median(times)), float(np.percentile(times, 95)), float(np.sum(times))


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine_info() -> dict[str, Any]:
    """The machine and library versions, recorded with every report."""
    return {
        "cpu": _cpu_name(),
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "casadi": _version("casadi"),
        "osqp": _version("osqp"),
        "qpsolvers": _version("qpsolvers"),
        "eyecontrol": _version("eyecontrol"),
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }
