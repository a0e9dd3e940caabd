"""``eyecontrol depth-sequence``: the binocular main sequence (saccades between depth planes).

The targets are a grid of version amplitude by vergence change from ``--from``
(:func:`eyecontrol.saccade.depth_grid`), or the points of ``--targets CSV``
(columns ``x_m,y_m,z_m``).  With ``--csv`` the rows stream to ``<csv>.partial``
as the saccades finish, and the file is renamed to ``<csv>`` when the sweep is
done; a failed sweep leaves its finished rows in the ``.partial``.
"""

from __future__ import annotations

import argparse
import csv
import os

import numpy as np

from ..errors import EyeControlError
from ..saccade import depth_grid, depth_sequence
from ..saccade.depth_sequence import COLUMNS, row_of
from ._common import CliError, add_common, add_number, check_writable, emit, finite_float, format_table, read_csv
from ._progress import progress_bar
from .saccade import MUSCLE_CHOICES, add_binocular_options, head_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("depth-sequence", help="binocular saccades over version amplitude and vergence change",
                       description="Free-time binocular saccades from --from to each target: a grid of version "
                       "amplitudes (--amplitudes, along --direction) by vergence changes (--vergence-changes), "
                       "or the points of --targets CSV (x_m,y_m,z_m). Head frame: x to the subject's left, y up, "
                       "z forward, in metres.")
    p.add_argument("--from", dest="from_point", nargs=3, type=finite_float, default=[0.0, 0.0, 1.0],
                   metavar=("X", "Y", "Z"), help="the start fixation point [m] (default 0 0 1)")
    p.add_argument("--amplitudes", nargs="+", type=finite_float, metavar="A",
                   help="version amplitudes [deg], >= 0 (default 0 5 10 20 when --targets is not given)")
    p.add_argument("--vergence-changes", nargs="+", type=finite_float, default=[0.0], metavar="V",
                   help="vergence changes [deg] (positive: converge; default 0)")
    p.add_argument("--direction", type=finite_float, default=0.0,
                   help="direction of the version change [deg]: 0 towards the subject's left, 90 up (default 0)")
    p.add_argument("--targets", metavar="CSV", help="target points, columns x_m,y_m,z_m (instead of the grid)")
    add_number(p, "--intervals", limit="intervals", integer=True, default=100, help="control intervals (default 100)")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_CHOICES, help="muscle model (default linear)")
    add_binocular_options(p)
    p.add_argument("--csv", metavar="PATH", help="write one row per target (streamed to PATH.partial)")
    p.add_argument("--plot", metavar="PATH", help="write peak vergence and version velocities against the grid")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_common(p)
    p.set_defaults(func=run)


class _Stream:
    """Rows written to ``<path>.partial`` as they finish, renamed over ``path`` by :meth:`commit`."""

    def __init__(self, path: str, header: list[str]) -> None:
        self.path, self.partial = path, path + ".partial"
        self.handle = open(self.partial, "w", newline="")
        self.writer = csv.writer(self.handle)
        self.add(header)

    def add(self, row: list) -> None:
        self.writer.writerow([repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in row])
        self.handle.flush()

    def commit(self) -> None:
        self.handle.close()
        os.replace(self.partial, self.path)


def run(args: argparse.Namespace) -> int:
    check_writable(args.plot)
    check_writable(args.csv)
    if args.csv and args.targets and os.path.abspath(args.csv) == os.path.abspath(args.targets):
        raise CliError(f"--csv {args.csv} would overwrite the input --targets; choose another name")
    head = head_from_args(args)
    if args.targets:
        if args.amplitudes:
            raise CliError("give either --targets or --amplitudes (with --vergence-changes), not both")
        targets, labels = read_csv(args.targets, ["x_m", "y_m", "z_m"]), None
    else:
        amplitudes = args.amplitudes if args.amplitudes else [0.0, 5.0, 10.0, 20.0]
        targets, labels = depth_grid(args.from_point, np.radians(amplitudes), np.radians(args.vergence_changes),
                                     head, np.radians(args.direction))
        keep = [i for i, t in enumerate(targets) if not np.allclose(t, args.from_point, rtol=0, atol=1e-12)]
        targets, labels = targets[keep], labels[keep]  # the start itself: nothing to plan
        if not keep:
            raise CliError("the grid holds only the start itself: give a non-zero amplitude or vergence change")
    stream = _Stream(args.csv, list(COLUMNS)) if args.csv else None
    label_of = (lambda i: labels[i]) if labels is not None else (lambda i: (np.nan, np.nan))
    update, close = progress_bar(len(targets), not args.no_progress, "depth-sequence", "saccade",
                                 lambda r: f"{np.round(r.target, 3).tolist()} m {r.duration_s * 1e3:.1f} ms")

    def finished(i: int, r) -> None:
        if stream:
            stream.add(row_of(r, label_of(i)))
        if update:
            update(i, r)

    try:
        res = depth_sequence(args.from_point, targets, head, labels=labels, rule=args.rule, pulleys=args.pulleys,
                             l2_gain=args.l2_gain, intervals=args.intervals, muscle=args.muscle, progress=finished)
    except EyeControlError as exc:
        if stream:
            stream.handle.close()
            exc = type(exc)(f"{exc}; the finished rows are in {stream.partial}", status=exc.status,
                            result=exc.result)
        raise exc from None
    finally:
        close()
    if stream:
        stream.commit()
    if args.plot:
        from ..plots.depth_saccade import plot_depth_sequence

        plot_depth_sequence(res, path=args.plot)
    rows = res.rows()
    payload = {"start_m": list(args.from_point), "rule": args.rule, "rows": rows, "status": res.status,
               "converged": res.converged, "build_time_s": res.build_time_s, "solve_time_s": res.solve_time_s}
    shown = ("version_amplitude_deg", "vergence_change_deg", "duration_s", "peak_version_velocity_deg_s",
             "peak_vergence_velocity_deg_s", "status", "iterations")
    emit(args, payload, format_table(list(shown), [[row[c] for c in shown] for row in rows]))
    return 0
