"""Safe file output: atomic replacement, streamed sweeps that resume, and never an output over an input.

- :func:`atomic_write` and :func:`atomic_path` write to a temporary file in
  the target's own folder and rename it over the target (``os.replace``,
  atomic on POSIX and Windows), so a reader sees either the old file or the
  complete new one.  On any exception, an interrupt included, the temporary
  file is removed and the target is untouched.
- :class:`PartialCsv` streams a sweep's rows to ``<output>.partial`` as cases
  finish and renames it over ``<output>`` when the sweep is complete; a rerun
  with the same settings resumes from it.
- :func:`check_output_path` refuses, before any work, an output that cannot
  be written or that is one of the inputs (also under another name or
  through a symbolic link).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import stat
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from typing import IO, Any

import numpy as np

from .errors import InvalidInput

__all__ = ["atomic_path", "atomic_write", "same_file", "check_output_path", "csv_cell", "PartialCsv"]


def _new_file_mode(target: str) -> int:
    """The target's own permissions, or those a plain ``open`` would give a new file."""
    try:
        return stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _fsync(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str) -> Iterator[str]:
    """A temporary file name beside ``path``, renamed over ``path`` when the block ends without error.

    For writers that want a file name (``Figure.savefig``).  A symbolic link
    at ``path`` is kept: its target is replaced.  The temporary name does not
    end in the target's extension, so a writer must be told the format.
    """
    target = os.path.realpath(path)
    folder = os.path.dirname(target)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(target)}.", suffix=".tmp")
    os.close(fd)
    try:
        yield tmp
        _fsync(tmp)
        os.chmod(tmp, _new_file_mode(target))
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_write(path: str, *, binary: bool = False, newline: str | None = None) -> Iterator[IO[Any]]:
    """An open file (text: UTF-8) whose content replaces ``path`` atomically when the block ends without error."""
    with atomic_path(path) as tmp:
        if binary:
            handle: IO[Any] = open(tmp, "wb")
        else:
            handle = open(tmp, "w", encoding="utf-8", newline=newline)
        with handle:
            yield handle


def same_file(a: str, b: str) -> bool:
    """True when ``a`` and ``b`` name one file: the same path, a hard link, or a symbolic link to it."""
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist yet: compare the resolved names
        return os.path.realpath(a) == os.path.realpath(b)


def check_output_path(path: str, what: str = "output", inputs: Mapping[str, str | None] | None = None) -> None:
    """Refuse an output that cannot be written, or that would overwrite one of ``inputs``.

    Parameters
    ----------
    path : the output file.
    what : its name in messages (an option such as ``--csv``).
    inputs : name -> path of the files the run reads; ``None`` entries are skipped.

    Raises
    ------
    InvalidInput
        The folder does not exist or is not writable, the path is a folder or a
        read-only file, or it names one of the inputs.
    """
    if not path:
        raise InvalidInput(f"{what} needs a file name, got {path!r}")
    target = os.path.realpath(path)
    folder = os.path.dirname(target)
    if not os.path.isdir(folder):
        raise InvalidInput(f"cannot write {what} {path}: folder {os.path.dirname(os.path.abspath(path))} "
                           "does not exist")
    if os.path.isdir(target):
        raise InvalidInput(f"cannot write {what} {path}: it is a folder")
    if not os.access(folder, os.W_OK | os.X_OK) or (os.path.exists(target) and not os.access(target, os.W_OK)):
        raise InvalidInput(f"cannot write {what} {path}: permission denied")
    for name, source in (inputs or {}).items():
        if source and same_file(path, source):
            raise InvalidInput(f"refusing to write {what} {path}: it is the same file as {name} {source}; "
                               "choose another output name")


def csv_cell(value: Any) -> Any:
    """A CSV cell: floats at full precision (``repr``), everything else as it is."""
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return value


