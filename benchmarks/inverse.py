"""Benchmark suite ``inverse``: closed-form throughput, the exact batched QP against qpsolvers loops, OSQP reuse.

Usage (from the repository root)::

    python benchmarks/inverse.py            # full budgets
    python benchmarks/inverse.py --quick    # smaller, for a first look

It is ``eyecontrol bench --suite inverse``, and takes every other option of
that command (``--solver``, ``--json``, ``--output``, ``--csv``, ``--plot``);
the suite itself is ``eyecontrol/bench/inverse.py``.
"""

import sys

from eyecontrol.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--suite", "inverse", *sys.argv[1:]]))
