"""The command line of every sweep: ``--workers``, ``--dask``, ``--scheduler``, the progress bar, the exit.

A sweep command adds the options with :func:`add_sweep_options`, runs its
cases with :func:`run_cases` and ends with :func:`finish`::

    add_sweep_options(parser)                                  # in register()
    result = run_cases(args, task, cases, csv=args.csv, settings={...})
    return finish(args, result, payload, table)               # 0, or 3 when a case failed
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ..sweep import Outcome, Sweep, SweepResult, SweepTask, open_engine
from . import _signals
from ._common import add_number, emit, log

__all__ = ["add_sweep_options", "run_cases", "finish", "progress_bar"]


def add_sweep_options(parser: argparse.ArgumentParser) -> None:
    """The options every sweep command takes, in one group of its help."""
    group = parser.add_argument_group("sweep", "where the cases run; with --csv, finished rows are kept in "
                                      "<csv>.partial until the sweep is done, and a rerun resumes from it")
    add_number(group, "--workers", limit="workers", integer=True, default=None, metavar="N",
               help="local worker processes (default 1: this process); with --dask, the cluster's workers "
               "(default: one per core)")
    engines = group.add_mutually_exclusive_group()
    engines.add_argument("--dask", action="store_true", help="run on a new Dask LocalCluster (the dask extra)")
    engines.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                         help="run on the existing Dask cluster of this scheduler")
    add_number(group, "--chunk-size", limit="chunk_size", integer=True, default=None, metavar="N",
               help="cases sent to a worker at once (default: the sweep's own, 1 for saccades)")
    group.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def progress_bar(label: str, enabled: bool, describe: Callable[[Outcome], str]) -> tuple[
        Callable[[int, int, Outcome | None], None], Callable[[], None]]:
    """``(update, close)``: a tqdm bar on stderr when tqdm is installed, else one plain line per case."""
    if not enabled:
        return lambda done, total, outcome: None, lambda: None
    try:
        from tqdm import tqdm
    except ImportError:
        def plain(done: int, total: int, outcome: Outcome | None) -> None:
            if outcome is not None:
                log(f"{label}: {done}/{total} {describe(outcome)} {outcome.status}")
        return plain, lambda: None
    bars: list[Any] = []

    def update(done: int, total: int, outcome: Outcome | None) -> None:
        if not bars:
            bars.append(tqdm(total=total, initial=done, desc=label, unit="case", file=sys.stderr, leave=False))
        if outcome is not None:
            bars[0].set_postfix_str(describe(outcome), refresh=False)
            bars[0].update(1)
    return update, lambda: bars[0].close() if bars else None


def _describe_keys(outcome: Outcome) -> str:
    return " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in outcome.case.items())


def run_cases(args: argparse.Namespace, task: SweepTask, cases: Sequence[Mapping[str, Any]], *,
              csv: str | None, settings: Mapping[str, Any],
              describe: Callable[[Outcome], str] = _describe_keys) -> SweepResult:
    """Resume from ``<csv>.partial``, run the pending cases on the engine the options name, write ``csv``.

    Every check of the inputs comes before.  The engine starts first, so that an unreachable
    scheduler (exit 2) leaves no file behind.  A failed case keeps its row (with its status) and
    the CSV is written when every case has one; an interrupt stops the workers and leaves the
    ``.partial`` and no file under the final name.
    """
    command = getattr(args, "command", None) or task.name
    update, close = progress_bar(command, not getattr(args, "no_progress", False), describe)
    with open_engine(args.workers, dask=args.dask, scheduler=args.scheduler) as engine, \
            Sweep(task, cases, csv=csv, settings=settings) as sweep:
        if sweep.resumed:
            log(f"{command}: resuming from {csv}.partial: {sweep.resumed} of {len(sweep.cases)} cases done")
        try:
            result = sweep.run(engine, chunk_size=args.chunk_size, progress=update)
        finally:
            close()
        _signals.check()  # a solver that swallowed Ctrl-C: the signal decides, and nothing is committed
        sweep.commit()
    return result


def finish(args: argparse.Namespace, result: SweepResult, payload: dict[str, Any], table: str) -> int:
    """Write the payload (or the table) and return 0, or 3 with a one-line error when some case failed."""
    failures = result.failures
    payload.update({"engine": result.engine, "workers": result.workers, "builds": result.builds,
                    "failed": len(failures)})
    if not failures:
        emit(args, payload, table)
        return 0
    counts: dict[str, int] = {}
    for outcome in failures:
        counts[outcome.status] = counts.get(outcome.status, 0) + 1
    first = failures[0]
    where = f"; every row is in {args.csv} with its status" if getattr(args, "csv", None) else ""
    message = (f"{len(failures)} of {len(result.outcomes)} cases failed ("
               + ", ".join(f"{n} {status}" for status, n in counts.items())
               + f"); first {_describe_keys(first)}: {first.message or first.status}{where}")
    log(f"eyecontrol {getattr(args, 'command', '')}: error: {message}".replace("  ", " "))
    payload.update({"status": "failed", "converged": False, "error": message})
    emit(args, payload, table)
    return 3
