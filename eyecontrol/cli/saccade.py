"""``eyecontrol saccade``: one optimal saccade (multiple-shooting OCP)."""

from __future__ import annotations

import argparse

import numpy as np

from ..saccade import solve_saccade
from ._common import CliError, add_common, check_writable, emit, finite_float, format_table, plant_from_args

MUSCLE_CHOICES = ("linear", "hill")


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


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("saccade", help="optimal saccade trajectory (multiple-shooting OCP, IPOPT)",
                       description="Plan the saccade that minimises effort plus a cost of time, from rest "
                       "at the start to rest at the target Listing orientation, with free final time "
                       "(or --duration). From a start other than primary, the target lies at angular "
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
    res = solve_saccade(np.radians(args.amplitude), np.radians(args.direction),
                        from_alpha=np.radians(args.from_alpha), from_theta=np.radians(args.from_theta),
                        duration=args.duration, intervals=args.intervals, muscle=args.muscle,
                        params=plant_from_args(args), verbose=args.verbose)
    payload = res.summary()
    if args.plot:
        from ..plots.saccade import plot_saccade

        plot_saccade(res, path=args.plot)
    table = format_table(
        ["amplitude_deg", "duration_s", "peak_velocity_deg_s", "accel_fraction", "final_error_deg",
         "max_torsion_deg", "status", "iterations", "solve_time_s"],
        [[args.amplitude, res.duration_s, payload["peak_velocity_deg_s"], res.acceleration_fraction,
          payload["final_error_deg"], payload["max_torsion_deg"], res.status, res.iterations,
          res.solve_time_s]])
    emit(args, payload, table)
    return 0
