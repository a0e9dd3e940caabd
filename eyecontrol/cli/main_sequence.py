"""``eyecontrol main-sequence``: optimal saccades over a range of amplitudes.

With ``--csv`` the rows stream to ``<csv>.partial`` as the saccades finish and
the file is renamed to ``<csv>`` when the sweep is done; a rerun with the same
settings resumes from the ``.partial`` and solves only the amplitudes missing
from it (:class:`eyecontrol.fileio.PartialCsv`).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from ..errors import EyeControlError
from ..fileio import PartialCsv
from ..saccade import main_sequence, reference_duration, saccade_endpoints
from ._common import (
    add_common,
    add_number,
    check_outputs,
    emit,
    fail,
    format_table,
    log,
    plant_from_args,
    require_finite,
)
from . import _signals
from .saccade import THREADS, add_saccade_options

COLUMNS = ("amplitude_deg", "duration_s", "peak_velocity_deg_s", "acceleration_fraction", "status",
           "iterations", "solve_time_s", "reference_duration_s")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("main-sequence", help="optimal saccades over a range of amplitudes",
                       description="Free-time optimal saccades from primary position, one per amplitude, "
                       "each warm-started from the previous; compares duration with the human main "
                       "sequence D = 2.2 A + 21 ms. With --csv, finished rows are kept in <csv>.partial "
                       "until the sweep is done, and a rerun with the same settings resumes from it.")
    add_number(p, "--amplitudes", limit="amplitude", nargs="+", required=True, metavar="A", help="amplitudes [deg]")
    add_saccade_options(p)
    p.add_argument("--plot", metavar="PATH", help="write duration and peak velocity against amplitude")
    p.add_argument("--csv", metavar="PATH", help="write one row per amplitude (streamed to PATH.partial)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_common(p)
    p.set_defaults(func=run)


def _progress_bar(total: int, enabled: bool):
    """A tqdm bar on stderr when tqdm is installed, else one plain line per saccade."""
    if not enabled:
        return lambda i, res: None, lambda: None
    try:
        from tqdm import tqdm
    except ImportError:
        def plain(i: int, res) -> None:
            log(f"main-sequence: {i + 1}/{total} {np.degrees(res.amplitude):g} deg {res.duration_s * 1e3:.1f} ms")
        return plain, lambda: None
    bar = tqdm(total=total, desc="main-sequence", unit="saccade", file=sys.stderr, leave=False)

    def update(i: int, res) -> None:
        bar.set_postfix_str(f"{np.degrees(res.amplitude):g} deg")
        bar.update(1)
    return update, bar.close


def _row(amplitude_deg: float, res) -> list[Any]:
    return [amplitude_deg, res.duration_s, float(np.degrees(res.peak_velocity)), res.acceleration_fraction,
            res.status, res.iterations, res.solve_time_s, float(reference_duration(np.radians(amplitude_deg)))]


def _typed(cell: str) -> Any:
    """A cell read back from a ``.partial``: int, float or text."""
    for kind in (int, float):
        try:
            return kind(cell)
        except ValueError:
            pass
    return cell


def run(args: argparse.Namespace) -> int:
    amplitudes = [float(a) for a in args.amplitudes]
    for a in amplitudes:  # every target, before the first solve
        saccade_endpoints(np.radians(a), np.radians(args.direction))
    check_outputs({"--csv": args.csv, "--plot": args.plot})
    settings = {"command": "main-sequence", "direction_deg": args.direction, "intervals": args.intervals,
                "muscle": args.muscle, "preset": args.preset}
    sweep = PartialCsv(args.csv, COLUMNS, ("amplitude_deg",), settings) if args.csv else None
    done = sweep.resume() if sweep else {}
    keys = [PartialCsv.key([a]) for a in amplitudes]
    todo = list(dict.fromkeys(a for a, k in zip(amplitudes, keys) if k not in done))
    if sweep and len(todo) < len(set(keys)):
        log(f"main-sequence: resuming from {sweep.partial}: {len(set(keys)) - len(todo)} of {len(set(keys))} "
            "amplitudes done")
    rows: dict[tuple[str, ...], list[Any]] = {k: [_typed(c) for c in done[k]] for k in keys if k in done}
    by_radians = {float(np.radians(a)): a for a in todo}
    update, close = _progress_bar(len(todo), not args.no_progress)

    def finished(i: int, res) -> None:
        row = _row(by_radians[float(res.amplitude)], res)
        if sweep:
            sweep.add(row)
        rows[PartialCsv.key(row[:1])] = row
        update(i, res)

    res = None
    try:
        if todo:
            res = main_sequence(np.radians(todo), np.radians(args.direction), intervals=args.intervals,
                                muscle=args.muscle, params=plant_from_args(args), threads=THREADS,
                                progress=finished)
    except EyeControlError as exc:
        kept = f"; the finished rows are kept in {sweep.partial}: rerun to resume" if sweep else ""
        return fail(f"{exc}{kept}", exc.exit_code, args, status=exc.status, result=exc.result)
    finally:
        close()
        if sweep:
            sweep.close()
    table_rows = [rows[k] for k in keys]
    for row in table_rows:
        require_finite(f"the saccade of {row[0]} deg", row[1:4])
    _signals.check()
    if sweep:
        sweep.commit(keys)
    if args.plot:
        from ..plots.saccade import plot_main_sequence_rows

        columns = np.array([row[:3] for row in table_rows], dtype=float).T
        plot_main_sequence_rows(*columns, path=args.plot)
    payload = {"direction_deg": args.direction, "rows": [dict(zip(COLUMNS, row)) for row in table_rows],
               "status": "ok", "converged": True, "resumed": len(set(keys)) - len(todo),
               "build_time_s": res.build_time_s if res else 0.0, "solve_time_s": res.solve_time_s if res else 0.0}
    emit(args, payload, format_table(list(COLUMNS), table_rows))
    return 0
