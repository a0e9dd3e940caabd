"""``eyecontrol direct``: the orientation that four forces hold (Section 4.1)."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..direct import METHODS, MODELS, SOLVERS, DirectResult, solve_direct
from ..errors import Infeasible, NotConverged
from ..geometry import MUSCLES
from ..limits import check
from ..names import force_columns, labels
from ..params import PlantParams
from ._direct_binocular import add_binocular, binocular_handler, binocular_requested
from ._common import (
    CliError,
    add_common,
    add_number,
    check_forces,
    check_outputs,
    emit,
    fail,
    fail_batch,
    format_table,
    plant_from_args,
    read_csv,
    require_finite,
    write_csv,
)

FORCE_COLUMNS = tuple(f"{m}_N" for m in MUSCLES)
RESULT_COLUMNS = ("theta_deg", "alpha_deg", "axis_x", "axis_y", "axis_z", "rotation_vector_x_deg",
                  "rotation_vector_y_deg", "rotation_vector_z_deg", "torsion_deg", "iterations",
                  "residual_torque_Nm", "status")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "direct", help="orientation that four muscle forces hold",
        description="Static direct problem: the eye orientation held by four muscle forces [N] "
        "(lateral superior medial inferior), by the paper's recursive algorithm (eqs. 17-21) or a "
        "Newton rootfind of the Listing model (eq. 16) or of the 3-D pulley model (eq. 5).")
    src = p.add_mutually_exclusive_group()  # one of --forces, --input, --binocular: checked by handler
    add_number(src, "--forces", limit="force", nargs="+", metavar="F",
               help="one force per muscle in N, in the plant's order (the paper's: lateral superior medial "
               "inferior; upat: LR SR MR IR SO IO)")
    src.add_argument("--input", metavar="CSV", help=f"batch input with columns {','.join(FORCE_COLUMNS)}")
    p.add_argument("--output", metavar="CSV", help="batch output: the input columns plus the orientation")
    p.add_argument("--method", default="newton", choices=METHODS, help="solver (default newton)")
    p.add_argument("--model", default=None, choices=MODELS,
                   help="listing: eq. (16), 2 unknowns (the paper's four recti); pulley: 3-D equilibrium with "
                   "eq. (5), no Listing assumption (newton only). Default listing for the paper's four recti, "
                   "pulley for any other plant")
    p.add_argument("--solver", default="newton", choices=SOLVERS, help="CasADi rootfinder for --method newton")
    add_number(p, "--tol", limit="tol", default=1e-12, help="stopping tolerance (default 1e-12)")
    add_number(p, "--max-iter", limit="max_iter", integer=True, default=None,
               help="iteration limit (default 500 recursive, 50 newton)")
    add_number(p, "--theta-max", limit="theta_max", default=50.0, metavar="DEG",
               help="largest supported equilibrium angle in degrees (default 50)")
    add_binocular(p)
    add_common(p)
    p.set_defaults(func=handler)


def _plant(args: argparse.Namespace) -> PlantParams:
    """The plant, and ``args.model`` settled: listing for the paper's four recti, pulley for any other plant."""
    params = plant_from_args(args, any_plant=True)
    if args.model is None:
        args.model = "listing" if params.is_paper_set else "pulley"
    return params


def _options(args: argparse.Namespace) -> dict[str, Any]:
    if args.method == "recursive" and args.model != "listing":
        raise CliError("--method recursive solves the listing model only (eqs. 17-21); "
                       "use --method newton for --model pulley")
    opts: dict[str, Any] = {"tol": args.tol, "theta_max": math.radians(args.theta_max)}
    if args.max_iter is not None:
        opts["max_iter"] = args.max_iter
    if args.method == "newton":
        opts["solver"] = args.solver
    return opts


