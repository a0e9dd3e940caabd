"""``eyecontrol compare-costs``: every saccade cost side by side over a range of amplitudes, on the sweep runner.

Each cost and amplitude is one case of :mod:`eyecontrol.sweep`
(:func:`eyecontrol.saccade.compare_costs.compare_costs_task`): with ``--workers N`` the saccades
run in N local processes, with ``--dask`` on a Dask cluster; with ``--csv`` the rows stream to
``<csv>.partial`` and a rerun with the same settings resumes.  A saccade that fails keeps its row,
with its status, and the command exits 3.
"""

from __future__ import annotations

import argparse

import numpy as np

from ..saccade import saccade_endpoints
from ..saccade.compare_costs import compare_costs_task, noise_model
from ..saccade.costs import COSTS, FIXATION_S, NOISE_CONSTANT
from ..saccade.sweep import SaccadeSweep
from ..sweep import Outcome
from ._common import add_common, add_number, check_outputs, format_table, plant_from_args
from ._sweep import add_sweep_options, finish, run_cases
from .saccade import MUSCLE_CHOICES, MUSCLE_HELP

DEFAULT_AMPLITUDES_DEG = (2.0, 5.0, 10.0, 20.0, 30.0, 40.0)
TABLE = ("cost", "amplitude_deg", "duration_s", "duration_error", "peak_velocity_deg_s", "acceleration_fraction",
         "n_peaks", "jerk_index", "arrival_deceleration", "landing_speed", "pulse_ratio", "antagonist_pulse_ratio",
         "braking_ratio", "zigzag", "endpoint_sd_deg", "status")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare-costs", help="every saccade cost side by side over amplitudes",
                       description="The main sequence of every cost (effort, min-variance, min-variance+time, "
                       "min-jerk), each saccade measured: duration against 2.2 A + 21 ms, peak velocity, "
                       "acceleration fraction, the velocity profile's peaks and largest jump in acceleration, the "
                       "speed 5 % before the end (the landing), the agonist's pulse and the antagonist's silence "
                       "and braking, drive zig-zag, and the endpoint SD under one noise model. Horizontal saccades "
                       "(direction 90 deg) by default, as the human data. With --csv, finished rows are kept in "
                       "<csv>.partial until the sweep is done, and a rerun with the same settings resumes from it.")
    add_number(p, "--amplitudes", limit="amplitude", nargs="+", default=list(DEFAULT_AMPLITUDES_DEG), metavar="A",
               help="amplitudes [deg] (default 2 5 10 20 30 40)")
    p.add_argument("--costs", nargs="+", choices=list(COSTS), default=list(COSTS), metavar="NAME",
                   help=f"the costs to compare (default all: {', '.join(COSTS)})")
    add_number(p, "--direction", limit="alpha", default=90.0,
               help="angle alpha [deg] of the Listing-plane direction (eq. 41); default 90 (horizontal)")
    add_number(p, "--intervals", limit="intervals", integer=True, default=50, help="control intervals (default 50)")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_CHOICES, help=MUSCLE_HELP)
    add_number(p, "--noise-constant", limit="noise_constant", default=NOISE_CONSTANT, metavar="K",
               help=f"noise constant k [s^0.5] of the variance costs and of endpoint_sd_deg (default "
               f"{NOISE_CONSTANT:g})")
    add_number(p, "--fixation-period", limit="fixation_period", default=FIXATION_S, metavar="S",
               help=f"post-saccadic period [s] of the variance (default {FIXATION_S:g})")
    p.add_argument("--csv", metavar="PATH", help="write one row per cost and amplitude (streamed to PATH.partial)")
    p.add_argument("--plot", metavar="PATH", help="write one row of panels per cost: normalised velocity "
                   "profiles, duration and peak velocity against human data")
    add_sweep_options(p)
    add_common(p)
    p.set_defaults(func=run)


def _describe(outcome: Outcome) -> str:
    return f"{outcome.case['cost']} {outcome.case['amplitude_deg']:g} deg"


def run(args: argparse.Namespace) -> int:
    amplitudes = [float(a) for a in args.amplitudes]
    for a in amplitudes:  # every target, before the first solve
        saccade_endpoints(np.radians(a), np.radians(args.direction))
    check_outputs({"--csv": args.csv, "--plot": args.plot})
    noise = noise_model(args.noise_constant, args.fixation_period)
    costs = list(dict.fromkeys(args.costs))
    settings = {"command": "compare-costs", "direction_deg": args.direction, "intervals": args.intervals,
                "muscle": args.muscle, "preset": args.preset, **noise}
    task = compare_costs_task(SaccadeSweep(plant_from_args(args), args.muscle, args.intervals, args.direction,
                                           cost_weights=tuple(noise.items())))
    cases = [{"cost": c, "amplitude_deg": a} for c in costs for a in amplitudes]
    result = run_cases(args, task, cases, csv=args.csv, settings=settings, describe=_describe)
    rows = result.as_dicts()
    solved = [row for row, outcome in zip(rows, result.outcomes) if outcome.ok]
    if args.plot and solved:
        from ..plots.saccade import plot_cost_comparison

        plot_cost_comparison(solved, path=args.plot)
    payload = {"costs": costs, "cost_details": {name: task.settings.cost_of({"cost": name}).describe()
                                                for name in costs},
               "direction_deg": args.direction, "intervals": args.intervals, **noise, "rows": rows,
               "status": "ok", "converged": True, "resumed": result.resumed, "build_time_s": result.build_time_s,
               "solve_time_s": result.solve_time_s}
    table = format_table(TABLE, [[row[c] for c in TABLE] for row in rows])
    return finish(args, result, payload, table)
