"""What a sweep runs, and how a worker process runs a chunk of its cases.

A sweep is a list of *cases*, each a mapping of the key columns to values
(``{"amplitude_deg": 10.0}``), and a :class:`SweepTask`: two plain
functions, importable by name so that a worker process can load them, and
the settings they share.  ``prepare(settings, group)`` builds what the
cases of one group need (e.g. the saccade NLP for one substep count); a
worker keeps it in a per-process cache keyed by ``(prepare, settings,
group)``, so each worker builds each problem once, with the first case of
the first chunk that needs it, and never once per case.
``solve(context, case)`` returns the values of one CSV row.

:func:`run_chunk` is the function every engine sends to its workers.
"""

from __future__ import annotations

import math
import os
import pickle
import re
import signal
import socket
import time
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from ..errors import EyeControlError, InvalidInput
from ..limits import check_int

__all__ = ["SweepTask", "CaseDone", "ChunkDone", "run_chunk", "run_pickled_chunk", "init_pool_worker",
           "WORKER_DIED", "ERROR", "failure_status"]

WORKER_DIED = "worker_died"  # the process running the case ended abruptly (a crash, os._exit, the OOM killer)
ERROR = "error"  # the case raised an exception that is not one of the toolkit's (a defect, a missing module)
CONTEXTS_PER_WORKER = 16  # built problems a worker keeps; a sweep rarely has more groups than this


@dataclass(frozen=True)
class SweepTask:
    """The cases' shared definition: output columns, and the functions a worker runs.

    Parameters
    ----------
    name : a label (progress bars, messages).
    columns : the CSV columns of a row, the keys and ``"status"`` among them.
    keys : the columns that identify a case; a case mapping holds exactly these.
    solve : ``solve(context, case) -> {column: value}`` for the other columns.  It
        raises an :class:`~eyecontrol.errors.EyeControlError` when the case fails
        (its ``status`` goes in the row); a returned ``"status"`` (default ``"ok"``)
        not among ``ok_statuses`` also counts as a failure.
    settings : what every case shares (hashable and picklable: a frozen dataclass).
    prepare : ``prepare(settings, group) -> context``, run once per worker and group;
        by default the context is ``None``.
    group : ``group(settings, case) -> hashable``: cases of one group share a context
        (and a chunk); one group by default.
    chunk_size : cases sent to a worker at once: 1 for cases that take a second, more
        for cheap ones, so that the engine's overhead per task (about a millisecond
        with Dask) stays small beside the work.
    ok_statuses : the statuses of a solved case (a resumed row is judged by them too).
    """

    name: str
    columns: tuple[str, ...]
    keys: tuple[str, ...]
    solve: Callable[[Any, Mapping[str, Any]], Mapping[str, Any]]
    settings: Hashable = None
    prepare: Callable[[Any, Hashable], Any] | None = None
    group: Callable[[Any, Mapping[str, Any]], Hashable] | None = None
    chunk_size: int = 1
    ok_statuses: tuple[str, ...] = ("ok",)

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", tuple(self.columns))
        object.__setattr__(self, "keys", tuple(self.keys))
        object.__setattr__(self, "ok_statuses", tuple(self.ok_statuses))
        if "status" not in self.columns or "status" in self.keys:
            raise InvalidInput(f"a sweep's columns need a 'status' column that is not a key, got columns "
                               f"{self.columns} and keys {self.keys}")
        missing = [k for k in self.keys if k not in self.columns]
        if not self.keys or missing:
            raise InvalidInput(f"every key of a sweep must be one of its columns {self.columns}; got keys "
                               f"{self.keys}")
        check_int("chunk_size", self.chunk_size, "chunk_size")

    def group_of(self, case: Mapping[str, Any]) -> Hashable:
        return self.group(self.settings, case) if self.group is not None else None

    def row(self, case: Mapping[str, Any], values: Mapping[str, Any] | None, status: str) -> list[Any]:
        """A CSV row in column order: the case's keys, then ``values`` (NaN where missing), and ``status``."""
        values = values or {}
        return [case[c] if c in self.keys else status if c == "status" else values.get(c, math.nan)
                for c in self.columns]


@dataclass
class CaseDone:
    """One case as a worker finished it: its row values, or why it failed."""

    status: str
    ok: bool
    values: dict[str, Any] | None = None
    message: str = ""
    seconds: float = 0.0


