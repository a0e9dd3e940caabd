"""``eyecontrol pursuit-bandwidth``: peak drive against frequency of a sinusoidal pursuit, and where it breaks.

Each frequency is one case of :mod:`eyecontrol.sweep`
(:mod:`eyecontrol.pursuit.bandwidth_sweep`), with the options of every sweep
(``--workers``, ``--dask``, ``--scheduler``; with ``--csv``, rows streamed to
``<csv>.partial`` and a rerun resuming from it).  A frequency whose tensions
leave ``[--fmin, --fmax]`` keeps its row with its status, and the command
exits 3.  The bisection for the highest frequency within the drive bounds then
runs here, between the solved frequencies.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..pursuit import BandwidthResult
from ..pursuit.bandwidth import max_frequency
from ..pursuit.bandwidth_sweep import BandwidthSweep, bandwidth_task
from ..sweep import Outcome
from ._common import add_common, add_number, check_outputs, format_table, plant_from_args
from ._sweep import add_sweep_options, finish, run_cases
from .pursuit import add_muscle_options, muscle_options

SHOWN = ("frequency_hz", "peak_drive_N", "min_drive_N", "peak_force_N", "feasible", "status")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("pursuit-bandwidth", help="peak drive against frequency of a sinusoidal pursuit",
                       description="For a sinusoid of --amplitude at each of --frequencies, the dynamic inverse "
                       "over one period: the peak drive, the least drive and the peak tension, whether the drives "
                       "stay within [0, N_max], and (by bisection) the highest frequency that keeps them there. "
                       "With --csv, finished rows are kept in <csv>.partial until the sweep is done, and a rerun "
                       "with the same settings resumes from it.")
    add_number(p, "--amplitude", limit="pursuit_amplitude", default=10.0, metavar="DEG",
               help="amplitude [deg] (default 10)")
    add_number(p, "--frequencies", limit="frequency", nargs="+", required=True, metavar="HZ", help="frequencies [Hz]")
    add_number(p, "--direction", limit="alpha", default=90.0, metavar="DEG",
               help="alpha of the Listing axis [deg]; 90 (default) is horizontal")
    add_muscle_options(p)
    p.add_argument("--plot", metavar="PATH", help="write the drives and tensions against frequency")
    p.add_argument("--csv", metavar="PATH", help="write one row per frequency (streamed to PATH.partial)")
    add_sweep_options(p)
    add_common(p)
    p.set_defaults(func=run)


def _describe(outcome: Outcome) -> str:
    return f"{outcome.case['frequency_hz']:g} Hz"


def _clean(row: dict[str, Any]) -> dict[str, Any]:
    """A row as JSON shows it: ``feasible`` a bool (a resumed row reads it back as text), no empty violation."""
    feasible = row["feasible"]
    row["feasible"] = feasible in (True, "True") if isinstance(feasible, (bool, str)) else None
    row["violation"] = row["violation"] if isinstance(row["violation"], str) and row["violation"] else None
    return row


def run(args: argparse.Namespace) -> int:
    frequencies = sorted(set(args.frequencies))
    check_outputs({"--plot": args.plot, "--csv": args.csv})
    options = muscle_options(args)
    settings = BandwidthSweep(math.radians(args.amplitude), math.radians(args.direction), plant_from_args(args, any_plant=True),
                              **options)
    saved = {"command": "pursuit-bandwidth", "amplitude_deg": args.amplitude, "direction_deg": args.direction,
             "preset": args.preset, **{k: v if math.isfinite(v) else None for k, v in options.items()
                                       if k != "muscle"}, "muscle": args.muscle}
    result = run_cases(args, bandwidth_task(settings), [{"frequency_hz": f} for f in frequencies], csv=args.csv,
                       settings=saved, describe=_describe)
    rows = [_clean(row) for row in result.as_dicts()]
    solved = [row for row, outcome in zip(rows, result.outcomes) if outcome.ok]
    f = np.array([row["frequency_hz"] for row in solved], dtype=float)
    feasible = np.array([row["feasible"] for row in solved], dtype=bool)
    best, width = max_frequency(settings.amplitude, f, feasible, settings.direction, settings.params, options)
    if args.plot and solved:
        from ..plots.pursuit import plot_bandwidth

        plot_bandwidth(BandwidthResult(
            status="ok", converged=True, solver="exact", residual=width, amplitude=settings.amplitude,
            direction=settings.direction, frequencies=f, feasible=feasible,
            **{k: np.array([row[c] for row in solved], dtype=float)
               for k, c in (("peak_drive", "peak_drive_N"), ("min_drive", "min_drive_N"),
                            ("peak_force", "peak_force_N"))},
            violations=[row["violation"] for row in solved], max_frequency=best, muscle=args.muscle,
            drive_max=settings.drive_max), path=args.plot)
    payload = {"amplitude_deg": args.amplitude, "direction_deg": args.direction, "muscle": args.muscle,
               "drive_max_N": settings.drive_max, "max_frequency_hz": best, "rows": rows, "status": "ok",
               "converged": True, "resumed": result.resumed}
    table = format_table(list(SHOWN), [[row[c] for c in SHOWN] for row in rows])
    limit = ("the drives stay within bounds at every frequency solved" if best is None and feasible.all()
             else "the drives break their bounds at every frequency solved" if best is None
             else f"highest frequency within the drive bounds: {best:.4g} Hz")
    return finish(args, result, payload, f"{table}\n{limit}")
