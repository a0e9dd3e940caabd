"""Shared plumbing of the commands: numbers and their ranges, output paths, stdout, CSV."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .. import validation
from ..errors import InvalidInput
from ..fileio import atomic_write, check_output_path, csv_cell, same_file
from ..limits import RANGES, Range, check, check_int
from ..params import PRESETS, PlantParams, preset
from ..names import abbreviation
from ..plantfile import load_plant
from ..results import to_jsonable
from . import _signals

__all__ = [
    "CliError",
    "StdoutError",
    "fail",
    "fail_batch",
    "finite_float",
    "positive_float",
    "nonnegative_float",
    "number",
    "add_number",
    "add_common",
    "plant_from_args",
    "emit",
    "write_stdout",
    "flush_stdout",
    "silence_stdout",
    "format_table",
    "read_csv",
    "write_csv",
    "check_outputs",
    "check_forces",
    "require_finite",
    "log",
]


class CliError(Exception):
    """A command-line error with its exit code (2 bad input, 3 not solved)."""

    def __init__(self, message: str, exit_code: int = 2, status: str | None = None) -> None:
        super().__init__(message)
        self.exit_code = exit_code
        self.status = status


class StdoutError(Exception):
    """Standard output cannot be written (a full disk, an I/O error; a closed pipe is a BrokenPipeError)."""


# --- stdout: one JSON object at most, flushed as it is written --------------------------------------------

_stdout_used = False


def write_stdout(text: str) -> None:
    """Write ``text`` and a newline to stdout and flush it, unless a signal arrived meanwhile.

    Raises
    ------
    BrokenPipeError
        The reader went away (the caller exits quietly).
    StdoutError
        Any other write error.
    """
    global _stdout_used
    _signals.check()
    _stdout_used = True  # even a failed write counts: never a second object after it
    if sys.stdout is None:
        raise StdoutError("cannot write to stdout: it is closed")
    try:
        sys.stdout.write(text + "\n")
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise StdoutError(f"cannot write to stdout: {exc.strerror or exc}") from None
    flush_stdout()


def flush_stdout() -> None:
    """Flush stdout; the errors as in :func:`write_stdout`."""
    if sys.stdout is None:
        return
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise StdoutError(f"cannot write to stdout: {exc.strerror or exc}") from None


def reset_stdout() -> None:
    global _stdout_used
    _stdout_used = False


def silence_stdout() -> None:
    """Point stdout at the null device, so that the interpreter's last flush cannot fail after a write error."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, fd)
    finally:
        os.close(null)


def log(message: str) -> None:
    """Logs and progress go to stderr (and nowhere when stderr is closed)."""
    if sys.stderr is None:
        return
    try:
        print(message, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def fail(message: str, code: int, args: argparse.Namespace | None = None, *,
         status: str | None = None, result: Any = None) -> int:
    """Print a one-line error on stderr (and a JSON error object with ``--json``, unless stdout was used)."""
    command = getattr(args, "command", None) or ""
    first_line = str(message).strip().splitlines()[0] if str(message).strip() else "error"
    log(f"eyecontrol {command}: error: {first_line}".replace("  ", " "))
    if args is not None and getattr(args, "json", False) and not _stdout_used:
        payload: dict[str, Any] = {"error": first_line, "exit_code": code, "status": status,
                                   "converged": False}
        if result is not None:
            payload["last_iterate"] = result.to_dict() if hasattr(result, "to_dict") else result
        write_stdout(json.dumps(to_jsonable(payload)))
    return code


def fail_batch(args: argparse.Namespace, error: Any, bad_lines: Sequence[int], payload: dict[str, Any]) -> int:
    """The exit of a batch with failed rows (every row already written with its status): name the first line."""
    shown = ", ".join(map(str, bad_lines[:10])) + (" ..." if len(bad_lines) > 10 else "")
    written = f"; every row is written to {args.output} with its status" if args.output else ""
    return fail(f"{args.input}: line {bad_lines[0]}: {error} ({len(bad_lines)} failing row(s): line(s) {shown})"
                f"{written}", error.exit_code, args, status=error.status, result=payload)


def emit(args: argparse.Namespace, payload: dict[str, Any], table: str) -> None:
    """Write ``payload`` as JSON with ``--json``, else the readable ``table``."""
    write_stdout(json.dumps(to_jsonable(payload)) if getattr(args, "json", False) else table)


# --- numbers -----------------------------------------------------------------------------------------------

def finite_float(text: str) -> float:
    """argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0 (prefer :func:`number`, which also bounds it)."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def nonnegative_float(text: str) -> float:
    """argparse type: a finite number >= 0 (prefer :func:`number`, which also bounds it)."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative number, got {text!r}")
    return value


