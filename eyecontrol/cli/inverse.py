"""``eyecontrol inverse``: the muscle forces that hold a Listing orientation (Section 4.2)."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..errors import Infeasible
from ..geometry import MUSCLES
from ..inverse import (
    EXACT,
    THETA_MAX_DEG,
    InverseResult,
    closed_form_forces,
    qp_forces,
    resolve_qp_solver,
    validate_theta_max,
)
from ._common import (
    CliError,
    add_common,
    check_writable,
    emit,
    finite_float,
    format_table,
    nonnegative_float,
    plant_from_args,
    positive_float,
    read_csv,
    write_csv,
)

METHODS = ("closed-form", "qp")
ANGLE_COLUMNS = ("alpha_deg", "theta_deg")
FORCE_COLUMNS = tuple(f"{m}_N" for m in MUSCLES)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "inverse", help="muscle forces that hold a Listing orientation",
        description="Static inverse problem: the four muscle forces [N] (lateral superior medial inferior) "
        "that hold the Listing orientation (v, theta), v = (cos alpha, sin alpha, 0) (eq. 41). "
        "closed-form: the paper's Section 4.2 (reproduces Figure 11); qp: least effort "
        "1/2 sum (f - tone)^2 within [fmin, fmax], through qpsolvers.")
    p.add_argument("--alpha", type=finite_float, metavar="DEG", help="axis angle alpha in degrees")
    p.add_argument("--theta", type=finite_float, metavar="DEG", help="rotation angle theta in degrees")
    p.add_argument("--input", metavar="CSV", help="batch input with columns alpha_deg,theta_deg")
    p.add_argument("--output", metavar="CSV", help="batch output: the input columns plus "
                   + ",".join(FORCE_COLUMNS) + ",residual_torque_Nm")
    p.add_argument("--method", default="closed-form", choices=METHODS, help="default closed-form")
    p.add_argument("--tone", type=nonnegative_float, metavar="N", help="qp: tonic level in N (default 0)")
    p.add_argument("--fmin", type=nonnegative_float, metavar="N", help="qp: lower force bound in N (default 0)")
    p.add_argument("--fmax", type=nonnegative_float, metavar="N", help="qp: upper force bound in N (default none)")
    p.add_argument("--solver", metavar="NAME",
                   help=f"qp: a qpsolvers backend (default osqp) or {EXACT!r}, the built-in batched solver")
    p.add_argument("--theta-max", type=positive_float, default=THETA_MAX_DEG, metavar="DEG",
                   help=f"largest supported theta in degrees (default {THETA_MAX_DEG:g}, at most 90)")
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
        raise CliError(f"--fmin {opts['fmin']:g} N is larger than --fmax {opts['fmax']:g} N; expected fmin <= fmax")
    return opts


def _solve(args: argparse.Namespace, alpha_deg: np.ndarray, theta_deg: np.ndarray) -> InverseResult:
    theta_max = validate_theta_max(math.radians(args.theta_max))
    opts = _qp_options(args)
    params = plant_from_args(args)
    alpha, theta = np.radians(alpha_deg), np.radians(theta_deg)
    if args.method == "closed-form":
        return closed_form_forces(alpha, theta, params, theta_max=theta_max)
    return qp_forces(alpha, theta, params, theta_max=theta_max, **opts)


def _common_payload(r: InverseResult) -> dict[str, Any]:
    return {
        "method": r.method, "solver": r.solver, "status": r.status, "converged": r.converged,
        "iterations": r.iterations, "tone_N": r.tone, "fmin_N": r.fmin,
        "fmax_N": r.fmax if math.isfinite(r.fmax) else None,
        "timings": {"build_time_s": r.build_time_s, "solve_time_s": r.solve_time_s},
        "muscles": list(MUSCLES),
    }


def _single(args: argparse.Namespace) -> int:
    r = _solve(args, np.asarray(args.alpha), np.asarray(args.theta))
    payload = {"alpha_deg": args.alpha, "theta_deg": args.theta, "forces_N": r.forces,
               "residual_torque_Nm": float(r.residual_torque_Nm), "effort_N2": float(r.effort),
               **_common_payload(r)}
    table = format_table(["muscle", "force_N"], zip(MUSCLES, r.forces))
    table += (f"\nmethod {r.method} ({r.solver}), status {r.status}; alpha = {args.alpha:g} deg, "
              f"theta = {args.theta:g} deg; effort {float(r.effort):.6g} N^2, "
              f"residual torque {float(r.residual_torque_Nm):.3g} N m")
    emit(args, payload, table)
    return 0


def _check_rows(path: str, theta_deg: np.ndarray, lines: np.ndarray, theta_max_deg: float) -> None:
    bad = np.flatnonzero((theta_deg < 0) | (theta_deg > theta_max_deg))
    if bad.size:
        i = int(bad[0])
        raise CliError(f"{path}: line {lines[i]}: theta_deg = {theta_deg[i]:g} is outside the supported range "
                       f"[0, {theta_max_deg:g}] deg; fix the row or raise --theta-max")


def _batch(args: argparse.Namespace) -> int:
    check_writable(args.output)
    data, lines = read_csv(args.input, ANGLE_COLUMNS, with_lines=True)
    alpha_deg, theta_deg = data[:, 0], data[:, 1]
    _check_rows(args.input, theta_deg, lines, args.theta_max)
    try:
        r = _solve(args, alpha_deg, theta_deg)
    except Infeasible as exc:
        raise Infeasible(f"{args.input}: {exc}", status=exc.status) from exc
    table_rows = np.column_stack([alpha_deg, theta_deg, r.forces, r.residual_torque_Nm])
    header = [*ANGLE_COLUMNS, *FORCE_COLUMNS, "residual_torque_Nm"]
    if args.output:
        write_csv(args.output, header, table_rows)
    payload = {
        "input": args.input, "output": args.output, "n": int(len(alpha_deg)),
        "alpha_deg": alpha_deg, "theta_deg": theta_deg, "forces_N": r.forces,
        "residual_torque_Nm": r.residual_torque_Nm, "effort_N2": r.effort,
        "max_residual_torque_Nm": r.residual, **_common_payload(r),
    }
    if args.output:
        table = (f"wrote {len(alpha_deg)} rows to {args.output} (method {r.method}, {r.solver}); "
                 f"largest residual torque {r.residual:.3g} N m")
    else:
        table = format_table(header, table_rows)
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
