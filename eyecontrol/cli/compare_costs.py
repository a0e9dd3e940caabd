"""``eyecontrol compare-costs``: every saccade cost side by side over a range of amplitudes."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..saccade.compare_costs import COMPARE_COLUMNS, compare_costs
from ..saccade.costs import COSTS, FIXATION_S, NOISE_CONSTANT, get_cost
from ._common import (add_common, atomic_output, check_writable, emit, finite_float, format_table, plant_from_args,
                      write_csv)
from .saccade import MUSCLE_CHOICES, _intervals

DEFAULT_AMPLITUDES_DEG = (2.0, 5.0, 10.0, 20.0, 30.0, 40.0)
TABLE = ("cost", "amplitude_deg", "duration_s", "duration_error", "peak_velocity_deg_s", "acceleration_fraction",
         "n_peaks", "jerk_index", "arrival_deceleration", "pulse_ratio", "antagonist_pulse_ratio", "braking_ratio",
         "zigzag", "endpoint_sd_deg")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare-costs", help="every saccade cost side by side over amplitudes",
                       description="The main sequence of every cost (effort, min-variance, min-variance+time, "
                       "min-jerk), each saccade measured: duration against 2.2 A + 21 ms, peak velocity, "
                       "acceleration fraction, the velocity profile's peaks and largest jump in acceleration, the "
                       "agonist's pulse and the antagonist's silence and braking, drive zig-zag, and the endpoint "
                       "SD under one noise model. Horizontal saccades (direction 90 deg) by default, as the "
                       "human data.")
    p.add_argument("--amplitudes", nargs="+", type=finite_float, default=list(DEFAULT_AMPLITUDES_DEG),
                   metavar="A", help="amplitudes [deg], each in (0, 40] (default 2 5 10 20 30 40)")
    p.add_argument("--costs", nargs="+", choices=list(COSTS), default=list(COSTS), metavar="NAME",
                   help=f"the costs to compare (default all: {', '.join(COSTS)})")
    p.add_argument("--direction", type=finite_float, default=90.0,
                   help="angle alpha [deg] of the Listing-plane direction (eq. 41); default 90 (horizontal)")
    p.add_argument("--intervals", type=_intervals, default=50, help="control intervals (>= 5, default 50)")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_CHOICES, help="muscle model (default linear)")
    p.add_argument("--noise-constant", type=finite_float, default=NOISE_CONSTANT, metavar="K",
                   help=f"noise constant k [s^0.5] of the variance costs and of endpoint_sd_deg "
                   f"(default {NOISE_CONSTANT:g})")
    p.add_argument("--fixation-period", type=finite_float, default=FIXATION_S, metavar="S",
                   help=f"post-saccadic period [s] of the variance (default {FIXATION_S:g})")
    p.add_argument("--csv", metavar="PATH", help="write one row per cost and amplitude")
    p.add_argument("--plot", metavar="PATH", help="write one row of panels per cost: normalised velocity "
                   "profiles, duration and peak velocity against human data")
    p.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_writable(args.plot)
    check_writable(args.csv)

    def progress(cost: str, i: int, res) -> None:
        if not args.no_progress:
            print(f"compare-costs: {cost} {np.degrees(res.amplitude):g} deg {res.duration_s * 1e3:.1f} ms",
                  file=sys.stderr)

    comp = compare_costs(np.radians(np.asarray(args.amplitudes, dtype=float)), np.radians(args.direction),
                         costs=args.costs, intervals=args.intervals, muscle=args.muscle,
                         params=plant_from_args(args), noise_constant=args.noise_constant,
                         fixation_s=args.fixation_period, progress=progress)
    rows = comp.rows()
    if args.csv:
        write_csv(args.csv, COMPARE_COLUMNS, [[row[c] for c in COMPARE_COLUMNS] for row in rows])
    if args.plot:
        from ..plots.saccade import plot_cost_comparison

        with atomic_output(args.plot) as tmp:
            plot_cost_comparison(comp, path=tmp)
    payload = comp.to_dict()
    payload["cost_details"] = {name: get_cost(name).describe() for name in comp.costs}
    payload["direction_deg"] = args.direction
    payload["intervals"] = args.intervals
    emit(args, payload, format_table(TABLE, [[row[c] for c in TABLE] for row in rows]))
    return 0
