"""Benchmark suite ``direct``: the paper's recursive algorithm against Newton rootfinds.

Usage (from the repository root)::

    python benchmarks/direct.py            # full budgets
    python benchmarks/direct.py --quick    # well under 30 s

It prints the rows, the ratios (goal: Newton >= 10x faster per solve than
the recursive algorithm at 1e-12) and the notes (batched throughput, goal
>= 1e5 solves/s).  ``eyecontrol bench --suite direct`` runs the same suite
and can write Markdown, CSV and a plot.
"""

from __future__ import annotations

import argparse
import sys

from eyecontrol.bench.core import machine_info
from eyecontrol.bench.direct import run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sample and budgets")
    parser.add_argument("--solver", nargs="+", default=None, help="only these solvers")
    args = parser.parse_args(argv)
    suite = run(quick=args.quick, solvers=args.solver)
    print(machine_info())
    print(f"{'case':16} {'solver':16} {'n':>6} {'per solve':>12} {'found':>6} {'max err deg':>12}  settings")
    for r in suite.rows:
        print(f"{r.case:16} {r.solver:16} {r.n:6d} {r.median_s / r.n * 1e6:9.2f} us {r.found:6d} "
              f"{r.max_error:12.2e}  {r.settings}")
    for ratio in suite.ratios:
        goal = "" if ratio.goal is None else f" (goal >= {ratio.goal:g}: {'met' if ratio.value >= ratio.goal else 'NOT met'})"
        print(f"{ratio.name}: {ratio.value:.1f}x{goal}")
    for note in suite.notes:
        print(note)
    return 0


if __name__ == "__main__":
    sys.exit(main())
