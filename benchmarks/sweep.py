"""Benchmark suite ``sweep``: the throughput of a 40-saccade sweep on 1 and 2 local workers and a 2-worker Dask LocalCluster.

Usage (from the repository root)::

    python benchmarks/sweep.py            # the 40-saccade sweep (a few minutes on 2 cores)
    python benchmarks/sweep.py --quick    # 4 saccades, for a first look

It is ``eyecontrol bench --suite sweep``, and takes every other option of
that command (``--solver``, ``--json``, ``--output``, ``--csv``, ``--plot``);
the suite itself is ``eyecontrol/bench/sweep.py``.
"""

import sys

from eyecontrol.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--suite", "sweep", *sys.argv[1:]]))
