"""Benchmark suite ``saccade``: the project's multiple-shooting OCP against a plain Opti formulation.

Usage (from the repository root)::

    python benchmarks/saccade.py            # 50, 100 and 200 intervals (the Opti baseline up to 100)
    python benchmarks/saccade.py --quick    # 10 intervals, well under a minute

``eyecontrol bench --suite saccade`` runs the same suite and can write
Markdown, CSV and a plot.
"""

from __future__ import annotations

import argparse
import sys

from eyecontrol.bench.core import machine_info
from eyecontrol.bench.saccade import run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few intervals, short budgets")
    parser.add_argument("--solver", nargs="+", default=None, help="only these: ocp, opti")
    args = parser.parse_args(argv)
    suite = run(quick=args.quick, solvers=args.solver)
    print(machine_info())
    print(f"{'case':12} {'solver':9} {'median s':>9} {'build s':>8} {'found':>5} {'max err deg':>11}  settings")
    for r in suite.rows:
        print(f"{r.case:12} {r.solver:9} {r.median_s:9.3f} {r.build_s:8.2f} {r.found:5d} {r.max_error:11.2e}  "
              f"{r.settings}")
    for ratio in suite.ratios:
        met = "met" if ratio.goal is not None and ratio.value >= ratio.goal else "NOT met"
        print(f"{ratio.name}: {ratio.value:.1f}x (goal >= {ratio.goal:g}: {met})")
    for note in suite.notes:
        print(note)
    return 0


if __name__ == "__main__":
    sys.exit(main())