def _payload(r: DirectResult, params: PlantParams | None = None) -> dict[str, Any]:
    """The JSON object of one solve, in degrees."""
    out: dict[str, Any] = {
        "forces_N": r.forces, "muscles": labels((params or PlantParams()).muscles), "method": r.method, "model": r.model, "solver": r.solver,
        "theta_deg": np.degrees(r.theta), "axis": r.axis, "alpha_deg": np.degrees(r.alpha),
        "rotation_vector_deg": np.degrees(r.rotation_vector), "torsion_deg": np.degrees(r.torsion),
        "iterations": r.iterations, "converged": r.converged, "status": r.status,
        "residual": r.residual, "residual_torque_Nm": r.residual,
    }
    if r.trace_theta is not None:
        out["trace_theta_deg"] = np.degrees(r.trace_theta)
    return out


def _rows(r: DirectResult) -> list[list[Any]]:
    deg = np.degrees
    its = r.iterations if r.iterations is not None else np.full(r.batch_shape, "")
    cols = [deg(r.theta), deg(r.alpha), *r.axis.T, *deg(r.rotation_vector).T, deg(r.torsion),
            np.broadcast_to(its, r.batch_shape), r.residual_torque_Nm, r.case_status]
    return [list(row) for row in zip(*cols)]


def _single(args: argparse.Namespace) -> int:
    params = _plant(args)
    forces = check_forces(args.forces, params=params)
    opts = _options(args)
    try:
        r = solve_direct(forces, params, method=args.method, model=args.model, **opts)
    except (NotConverged, Infeasible) as exc:
        return fail(str(exc), exc.exit_code, args, status=exc.status,
                    result=_payload(exc.result, params) if exc.result is not None else None)
    require_finite("the equilibrium's residual torque", r.residual)
    require_finite("the orientation", r.rotation_vector)
    deg = np.degrees
    table = format_table(
        ["quantity", "value"],
        [["theta_deg", float(deg(r.theta))], ["alpha_deg", float(deg(r.alpha))],
         ["axis", " ".join(f"{a:.6f}" for a in r.axis)],
         ["rotation_vector_deg", " ".join(f"{a:.6g}" for a in deg(r.rotation_vector))],
         ["torsion_deg", float(deg(r.torsion))], ["iterations", r.iterations],
         ["residual_torque_Nm", r.residual], ["status", r.status], ["method", f"{r.method} / {r.model}"]])
    emit(args, _payload(r, params), table)
    return 0


def _batch(args: argparse.Namespace) -> int:
    check_outputs({"--output": args.output}, {"--input": args.input})
    params = _plant(args)
    opts = _options(args)
    columns = force_columns(params.muscles)
    forces, lines = read_csv(args.input, columns, with_lines=True)
    for line, row in zip(lines, forces):
        if np.any(row < 0):
            raise CliError(f"{args.input}: line {line}: forces must be non-negative (muscles only pull), "
                           f"got {row.tolist()}")
        for name, x in zip(columns, row):
            try:
                check("force", x, name)
            except ValueError as exc:
                raise CliError(f"{args.input}: line {line}: {exc}") from None
    failure = None
    try:
        r = solve_direct(forces, params, method=args.method, model=args.model, **opts)
    except (NotConverged, Infeasible) as exc:
        if exc.result is None:
            raise
        failure, r = exc, exc.result
    if failure is None:
        require_finite("the equilibria's residual torques", r.residual_torque_Nm)
    rows = [list(f) + row for f, row in zip(forces.tolist(), _rows(r))]
    header = list(columns) + list(RESULT_COLUMNS)
    if args.output:
        write_csv(args.output, header, rows)
    payload = {"method": r.method, "model": r.model, "solver": r.solver, "n": len(rows),
               "muscles": labels(params.muscles),
               "converged": r.converged, "status": r.status, "residual": r.residual,
               "rows": [dict(zip(header, row)) for row in rows]}
    if failure is not None:
        return fail_batch(args, failure, [int(lines[i]) for i in np.flatnonzero(~r.converged_mask)], payload)
    emit(args, payload, f"wrote {len(rows)} rows to {args.output}" if args.output
         else format_table(header, rows))
    return 0


def handler(args: argparse.Namespace) -> int:
    if binocular_requested(args):
        return binocular_handler(args)
    if args.forces is None and args.input is None:
        raise CliError("one of --forces, --input or --binocular is required")
    if args.output and not args.input:
        raise CliError("--output needs --input CSV (batch mode)")
    return _batch(args) if args.input else _single(args)
