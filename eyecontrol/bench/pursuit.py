"""Benchmark suite ``pursuit``: the whole dynamic inverse of a path against looping its per-instant QP.

Path: the acceptance sinusoid, 10 deg horizontal at 0.5 Hz for 4 s, sampled at
1 kHz (4,001 samples), linear muscle, the resting floor of the saccade module.

Rows
----
- ``pursuit/inverse`` (``exact``): the whole dynamic inverse in one call, from
  the path's jet to the drives: the exact kinematics, the least-effort active
  states of every sample (one batched exact QP), their exact rates and the
  drives of eq. (15).  ``found`` counts the samples whose tensions give the
  path's torque on all three rows of eq. (5) within ``TORQUE_NM`` (checked by
  the numpy geometry inside the call) with drives within their bounds;
  ``max_error`` is the largest torque residual [N m].
- ``pursuit/qp-loop`` (one per installed qpsolvers backend): only the
  per-instant QP, ``min 1/2 |F|^2 s.t. A F = b, F >= max(floor, -c/a)``, one
  ``qpsolvers.solve_problem`` call per sample on problems built beforehand
  (not timed, which favours the loop), for a subsample.  ``found`` counts the
  active states within ``AGREE_N`` of the exact batch; ``max_error`` is the
  largest deviation [N].

Ratio: per-sample time of each loop over the whole batched inverse; the
loop does less (the QP only), so the ratio understates the batch's lead.  The
batch's wall time against its goal (well under a second) is a note.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..inverse import available_qp_solvers
from ..inverse.qp import SOLVER_SETTINGS, _prepare
from ..plant import build_plant
from ..pursuit import DRIVE_MAX_N, dynamic_inverse, listing_kinematics, sine_path
from ..pursuit.dynamic import _problem_data, _split
from ..pursuit.kinematics import evaluate
from .core import BenchRow, Ratio, Suite, summarize, time_call
from .inverse import BACKENDS, solve_each

__all__ = ["run", "SOLVERS", "acceptance_path"]

SOLVERS = ("exact", *BACKENDS)
AGREE_N = 1e-8  # the QP tolerance of the test suite
TORQUE_NM = 1e-16  # the tensions' torque residual: round-off of ~1e-3 N m torques
GOAL_S = 1.0


def acceptance_path() -> tuple[np.ndarray, np.ndarray]:
    """``(t, jet)`` of the acceptance sinusoid at 1 kHz."""
    path = sine_path(math.radians(10.0), 0.5, direction=math.pi / 2, duration=4.0)
    t = path.grid(1000.0)
    return t, path.jet(t)


def _batch(suite: Suite, t: np.ndarray, jet: np.ndarray, budget: float):
    def solve():
        return dynamic_inverse(listing_kinematics(t, jet))

    times, res = time_call(solve, budget_s=budget)
    ok = (res.torque_residual <= TORQUE_NM) & np.all((res.drive >= 0) & (res.drive <= DRIVE_MAX_N), axis=-1)
    med, p95, total = summarize(times)
    row = BenchRow("pursuit", "pursuit/inverse", "exact", "4 s at 1 kHz: kinematics, batched QP, rates, drives",
                   t.size, med, p95, total, 0.0, int(np.sum(ok)), float(np.max(res.torque_residual)), "N m")
    suite.rows.append(row)
    met = "met" if med < GOAL_S else "NOT met"
    suite.notes.append(f"whole dynamic inverse of {t.size} samples: median {med:.3f} s (goal well under "
                       f"{GOAL_S:g} s: {met})")
    return row, res


def _problems(t: np.ndarray, jet: np.ndarray, res, sparse: bool) -> list:
    """The per-instant QPs at times ``t`` (jet (4, n, 3)), rows divided by r (O(1) entries, as the inverse QP)."""
    import qpsolvers
    import scipy.sparse as sp

    kin = listing_kinematics(t, jet)
    values, _ = evaluate(_problem_data(build_plant(res.params, res.muscle)), kin.quaternion, kin.angular_velocity,
                         kin.torque, kin.quaternion_rate, kin.angular_acceleration, kin.torque_rate)
    A, b, a, c = _split(values)
    A, b = A / res.params.radius, b / res.params.radius
    lo = np.maximum(res.floor, -c / a)
    P = sp.eye(4, format="csc") if sparse else np.eye(4)
    return [qpsolvers.Problem(P, np.zeros(4), A=sp.csc_matrix(A[k]) if sparse else A[k], b=b[k], lb=lo[k])
            for k in range(t.size)]


def _loop(suite: Suite, name: str, t: np.ndarray, jet: np.ndarray, res, sample: np.ndarray,
          budget: float) -> BenchRow:
    import qpsolvers

    _prepare(name)
    problems = _problems(t[sample], jet[:, sample], res, name in qpsolvers.sparse_solvers)
    opts = SOLVER_SETTINGS.get(name, {})
    times, x = time_call(lambda: solve_each(problems, name, opts), budget_s=budget)
    err = np.max(np.abs(x - res.active_state[sample]), axis=-1)
    err = np.where(np.isfinite(err), err, np.inf)
    med, p95, total = summarize(times)
    settings = ", ".join(f"{k}={v}" for k, v in opts.items()) or "defaults"
    row = BenchRow("pursuit", "pursuit/qp-loop", name, settings, len(sample), med, p95, total, 0.0,
                   int(np.sum(err <= AGREE_N)), float(np.max(err)), "N")
    suite.rows.append(row)
    return row


def run(quick: bool = False, solvers: Sequence[str] | None = None) -> Suite:
    """Time the dynamic inverse; see the module docstring for the rows and the ratio."""
    wanted = None if solvers is None else {s.lower() for s in solvers}
    n_loop, budget = (100, 0.5) if quick else (1000, 2.0)
    suite = Suite("pursuit", notes=[
        "path: 10 deg horizontal sinusoid, 0.5 Hz, 4 s at 1 kHz (4001 samples), linear muscle; the batch's "
        f"max_error is the torque residual [N m], the loops' the deviation from the batch's active states [N] "
        f"(found: within {AGREE_N:g} N)"])
    t, jet = acceptance_path()
    batch, res = _batch(suite, t, jet, budget)
    if wanted is not None and "exact" not in wanted:
        suite.rows.remove(batch)
    sample = np.linspace(0, t.size - 1, n_loop).astype(int)
    installed = set(available_qp_solvers())
    for name in BACKENDS:
        if wanted is not None and name not in wanted:
            continue
        if name not in installed:
            suite.notes.append(f"{name}: skipped, not installed (installed: {', '.join(sorted(installed))})")
            continue
        row = _loop(suite, name, t, jet, res, sample, budget)
        suite.ratios.append(Ratio.between(f"per-sample time, looped {name} QP / whole batched dynamic inverse",
                                          row, batch))
    return suite