@dataclass
class ChunkDone:
    """A finished chunk: its cases in order, the worker that ran it, whether it built a context, its CPU time.

    ``cpu_s`` is the worker process's CPU time over the chunk (all its threads): beside the wall time
    it tells how much of a core the worker had, on a machine that others share.
    """

    index: int
    worker: str
    cases: list[CaseDone] = field(default_factory=list)
    built: bool = False
    prepare_s: float = 0.0
    cpu_s: float = 0.0


# A local pool's workers tell the parent which chunk each process starts (multiprocessing.SimpleQueue),
# so that a chunk whose process dies is known by name.  None in the parent and on Dask workers.
_EVENTS: Any = None


def init_pool_worker(events: Any) -> None:
    """Initializer of a local pool's processes: Ctrl-C is the parent's to handle; note where chunks run.

    Ctrl-C at a terminal reaches the whole process group; the workers ignore it, and the parent,
    which handles it, stops them (:meth:`eyecontrol.sweep.engines.LocalPool.close`).
    """
    global _EVENTS
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _EVENTS = events


@lru_cache(maxsize=CONTEXTS_PER_WORKER)
def _context(prepare: Callable[[Any, Hashable], Any], settings: Hashable, group: Hashable) -> Any:
    return prepare(settings, group)


def failure_status(exc: BaseException) -> str:
    """The status of a failed case: the solver's own, else the error's class in snake case."""
    status = getattr(exc, "status", None)
    return status or re.sub(r"(?<!^)(?=[A-Z])", "_", type(exc).__name__).lower()


def _solve(task: SweepTask, context: Any, case: Mapping[str, Any]) -> CaseDone:
    t0 = time.perf_counter()
    try:
        values = dict(task.solve(context, case))
        status = str(values.get("status", "ok"))
        done = CaseDone(status, status in task.ok_statuses, values)
    except EyeControlError as exc:  # a case the model could not solve: its status, and the sweep goes on
        done = CaseDone(failure_status(exc), False, message=str(exc).splitlines()[0] if str(exc) else "")
    except Exception as exc:  # noqa: BLE001 - a defect in one case must not lose the others
        done = CaseDone(ERROR, False, message=f"{type(exc).__name__}: {exc}")
    done.seconds = time.perf_counter() - t0
    return done


def run_pickled_chunk(index: int, count: int, blob: bytes) -> ChunkDone:
    """:func:`run_chunk` on ``blob = pickle.dumps((task, group, cases))`` of ``count`` cases, in a pool's process.

    The pool's own unpickling happens before any of this code runs, and a chunk it cannot unpickle
    (a function that this process cannot import) would end the worker unnamed; unpickled here, after the
    worker has said which chunk it runs, such a chunk fails by name instead.
    """
    _EVENTS.put((index, os.getpid()))
    try:
        task, group, cases = pickle.loads(blob)
    except Exception as exc:  # noqa: BLE001 - ModuleNotFoundError, AttributeError: the worker cannot load it
        message = f"the worker cannot load the chunk: {type(exc).__name__}: {exc}"
        return ChunkDone(index, _worker_name(), [CaseDone(ERROR, False, message=message) for _ in range(count)])
    return run_chunk(task, index, group, cases)


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def run_chunk(task: SweepTask, index: int, group: Hashable, cases: Sequence[Mapping[str, Any]]) -> ChunkDone:
    """Run one chunk's cases in order in this process, with the group's context from the process's cache."""
    chunk = ChunkDone(index, _worker_name())
    cpu = time.process_time()
    try:
        _run_cases(chunk, task, group, cases)
    finally:
        chunk.cpu_s = time.process_time() - cpu
    return chunk


def _run_cases(chunk: ChunkDone, task: SweepTask, group: Hashable, cases: Sequence[Mapping[str, Any]]) -> None:
    context = None
    if task.prepare is not None:
        misses, t0 = _context.cache_info().misses, time.perf_counter()
        try:
            context = _context(task.prepare, task.settings, group)
        except Exception as exc:  # noqa: BLE001 - every case of the chunk fails, with the reason
            status = failure_status(exc) if isinstance(exc, EyeControlError) else ERROR
            message = f"preparing {task.name} failed: {type(exc).__name__}: {exc}".splitlines()[0]
            chunk.cases = [CaseDone(status, False, message=message) for _ in cases]
            return
        chunk.built = _context.cache_info().misses > misses
        chunk.prepare_s = time.perf_counter() - t0 if chunk.built else 0.0
    chunk.cases = [_solve(task, context, case) for case in cases]
