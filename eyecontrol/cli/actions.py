"""``eyecontrol actions``: each muscle's horizontal, vertical and torsional action, as a table and a chart."""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..clinical.actions import ACTION_NAMES, muscle_actions
from ..names import abbreviation
from ._common import CliError, add_common, add_number, check_outputs, emit, finite_float, format_table, \
    plant_from_args, plant_label, write_csv

DEFAULT_HORIZONTAL = (-30.0, -15.0, 0.0, 15.0, 30.0)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("actions", help="each muscle's horizontal, vertical and torsional action at a list of gazes",
                       description="Each muscle's actions at a gaze: its torque per newton [mm = mN m / N], split on "
                       "the eye's own axes. Vertical action is the rotation of the line of sight about the "
                       "horizontal axis that is perpendicular to it (not about a head-fixed axis), positive = "
                       "elevation; horizontal action is the rotation about the axis perpendicular to the line of "
                       "sight in its vertical plane, positive = abduction; torsional action is the rotation about "
                       "the line of sight, positive = intorsion. The eye is a left eye; a gaze is H V in degrees, "
                       "H positive in abduction, V positive up. Default gazes: H = -30 -15 0 15 30 at V = 0. "
                       "The default plant is --preset upat (six muscles).")
    p.add_argument("--gaze", nargs=2, type=finite_float, action="append", metavar=("H", "V"),
                   help="a gaze in degrees (repeat for more)")
    p.add_argument("--vertical", nargs="+", type=finite_float, metavar="V", default=None,
                   help="instead of --gaze: the default horizontal gazes at each of these vertical gazes [deg]")
    add_number(p, "--torsion-deg", limit="torsion", metavar="DEG", default=0.0,
               help="torsion about the line of sight, positive intorsion (default 0, Listing's law)")
    p.add_argument("--output", metavar="CSV", help="the table as CSV (one row per gaze and muscle)")
    p.add_argument("--plot", metavar="PATH", help="the action chart: the three actions against the horizontal gaze")
    add_common(p, default_preset="upat")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_outputs({"--output": args.output, "--plot": args.plot})
    if args.gaze and args.vertical:
        raise CliError("give --gaze H V or --vertical V ..., not both")
    if args.gaze:
        gazes = np.array(args.gaze)
    else:
        verticals = args.vertical or [0.0]
        gazes = np.array([(h, v) for v in verticals for h in DEFAULT_HORIZONTAL])
    params = plant_from_args(args, any_plant=True)
    result = muscle_actions(params, np.radians(gazes), math.radians(args.torsion_deg))
    columns = ["horizontal_gaze_deg", "vertical_gaze_deg", "muscle", *(f"{a}_action_mm" for a in ACTION_NAMES)]
    rows = [[h, v, name, *(1e3 * result.actions[g, i])] for g, (h, v) in enumerate(gazes)
            for i, name in enumerate(params.muscles)]
    if args.output:
        write_csv(args.output, columns, rows)
    if args.plot:
        from ..plots.actions import plot_actions

        plot_actions(result, args.plot)
    payload = {"plant": plant_label(args), **result.to_dict(), "output": args.output, "plot": args.plot}
    table = format_table(["H [deg]", "V [deg]", "muscle", "horizontal [mm]", "vertical [mm]", "torsional [mm]"],
                         [[f"{r[0]:g}", f"{r[1]:g}", abbreviation(r[2]), *(f"{x:+.3f}" for x in r[3:])]
                          for r in rows])
    table += ("\nactions per newton [mm]: horizontal + abduction, vertical + elevation (about the horizontal axis "
              f"perpendicular to the line of sight), torsional + intorsion; plant {plant_label(args)}, left eye")
    emit(args, payload, table)
    return 0
