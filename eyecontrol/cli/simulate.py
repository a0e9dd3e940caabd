"""``eyecontrol simulate``: dynamic response to constant forces or drives."""

from __future__ import annotations

import argparse

import numpy as np

from ..geometry import listing_from_rotvec, listing_rotvec
from ..names import labels
from ..muscles import MUSCLE_MODELS
from ..simulate import simulate
from . import _signals
from ._common import (
    add_common,
    add_number,
    check_forces,
    check_outputs,
    emit,
    format_table,
    plant_from_args,
    require_finite,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="dynamic response to constant forces or neural drives",
                       description="Integrate the plant (eq. 10) from rest under constant muscle tensions "
                       "(--forces) or constant neural drives through a muscle model (--drives).")
    src = p.add_mutually_exclusive_group(required=True)
    add_number(src, "--forces", limit="force", nargs="+", metavar="F",
               help="one tension [N] per muscle, in the plant's order (the paper's: lateral superior medial inferior)")
    add_number(src, "--drives", limit="force", nargs="+", metavar="N",
               help="one neural drive [N] per muscle through --muscle")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_MODELS, help="muscle model for --drives")
    add_number(p, "--duration", limit="sim_duration", default=3.0, help="simulated time [s] (default 3)")
    add_number(p, "--points", limit="points", integer=True, default=301, help="output samples (default 301)")
    add_number(p, "--from-alpha", limit="alpha", default=0.0, help="start orientation alpha [deg]")
    add_number(p, "--from-theta", limit="theta", default=0.0, help="start orientation theta [deg]")
    p.add_argument("--plot", metavar="PATH", help="write a Figure 13-like plot")
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = plant_from_args(args, any_plant=True)
    values = check_forces(args.forces if args.forces is not None else args.drives,
                          "--forces" if args.forces is not None else "--drives", params)
    check_outputs({"--plot": args.plot})
    u0 = listing_rotvec(np.deg2rad(args.from_alpha), np.deg2rad(args.from_theta))
    kw = {"forces": values} if args.forces is not None else {"drive": values, "muscle": args.muscle}
    res = simulate(**kw, duration=args.duration, params=params,
                   initial_rotation_vector=u0, n_points=args.points)
    require_finite("the simulated orientation", res.rotation_vector)
    alpha, theta, _ = listing_from_rotvec(res.final_rotation_vector)
    final = np.rad2deg(res.final_rotation_vector)
    payload = {
        "inputs": "forces" if args.forces is not None else f"drives ({args.muscle})",
        "inputs_N": values,
        "duration_s": args.duration,
        "final_rotation_vector_deg": final,
        "final_theta_deg": np.rad2deg(theta),
        "final_alpha_deg": np.rad2deg(alpha),
        "max_torsion_deg": np.rad2deg(res.max_torsion),
        "final_speed_deg_s": np.rad2deg(np.linalg.norm(res.angular_velocity[-1])),
        "status": res.status,
        "converged": res.converged,
        "quaternion_drift": res.residual,
        "solver": res.solver,
        "build_time_s": res.build_time_s,
        "solve_time_s": res.solve_time_s,
        "t": res.t,
        "rotation_vector_deg": np.rad2deg(res.rotation_vector),
        "angular_velocity_deg_s": np.rad2deg(res.angular_velocity),
        "forces_N": res.forces,
        "muscles": labels(params.muscles),
    }
    if res.active_state is not None:
        payload["active_state_N"] = res.active_state
    _signals.check()
    if args.plot:
        from ..plots.simulate import plot_simulation

        plot_simulation(res, args.plot)
    rows = [["final rotation vector [deg]", " ".join(f"{x:.6f}" for x in final)],
            ["final theta [deg]", f"{np.rad2deg(theta):.6f}"],
            ["final alpha [deg]", f"{np.rad2deg(alpha):.6f}"],
            ["max torsion [deg]", f"{np.rad2deg(res.max_torsion):.3e}"],
            ["final tensions [N] (" + ", ".join(labels(params.muscles)) + ")",
             " ".join(f"{x:.4f}" for x in res.forces[-1])]]
    emit(args, payload, format_table(["quantity", "value"], rows))
    return 0