def _line(row: Sequence[Any]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow([csv_cell(v) for v in row])
    return buffer.getvalue()


class PartialCsv:
    """A sweep's CSV, streamed to ``<path>.partial`` row by row and renamed over ``path`` when complete.

    The ``.partial`` starts with one line ``# eyecontrol partial {settings as JSON}``, then the
    CSV header, then one line per finished case, each flushed and synced as it comes, so an
    interrupt loses at most the case in flight.  A rerun with the same settings and header
    resumes: :meth:`resume` returns the rows already done, keyed by their ``keys`` columns,
    and the sweep skips them.  A ``.partial`` from other settings is refused, never reused.
    Nothing is written under ``path`` before :meth:`commit`.

    Parameters
    ----------
    path : the final CSV file.
    header : its column names.
    keys : the columns that identify a case (e.g. ``("amplitude_deg",)``).
    settings : everything else the rows depend on (JSON-serialisable).
    """

    MARK = "# eyecontrol partial "

    def __init__(self, path: str, header: Sequence[str], keys: Sequence[str], settings: Mapping[str, Any]) -> None:
        self.path = path
        self.partial = path + ".partial"
        self.header = list(header)
        self.key_index = [self.header.index(k) for k in keys]
        self.settings = json.loads(json.dumps(dict(settings), sort_keys=True))
        self.rows: dict[tuple[str, ...], list[str]] = {}
        self._handle: IO[str] | None = None

    @staticmethod
    def key(values: Sequence[Any]) -> tuple[str, ...]:
        """The key of a case from the values of its key columns, as they are written to the file."""
        return tuple(str(csv_cell(v)) for v in values)

    def _row_key(self, row: Sequence[Any]) -> tuple[str, ...]:
        return self.key([row[i] for i in self.key_index])

    def resume(self) -> dict[tuple[str, ...], list[str]]:
        """Open the ``.partial`` for appending, creating it if needed; return the rows already done.

        Raises
        ------
        InvalidInput
            The ``.partial`` holds other settings or another header, or a damaged row.
        """
        if os.path.exists(self.partial):
            self._load()
            self._handle = open(self.partial, "a", encoding="utf-8", newline="")
        else:
            self._handle = open(self.partial, "w", encoding="utf-8", newline="")
            self._write(self.MARK + json.dumps(self.settings, sort_keys=True) + "\n" + _line(self.header))
        return dict(self.rows)

    def _load(self) -> None:
        with open(self.partial, encoding="utf-8", newline="") as handle:
            text = handle.read()
        complete = text[:text.rfind("\n") + 1]  # a torn last line (an interrupted write) is dropped
        lines = complete.splitlines(keepends=True)
        how = "; rerun with those settings to resume, or delete it to start over"
        if not lines or not lines[0].startswith(self.MARK):
            raise InvalidInput(f"{self.partial} is not a partial sweep written by eyecontrol{how}")
        try:
            saved = json.loads(lines[0][len(self.MARK):])
        except ValueError:
            raise InvalidInput(f"{self.partial}: line 1: unreadable settings{how}") from None
        if saved != self.settings:
            changed = sorted(k for k in set(saved) | set(self.settings) if saved.get(k) != self.settings.get(k))
            shown = ", ".join(f"{k} = {saved.get(k)!r} there, {self.settings.get(k)!r} now" for k in changed)
            raise InvalidInput(f"{self.partial} was written with other settings ({shown}){how}")
        rows = list(csv.reader(lines[1:]))
        if not rows or rows[0] != self.header:
            raise InvalidInput(f"{self.partial}: line 2: the header differs from {','.join(self.header)}{how}")
        for n, row in enumerate(rows[1:], start=3):
            if len(row) != len(self.header):
                raise InvalidInput(f"{self.partial}: line {n}: expected {len(self.header)} fields, got {len(row)}"
                                   f"{how}")
            self.rows[self._row_key(row)] = row
        if len(complete) != len(text):
            with open(self.partial, "r+", encoding="utf-8", newline="") as handle:
                handle.truncate(len(complete.encode("utf-8")))

    def _write(self, text: str) -> None:
        if self._handle is None:
            raise RuntimeError("PartialCsv: call resume() before adding rows")
        self._handle.write(text)
        self._handle.flush()
        os.fsync(self._handle.fileno())

    def add(self, row: Sequence[Any]) -> None:
        """Append one finished case."""
        cells = [str(csv_cell(v)) for v in row]
        self._write(_line(cells))
        self.rows[self._row_key(cells)] = cells

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def commit(self, order: Sequence[tuple[str, ...]]) -> None:
        """Write ``path`` atomically with the header and the rows of ``order`` (keys), then drop the ``.partial``."""
        self.close()
        missing = [k for k in order if k not in self.rows]
        if missing:
            raise RuntimeError(f"PartialCsv.commit: rows {missing} were never added")
        with atomic_write(self.path, newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(self.header)
            writer.writerows(self.rows[k] for k in order)
        os.unlink(self.partial)

    def __enter__(self) -> PartialCsv:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
