"""Benchmark suite ``pursuit``: the whole dynamic inverse of a 4 s path at 1 kHz against looping its QP.

Usage (from the repository root)::

    python benchmarks/pursuit.py            # full budgets
    python benchmarks/pursuit.py --quick    # smaller, for a first look

It is ``eyecontrol bench --suite pursuit``, and takes every other option of
that command (``--solver``, ``--json``, ``--output``, ``--csv``, ``--plot``);
the suite itself is ``eyecontrol/bench/pursuit.py``.
"""

import sys

from eyecontrol.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--suite", "pursuit", *sys.argv[1:]]))
