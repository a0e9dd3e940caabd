"""``eyecontrol inverse``: the muscle forces that hold a Listing orientation (Section 4.2)."""

from __future__ import annotations

import argparse
import dataclasses
import math
from typing import Any

import numpy as np

from ..errors import Infeasible, NotConverged
from ..geometry import MUSCLES
from ..inverse import (
    EXACT,
    THETA_MAX_DEG,
    InverseResult,
    closed_form_forces,
    qp_forces,
    resolve_qp_solver,
)
from ..limits import RANGES, check, fmt
from ._common import (
    CliError,
    add_common,
    add_number,
    check_outputs,
    emit,
    fail_batch,
    finite_float,
    format_table,
    plant_from_args,
    read_csv,
    require_finite,
    write_csv,
)

METHODS = ("closed-form", "qp")
ANGLE_COLUMNS = ("alpha_deg", "theta_deg")
FORCE_COLUMNS = tuple(f"{m}_N" for m in MUSCLES)
OUTPUT_COLUMNS = (*ANGLE_COLUMNS, *FORCE_COLUMNS, "residual_torque_Nm", "status")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "inverse", help="muscle forces that hold a Listing orientation",
        description="Static inverse problem: the four muscle forces [N] (lateral superior medial inferior) "
        "that hold the Listing orientation (v, theta), v = (cos alpha, sin alpha, 0) (eq. 41). "
        "closed-form: the paper's Section 4.2 (reproduces Figure 11); qp: least effort "
        "1/2 sum (f - tone)^2 within [fmin, fmax], through qpsolvers.")
    add_number(p, "--alpha", limit="alpha", metavar="DEG", help="axis angle alpha in degrees")
    p.add_argument("--theta", type=finite_float, metavar="DEG",
                   help="rotation angle theta in degrees; range [0, --theta-max]")
    p.add_argument("--input", metavar="CSV", help="batch input with columns alpha_deg,theta_deg")
    p.add_argument("--output", metavar="CSV", help="batch output: the input columns plus "
                   + ",".join(OUTPUT_COLUMNS[2:]) + " (every row is written, a failed one with its status)")
    p.add_argument("--method", default="closed-form", choices=METHODS, help="default closed-form")
    add_number(p, "--tone", limit="tone", metavar="N", help="qp: tonic level in N (default 0)")
    add_number(p, "--fmin", limit="fmin", metavar="N", help="qp: lower force bound in N (default 0)")
    add_number(p, "--fmax", limit="fmax", metavar="N", help="qp: upper force bound in N (default none)")
    p.add_argument("--solver", metavar="NAME",
                   help=f"qp: a qpsolvers backend (default osqp) or {EXACT!r}, the built-in batched solver")
    add_number(p, "--theta-max", limit="theta_max", default=THETA_MAX_DEG, metavar="DEG",
               help=f"largest supported theta in degrees (default {THETA_MAX_DEG:g})")
    add_common(p)
    p.set_defaults(func=handler)


def _qp_options(args: argparse.Namespace) -> dict[str, Any]:
    given = [f"--{name}" for name in ("tone", "fmin", "fmax", "solver") if getattr(args, name) is not None]
    if args.method == "closed-form":
        if given:
            verb = "applies" if len(given) == 1 else "apply"
            raise CliError(f"{', '.join(given)} {verb} only to --method qp; the closed form has no bounds or solver")
        return {}
    opts: dict[str, Any] = {
        "tone": args.tone or 0.0,
        "fmin": args.fmin or 0.0,
        "fmax": math.inf if args.fmax is None else args.fmax,
        "solver": resolve_qp_solver(args.solver or "osqp"),
    }
    if opts["fmin"] > opts["fmax"]:
        raise CliError(f"--fmin {fmt(opts['fmin'])} N is larger than --fmax {fmt(opts['fmax'])} N; "
                       "expected fmin <= fmax")
    return opts


def _theta_range(args: argparse.Namespace) -> Any:
    return dataclasses.replace(RANGES["theta"], hi=args.theta_max, why="the supported range; see --theta-max")


def _solve(args: argparse.Namespace, opts: dict[str, Any], alpha_deg: np.ndarray,
           theta_deg: np.ndarray) -> InverseResult:
    params = plant_from_args(args)
    alpha, theta = np.radians(alpha_deg), np.radians(theta_deg)
    theta_max = math.radians(args.theta_max)
    if args.method == "closed-form":
        r = closed_form_forces(alpha, theta, params, theta_max=theta_max)
    else:
        r = qp_forces(alpha, theta, params, theta_max=theta_max, **opts)
    require_finite("the residual torque", r.residual_torque_Nm)
    require_finite("the forces", r.forces)
    return r


