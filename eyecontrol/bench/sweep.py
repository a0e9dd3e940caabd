"""Benchmark suite ``sweep``: a saccade sweep's throughput on 1 and 2 local workers and on Dask.

The sweep is 40 free-time saccades from primary position, amplitudes
10-30 deg in 5 deg steps in 8 directions, at 40 intervals
(:mod:`eyecontrol.saccade.sweep`, one saccade per chunk), run through
:class:`eyecontrol.sweep.Sweep` on

- ``serial``: this process alone (what ``--workers 1`` does);
- ``local``: a pool of 2 local processes (``--workers 2``);
- ``dask``: a 2-worker Dask ``LocalCluster`` (``--dask --workers 2``).

Each engine first runs a warm-up, untimed: ``WORKERS`` saccades of each
amplitude, so that its workers have started and each has built the
problem of each amplitude (the warm-up's time, start-up included, goes in
the notes); then the timed run of the whole sweep, whose ``settings`` say
how many problems were built during it (0 when the warm-up covered them all).
``median_s`` is the timed run's wall time for all ``n`` saccades, so
*per solve* is the inverse throughput.  ``found`` counts the saccades that
converged with the same duration as the serial run; ``max_error`` is the
largest duration difference from it [s] (each saccade is solved on its own,
so it is the same computation wherever it runs).

Ratios: 2 local workers over 1 (goal >= 1.7x), and Dask over the local
pool (goal >= 0.8x: within 20 %).  On a machine that other work shares,
the ratios measure the cores that were free: each row says how many cores
its workers kept busy (their CPU time over the wall time), and the notes
give the CPU time per saccade, which the engine should not change.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

from ..params import PlantParams
from ..saccade.sweep import SaccadeSweep, saccade_task
from ..sweep import DaskEngine, Engine, InProcess, LocalPool, Sweep, SweepResult, SweepTask
from .core import BenchRow, Ratio, Suite

__all__ = ["run", "SOLVERS"]

SOLVERS = ("serial", "local", "dask")
WORKERS = 2


def _cases(quick: bool) -> list[dict[str, float]]:
    amplitudes = (10.0, 20.0) if quick else (10.0, 15.0, 20.0, 25.0, 30.0)
    directions = (0.0, 90.0) if quick else tuple(45.0 * k for k in range(8))
    return [{"amplitude_deg": a, "direction_deg": d} for a in amplitudes for d in directions]


def _engine(name: str) -> Engine:
    if name == "serial":
        return InProcess()
    if name == "local":
        return LocalPool(WORKERS)
    return DaskEngine(WORKERS)


def _warm_up(cases: list[dict[str, float]]) -> list[dict[str, float]]:
    """The first ``WORKERS`` cases of each amplitude: with builds dominating, each worker takes one of them."""
    seen: dict[float, int] = {}
    chosen = []
    for case in cases:
        seen[case["amplitude_deg"]] = seen.get(case["amplitude_deg"], 0) + 1
        if seen[case["amplitude_deg"]] <= WORKERS:
            chosen.append(case)
    return chosen


def _timed(engine: Engine, task: SweepTask, cases: list[dict[str, float]]) -> tuple[SweepResult, float, SweepResult]:
    """(warm-up, its wall time, timed run of every case) on an engine that has started."""
    t0 = time.perf_counter()
    with Sweep(task, _warm_up(cases)) as sweep:
        cold = sweep.run(engine)
    cold_s = time.perf_counter() - t0
    with Sweep(task, cases) as sweep:
        warm = sweep.run(engine)
    return cold, cold_s, warm


def _durations(result: SweepResult) -> list[float]:
    index = result.task.columns.index("duration_s")
    return [row[index] if outcome.ok else math.nan for row, outcome in zip(result.rows, result.outcomes)]


def run(quick: bool = False, solvers: Sequence[str] | None = None) -> Suite:
    """Time the saccade sweep on each engine; see the module docstring."""
    chosen = [s for s in SOLVERS if not solvers or s in solvers]
    if "serial" not in chosen:
        chosen.insert(0, "serial")  # the reference of every other row, and of the ratios
    suite = Suite("sweep")
    K = 20 if quick else 40
    cases = _cases(quick)
    task = saccade_task(SaccadeSweep(PlantParams.paper(), "linear", K), with_direction=True)
    case = f"saccades_{len(cases)}_K{K}"
    reference: list[float] | None = None
    for name in chosen:
        t0 = time.perf_counter()
        try:
            engine = _engine(name)
        except ImportError as exc:  # SolverNotFound: Dask is not installed
            suite.notes.append(f"{name}: skipped, {exc}")
            continue
        with engine:
            start_s = time.perf_counter() - t0
            cold, cold_s, warm = _timed(engine, task, cases)
        durations = _durations(warm)
        reference = reference or durations
        errors = [abs(d - r) for d, r in zip(durations, reference)]
        found = sum(1 for e in errors if e == 0.0)
        wall = warm.solve_time_s
        suite.rows.append(BenchRow("sweep", case, name, f"{engine.workers} worker(s), {warm.cpu_s / wall:.2f} cores "
                                   f"busy, {warm.builds} built while timed, {cold.builds} in the warm-up",
                                   len(cases), wall, wall, wall,
                                   cold.build_time_s, found,
                                   max((e for e in errors if math.isfinite(e)), default=math.inf), "s"))
        suite.notes.append(f"{name}: {len(cases) / wall:.2f} saccades/s, {warm.cpu_s / len(cases):.3f} CPU s per "
                           f"saccade; warm-up of {len(_warm_up(cases))} "
                           f"saccades {start_s + cold_s:.1f} s (engine start {start_s:.1f} s, {cold.builds} "
                           "problems built)")
    rows = {r.solver: r for r in suite.rows}
    if "serial" in rows and "local" in rows:
        suite.ratios.append(Ratio.between(f"throughput, {WORKERS} local workers / 1", rows["serial"],
                                          rows["local"], goal=1.7))
    if "local" in rows and "dask" in rows:
        suite.ratios.append(Ratio.between(f"throughput, Dask LocalCluster / local pool ({WORKERS} workers)",
                                          rows["local"], rows["dask"], goal=0.8))
    return suite
