"""The sweep runner: cases in chunks on an engine, rows streamed to ``<csv>.partial``, resumed on a rerun.

:class:`Sweep` is the one runner of every sweep of the toolkit::

    with Sweep(task, cases, csv="out.csv", settings={...}) as sweep:   # resumes from out.csv.partial
        result = sweep.run(engine, progress=callback)                   # only the cases not done yet
        sweep.commit()                                                  # out.csv, in the order of `cases`

Cases are grouped (:attr:`SweepTask.group`), so that a chunk's cases share
one built problem, and cut into chunks of ``chunk_size``.  Each finished
case is appended to the ``.partial`` (:class:`eyecontrol.fileio.PartialCsv`)
as its chunk comes back; an interrupt leaves the ``.partial`` and no file
under the final name.  A case that failed keeps its row, with its status;
a rerun that resumes from the ``.partial`` keeps every row except those of
:data:`RETRIED_ON_RESUME` (a dead worker, a task a worker could not load),
whose cases it runs again.  :func:`run_sweep` does all three steps.
"""

from __future__ import annotations

import pickle
import time
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidInput
from ..fileio import PartialCsv
from ..limits import check_int
from .engines import Engine, InProcess, Lost
from .task import ERROR, WORKER_DIED, ChunkDone, SweepTask

__all__ = ["Sweep", "SweepResult", "Outcome", "run_sweep", "RETRIED_ON_RESUME"]

# Failures of the runner, not of the case (a dead worker, a node that cannot load the task): a rerun tries
# these cases again.  A case that failed in its solver keeps its row, as a success does.
RETRIED_ON_RESUME = (WORKER_DIED, ERROR)

Progress = Callable[[int, int, "Outcome | None"], None]


@dataclass
class Outcome:
    """One case of a sweep: its row (in the task's column order), its status and where it ran."""

    case: dict[str, Any]
    row: list[Any]
    status: str
    ok: bool
    message: str = ""
    worker: str = ""
    seconds: float = 0.0
    resumed: bool = False


@dataclass
class SweepResult:
    """The cases of a sweep in the order given (duplicates once), with what the run cost.

    ``builds`` counts the contexts (built problems) prepared across the workers and
    ``build_time_s`` their time; ``solve_time_s`` is the wall time of the run and ``cpu_s`` the
    CPU time the workers spent on its chunks (``cpu_s / solve_time_s``: the cores kept busy).
    """

    task: SweepTask
    outcomes: list[Outcome]
    engine: str
    workers: int
    chunks: int = 0
    builds: int = 0
    build_time_s: float = 0.0
    solve_time_s: float = 0.0
    cpu_s: float = 0.0
    resumed: int = 0

    @property
    def rows(self) -> list[list[Any]]:
        return [o.row for o in self.outcomes]

    @property
    def failures(self) -> list[Outcome]:
        return [o for o in self.outcomes if not o.ok]

    @property
    def ok(self) -> bool:
        return not self.failures

    def as_dicts(self) -> list[dict[str, Any]]:
        return [dict(zip(self.task.columns, row)) for row in self.rows]


def _typed(cell: str) -> Any:
    """A cell read back from a ``.partial``: int, float or text, as it was written."""
    for kind in (int, float):
        try:
            return kind(cell)
        except ValueError:
            pass
    return cell


