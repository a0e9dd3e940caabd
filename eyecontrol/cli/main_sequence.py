"""``eyecontrol main-sequence``: optimal saccades over a range of amplitudes, on the sweep runner.

Each amplitude is one case of :mod:`eyecontrol.sweep` (:mod:`eyecontrol.saccade.sweep`): with
``--workers N`` the saccades run in N local processes, with ``--dask`` on a Dask cluster.  With
``--csv`` the rows stream to ``<csv>.partial`` as the saccades finish and the file is renamed to
``<csv>`` when the sweep is done; a rerun with the same settings resumes from the ``.partial`` and
solves only the amplitudes missing from it.  A saccade that fails keeps its row, with its status,
and the command exits 3.  Any plant: ``--preset upat`` (six muscles) holds Listing's law in
flight (:mod:`eyecontrol.saccade.ocp`).
"""

from __future__ import annotations

import argparse

import numpy as np

from ..saccade import saccade_endpoints
from ..saccade.costs import get_cost
from ..saccade.sweep import SaccadeSweep, saccade_task
from ..sweep import Outcome
from ._common import add_common, add_number, check_outputs, format_table, plant_from_args
from ._sweep import add_sweep_options, finish, run_cases
from .saccade import add_saccade_options, cost_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("main-sequence", help="optimal saccades over a range of amplitudes",
                       description="Optimal saccades from primary position, one per amplitude, each solved "
                       "on its own (free time; min-variance and min-jerk at the human duration); compares "
                       "duration with the human main sequence D = 2.2 A + 21 ms. With --csv, finished rows are kept in <csv>.partial until the "
                       "sweep is done, and a rerun with the same settings resumes from it.")
    add_number(p, "--amplitudes", limit="amplitude", nargs="+", required=True, metavar="A", help="amplitudes [deg]")
    add_saccade_options(p)
    p.add_argument("--plot", metavar="PATH", help="write duration and peak velocity against amplitude")
    p.add_argument("--csv", metavar="PATH", help="write one row per amplitude (streamed to PATH.partial)")
    add_sweep_options(p)
    add_common(p)
    p.set_defaults(func=run)


def _describe(outcome: Outcome) -> str:
    return f"{outcome.case['amplitude_deg']:g} deg"


def run(args: argparse.Namespace) -> int:
    amplitudes = [float(a) for a in args.amplitudes]
    for a in amplitudes:  # every target, before the first solve
        saccade_endpoints(np.radians(a), np.radians(args.direction))
    check_outputs({"--csv": args.csv, "--plot": args.plot})
    cost = cost_from_args(args)
    settings = {"command": "main-sequence", "direction_deg": args.direction, "intervals": args.intervals,
                "muscle": args.muscle, "preset": args.preset}
    if cost != get_cost():  # the default cost's partial files stay those of every earlier build
        settings.update({"cost": cost.name, "cost_parameters": dict(cost.values)})
    params = plant_from_args(args, any_plant=True)
    if getattr(args, "plant", None):  # a plant file: its parameters, so that another plant's rows are never resumed
        settings["plant_parameters"] = repr(params)
    # the parameters given, not the defaults: a default calibrated per plant (the effort's time weight for a plant
    # other than the paper's, eyecontrol.saccade.solve.plant_time_weight) is then calibrated in each worker
    given = tuple(sorted((k, cost.values[k]) for k in cost.given))
    task = saccade_task(SaccadeSweep(params, args.muscle, args.intervals, args.direction, cost.name, given))
    result = run_cases(args, task, [{"amplitude_deg": a} for a in amplitudes], csv=args.csv, settings=settings,
                       describe=_describe)
    rows = result.rows
    solved = [row for row, outcome in zip(rows, result.outcomes) if outcome.ok]
    if args.plot and solved:
        from ..plots.saccade import plot_main_sequence_rows

        plot_main_sequence_rows(*np.array([row[:3] for row in solved], dtype=float).T, path=args.plot)
    payload = {"direction_deg": args.direction, "cost": cost.name, "rows": result.as_dicts(), "status": "ok",
               "converged": True, "resumed": result.resumed, "build_time_s": result.build_time_s,
               "solve_time_s": result.solve_time_s}
    return finish(args, result, payload, format_table(list(task.columns), rows))
