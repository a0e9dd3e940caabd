"""Benchmark suite ``inverse``: closed-form throughput, exact batched QP against qpsolvers loops, OSQP reuse.

Usage (from the repository root)::

    python benchmarks/inverse.py            # full budgets
    python benchmarks/inverse.py --quick    # well under 30 s

It prints the rows, the ratios (goal: the exact batched QP >= 100x faster per
solve than a loop of qpsolvers calls; OSQP fresh setup against a reused
workspace) and the notes (closed-form throughput, goal >= 1e6 orientations/s).
``eyecontrol bench --suite inverse`` runs the same suite and can write
Markdown, CSV and a plot.
"""

from __future__ import annotations

import argparse
import sys

from eyecontrol.bench.core import machine_info
from eyecontrol.bench.inverse import run
from eyecontrol.bench.report import assemble, to_markdown


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sample and budgets")
    parser.add_argument("--solver", nargs="+", default=None,
                        help="only these (closed-form, exact, osqp, daqp, ..., osqp-reused)")
    args = parser.parse_args(argv)
    suite = run(quick=args.quick, solvers=args.solver)
    print(to_markdown(assemble([suite], machine_info(), quick=args.quick, solvers=args.solver),
                      title="eyecontrol bench: inverse"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
