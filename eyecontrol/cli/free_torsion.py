"""``eyecontrol free-torsion``: does Listing's law emerge from least effort?"""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..clinical.actions import gaze_vector
from ..geometry import listing_from_gaze
from ..inverse.torsion import free_torsion_forces, least_effort, torsion_rotvec
from ..limits import Range
from ._common import add_common, add_number, check_outputs, emit, format_table, plant_from_args, plant_label, \
    write_csv

_RANGE = Range(1.0, 40.0, "deg", "the gaze grid's half-width")
_STEP = Range(1.0, 20.0, "deg", "the gaze grid's step")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("free-torsion", help="does Listing's law emerge from least effort? the free torsion over "
                       "a gaze grid",
                       description="At every gaze of a grid (horizontal and vertical, Fick angles, the single eye "
                       "a left eye: horizontal + abduction) solve the least-effort inverse problem with the torsion "
                       "about the line of sight free (inverse --torsion free) and compare it with Listing's law "
                       "(torsion 0): the torsion, the torsional component u3 of the rotation vector (Listing's "
                       "plane is u3 = 0) and the effort saved. The default plant is --preset upat.")
    add_number(p, "--range", limit="theta", rng=_RANGE, default=30.0, metavar="DEG",
               help="the grid spans +-DEG horizontally and vertically (default 30)")
    add_number(p, "--step", limit="step", rng=_STEP, default=10.0, metavar="DEG", help="grid step (default 10)")
    p.add_argument("--csv", metavar="PATH", help="one row per gaze")
    p.add_argument("--plot", metavar="PATH", help="the free torsion over the grid, and off Listing's plane")
    add_common(p, default_preset="upat")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_outputs({"--csv": args.csv, "--plot": args.plot})
    params = plant_from_args(args, any_plant=True)
    levels = np.arange(-args.range, args.range + 1e-9, args.step)
    H, V = (x.ravel() for x in np.meshgrid(levels, levels))
    alpha, theta = listing_from_gaze(gaze_vector(np.radians(H), np.radians(V)))
    result, T = free_torsion_forces(alpha, theta, params)
    u3 = np.degrees(torsion_rotvec(alpha, theta, T)[:, 2])
    listing = least_effort(torsion_rotvec(alpha, theta, 0.0), params, 0.0, 0.0, math.inf)
    free = 0.5 * np.sum(result.forces ** 2, axis=-1)
    saving = np.where(np.isfinite(listing) & (listing > 0), 1.0 - free / np.where(listing > 0, listing, 1.0),
                      np.nan)
    rows = [[h, v, t, u, s] for h, v, t, u, s in zip(H, V, np.degrees(T), u3, 100 * saving)]
    columns = ["horizontal_deg", "vertical_deg", "free_torsion_deg", "u3_deg", "effort_saved_percent"]
    if args.csv:
        write_csv(args.csv, columns, rows)
    if args.plot:
        from ..plots.torsion import plot_free_torsion

        plot_free_torsion(H, V, np.degrees(T), u3, args.plot,
                          title=f"least effort with the torsion free, plant {plant_label(args)}")
    rms, worst = float(np.sqrt(np.mean(u3 ** 2))), float(np.max(np.abs(u3)))
    payload = {"plant": plant_label(args), "muscles": list(params.muscles), "horizontal_deg": H,
               "vertical_deg": V, "free_torsion_deg": np.degrees(T), "u3_deg": u3,
               "effort_saved_percent": 100 * saving, "listing_plane_rms_deg": rms, "listing_plane_max_deg": worst,
               "residual_torque_Nm": result.residual, "converged": result.converged, "csv": args.csv,
               "plot": args.plot}
    table = format_table(columns, [[f"{x:g}" if i < 2 else f"{x:.4f}" for i, x in enumerate(r)] for r in rows])
    table += (f"\noff Listing's plane (u3): RMS {rms:.3f} deg, largest {worst:.3f} deg over +-{args.range:g} deg; "
              f"plant {plant_label(args)}")
    emit(args, payload, table)
    return 0
