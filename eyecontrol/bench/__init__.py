"""Benchmark harness: timings a user can trust, with correctness checked.

Each suite is a module of this package with a function
``run(quick: bool = False, solvers: Sequence[str] | None = None) -> Suite``.
``SUITES`` is the single registry; ``eyecontrol bench`` and the scripts in
``benchmarks/`` both go through it.
"""

from __future__ import annotations

from .core import BenchRow, Ratio, Suite, machine_info, time_call

__all__ = ["SUITES", "BenchRow", "Ratio", "Suite", "machine_info", "time_call"]

# suite name -> module that provides run(quick, solvers) -> Suite
SUITES = {
    "inverse": "eyecontrol.bench.inverse",
    "direct": "eyecontrol.bench.direct",
    "saccade": "eyecontrol.bench.saccade",
}
