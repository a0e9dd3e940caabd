"""``eyecontrol depth-sequence``: the binocular main sequence (saccades between depth planes), on the sweep runner.

The targets are a grid of version amplitude by vergence change from ``--from``
(:func:`eyecontrol.saccade.depth_grid`), or the points of ``--targets CSV``
(columns ``x_m,y_m,z_m``).  Each target is one case of :mod:`eyecontrol.sweep`
(:mod:`eyecontrol.saccade.depth_sweep`): with ``--workers N`` the saccades run
in N local processes, with ``--dask`` on a Dask cluster.  With ``--csv`` the
rows stream to ``<csv>.partial`` as the saccades finish and the file is renamed
to ``<csv>`` when the sweep is done; a rerun with the same settings resumes from
the ``.partial`` and solves only the targets missing from it.  A saccade that
fails keeps its row, with its status, and the command exits 3.
"""

from __future__ import annotations

import argparse

import numpy as np

from ..saccade import depth_grid
from ..saccade.depth_sequence import target_labels
from ..saccade.depth_sweep import DepthSweep, depth_cases, depth_task
from ..sweep import Outcome
from ._common import CliError, add_common, add_number, check_outputs, finite_float, format_table, read_csv
from ._sweep import add_sweep_options, finish, run_cases
from .saccade import MUSCLE_CHOICES, MUSCLE_HELP, add_binocular_options, head_from_args

SHOWN = ("version_amplitude_deg", "vergence_change_deg", "duration_s", "peak_version_velocity_deg_s",
         "peak_vergence_velocity_deg_s", "status", "iterations")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("depth-sequence", help="binocular saccades over version amplitude and vergence change",
                       description="Free-time binocular saccades from --from to each target, each solved on its "
                       "own: a grid of version amplitudes (--amplitudes, along --direction) by vergence changes "
                       "(--vergence-changes), or the points of --targets CSV (x_m,y_m,z_m). Head frame: x to the "
                       "subject's left, y up, z forward, in metres. With --csv, finished rows are kept in "
                       "<csv>.partial until the sweep is done, and a rerun with the same settings resumes from it.")
    p.add_argument("--from", dest="from_point", nargs=3, type=finite_float, default=[0.0, 0.0, 1.0],
                   metavar=("X", "Y", "Z"), help="the start fixation point [m] (default 0 0 1)")
    add_number(p, "--amplitudes", limit="version_amplitude", nargs="+", metavar="A",
               help="version amplitudes [deg] (default 0 5 10 20 when --targets is not given)")
    add_number(p, "--vergence-changes", limit="vergence_change", nargs="+", default=[0.0], metavar="V",
               help="vergence changes [deg] (positive: converge; default 0)")
    add_number(p, "--direction", limit="alpha", default=0.0,
               help="direction of the version change [deg]: 0 towards the subject's left, 90 up (default 0)")
    p.add_argument("--targets", metavar="CSV", help="target points, columns x_m,y_m,z_m (instead of the grid)")
    add_number(p, "--intervals", limit="intervals", integer=True, default=100, help="control intervals (default 100)")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_CHOICES, help=MUSCLE_HELP)
    add_binocular_options(p)
    p.add_argument("--csv", metavar="PATH", help="write one row per target (streamed to PATH.partial)")
    p.add_argument("--plot", metavar="PATH", help="write peak vergence and version velocities against the grid")
    add_sweep_options(p)
    add_common(p)
    p.set_defaults(func=run)


def _describe(outcome: Outcome) -> str:
    c = outcome.case
    return f"{c['version_amplitude_deg']:.3g} deg version, {c['vergence_change_deg']:.3g} deg vergence"


def _targets(args: argparse.Namespace, settings: DepthSweep) -> tuple[np.ndarray, np.ndarray]:
    """The targets (n, 3) [m] and their labels (n, 2) [rad], every one checked before the first solve."""
    if args.targets:
        if args.amplitudes:
            raise CliError("give either --targets or --amplitudes (with --vergence-changes), not both")
        targets = read_csv(args.targets, ["x_m", "y_m", "z_m"])
        labels = target_labels(settings.head, settings.start, targets)
    else:
        amplitudes = args.amplitudes if args.amplitudes else [0.0, 5.0, 10.0, 20.0]
        targets, labels = depth_grid(settings.start, np.radians(amplitudes), np.radians(args.vergence_changes),
                                     settings.head, np.radians(args.direction))
        keep = [i for i, t in enumerate(targets) if not np.allclose(t, settings.start, rtol=0, atol=1e-12)]
        if not keep:
            raise CliError("the grid holds only the start itself: give a non-zero amplitude or vergence change")
        targets, labels = targets[keep], labels[keep]  # the start itself: nothing to plan
    for target in targets:
        settings.endpoints(target)
    return targets, labels


def run(args: argparse.Namespace) -> int:
    check_outputs({"--csv": args.csv, "--plot": args.plot}, {"--targets": args.targets})
    settings = DepthSweep(tuple(args.from_point), head_from_args(args), args.rule, args.pulleys, args.l2_gain,
                          args.intervals, args.muscle)
    targets, labels = _targets(args, settings)
    task = depth_task(settings)
    saved = {"command": "depth-sequence", "start_m": list(settings.start), "rule": settings.rule,
             "pulleys": settings.pulleys, "l2_gain": settings.l2_gain, "ipd_m": settings.head.ipd,
             "intervals": settings.intervals, "muscle": settings.muscle, "preset": args.preset}
    result = run_cases(args, task, depth_cases(targets, labels), csv=args.csv, settings=saved, describe=_describe)
    rows = result.as_dicts()
    solved = [row for row, outcome in zip(rows, result.outcomes) if outcome.ok]
    if args.plot and solved:
        from ..plots.depth_saccade import plot_depth_sequence_rows

        plot_depth_sequence_rows(solved, settings.start, path=args.plot)
    payload = {"start_m": list(settings.start), "rule": settings.rule, "pulleys": settings.pulleys, "rows": rows,
               "iterations": [row["iterations"] for row in rows], "status": "ok", "converged": True,
               "resumed": result.resumed, "build_time_s": result.build_time_s, "solve_time_s": result.solve_time_s}
    return finish(args, result, payload, format_table(list(SHOWN), [[row[c] for c in SHOWN] for row in rows]))
