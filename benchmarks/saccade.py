"""Benchmark suite ``saccade``: the multiple-shooting OCP against a plain Opti formulation, cold and warm, and the main-sequence sweep.

Usage (from the repository root)::

    python benchmarks/saccade.py            # full budgets
    python benchmarks/saccade.py --quick    # smaller, for a first look

It is ``eyecontrol bench --suite saccade``, and takes every other option of
that command (``--solver``, ``--json``, ``--output``, ``--csv``, ``--plot``);
the suite itself is ``eyecontrol/bench/saccade.py``.
"""

import sys

from eyecontrol.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--suite", "saccade", *sys.argv[1:]]))
