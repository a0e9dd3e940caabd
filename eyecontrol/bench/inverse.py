"""Benchmark suite ``inverse``: closed-form throughput, exact batched QP against qpsolvers loops, OSQP reuse.

Sample: random Listing orientations, alpha uniform on the circle, theta uniform
in [0, 45] deg; the QP is the default least-effort problem (tone 0, fmin 0, no fmax).

Rows
----
- ``closed-form/batch``: one vectorised call over the whole sample.  ``found``
  counts orientations whose equilibrium residual is below 1e-12 N m;
  ``max_error`` is the largest residual [N m].
- ``qp/batch`` (``exact``): :func:`eyecontrol.inverse.qp_forces_exact` over the
  whole sample (>= 1e4 orientations), equilibrium rows included (numpy rows for
  a batch this large).  ``found`` counts answers that pass the KKT check
  (stationarity within 1e-10 N, bounds) and whose equilibrium residual,
  recomputed by the independent numpy path :func:`equilibrium_residual`
  outside the timing, is below 1e-12 N m; ``max_error`` is the largest
  stationarity error [N].
- ``qp/loop`` (one per installed backend): a Python loop of
  ``qpsolvers.solve_problem`` calls on prebuilt problems for a subsample of the
  same orientations (matrix building not timed, which favours the loop).
  ``found`` counts answers within 1e-8 N of the exact solver, ``max_error`` is
  the largest deviation [N].
- ``six/batch`` (``exact-six``): :func:`eyecontrol.inverse.pulley_forces` with ``solver="exact"`` on the
  six-muscle UPAT plant (``preset("upat")``): orientations with gaze up to 45 deg and torsion within +-3 deg,
  all three torque rows, the moment arms and the N-variable exact solver included.  ``found`` counts answers
  whose residual, recomputed through eq. (5) by the result, is within the holding tolerance; the
  throughput goal (``SIX_THROUGHPUT_GOAL``, orientations/s) is a note.  ``six/loop`` (``osqp-six``): the
  same QP through qpsolvers' OSQP in a loop on a subsample, checked against the batch to 1e-8 N.
- ``osqp/latency``: OSQP per call, a fresh setup through qpsolvers against one
  reused ``osqp.OSQP`` workspace updated with each orientation's data
  (:class:`eyecontrol.inverse.OSQPSession`); checked like the loops.

Ratios: looped backend over exact batched, per solve: the loop's time over its
n calls against the batch's time over its N cases (goal >= 100); OSQP fresh
over reused; each built by :meth:`Ratio.between`, so a row that missed its
reference claims nothing.  A backend that misses the goal gets a note saying
why.  The closed-form throughput (goal >= 1e6 orientations/s) is a note.
Every row names the unit of its ``max_error`` in ``error_unit``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np

from ..inverse import (OSQPSession, available_qp_solvers, closed_form_forces, equilibrium_matrix,
                       equilibrium_residual, qp_forces_exact)
from ..inverse.qp import SOLVER_SETTINGS, _prepare, _problem
from ..params import PlantParams
from .core import BenchRow, Ratio, Suite, summarize, time_call

__all__ = ["run", "BACKENDS", "SOLVERS", "sample_orientations", "solve_each"]

BACKENDS = ("osqp", "daqp", "proxqp", "quadprog", "clarabel", "highs")
SOLVERS = ("closed-form", "exact", *BACKENDS, "osqp-fresh", "osqp-reused", "exact-six", "osqp-six")
AGREE_N = 1e-8
RESIDUAL_NM = 1e-12
KKT_N = 1e-10
THROUGHPUT_GOAL = 1e6
SIX_THROUGHPUT_GOAL = 5e5  # orientations/s, six muscles, three rows, on one core
LOOP_GOAL = 100.0


def sample_orientations(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, theta) [rad] of n random Listing orientations up to 45 degrees."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-math.pi, math.pi, n), np.radians(rng.uniform(0.0, 45.0, n))


def _closed_form(suite: Suite, alpha: np.ndarray, theta: np.ndarray, budget: float) -> None:
    times, r = time_call(lambda: closed_form_forces(alpha, theta), budget_s=budget)
    med, p95, total = summarize(times)
    suite.rows.append(BenchRow("inverse", "closed-form/batch", "closed-form", "numpy, residual included",
                               len(alpha), med, p95, total, 0.0,
                               int(np.sum(r.residual_torque_Nm < RESIDUAL_NM)), float(r.residual), "N m"))
    rate = len(alpha) / med
    suite.notes.append(f"closed-form throughput: {rate:,.0f} orientations/s "
                       f"(goal >= {THROUGHPUT_GOAL:,.0f}: {'met' if rate >= THROUGHPUT_GOAL else 'NOT met'})")


def _kkt_errors(r, A: np.ndarray) -> np.ndarray:
    stat = r.forces - r.tone + np.einsum("nij,ni->nj", A, r.lagrange_eq) + r.lagrange_box
    return np.max(np.abs(stat), axis=-1)


def _exact(suite: Suite, alpha: np.ndarray, theta: np.ndarray, budget: float) -> tuple[BenchRow, np.ndarray]:
    times, r = time_call(lambda: qp_forces_exact(alpha, theta), budget_s=budget)
    A, _ = equilibrium_matrix(alpha, theta)
    err = _kkt_errors(r, A)
    residual = equilibrium_residual(r.forces, alpha, theta)  # the independent numpy check, not timed
    ok = (err <= KKT_N) & (residual < RESIDUAL_NM) & np.all(r.forces >= 0, -1)
    med, p95, total = summarize(times)
    row = BenchRow("inverse", "qp/batch", "exact", "vectorised active set (enumeration fallback), rows included",
                   len(alpha), med, p95, total, r.build_time_s, int(np.sum(ok)), float(err.max()), "N")
    suite.rows.append(row)
    return row, r.forces


def _scaled_rows(alpha: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Equilibrium rows divided by r, as :func:`eyecontrol.inverse.qp_forces` hands them to a backend."""
    A, b = equilibrium_matrix(alpha, theta)
    r = PlantParams().radius
    return A / r, b / r


