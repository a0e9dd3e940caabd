"""``eyecontrol main-sequence``: optimal saccades over a range of amplitudes."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..saccade import main_sequence, reference_duration
from ._common import add_common, check_writable, emit, finite_float, format_table, plant_from_args, write_csv
from .saccade import MUSCLE_CHOICES, _intervals, add_cost_options, cost_weights

COLUMNS = ("amplitude_deg", "duration_s", "peak_velocity_deg_s", "acceleration_fraction", "status",
           "iterations", "solve_time_s")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("main-sequence", help="optimal saccades over a range of amplitudes",
                       description="Free-time optimal saccades from primary position, one per amplitude, "
                       "each warm-started from the previous; compares duration with the human main "
                       "sequence D = 2.2 A + 21 ms.")
    p.add_argument("--amplitudes", nargs="+", type=finite_float, required=True, metavar="A",
                   help="amplitudes [deg], each in (0, 40]")
    p.add_argument("--direction", type=finite_float, default=0.0,
                   help="angle alpha [deg] of the Listing-plane direction (eq. 41); default 0")
    p.add_argument("--intervals", type=_intervals, default=100, help="control intervals (>= 5, default 100)")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_CHOICES, help="muscle model (default linear)")
    p.add_argument("--plot", metavar="PATH", help="write duration and peak velocity against amplitude")
    p.add_argument("--csv", metavar="PATH", help="write one row per amplitude")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_cost_options(p)
    add_common(p)
    p.set_defaults(func=run)


def _progress_bar(total: int, enabled: bool):
    """A tqdm bar on stderr when tqdm is installed, else one plain line per saccade."""
    if not enabled:
        return None, lambda: None
    try:
        from tqdm import tqdm
    except ImportError:
        def plain(i: int, res) -> None:
            print(f"main-sequence: {i + 1}/{total} {np.degrees(res.amplitude):g} deg "
                  f"{res.duration_s * 1e3:.1f} ms", file=sys.stderr)
        return plain, lambda: None
    bar = tqdm(total=total, desc="main-sequence", unit="saccade", file=sys.stderr, leave=False)

    def update(i: int, res) -> None:
        bar.set_postfix_str(f"{np.degrees(res.amplitude):g} deg")
        bar.update(1)
    return update, bar.close


def run(args: argparse.Namespace) -> int:
    check_writable(args.plot)
    check_writable(args.csv)
    amps = np.radians(np.asarray(args.amplitudes, dtype=float))
    weights = cost_weights(args)
    update, close = _progress_bar(len(amps), not args.no_progress)
    try:
        res = main_sequence(amps, np.radians(args.direction), intervals=args.intervals, muscle=args.muscle,
                            params=plant_from_args(args), progress=update, cost=args.cost, weights=weights)
    finally:
        close()
    rows = res.rows()
    for row, a in zip(rows, res.amplitudes):
        row["reference_duration_s"] = float(reference_duration(a))
    if args.csv:
        write_csv(args.csv, list(COLUMNS) + ["reference_duration_s"],
                  [[row[c] for c in COLUMNS] + [row["reference_duration_s"]] for row in rows])
    if args.plot:
        from ..plots.saccade import plot_main_sequence

        plot_main_sequence(res, path=args.plot)
    payload = {"direction_deg": args.direction, "cost": args.cost, "rows": rows, "status": res.status,
               "converged": res.converged, "build_time_s": res.build_time_s, "solve_time_s": res.solve_time_s}
    table = format_table(list(COLUMNS) + ["reference_duration_s"],
                         [[row[c] for c in COLUMNS] + [row["reference_duration_s"]] for row in rows])
    emit(args, payload, table)
    return 0
