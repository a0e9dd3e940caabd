"""One runner for every sweep: cases in chunks on local processes or Dask, rows streamed and resumed.

- :class:`SweepTask`: the columns of a sweep's rows and the functions a worker
  runs (``prepare`` once per worker and problem, ``solve`` once per case);
- :class:`Sweep` / :func:`run_sweep`: resume from ``<csv>.partial``, run the
  cases that are not done, stream each row, write ``<csv>`` at the end;
- engines (:func:`open_engine`): :class:`InProcess`, :class:`LocalPool`
  (``multiprocessing``, spawn) and :class:`DaskEngine` (a new
  ``LocalCluster`` or an existing scheduler).

A case whose worker dies gets the status :data:`WORKER_DIED`; the sweep goes on.
"""

from .engines import CONNECT_TIMEOUT_S, DaskEngine, Engine, InProcess, LocalPool, Lost, open_engine, usable_cores
from .runner import RETRIED_ON_RESUME, Outcome, Sweep, SweepResult, run_sweep
from .task import ERROR, WORKER_DIED, SweepTask

__all__ = [
    "SweepTask",
    "Sweep",
    "SweepResult",
    "Outcome",
    "run_sweep",
    "Engine",
    "InProcess",
    "LocalPool",
    "DaskEngine",
    "Lost",
    "open_engine",
    "usable_cores",
    "CONNECT_TIMEOUT_S",
    "WORKER_DIED",
    "ERROR",
    "RETRIED_ON_RESUME",
]