def solve_each(problems: list, name: str, opts: dict) -> np.ndarray:
    """One ``qpsolvers.solve_problem`` call per problem, in a Python loop: (n, 4), NaN where a solve failed."""
    import qpsolvers

    out = np.full((len(problems), 4), np.nan)
    for k, problem in enumerate(problems):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sol = qpsolvers.solve_problem(problem, name, **opts)
        except Exception:  # noqa: BLE001 - a failed solve is counted, not fatal
            continue
        if sol.found and sol.x is not None:
            out[k] = sol.x
    return out


def _loop(suite: Suite, name: str, alpha: np.ndarray, theta: np.ndarray, ref: np.ndarray,
          budget: float) -> BenchRow | None:
    import qpsolvers

    _prepare(name)
    A, b = _scaled_rows(alpha, theta)
    sparse = name in qpsolvers.sparse_solvers
    problems = [_problem(A[k], b[k], 0.0, 0.0, math.inf, sparse) for k in range(len(alpha))]
    opts = SOLVER_SETTINGS.get(name, {})
    times, x = time_call(lambda: solve_each(problems, name, opts), budget_s=budget)
    err = np.max(np.abs(x - ref), axis=-1)
    err = np.where(np.isfinite(err), err, np.inf)
    med, p95, total = summarize(times)
    settings = ", ".join(f"{k}={v}" for k, v in opts.items()) or "defaults"
    row = BenchRow("inverse", "qp/loop", name, settings, len(alpha), med, p95, total, 0.0,
                   int(np.sum(err <= AGREE_N)), float(err.max()), "N")
    suite.rows.append(row)
    return row


def _latency(suite: Suite, alpha: np.ndarray, theta: np.ndarray, ref: np.ndarray,
             budget: float) -> tuple[BenchRow, BenchRow]:
    fresh = _loop(suite, "osqp", alpha, theta, ref, budget)
    fresh.case = "osqp/latency"
    fresh.solver = "osqp-fresh"
    session = OSQPSession()
    A, b = equilibrium_matrix(alpha, theta)

    def solve_all() -> np.ndarray:
        out = np.full((len(alpha), 4), np.nan)
        for k in range(len(alpha)):
            try:
                out[k] = session.solve_rows(A[k], b[k])[0]
            except Exception:  # noqa: BLE001 - counted as not found
                continue
        return out

    times, x = time_call(solve_all, budget_s=budget)
    err = np.max(np.abs(x - ref), axis=-1)
    err = np.where(np.isfinite(err), err, np.inf)
    med, p95, total = summarize(times)
    reused = BenchRow("inverse", "osqp/latency", "osqp-reused", "one osqp.OSQP, update(Ax, l, u), warm start",
                      len(alpha), med, p95, total, 0.0, int(np.sum(err <= AGREE_N)), float(err.max()), "N")
    suite.rows.append(reused)
    return fresh, reused


