"""``eyecontrol saccade``: one optimal saccade (multiple-shooting OCP)."""

from __future__ import annotations

import argparse

import numpy as np

from ..saccade import solve_saccade
from ..saccade.costs import COSTS, DEFAULT_COST
from ._common import CliError, add_common, check_writable, emit, finite_float, format_table, plant_from_args

MUSCLE_CHOICES = ("linear", "hill")
# command-line flag -> the cost parameter it sets (eyecontrol.saccade.costs)
COST_FLAGS = {"noise_constant": "--noise-constant", "fixation_s": "--fixation-period", "time_weight": "--time-weight"}


def _intervals(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    return value


def add_saccade_options(p: argparse.ArgumentParser) -> None:
    """Options shared by ``saccade`` and ``main-sequence``."""
    p.add_argument("--direction", type=finite_float, default=0.0,
                   help="angle alpha [deg] of the Listing-plane direction v = (cos a, sin a, 0) (eq. 41); "
                   "default 0")
    p.add_argument("--from-alpha", type=finite_float, default=0.0, help="start orientation alpha [deg]")
    p.add_argument("--from-theta", type=finite_float, default=0.0, help="start orientation theta [deg]")
    p.add_argument("--intervals", type=_intervals, default=100, help="control intervals (>= 5, default 100)")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_CHOICES, help="muscle model (default linear)")
    p.add_argument("--verbose", action="store_true", help="IPOPT's log on stdout")
    add_cost_options(p)


def add_cost_options(p: argparse.ArgumentParser) -> None:
    """``--cost`` and the cost parameters (shared by ``saccade`` and ``main-sequence``)."""
    p.add_argument("--cost", default=DEFAULT_COST, choices=list(COSTS),
                   help="the saccade's cost (default effort): " + "; ".join(
                       f"{name}: {cls.summary}" for name, cls in COSTS.items()))
    p.add_argument("--noise-constant", type=finite_float, default=None, metavar="K",
                   help="min-variance costs: the drive's noise constant k [s^0.5] (white noise of intensity "
                   "(k N)^2)")
    p.add_argument("--fixation-period", type=finite_float, default=None, metavar="S",
                   help="min-variance costs: the post-saccadic period [s] whose variance is minimised")
    p.add_argument("--time-weight", type=finite_float, default=None, metavar="W",
                   help="the cost of time: N^2 per 0.1 s for effort, deg^2 of variance per s for "
                   "min-variance+time")


def cost_weights(args: argparse.Namespace) -> dict[str, float]:
    """The cost parameters given on the command line; one the chosen cost lacks is a CliError (exit 2)."""
    params = {p.name for p in COSTS[args.cost].parameters}
    out = {}
    for name, flag in COST_FLAGS.items():
        value = getattr(args, flag[2:].replace("-", "_"))
        if value is None:
            continue
        if name not in params:
            raise CliError(f"{flag} does not apply to the {args.cost} cost (its parameters: "
                           f"{', '.join(sorted(params)) or 'none'})")
        out[name] = value
    return out


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("saccade", help="optimal saccade trajectory (multiple-shooting OCP, IPOPT)",
                       description="Plan the saccade that minimises the cost (--cost; default effort plus a "
                       "cost of time), from rest at the start to rest at the target Listing orientation, with "
                       "free final time (or --duration; min-variance and min-jerk default to the human "
                       "2.2 A + 21 ms). From a start other than primary, the target lies at angular "
                       "distance --amplitude along v(--direction) in Listing's plane.")
    p.add_argument("--amplitude", type=finite_float, required=True, help="saccade amplitude [deg], in (0, 40]")
    add_saccade_options(p)
    p.add_argument("--duration", type=finite_float, default=None,
                   help="fixed duration [s] (default: free final time)")
    p.add_argument("--plot", metavar="PATH", help="write orientation, speed, forces and drives against time")
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_writable(args.plot)
    if args.duration is not None and args.duration <= 0:
        raise CliError(f"--duration must be positive, got {args.duration:g} s")
    weights = cost_weights(args)
    res = solve_saccade(np.radians(args.amplitude), np.radians(args.direction),
                        from_alpha=np.radians(args.from_alpha), from_theta=np.radians(args.from_theta),
                        duration=args.duration, intervals=args.intervals, muscle=args.muscle,
                        params=plant_from_args(args), verbose=args.verbose, cost=args.cost, weights=weights)
    payload = res.summary()
    if args.plot:
        from ..plots.saccade import plot_saccade

        plot_saccade(res, path=args.plot)
    table = format_table(
        ["cost", "amplitude_deg", "duration_s", "peak_velocity_deg_s", "accel_fraction", "final_error_deg",
         "max_torsion_deg", "status", "iterations", "solve_time_s"],
        [[res.cost_name, args.amplitude, res.duration_s, payload["peak_velocity_deg_s"], res.acceleration_fraction,
          payload["final_error_deg"], payload["max_torsion_deg"], res.status, res.iterations,
          res.solve_time_s]])
    emit(args, payload, table)
    return 0