def _common_payload(r: InverseResult) -> dict[str, Any]:
    return {
        "method": r.method, "solver": r.solver, "status": r.status, "converged": r.converged,
        "iterations": r.iterations, "tone_N": r.tone, "fmin_N": r.fmin,
        "fmax_N": r.fmax if math.isfinite(r.fmax) else None,
        "timings": {"build_time_s": r.build_time_s, "solve_time_s": r.solve_time_s},
        "muscles": list(MUSCLES),
    }


def _single(args: argparse.Namespace) -> int:
    check("theta", args.theta, "--theta", rng=_theta_range(args))
    r = _solve(args, _qp_options(args), np.asarray(args.alpha), np.asarray(args.theta))
    payload = {"alpha_deg": args.alpha, "theta_deg": args.theta, "forces_N": r.forces,
               "residual_torque_Nm": float(r.residual_torque_Nm), "effort_N2": float(r.effort),
               **_common_payload(r)}
    table = format_table(["muscle", "force_N"], zip(MUSCLES, r.forces))
    table += (f"\nmethod {r.method} ({r.solver}), status {r.status}; alpha = {fmt(args.alpha)} deg, "
              f"theta = {fmt(args.theta)} deg; effort {float(r.effort):.6g} N^2, "
              f"residual torque {float(r.residual_torque_Nm):.3g} N m")
    emit(args, payload, table)
    return 0


def _check_rows(args: argparse.Namespace, data: np.ndarray, lines: np.ndarray) -> None:
    """Every row's angles in range, named by its line in the file."""
    for (alpha_deg, theta_deg), line in zip(data, lines):
        try:
            check("alpha", alpha_deg, "alpha_deg")
            check("theta", theta_deg, "theta_deg", rng=_theta_range(args))
        except ValueError as exc:
            raise CliError(f"{args.input}: line {line}: {exc}") from None


def _solve_rows(args: argparse.Namespace, opts: dict[str, Any], alpha_deg: np.ndarray, theta_deg: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, list[str], list[tuple[int, Exception]]]:
    """Forces, residuals and statuses row by row, after a batch failed: each row gets its own status."""
    forces, residual = np.full((alpha_deg.size, 4), np.nan), np.full(alpha_deg.size, np.nan)
    status, failures = [], []
    for i in range(alpha_deg.size):
        try:
            r = _solve(args, opts, alpha_deg[i], theta_deg[i])
        except (Infeasible, NotConverged, CliError) as exc:
            status.append(exc.status or "failed")
            failures.append((i, exc))
            continue
        forces[i], residual[i] = r.forces, float(r.residual_torque_Nm)
        status.append(r.status)
    return forces, residual, status, failures


def _batch(args: argparse.Namespace) -> int:
    check_outputs({"--output": args.output}, {"--input": args.input})
    opts = _qp_options(args)
    data, lines = read_csv(args.input, ANGLE_COLUMNS, with_lines=True)
    _check_rows(args, data, lines)
    alpha_deg, theta_deg = data[:, 0], data[:, 1]
    try:
        r = _solve(args, opts, alpha_deg, theta_deg)
        forces, residual, status, failures = r.forces, r.residual_torque_Nm, [r.status] * len(lines), []
    except (Infeasible, NotConverged, CliError) as exc:
        if isinstance(exc, CliError) and exc.exit_code != 3:
            raise
        forces, residual, status, failures = _solve_rows(args, opts, alpha_deg, theta_deg)
        if not failures:  # the batch failed as a whole, every row alone succeeds: report the batch's error
            raise
    rows = [[a, t, *f, res, st] for a, t, f, res, st in zip(alpha_deg, theta_deg, forces, residual, status)]
    if args.output:
        write_csv(args.output, OUTPUT_COLUMNS, rows)
    payload = {
        "input": args.input, "output": args.output, "n": int(len(alpha_deg)),
        "alpha_deg": alpha_deg, "theta_deg": theta_deg, "forces_N": forces,
        "residual_torque_Nm": residual, "status_per_row": status,
        "max_residual_torque_Nm": float(np.nanmax(residual)) if np.any(np.isfinite(residual)) else None,
    }
    if failures:
        return fail_batch(args, failures[0][1], [int(lines[i]) for i, _ in failures], payload)
    payload.update({"effort_N2": r.effort, **_common_payload(r)})
    if args.output:
        table = (f"wrote {len(alpha_deg)} rows to {args.output} (method {r.method}, {r.solver}); "
                 f"largest residual torque {r.residual:.3g} N m")
    else:
        table = format_table(OUTPUT_COLUMNS, rows)
    emit(args, payload, table)
    return 0


def handler(args: argparse.Namespace) -> int:
    if args.input:
        if args.alpha is not None or args.theta is not None:
            raise CliError("give either --alpha and --theta, or --input CSV, not both")
        return _batch(args)
    if args.output:
        raise CliError("--output needs --input CSV (batch mode)")
    if args.alpha is None or args.theta is None:
        raise CliError("give --alpha DEG and --theta DEG (or --input CSV with columns alpha_deg,theta_deg)")
    return _single(args)
