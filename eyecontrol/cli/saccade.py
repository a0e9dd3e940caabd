"""``eyecontrol saccade``: one optimal saccade (multiple-shooting OCP)."""

from __future__ import annotations

import argparse
import os

import numpy as np

from ..saccade import saccade_endpoints, solve_saccade
from . import _signals
from ._common import add_common, add_number, check_outputs, emit, format_table, plant_from_args, require_finite

MUSCLE_CHOICES = ("linear", "hill")
# One command solves one saccade at a time: two threads evaluate its step derivatives where the
# machine has two cores (see eyecontrol.saccade.ocp.build_problem: faster when a core is free).
THREADS = min(2, os.cpu_count() or 1)


def add_saccade_options(p: argparse.ArgumentParser) -> None:
    """Options shared by ``saccade`` and ``main-sequence``."""
    add_number(p, "--direction", limit="alpha", default=0.0,
               help="angle alpha [deg] of the Listing-plane direction v = (cos a, sin a, 0) (eq. 41); default 0")
    add_number(p, "--intervals", limit="intervals", integer=True, default=100, help="control intervals (default 100)")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_CHOICES, help="muscle model (default linear)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("saccade", help="optimal saccade trajectory (multiple-shooting OCP, IPOPT)",
                       description="Plan the saccade that minimises effort plus a cost of time, from rest "
                       "at the start to rest at the target Listing orientation, with free final time "
                       "(or --duration). From a start other than primary, the target lies at angular "
                       "distance --amplitude along v(--direction) in Listing's plane.")
    add_number(p, "--amplitude", limit="amplitude", required=True, help="saccade amplitude [deg]")
    add_saccade_options(p)
    add_number(p, "--from-alpha", limit="alpha", default=0.0, help="start orientation alpha [deg]")
    add_number(p, "--from-theta", limit="eccentricity", default=0.0, help="start orientation theta [deg]")
    add_number(p, "--duration", limit="saccade_duration", default=None,
               help="fixed duration [s] (default: free final time)")
    p.add_argument("--verbose", action="store_true", help="IPOPT's log on stdout")
    p.add_argument("--plot", metavar="PATH", help="write orientation, speed, forces and drives against time")
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    start = {"from_alpha": np.radians(args.from_alpha), "from_theta": np.radians(args.from_theta)}
    saccade_endpoints(np.radians(args.amplitude), np.radians(args.direction), **start)  # the target, before any work
    check_outputs({"--plot": args.plot})
    res = solve_saccade(np.radians(args.amplitude), np.radians(args.direction), **start,
                        duration=args.duration, intervals=args.intervals, muscle=args.muscle,
                        params=plant_from_args(args), threads=THREADS, verbose=args.verbose)
    require_finite("the saccade's residual", res.residual)
    payload = res.summary()
    _signals.check()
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