def _six(suite: Suite, n: int, n_loop: int, budget: float) -> None:
    """The six-muscle rows (module docstring)."""
    from ..inverse import pulley_forces
    from ..inverse.torsion import torsion_rotvec
    from ..params import preset

    upat = preset("upat")
    alpha, theta = sample_orientations(n, seed=1)
    torsion = np.radians(np.random.default_rng(2).uniform(-3.0, 3.0, n))
    u = torsion_rotvec(alpha, theta, torsion)
    times, r = time_call(lambda: pulley_forces(u, upat, solver="exact"), budget_s=budget)
    med, p95, total = summarize(times)
    batch = BenchRow("inverse", "six/batch", "exact-six", "UPAT, 3 rows, moment arms and rank included", n, med,
                     p95, total, 0.0, int(np.sum(r.holdable)), float(r.residual), "N m")
    suite.rows.append(batch)
    rate = n / med
    suite.notes.append(f"six-muscle exact throughput: {rate:,.0f} orientations/s (goal >= "
                       f"{SIX_THROUGHPUT_GOAL:,.0f}: {'met' if rate >= SIX_THROUGHPUT_GOAL else 'NOT met'})")
    step = n // n_loop
    sub = u[::step][:n_loop]
    ref = r.forces[::step][:n_loop]

    def loop() -> np.ndarray:
        return np.stack([pulley_forces(uk, upat, solver="osqp").forces for uk in sub])

    times, x = time_call(loop, budget_s=budget)
    err = np.max(np.abs(x - ref), axis=-1)
    med, p95, total = summarize(times)
    row = BenchRow("inverse", "six/loop", "osqp-six", "pulley_forces per orientation", len(sub), med, p95, total,
                   0.0, int(np.sum(err <= AGREE_N)), float(err.max()), "N")
    suite.rows.append(row)
    suite.ratios.append(Ratio.between("six muscles, per-orientation time, OSQP loop / exact batched", row, batch,
                                      slow_label="osqp-six", fast_label="exact-six"))


def run(quick: bool = False, solvers: Sequence[str] | None = None) -> Suite:
    """Time the inverse solvers; see the module docstring for the rows and ratios.

    ``solvers`` restricts the qpsolvers backends (and ``closed-form``, ``exact``,
    ``osqp-reused``); a backend that is not installed becomes a note.
    """
    wanted = None if solvers is None else {s.lower() for s in solvers}
    n_cf, n_batch, n_loop, n_lat, budget = (200_000, 20_000, 20, 50, 0.2) if quick else \
        (1_000_000, 200_000, 200, 500, 1.0)
    suite = Suite("inverse", notes=[
        "sample: random Listing orientations, theta uniform in [0, 45] deg; QP: tone 0, fmin 0, no fmax; "
        f"loops and OSQP checked against the exact solver to {AGREE_N:g} N"])
    alpha, theta = sample_orientations(max(n_cf, n_batch))
    if wanted is None or "closed-form" in wanted:
        _closed_form(suite, alpha[:n_cf], theta[:n_cf], budget)
    a, t = alpha[:n_batch], theta[:n_batch]
    exact_row, ref = _exact(suite, a, t, budget)
    if wanted is not None and "exact" not in wanted:
        suite.rows.remove(exact_row)
    step = n_batch // n_loop
    la, lt, lref = a[::step][:n_loop], t[::step][:n_loop], ref[::step][:n_loop]
    installed = set(available_qp_solvers())
    for name in sorted(set(BACKENDS) | installed | ((wanted or set()) - set(SOLVERS))):
        if wanted is not None and name not in wanted:
            continue
        if name not in installed:
            suite.notes.append(f"{name}: skipped, not installed (installed: {', '.join(sorted(installed))})")
            continue
        row = _loop(suite, name, la, lt, lref, budget)
        ratio = Ratio.between(f"per-solve time, looped {name} / exact batched", row, exact_row, LOOP_GOAL,
                              slow_label=f"{name} loop", fast_label="exact batch")
        suite.ratios.append(ratio)
        if ratio.met is False:
            suite.notes.append(
                f"{name} loop / exact batch = {ratio.value:.0f}x < {LOOP_GOAL:.0f}x: one {name} call costs "
                f"{row.median_s / row.n * 1e6:.1f} us, near the floor of a qpsolvers call from Python "
                f"(problem checks and conversions around a compiled solver); the goal would need the batch "
                f"below {row.median_s / row.n / LOOP_GOAL * 1e9:.0f} ns per case, while the vectorised "
                f"active set costs {exact_row.median_s / exact_row.n * 1e9:.0f} ns (rows included): 3 steps "
                "of ~100 array operations per case at ~1 ns each")
    if "osqp" in installed and (wanted is None or {"osqp", "osqp-fresh", "osqp-reused"} & wanted):
        step = n_batch // n_lat
        fresh, reused = _latency(suite, a[::step][:n_lat], t[::step][:n_lat], ref[::step][:n_lat], budget)
        suite.ratios.append(Ratio.between("OSQP per-call latency, fresh setup / reused workspace", fresh, reused,
                                          slow_label="osqp-fresh", fast_label="osqp-reused"))
    elif "osqp" not in installed and (wanted is None or {"osqp", "osqp-fresh", "osqp-reused"} & wanted):
        suite.notes.append("osqp latency: skipped, osqp not installed")
    if wanted is None or {"exact-six", "osqp-six"} & wanted:
        _six(suite, n_batch, n_loop // 4, budget)
    return suite
