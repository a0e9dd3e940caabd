"""``eyecontrol double-step``: a target that jumps in flight, and the saccade replanned from the state there."""

from __future__ import annotations

import argparse

from ..saccade.double_step import double_step, gaze_target
from ..plant import PLANT_MUSCLES
from ..saccade.planner import Planner
from . import _signals
from .saccade import MUSCLE_HELP
from ._common import add_common, add_number, check_outputs, emit, format_table, plant_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("double-step", help="a target that jumps during the saccade, replanned in flight",
                       description="The double-step paradigm (Becker & Juergens 1979). A saccade starts from rest "
                       "at --from towards --first; at --step-ms the target jumps to --second. The planner replans "
                       "from the eye's state at the step time plus its own measured planning latency (the eye "
                       "keeps moving on the first plan meanwhile; --latency-ms imposes a latency instead). Gazes "
                       "are Fick angles in degrees, horizontal (positive abduction) and vertical (positive up).")
    add_number(p, "--first", limit="gaze_angle", nargs=2, metavar=("AZ", "EL"), required=True,
               help="the first target's gaze [deg]")
    add_number(p, "--second", limit="gaze_angle", nargs=2, metavar=("AZ", "EL"), required=True,
               help="the second target's gaze [deg]")
    add_number(p, "--from", dest="start", limit="gaze_angle", nargs=2, metavar=("AZ", "EL"), default=[0.0, 0.0],
               help="the start's gaze [deg], at rest (default primary)")
    add_number(p, "--step-ms", limit="step_time_ms", required=True, help="when the target jumps [ms]")
    add_number(p, "--latency-ms", limit="latency_ms", default=None,
               help="impose this planning latency [ms] (default: the planner's own, measured)")
    add_number(p, "--intervals", limit="intervals", integer=True, default=50, help="control intervals (default 50)")
    p.add_argument("--muscle", default="linear", choices=PLANT_MUSCLES, help=MUSCLE_HELP)
    p.add_argument("--plot", metavar="PATH", help="write both plans, the switch point and the fresh saccade")
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_outputs({"--plot": args.plot})
    first, second, start = (gaze_target(*g) for g in (args.first, args.second, args.start))
    params = plant_from_args(args, any_plant=True)
    planner = Planner(params, args.muscle, args.intervals)
    _signals.check()
    res = double_step(planner, first, second, args.step_ms * 1e-3, start=start,
                      latency_s=None if args.latency_ms is None else args.latency_ms * 1e-3)
    payload = res.summary()
    _signals.check()
    if args.plot:
        from ..plots.realtime import plot_double_step

        plot_double_step(res, path=args.plot)
    table = format_table(["step_ms", "latency_ms", "switch_ms", "landed_first", "total_ms", "fresh_ms", "extra_ms",
                          "final_error_deg", "method", "kkt_residual"],
                         [[res.step_time_s * 1e3, res.replan_latency_s * 1e3, res.switch_time_s * 1e3,
                           res.landed_first, res.total_time_s * 1e3, res.fresh_time_s * 1e3, res.extra_time_s * 1e3,
                           payload["final_error_deg"], res.second.method, res.residual]])
    emit(args, payload, table)
    return 0