def number(limit: str, *, integer: bool = False, rng: Range | None = None) -> Callable[[str], float | int]:
    """argparse type: a number inside ``limits.RANGES[limit]`` (or ``rng``), checked as it is parsed."""
    def parse(text: str) -> float | int:
        if integer:
            try:
                value: float | int = int(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        else:
            value = finite_float(text)
        try:
            return check_int(limit, value, "value") if integer else check(limit, value, "value", rng=rng)
        except InvalidInput as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    parse.__name__ = limit
    return parse


def add_number(parser: Any, *flags: str, limit: str, help: str, integer: bool = False,
               rng: Range | None = None, **kwargs: Any) -> None:
    """``parser.add_argument`` for a number checked against its range, which the help text states."""
    r = rng if rng is not None else RANGES[limit]
    parser.add_argument(*flags, type=number(limit, integer=integer, rng=rng),
                        help=f"{help}; range {r.describe()}", **kwargs)


def add_common(parser: argparse.ArgumentParser, default_preset: str | None = "paper",
               default_text: str | None = None) -> None:
    """``--json``, ``--preset`` and ``--plant`` for every command.

    ``default_preset=None`` leaves the preset to the command (``default_text`` says which it takes).
    """
    parser.add_argument("--json", action="store_true", help="write one JSON object to stdout")
    parser.add_argument("--preset", default=default_preset, choices=sorted(PRESETS),
                        help="plant parameters: paper (the paper's four recti, r = 11 mm), text (r = 12 mm) or "
                             f"upat (the six muscles of the UPAT eye model); default {default_text or default_preset}")
    parser.add_argument("--plant", metavar="FILE", default=None,
                        help="a plant file (TOML or JSON, as 'eyecontrol plant show' writes it); overrides --preset")


def plant_from_args(args: argparse.Namespace, *, any_plant: bool = False) -> PlantParams:
    """The plant of ``--plant FILE`` or ``--preset``.

    Commands that are not yet built for any muscle set (``any_plant=False``)
    refuse a plant other than the paper's four recti with exit 2, rather than
    drop muscles.
    """
    path = getattr(args, "plant", None)
    params = load_plant(path) if path else preset(getattr(args, "preset", "paper"))
    if not any_plant and not params.is_paper_set:
        which = f"the plant file {path!r}" if path else f"--preset {args.preset}"
        raise CliError(f"{getattr(args, 'command', 'this command')} works with the paper's four recti only; "
                       f"{which} has {params.n_muscles} muscles ({', '.join(params.muscles)}) on {params.path!r} "
                       "paths")
    return params


def plant_label(args: argparse.Namespace) -> str:
    """How results name their plant: the preset, or ``file:PATH``."""
    path = getattr(args, "plant", None)
    return f"file:{path}" if path else getattr(args, "preset", "paper")


def check_forces(values: Sequence[float], what: str = "--forces", params: PlantParams | None = None) -> np.ndarray:
    """One force [N] per muscle of ``params`` (the paper's four by default): the count here, every other rule
    the API's (:func:`eyecontrol.validation.check_forces`)."""
    n = 4 if params is None else params.n_muscles
    if len(values) != n:
        names = "lateral superior medial inferior" if params is None or params.is_paper_set else \
            " ".join(abbreviation(m) for m in params.muscles)
        raise CliError(f"{what} needs {n} forces ({names}) in N, got {len(values)}")
    return validation.check_forces(values, what, params)


def require_finite(what: str, value: Any) -> None:
    """Exit 3 rather than report success when a result holds a non-finite number."""
    if not np.all(np.isfinite(np.asarray(value, dtype=float))):
        raise CliError(f"{what} is not finite; no trustworthy result", exit_code=3, status="non_finite")


# --- files -------------------------------------------------------------------------------------------------

def check_outputs(outputs: Mapping[str, str | None], inputs: Mapping[str, str | None] | None = None,
                  plots: Sequence[str] = ("--plot",)) -> None:
    """Every output path writable, none an input or another output, every plot of a known format.

    Called before any work, so that a typo costs no solve.
    """
    given = [(flag, path) for flag, path in outputs.items() if path]
    for i, (flag, path) in enumerate(given):
        check_output_path(path, flag, inputs)
        if flag in plots:
            from ..plots._save import plot_format

            plot_format(path)
        for other, path2 in given[:i]:
            if same_file(path, path2):
                raise CliError(f"{other} and {flag} name the same file {path}; give each its own")


def read_csv(path: str, columns: Sequence[str], *, with_lines: bool = False) -> Any:
    """Read the named numeric ``columns`` of a CSV file, shape (rows, len(columns)).

    With ``with_lines``, also return each row's line number in the file (blank
    lines are skipped, so later messages must use these, not row indices).

    The file is UTF-8, with or without a byte-order mark.  Every problem is a
    :class:`CliError` that names the file and the line: a missing file, a byte
    that is not UTF-8, missing or duplicated columns, a short row, an
    unparsable or non-finite number.
    """
    try:
        with open(path, "rb") as handle:
            raw = handle.read()
    except OSError as exc:
        raise CliError(f"cannot read {path}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise CliError(f"{path}: line {line}: byte 0x{raw[exc.start]:02x} is not UTF-8; "
                       "save the file as UTF-8") from None
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        rows, lines = _read_rows(path, reader, columns)
    except csv.Error as exc:
        raise CliError(f"{path}: line {reader.line_num}: {exc}") from None
    if not rows:
        raise CliError(f"{path}: no data rows after the header")
    data = np.array(rows, dtype=float)
    return (data, np.array(lines)) if with_lines else data


def _read_rows(path: str, reader: Any, columns: Sequence[str]) -> tuple[list[list[float]], list[int]]:
    header = next(reader, None)
    if header is None:
        raise CliError(f"{path}: the file is empty; expected a header {','.join(columns)}")
    header = [h.strip() for h in header]
    seen: set[str] = set()
    for name in header:
        if name and name in seen:
            raise CliError(f"{path}: line 1: column {name!r} appears more than once; keep one copy")
        seen.add(name)
    missing = [c for c in columns if c not in header]
    if missing:
        raise CliError(f"{path}: line 1: missing column(s) {','.join(missing)}; "
                       f"expected a header with {','.join(columns)}, got {','.join(header)}")
    index = [header.index(c) for c in columns]
    rows, lines = [], []
    for row in reader:
        line = reader.line_num
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise CliError(f"{path}: line {line}: expected {len(header)} fields, got {len(row)}")
        values = []
        for i, name in zip(index, columns):
            text = row[i].strip()
            try:
                value = float(text)
            except ValueError:
                raise CliError(f"{path}: line {line}: {name} is not a number: {text!r}") from None
            if not math.isfinite(value):
                raise CliError(f"{path}: line {line}: {name} must be finite, got {text!r}")
            values.append(value)
        rows.append(values)
        lines.append(line)
    return rows, lines


def write_csv(path: str, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """Write a CSV table atomically (a temporary file renamed over ``path``); a write error exits 2."""
    _signals.check()
    try:
        with atomic_write(path, newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(header)
            writer.writerows([csv_cell(v) for v in row] for row in rows)
            _signals.check()
    except OSError as exc:
        raise CliError(f"cannot write {path}: {exc.strerror or exc}") from None


def _fmt(value: Any) -> str:
    if isinstance(value, (float, np.floating)):
        return f"{value:.6g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.3e}"
    return str(value)


def format_table(headers: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A plain aligned text table."""
    cells = [list(map(str, headers))] + [[_fmt(v) for v in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
