"""Benchmark suite ``direct``: the recursive algorithm against Newton rootfinds.

The sample is realistic: forces that hold random Listing orientations up to
45 degrees, half from the paper's closed form (co-contracting) and half from
the minimum-effort QP (antagonists silent).  Every answer is checked against
the converged Newton solution of the pulley model (tol 1e-14); ``found``
counts the answers within ``AGREE_DEG`` of it, ``max_error`` is in degrees
(``error_unit`` "deg").

Rows: looped single solves (``n`` solves per timed call, one API call each)
and whole batches (one call: numpy for the recursive algorithm, a mapped
CasADi rootfinder for Newton).  Ratios: per-solve time of the recursive
algorithm over Newton, at 1e-12 (goal >= 10), and batched over looped Newton.
``auto`` is :func:`eyecontrol.direct.direct_newton`'s default: fast_newton,
then newton on the cases it leaves unconverged, compiled for batches when a C
compiler is found (the library is cached on disk, so the compile is paid once
per machine, outside the timings after the warm-up).
The batched throughput (goal >= 1e5 solves/s) and the iteration counts go
into ``notes`` and ``settings``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..direct import NOT_REPORTED, direct_newton, direct_recursive
from ..errors import SolverNotFound
from ..inverse import closed_form_forces, qp_forces_exact
from .core import BenchRow, Ratio, Suite, summarize, time_call

__all__ = ["run", "SOLVERS", "sample_forces"]

SOLVERS = ("recursive", "auto", "newton", "fast_newton", "kinsol", "fast_newton-jit")
TOL = 1e-12
AGREE_DEG = 1e-8  # the round-trip tolerance of the test suite
THROUGHPUT_GOAL = 1e5


def sample_forces(n: int, seed: int = 0) -> np.ndarray:
    """(n, 4) forces holding random Listing orientations up to 45 degrees."""
    rng = np.random.default_rng(seed)
    alpha = rng.uniform(-math.pi, math.pi, n)
    theta = np.radians(rng.uniform(0.0, 45.0, n))
    half = n // 2
    return np.concatenate([closed_form_forces(alpha[:half], theta[:half]).forces,
                           qp_forces_exact(alpha[half:], theta[half:]).forces])


def _solver(method: str, model: str, solver: str) -> Callable[[np.ndarray], object]:
    if method == "recursive":
        return lambda f: direct_recursive(f, tol=TOL)
    name = solver.removesuffix("-jit")
    # auto keeps direct_newton's default jit=None: batches compiled (cached on disk), single solves interpreted
    jit = True if solver.endswith("-jit") else (None if name == "auto" else False)
    return lambda f: direct_newton(f, model=model, tol=TOL, solver=name, jit=jit)


def _check(u: np.ndarray, ref: np.ndarray) -> tuple[int, float]:
    err = np.degrees(np.max(np.abs(u - ref), axis=-1))
    return int(np.sum(err <= AGREE_DEG)), float(np.max(err))


def _iterations(results: Sequence[object]) -> str:
    its = np.concatenate([np.ravel(r.iterations) for r in results])
    its = its[its != NOT_REPORTED]
    if not its.size:
        return "iterations not reported"
    return f"iterations median {np.median(its):.0f}, max {its.max()}"


def _looped(suite: Suite, model: str, solver: str, forces: np.ndarray, ref: np.ndarray,
            budget: float) -> BenchRow | None:
    method = "recursive" if solver == "recursive" else "newton"
    solve = _solver(method, model, solver)
    try:
        solve(forces[0])
    except SolverNotFound as exc:
        suite.notes.append(f"{solver}: skipped, {exc}")
        return None
    times, results = time_call(lambda: [solve(f) for f in forces], budget_s=budget)
    found, err = _check(np.array([r.rotation_vector for r in results]), ref)
    med, p95, total = summarize(times)
    row = BenchRow("direct", f"single/{model}", solver, f"tol={TOL:g}; {_iterations(results)}",
                   len(forces), med, p95, total, results[0].build_time_s, found, err, "deg")
    suite.rows.append(row)
    return row


def _batched(suite: Suite, model: str, solver: str, forces: np.ndarray, ref: np.ndarray,
             budget: float) -> BenchRow | None:
    method = "recursive" if solver == "recursive" else "newton"
    solve = _solver(method, model, solver)
    try:
        first = solve(forces)
    except SolverNotFound as exc:
        suite.notes.append(f"{solver}: skipped, {exc}")
        return None
    times, result = time_call(lambda: solve(forces), budget_s=budget, warmup=0)
    found, err = _check(result.rotation_vector, ref)
    med, p95, total = summarize(times)
    row = BenchRow("direct", f"batch/{model}", solver, f"tol={TOL:g}; {_iterations([result])}",
                   len(forces), med, p95, total, first.build_time_s, found, err, "deg")
    suite.rows.append(row)
    return row


def run(quick: bool = False, solvers: Sequence[str] | None = None) -> Suite:
    """Time the direct solvers; see the module docstring for the rows and ratios."""
    wanted = [s for s in SOLVERS if solvers is None or s in {x.lower() for x in solvers}]
    n_single, n_batch, budget = (20, 2000, 0.3) if quick else (100, 20000, 1.0)
    suite = Suite("direct", notes=[f"sample: forces holding random Listing orientations up to 45 deg "
                                   f"(closed form and minimum-effort QP); reference: Newton, pulley "
                                   f"model, tol 1e-14; found = within {AGREE_DEG:g} deg"])
    forces = sample_forces(n_batch)
    ref = direct_newton(forces, model="pulley", tol=1e-14).rotation_vector
    single, single_ref = forces[:: n_batch // n_single][:n_single], ref[:: n_batch // n_single][:n_single]

    plan = [("listing", s) for s in wanted] + [("pulley", s) for s in wanted if s != "recursive"]
    loops, batches = {}, {}
    for model, solver in plan:
        if solver != "fast_newton-jit":  # a compiled solver's worth is in batches
            loops[model, solver] = _looped(suite, model, solver, single, single_ref, budget)
        batches[model, solver] = _batched(suite, model, solver, forces, ref, budget)

    rec = loops.get(("listing", "recursive"))
    for (model, solver), row in loops.items():
        if rec is not None and row is not None and solver != "recursive":
            suite.ratios.append(Ratio.between(f"per-solve time, recursive / newton ({model}, {solver})", rec, row,
                                              10.0, slow_label="recursive", fast_label=f"{solver} ({model})"))
        brow = batches.get((model, solver))
        if row is not None and brow is not None:
            suite.ratios.append(Ratio.between(f"per-solve time, looped / batched ({model}, {solver})", row, brow,
                                              slow_label=f"{solver} looped", fast_label=f"{solver} batched"))
    for (model, solver), row in batches.items():
        if row is not None:
            rate = row.n / row.median_s
            met = "met" if rate >= THROUGHPUT_GOAL else "NOT met"
            suite.notes.append(f"batched throughput {solver} ({model}): {rate:,.0f} solves/s "
                               f"(goal >= {THROUGHPUT_GOAL:,.0f}: {met})")
    return suite
