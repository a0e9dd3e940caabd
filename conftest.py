"""Root pytest configuration: every figure renders off-screen.

Set here, at the root, so that it also reaches the notebook kernels that
nbmake starts as child processes.
"""

import os

os.environ["MPLBACKEND"] = "Agg"

import matplotlib  # noqa: E402

matplotlib.use("Agg")
