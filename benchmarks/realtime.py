"""Benchmark suite ``realtime``: the saccade planner's cold plans and replans in flight against the full solve.

Usage (from the repository root)::

    python benchmarks/realtime.py            # the full grid (7 amplitudes x 8 directions, starts off primary)
    python benchmarks/realtime.py --quick    # 5 and 20 deg in 2 directions, one start off primary

It is ``eyecontrol bench --suite realtime``, and takes every other option of
that command (``--solver``, ``--json``, ``--output``, ``--csv``, ``--plot``);
the suite itself is ``eyecontrol/bench/realtime.py``.
"""

import sys

from eyecontrol.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--suite", "realtime", *sys.argv[1:]]))
