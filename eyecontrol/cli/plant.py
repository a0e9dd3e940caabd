"""``eyecontrol plant show``: a plant's muscles and orbit, as a table or as a plant file."""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..geometry import insertion_points, pulley_points
from ..plantfile import plant_to_dict, save_plant
from ._common import add_common, check_outputs, format_table, plant_from_args, plant_label, write_stdout


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plant", help="show a plant (--preset or --plant FILE), or write it as a plant file",
                       description="Show a plant: its globe, its orbit and each muscle's insertion, pulley "
                       "(effective origin) and strength. With --json, stdout is the plant file itself (JSON), "
                       "which --plant FILE reads back to the same plant; -o FILE writes it as TOML or JSON "
                       "(by the suffix).")
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    show = actions.add_parser("show", help="the plant as a table, or with --json as a plant file")
    show.add_argument("-o", "--output", metavar="FILE", default=None,
                      help="also write the plant file (.toml or .json), atomically")
    add_common(show)
    show.set_defaults(func=run)


def _mm(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{1e3 * x:.3f}" for x in v) + ")"


def run(args: argparse.Namespace) -> int:
    if args.output:
        check_outputs({"--output": args.output}, {"--plant": args.plant})
    params = plant_from_args(args, any_plant=True)
    if args.output:
        save_plant(params, args.output)
    if args.json:
        write_stdout(json.dumps(plant_to_dict(params), indent=2))
        return 0
    rho = params.insertion_radii or (params.radius,) * params.n_muscles
    rows = [[name, _mm(r * c), _mm(p), f"{f:g}", f"{s:g}", f"{1e3 * sl:g}"]
            for name, r, c, p, f, s, sl in zip(params.muscles, rho, insertion_points(params), pulley_points(params),
                                               params.muscle_f_max, params.strength, params.slack)]
    head = (f"plant {plant_label(args)}: {params.n_muscles} muscles on {params.path!r} paths, radius "
            f"{1e3 * params.radius:g} mm, K = {params.K:.6g} N m/rad, K3 = {params.K3:.6g} N m/rad^3, "
            f"B = {params.B:.6g} N m s/rad, J = {params.J:.6g} kg m^2 (eye frame: h1 lateral, h2 up, h3 forward)")
    table = format_table(["muscle", "insertion [mm]", "pulley [mm]", "f_max [N]", "strength", "slack [mm]"], rows)
    write_stdout(head + "\n" + table)
    return 0
