"""Benchmark: the exact batched N-variable box QP (``solve_box_qp_n``) against a per-case OSQP loop.

Usage (from the repository root)::

    python benchmarks/boxqp.py            # 200,000 cases batched, 200 through the OSQP loop
    python benchmarks/boxqp.py --quick    # 20,000 and 50, for a first look
    python benchmarks/boxqp.py --json     # one JSON object on stdout

The problems resemble the use case: N = 6 forces, m = 3 torque rows, each column a random unit torque
direction times a 0.012 m radius, ``b = A f0`` for forces ``f0`` drawn in [0, 0.3] N (so b ~ 1e-4..1e-3
N m), tone 0, ``0 <= f``.  The loop hands OSQP the rows divided by the radius, as
:func:`eyecontrol.inverse.qp_forces` does for its backends (the same QP, O(1) rows), with the
project's OSQP settings (``SOLVER_SETTINGS``, polished).

Method as in ``benchmarks/README.md``: warm-up call, repetitions until a time budget is used, the
median per call; every timed answer checked (the batch by its own KKT check, ``kkt <= KKT_RTOL``;
the loop against the batch, to 1e-8 N), and the speed ratio built by ``Ratio.between`` from the two
rows of this one run, so it refuses a row that missed its reference.  The machine may be shared:
both wall and CPU (``time.process_time``) rates are printed, and the ratio from each.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings

import numpy as np

from eyecontrol.bench.core import BenchRow, Ratio, machine_info, summarize, time_call_cpu
from eyecontrol.inverse.boxqp import KKT_RTOL, solve_box_qp_n
from eyecontrol.inverse.qp import SOLVER_SETTINGS, _problem

RADIUS_M = 0.012
AGREE_N = 1e-8  # the loop's forces against the exact batch [N]
THROUGHPUT_GOAL = 5e5  # cases per second on one core (N = 6, m = 3)


def torque_problems(n: int, m: int = 3, N: int = 6, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random feasible problems: A (n, m, N) unit directions times the radius, b = A f0 (n, m)."""
    rng = np.random.default_rng(seed)
    D = rng.normal(size=(n, m, N))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    A = RADIUS_M * D
    f0 = rng.uniform(0.0, 0.3, size=(n, N))
    return A, np.einsum("kmn,kn->km", A, f0)


def osqp_loop(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """One qpsolvers/OSQP solve per case, rows divided by the radius: forces (n, N), NaN where it failed."""
    import qpsolvers

    problems = [_problem(A[k] / RADIUS_M, b[k] / RADIUS_M, 0.0, 0.0, math.inf, True) for k in range(len(A))]
    opts = SOLVER_SETTINGS["osqp"]
    out = np.full((len(A), A.shape[-1]), np.nan)
    for k, problem in enumerate(problems):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = qpsolvers.solve_problem(problem, "osqp", **opts)
        if sol.found and sol.x is not None:
            out[k] = sol.x
    return out


def run(n: int, n_loop: int, budget: float, seed: int) -> dict:
    A, b = torque_problems(n, seed=seed)
    wall, cpu, r = time_call_cpu(lambda: solve_box_qp_n(A, b), budget_s=budget)
    ok = r.feasible & (r.kkt <= KKT_RTOL)
    exact = BenchRow.timed("boxqp", "N=6,m=3/batch", "exact", f"{n} cases", n, wall, found=int(ok.sum()),
                           max_error=float(np.max(r.kkt)), error_unit="kkt (scaled)")
    step = max(1, n // n_loop)
    idx = np.arange(0, n, step)[:n_loop]
    lwall, lcpu, x = time_call_cpu(lambda: osqp_loop(A[idx], b[idx]), budget_s=budget, min_reps=1)
    err = np.max(np.abs(x - r.f[idx]), axis=-1)
    err = np.where(np.isfinite(err), err, np.inf)
    loop = BenchRow.timed("boxqp", "N=6,m=3/loop", "osqp", "SOLVER_SETTINGS['osqp']", len(idx), lwall,
                          found=int(np.sum(err <= AGREE_N)), max_error=float(err.max()), error_unit="N")
    cpu_med = summarize(cpu)[0] / n, summarize(lcpu)[0] / len(idx)
    ratio_wall = Ratio.between("per-solve time, OSQP loop / exact batch (wall)", loop, exact)
    ratio_cpu = Ratio.between("per-solve time, OSQP loop / exact batch (CPU)", loop, exact,
                              seconds=(cpu_med[1], cpu_med[0]))
    return {
        "rows": [exact.as_dict(), loop.as_dict()],
        "ratios": [ratio_wall.as_dict(), ratio_cpu.as_dict()],
        "cases_per_s": {"wall": 1.0 / exact.per_solve_s, "cpu": 1.0 / cpu_med[0], "goal": THROUGHPUT_GOAL},
        "osqp_cases_per_s": {"wall": 1.0 / loop.per_solve_s, "cpu": 1.0 / cpu_med[1]},
        "iterations": r.iterations,
        "machine": machine_info(),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="20,000 batched cases and 50 looped")
    parser.add_argument("--n", type=int, default=None, help="batched cases (default 200,000)")
    parser.add_argument("--loop", type=int, default=None, help="cases through the OSQP loop (default 200)")
    parser.add_argument("--budget", type=float, default=None, help="seconds of repetitions per row")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = parser.parse_args(argv)
    n = args.n or (20_000 if args.quick else 200_000)
    n_loop = args.loop or (50 if args.quick else 200)
    budget = args.budget if args.budget is not None else (0.5 if args.quick else 3.0)
    if n < 1 or n_loop < 1 or n_loop > n or budget < 0:
        parser.error("need 1 <= --loop <= --n and --budget >= 0")
    out = run(n, n_loop, budget, args.seed)
    if args.json:
        print(json.dumps(out, indent=2, default=str))
        return 0
    rate, lrate = out["cases_per_s"], out["osqp_cases_per_s"]
    print(f"solve_box_qp_n, N = 6, m = 3: {n:,} cases, {out['iterations']} active-set steps at most")
    for row in out["rows"]:
        print(f"  {row['case']:<16} {row['solver']:<6} n={row['n']:<7} median {row['median_s']:.4g} s/call  "
              f"found {row['found']}/{row['n']}  max error {row['max_error']:.3g} {row['error_unit']}")
    print(f"  exact batch: {rate['wall']:,.0f} cases/s wall, {rate['cpu']:,.0f} cases/s CPU "
          f"(goal {rate['goal']:,.0f})")
    print(f"  OSQP loop:   {lrate['wall']:,.0f} cases/s wall, {lrate['cpu']:,.0f} cases/s CPU")
    for ratio in out["ratios"]:
        value = "not claimed (a row missed its reference)" if ratio["ratio"] is None else f"{ratio['ratio']:,.0f}x"
        print(f"  {ratio['name']}: {value}")
    load = out["machine"].get("load_1min")
    if load is not None:
        print(f"  load average at start: {load}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
