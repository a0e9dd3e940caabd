"""``eyecontrol import-osim``: an OpenSim eye model as a plant file (no OpenSim needed)."""

from __future__ import annotations

import argparse
import os

from ..opensim.eye_import import plant_from_osim
from ..plantfile import save_plant
from ._common import check_outputs, emit, format_table


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("import-osim", help="read an OpenSim eye model (.osim) into a plant file",
                       description="Read an OpenSim eye model with the standard library (no OpenSim install): "
                       "the eye joint and its coordinates, each muscle's path points (origin, pulley or "
                       "trochlea, insertion) in their frames, its max isometric force and lengths, the wrap "
                       "sphere of the globe and the orbital tissue law (-K q - K3 q^3 - B qdot on each eye "
                       "coordinate, or export-osim's bushing (K + K3 |u|^2) u and point dampers B), points in "
                       "bodies welded to ground taken through the weld. The points are mapped into eyecontrol's eye frame (OpenSim: x anterior, y "
                       "up, z right; a right eye is mirrored). Anything that cannot be mapped exits 2, naming "
                       "the element. The plant file is read by --plant FILE.")
    p.add_argument("model", metavar="MODEL.osim", help="the OpenSim model file")
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="the plant file to write (.toml or .json)")
    p.add_argument("--eye", choices=("right", "left"), default=None,
                   help="the model eye's side (default: from the eye body's name, r_eye or l_eye)")
    p.add_argument("--json", action="store_true", help="write one JSON object to stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_outputs({"--output": args.output}, {"MODEL": args.model})
    params, summary = plant_from_osim(args.model, args.eye)
    save_plant(params, args.output)
    payload = {"output": os.path.abspath(args.output), "source": os.path.abspath(args.model), **summary,
               "n_muscles": params.n_muscles, "path": params.path}
    rows = [["plant file", payload["output"]], ["model", summary["model"]],
            ["eye joint", f"{summary['eye_joint']} ({summary['side']} eye, body {summary['eye_body']})"],
            ["globe radius", f"{1e3 * summary['radius_m']:g} mm"],
            ["orbit", f"K = {summary['K_Nm_per_rad']:g} N m/rad, K3 = {summary['K3_Nm_per_rad3']:g} N m/rad^3, "
                      f"B = {summary['B_Nms_per_rad']:g} N m s/rad"]]
    rows += [[name, f"from {source}"] for name, source in summary["muscles"].items()]
    emit(args, payload, format_table(["quantity", "value"], rows))
    return 0
