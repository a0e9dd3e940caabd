"""Benchmark suite ``direct``: the paper's recursive algorithm against Newton rootfinds, single and batched.

Usage (from the repository root)::

    python benchmarks/direct.py            # full budgets
    python benchmarks/direct.py --quick    # smaller, for a first look

It is ``eyecontrol bench --suite direct``, and takes every other option of
that command (``--solver``, ``--json``, ``--output``, ``--csv``, ``--plot``);
the suite itself is ``eyecontrol/bench/direct.py``.
"""

import sys

from eyecontrol.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--suite", "direct", *sys.argv[1:]]))
