"""Run every benchmark suite, exactly as ``eyecontrol bench`` does.

Usage (from the repository root, after ``pip install -e .[bench]``)::

    python benchmarks/run_all.py                       # all suites, full budgets
    python benchmarks/run_all.py --quick               # all suites in under two minutes
    python benchmarks/run_all.py --suite inverse --solver osqp daqp
    python benchmarks/run_all.py --output benchmarks/README-table.md --csv benchmarks/results.csv \\
        --plot benchmarks/latency.png

Every option of ``eyecontrol bench`` is accepted (``--help`` lists them); the
suites themselves live in ``eyecontrol/bench/`` so that the command works
from a plain install.
"""

from __future__ import annotations

import sys

from eyecontrol.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
