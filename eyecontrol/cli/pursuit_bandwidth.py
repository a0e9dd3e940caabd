"""``eyecontrol pursuit-bandwidth``: peak drive against frequency of a sinusoidal pursuit, and where it breaks."""

from __future__ import annotations

import argparse
import math

from ..pursuit import bandwidth
from ._common import add_common, check_outputs, emit, finite_float, format_table, plant_from_args, write_csv
from .pursuit import add_muscle_options, muscle_options

COLUMNS = ("frequency_hz", "peak_drive_N", "min_drive_N", "peak_force_N", "feasible")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("pursuit-bandwidth", help="peak drive against frequency of a sinusoidal pursuit",
                       description="For a sinusoid of --amplitude at each of --frequencies, the dynamic inverse "
                       "over one period: the peak drive, the least drive and the peak tension, whether the drives "
                       "stay within [0, N_max], and (by bisection) the highest frequency that keeps them there.")
    p.add_argument("--amplitude", type=finite_float, default=10.0, metavar="DEG", help="amplitude [deg] (default 10)")
    p.add_argument("--frequencies", nargs="+", type=finite_float, required=True, metavar="HZ",
                   help="frequencies [Hz], each > 0")
    p.add_argument("--direction", type=finite_float, default=90.0, metavar="DEG",
                   help="alpha of the Listing axis [deg]; 90 (default) is horizontal")
    add_muscle_options(p)
    p.add_argument("--plot", metavar="PATH", help="write the drives and tensions against frequency")
    p.add_argument("--csv", metavar="PATH", help="write one row per frequency")
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_outputs({"--plot": args.plot, "--csv": args.csv})
    res = bandwidth(math.radians(args.amplitude), args.frequencies, math.radians(args.direction),
                    plant_from_args(args), **muscle_options(args))
    rows = res.rows()
    if args.csv:
        write_csv(args.csv, list(COLUMNS), [[row[c] for c in COLUMNS] for row in rows])
    if args.plot:
        from ..plots.pursuit import plot_bandwidth

        plot_bandwidth(res, path=args.plot)
    payload = {"amplitude_deg": args.amplitude, "direction_deg": args.direction, "muscle": res.muscle,
               "drive_max_N": res.drive_max, "max_frequency_hz": res.max_frequency, "rows": rows,
               "status": res.status, "converged": res.converged}
    table = format_table(list(COLUMNS), [[row[c] for c in COLUMNS] for row in rows])
    limit = ("the drives stay within bounds at every frequency swept" if res.max_frequency is None and all(res.feasible)
             else "the drives break their bounds at every frequency swept" if res.max_frequency is None
             else f"highest frequency within the drive bounds: {res.max_frequency:.4g} Hz")
    emit(args, payload, f"{table}\n{limit}")
    return 0