class Sweep:
    """A sweep's cases, its ``.partial`` (with ``csv``) and the outcomes so far.

    Parameters
    ----------
    task : what each case runs (:class:`SweepTask`).
    cases : mappings of the task's key columns to values; a repeated case runs once.
    csv : the final CSV file; rows stream to ``csv + ".partial"``.  ``None``: no file.
    settings : everything else the rows depend on (JSON-serialisable); a ``.partial``
        written with other settings is refused.

    Raises
    ------
    InvalidInput
        A case without the key columns, a task that cannot be sent to another process,
        or a ``.partial`` from other settings or columns.
    """

    def __init__(self, task: SweepTask, cases: Sequence[Mapping[str, Any]], *, csv: str | None = None,
                 settings: Mapping[str, Any] | None = None) -> None:
        self.task = task
        self.cases: dict[tuple[str, ...], dict[str, Any]] = {}
        for n, case in enumerate(cases):
            if not isinstance(case, Mapping) or set(case) != set(task.keys):
                raise InvalidInput(f"case {n} of {task.name} must map exactly the keys {task.keys}, got {case!r}")
            self.cases.setdefault(PartialCsv.key([case[k] for k in task.keys]), dict(case))
        try:
            pickle.dumps(task)
        except (pickle.PicklingError, AttributeError, TypeError) as exc:
            raise InvalidInput(f"the functions and settings of {task.name} must be importable by name and "
                               f"picklable (module-level functions, a frozen dataclass): {exc}") from None
        self.outcomes: dict[tuple[str, ...], Outcome] = {}
        self.partial = PartialCsv(csv, task.columns, task.keys, settings or {}) if csv else None
        if self.partial is not None:
            status = task.columns.index("status")
            for key, cells in self.partial.resume().items():
                if key in self.cases and cells[status] not in RETRIED_ON_RESUME:
                    row = [_typed(c) for c in cells]
                    self.outcomes[key] = Outcome(self.cases[key], row, cells[status],
                                                 ok=cells[status] in task.ok_statuses, resumed=True)
        self.resumed = len(self.outcomes)

    @property
    def pending(self) -> list[dict[str, Any]]:
        """The cases still to run, in the order given."""
        return [case for key, case in self.cases.items() if key not in self.outcomes]

    def _chunks(self, size: int) -> list[tuple[Hashable, list[dict[str, Any]]]]:
        groups: dict[Hashable, list[dict[str, Any]]] = {}
        for case in self.pending:
            groups.setdefault(self.task.group_of(case), []).append(case)
        return [(group, cases[i:i + size]) for group, cases in groups.items() for i in range(0, len(cases), size)]

    def run(self, engine: Engine | None = None, *, chunk_size: int | None = None,
            progress: Progress | None = None) -> SweepResult:
        """Run the pending cases on ``engine`` (this process by default), streaming each row as it comes.

        ``progress(done, total, outcome)`` is called once before the first case (``outcome`` None)
        and after each case.  ``chunk_size`` overrides the task's.
        """
        engine = engine if engine is not None else InProcess()
        size = check_int("chunk_size", chunk_size if chunk_size is not None else self.task.chunk_size,
                         "chunk_size")
        chunks = self._chunks(size)
        result = SweepResult(self.task, [], engine.name, engine.workers, chunks=len(chunks), resumed=self.resumed)
        total = len(self.cases)
        if progress is not None:
            progress(len(self.outcomes), total, None)
        t0 = time.perf_counter()
        for index, done in engine.run(self.task, chunks) if chunks else ():
            if isinstance(done, ChunkDone):
                result.builds += int(done.built)
                result.build_time_s += done.prepare_s
                result.cpu_s += done.cpu_s
            for case, outcome in zip(chunks[index][1], self._outcomes(chunks[index][1], done)):
                key = PartialCsv.key([case[k] for k in self.task.keys])
                self.outcomes[key] = outcome
                if self.partial is not None:
                    self.partial.add(outcome.row)
                if progress is not None:
                    progress(len(self.outcomes), total, outcome)
        result.solve_time_s = time.perf_counter() - t0
        result.outcomes = [self.outcomes[key] for key in self.cases]
        return result

    def _outcomes(self, cases: list[dict[str, Any]], done: ChunkDone | Lost) -> list[Outcome]:
        task = self.task
        if isinstance(done, Lost):
            return [Outcome(case, task.row(case, None, done.status), done.status, False, done.message)
                    for case in cases]
        return [Outcome(case, task.row(case, c.values, c.status), c.status, c.ok, c.message, done.worker,
                        c.seconds) for case, c in zip(cases, done.cases)]

    def commit(self) -> None:
        """Write the CSV (every case, in the order given) and remove the ``.partial``."""
        missing = [key for key in self.cases if key not in self.outcomes]
        if missing:
            raise InvalidInput(f"{self.task.name}: {len(missing)} case(s) have not run; run the sweep first")
        if self.partial is not None:
            self.partial.commit(list(self.cases))

    def close(self) -> None:
        if self.partial is not None:
            self.partial.close()

    def __enter__(self) -> Sweep:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_sweep(task: SweepTask, cases: Sequence[Mapping[str, Any]], engine: Engine | None = None, *,
              csv: str | None = None, settings: Mapping[str, Any] | None = None, chunk_size: int | None = None,
              progress: Progress | None = None) -> SweepResult:
    """Resume, run and commit a sweep in one call (see :class:`Sweep`); the CSV is written when every case ran."""
    with Sweep(task, cases, csv=csv, settings=settings) as sweep:
        result = sweep.run(engine, chunk_size=chunk_size, progress=progress)
        sweep.commit()
    return result

