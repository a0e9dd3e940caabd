"""``eyecontrol export-osim``: the plant as an OpenSim model file."""

from __future__ import annotations

import argparse
import os

from ..fileio import atomic_path
from ..limits import check
from ..names import RECTI
from ..opensim.export import write_model
from ..opensim.model import ACTUATORS, DEFAULT_IPD_M, DEGROOTE_MAX_FORCE_N, WRAPS, model_spec
from ..opensim.runtime import require_opensim
from ._common import (CliError, add_common, add_number, check_outputs, emit, format_table, plant_from_args,
                      plant_label)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export-osim", help="write the plant as an OpenSim model (.osim)",
                       description="Write the plant as an OpenSim 4 model: the globe on a gimbal joint with the "
                       "orbit's exact elastic (cubic too, where the plant has K3) and viscous torques, and every "
                       "muscle of the plant, named by its anatomical name, routed origin -> pulley (trochlea) -> "
                       "insertion and wrapped on the globe. Needs OpenSim (pip install \"eyecontrol[opensim]\").")
    p.add_argument("--output", required=True, metavar="PATH", help="the .osim file to write")
    p.add_argument("--actuator", default="path-actuator", choices=ACTUATORS,
                   help="path-actuator (control = tension [N], default) or degroote (the linear muscle with "
                   "activation dynamics; control = drive / f_max)")
    p.add_argument("--wrap", default=None, choices=WRAPS,
                   help="via-point (moment arm r, as eq. 6; the default for the paper's great-circle paths) or exact "
                   "(no via point: pulleys where the plant has them; the only layout, and the default, for 'wrap' "
                   "plants such as --preset upat)")
    p.add_argument("--binocular", action="store_true", help="two eyes: the plant's (left) eye and its mirror image")
    add_number(p, "--ipd", limit="ipd", default=None, metavar="M",
                   help=f"interpupillary distance [m] with --binocular (default {DEFAULT_IPD_M:g})")
    add_common(p)
    p.set_defaults(func=run)


def _write_atomically(spec: dict, path: str) -> dict:
    """The worker writes a temporary file in the target's folder, renamed over the target when complete."""
    with atomic_path(path) as tmp:
        return write_model(spec, tmp)


def run(args: argparse.Namespace) -> int:
    if args.ipd is not None and not args.binocular:
        raise CliError("--ipd applies to two eyes; add --binocular")
    ipd = check("ipd", DEFAULT_IPD_M if args.ipd is None else args.ipd, "--ipd")
    check_outputs({"--output": args.output})
    params = plant_from_args(args, any_plant=True)
    # the specification checks the plant and the options before OpenSim is needed
    spec = model_spec(params, actuator=args.actuator, wrap=args.wrap, binocular=args.binocular, ipd=ipd)
    require_opensim()
    summary = _write_atomically(spec, args.output)
    if args.actuator == "path-actuator":
        controls = "tension [N]"
    elif params.f_max is None:
        controls = f"drive / {DEGROOTE_MAX_FORCE_N:g} N"
    else:
        controls = "drive / f_max (" + ", ".join(f"{f:g}" for f in params.f_max) + " N)"
    coordinates = [c for eye in spec["eyes"] for c in eye["coordinates"]]
    muscles = [m["name"] for eye in spec["eyes"] for m in eye["muscles"]]
    payload = {
        "output": os.path.abspath(args.output),
        "preset": args.preset,
        "plant": plant_label(args),
        "actuator": args.actuator,
        "wrap": spec["wrap"],
        "binocular": args.binocular,
        "ipd_m": ipd if args.binocular else None,
        "controls": controls,
        "coordinates": coordinates,
    }
    if params.muscles == RECTI:
        payload["recti"] = muscles  # the four-recti key, kept for the paper's plant
    payload.update({"muscles": muscles, "bodies": summary["bodies"], "forces": summary["forces"]})
    rows = [["file", payload["output"]], ["eyes", "left and right" if args.binocular else "one (left)"],
            ["muscles", " ".join(m["muscle"] for m in spec["eyes"][0]["muscles"])],
            ["actuator", args.actuator], ["wrapping", spec["wrap"]], ["controls", controls],
            ["coordinates", " ".join(coordinates)], ["forces", summary["forces"]]]
    emit(args, payload, format_table(["quantity", "value"], rows))
    return 0
