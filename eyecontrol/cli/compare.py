"""``eyecontrol compare``: the paper's closed form against least-effort forces over a grid.

For each grid point (alpha every 15 degrees around the circle, theta from 0 to
``--theta-max`` every ``--step`` degrees) and each method it reports the forces,
the effort sum f^2, the co-contraction index, the smallest force and the
difference between the methods.  The co-contraction index is

    CCI = 2 [min(f_lateral, f_medial) + min(f_superior, f_inferior)] / sum f,

the share of the total force that antagonists spend against each other:
0 when one muscle of each pair is silent, 1 when each pair pulls equally.
"""

from __future__ import annotations

import argparse
import math

from ..inverse import CCI_DEFINITION, compare_methods
from ..limits import fmt
from . import _signals
from ._common import (
    CliError,
    add_common,
    add_number,
    check_outputs,
    emit,
    format_table,
    log,
    plant_from_args,
    require_finite,
    write_csv,
)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "compare", help="closed form against least-effort forces over a grid",
        description="Compare the paper's closed-form inverse (Section 4.2) with the least-effort QP "
        "(exact batched solver) over alpha = 0, 15, ..., 345 deg and theta = 0..--theta-max. "
        + CCI_DEFINITION + ".")
    add_number(p, "--theta-max", limit="theta", default=40.0, metavar="DEG",
               help="largest theta of the grid in degrees (default 40)")
    add_number(p, "--step", limit="step", default=5.0, metavar="DEG", help="theta step in degrees (default 5)")
    add_number(p, "--tone", limit="tone", default=0.0, metavar="N", help="QP tonic level in N (default 0)")
    add_number(p, "--fmin", limit="fmin", default=0.0, metavar="N", help="QP lower force bound in N (default 0)")
    add_number(p, "--fmax", limit="fmax", default=math.inf, metavar="N", help="QP upper force bound in N (default none)")
    p.add_argument("--csv", metavar="PATH", help="write the per-point table")
    p.add_argument("--plot", metavar="PATH", help="write polar maps of each muscle's force, both methods, difference")
    add_common(p)
    p.set_defaults(func=handler)


def handler(args: argparse.Namespace) -> int:
    if args.fmin > args.fmax:
        raise CliError(f"--fmin {fmt(args.fmin)} N is larger than --fmax {fmt(args.fmax)} N; expected fmin <= fmax")
    check_outputs({"--csv": args.csv, "--plot": args.plot})
    c = compare_methods(math.radians(args.theta_max), math.radians(args.step), args.tone, plant_from_args(args),
                        fmin=args.fmin, fmax=args.fmax)
    s = c.summary()
    for method in ("closed_form", "qp"):
        require_finite(f"the {method.replace('_', ' ')} residual torque", s[method]["max_residual_torque_Nm"])
    rows = c.rows()
    columns = c.columns()
    if args.csv:
        write_csv(args.csv, columns, rows)
        log(f"wrote {len(rows)} rows to {args.csv}")
    _signals.check()
    if args.plot:
        from ..plots.inverse import plot_comparison

        plot_comparison(c, args.plot)
        log(f"wrote {args.plot}")
    payload = {
        "theta_max_deg": args.theta_max, "step_deg": args.step, "alpha_step_deg": 15.0, "tone_N": args.tone,
        "fmin_N": args.fmin, "fmax_N": args.fmax if math.isfinite(args.fmax) else None,
        "co_contraction_index": CCI_DEFINITION, "summary": s,
        "columns": columns, "rows": [dict(zip(columns, row)) for row in rows],
        "csv": args.csv, "plot": args.plot,
    }
    cf, qp = s["closed_form"], s["qp"]
    table = format_table(
        ["metric", "closed form", "QP"],
        [
            ["mean effort [N^2]", cf["mean_effort_N2"], qp["mean_effort_N2"]],
            ["max effort [N^2]", cf["max_effort_N2"], qp["max_effort_N2"]],
            ["mean co-contraction", cf["mean_cci"], qp["mean_cci"]],
            ["smallest force [N]", cf["min_force_N"], qp["min_force_N"]],
            ["largest force [N]", cf["max_force_N"], qp["max_force_N"]],
            ["max residual [N m]", cf["max_residual_torque_Nm"], qp["max_residual_torque_Nm"]],
        ],
    )
    at = s["max_abs_difference_at"]
    table += (f"\n{s['points']} points; largest |QP - closed form| = {s['max_abs_difference_N']:.4g} N "
              f"({at['muscle']} at alpha = {at['alpha_deg']:g} deg, theta = {at['theta_deg']:g} deg); "
              f"QP effort / closed-form effort = {s.get('mean_effort_ratio_qp_over_cf', float('nan')):.3g} "
              f"(mean over theta > 0); a silent QP muscle at {100 * s['qp_silent_fraction']:.0f}% of points\n"
              f"{CCI_DEFINITION}")
    emit(args, payload, table)
    return 0
