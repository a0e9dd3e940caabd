"""``eyecontrol inverse``: the muscle forces that hold a Listing orientation (Section 4.2)."""

from __future__ import annotations

import argparse
import dataclasses
import math
from typing import Any

import numpy as np

from ..errors import Infeasible, NotConverged
from ..inverse import (
    EXACT,
    THETA_MAX_DEG,
    InverseResult,
    closed_form_forces,
    pulley_forces,
    qp_forces,
    resolve_qp_solver,
)
from ..inverse.torsion import COUNTER_ROLL_GAIN, counter_roll, free_torsion_forces, torsion_rotvec
from ..limits import RANGES, check, fmt
from ..names import force_columns, labels
from ..params import PlantParams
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
TORSION_RULES = ("listing", "free")
ANGLE_COLUMNS = ("alpha_deg", "theta_deg")


def output_columns(params: PlantParams, torsion: bool = False) -> tuple[str, ...]:
    """The batch CSV's columns: the angles, one force per muscle (named by it), the residual and the status."""
    return (*ANGLE_COLUMNS, *(("torsion_deg",) if torsion else ()), *force_columns(params.muscles),
            "residual_torque_Nm", "status")


OUTPUT_COLUMNS = output_columns(PlantParams())


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "inverse", help="muscle forces that hold a Listing orientation",
        description="Static inverse problem: the muscle forces [N] that hold the Listing orientation "
        "(v, theta), v = (cos alpha, sin alpha, 0) (eq. 41), turned about the line of sight by a torsion "
        "(positive intorsion; 0 by Listing's law). closed-form: the paper's Section 4.2 for its four recti "
        "(reproduces Figure 11; the default for them); qp: least effort 1/2 sum (f - tone)^2 within "
        "[fmin, fmax] through qpsolvers, with the two Listing rows of eq. (40) for the paper's four recti and "
        "all three torque rows for any other plant or any torsion (the default for them).")
    add_number(p, "--alpha", limit="alpha", metavar="DEG", help="axis angle alpha in degrees")
    p.add_argument("--theta", type=finite_float, metavar="DEG",
                   help="rotation angle theta in degrees; range [0, --theta-max]")
    p.add_argument("--input", metavar="CSV", help="batch input with columns alpha_deg,theta_deg")
    p.add_argument("--output", metavar="CSV", help="batch output: the input columns plus "
                   + ",".join(OUTPUT_COLUMNS[2:]) + " (every row is written, a failed one with its status)")
    p.add_argument("--method", default=None, choices=METHODS,
                   help="default closed-form for the paper's four recti at Listing's torsion, else qp")
    add_number(p, "--torsion-deg", limit="torsion", metavar="DEG", default=None,
               help="qp: the torsion about the line of sight, positive intorsion (default 0, Listing's law)")
    p.add_argument("--torsion", choices=TORSION_RULES, default=None,
                   help="qp: listing (torsion 0, default) or free: the torsion of least effort, searched over "
                   "+-15 deg (--torsion-deg and --head-tilt do not apply)")
    add_number(p, "--head-tilt", limit="head_tilt", metavar="DEG", default=None,
               help="qp: head tilt, positive right ear down; adds ocular counter-roll (the single eye is a "
               "left eye: it extorts on a right tilt)")
    add_number(p, "--counter-roll-gain", limit="counter_roll_gain", metavar="G", default=None,
               help=f"counter-roll per degree of head tilt (default {COUNTER_ROLL_GAIN:g}, Collewijn et al. 1985)")
    add_number(p, "--tone", limit="tone", metavar="N", help="qp: tonic level in N (default 0)")
    add_number(p, "--fmin", limit="fmin", metavar="N", help="qp: lower force bound in N (default 0)")
    add_number(p, "--fmax", limit="fmax", metavar="N", help="qp: upper force bound in N (default none)")
    p.add_argument("--solver", metavar="NAME",
                   help=f"qp: a qpsolvers backend (default osqp) or {EXACT!r}, the built-in batched solver")
    add_number(p, "--theta-max", limit="theta_max", default=THETA_MAX_DEG, metavar="DEG",
               help=f"largest supported theta in degrees (default {THETA_MAX_DEG:g})")
    add_common(p)
    p.set_defaults(func=handler)


def _torsion_given(args: argparse.Namespace) -> list[str]:
    return [f"--{name.replace('_', '-')}" for name in ("torsion_deg", "torsion", "head_tilt", "counter_roll_gain")
            if getattr(args, name) is not None]


def _resolve(args: argparse.Namespace) -> PlantParams:
    """The plant, and ``args.method`` settled: closed-form for the paper's recti at Listing's torsion, else qp."""
    params = plant_from_args(args, any_plant=True)
    torsion = _torsion_given(args)
    if args.method is None:
        args.method = "closed-form" if params.is_paper_set and not torsion else "qp"
    if args.method == "closed-form" and torsion:
        raise CliError(f"{', '.join(torsion)} need --method qp: the closed form holds Listing orientations only")
    if args.torsion == "free" and (args.torsion_deg is not None or args.head_tilt is not None):
        raise CliError("--torsion free finds the torsion itself; drop --torsion-deg and --head-tilt")
    if args.counter_roll_gain is not None and args.head_tilt is None:
        raise CliError("--counter-roll-gain applies to --head-tilt; add --head-tilt DEG")
    if args.torsion_deg is not None and args.head_tilt is not None:
        raise CliError("give --torsion-deg or --head-tilt (which sets the torsion by counter-roll), not both")
    return params


def _three_rows(args: argparse.Namespace, params: PlantParams) -> bool:
    """The qp on all three torque rows: any plant but the paper's, or any torsion."""
    return args.method == "qp" and (not params.is_paper_set or bool(_torsion_given(args)))


def _torsion(args: argparse.Namespace) -> float:
    """The torsion [rad] of ``--torsion-deg`` or of the counter-roll of ``--head-tilt`` (0: Listing's law)."""
    if args.head_tilt is not None:
        gain = COUNTER_ROLL_GAIN if args.counter_roll_gain is None else args.counter_roll_gain
        return float(counter_roll(math.radians(args.head_tilt), gain))
    return math.radians(args.torsion_deg or 0.0)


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


def _solve(args: argparse.Namespace, opts: dict[str, Any], alpha_deg: np.ndarray, theta_deg: np.ndarray,
           params: PlantParams) -> tuple[Any, np.ndarray | None]:
    """The result, and the torsion [rad] where the three-row qp solved for one (else None)."""
    alpha, theta = np.radians(alpha_deg), np.radians(theta_deg)
    theta_max = math.radians(args.theta_max)
    torsion = None
    if args.method == "closed-form":
        r = closed_form_forces(alpha, theta, params, theta_max=theta_max)
    elif not _three_rows(args, params):
        r = qp_forces(alpha, theta, params, theta_max=theta_max, **opts)
    elif args.torsion == "free":
        r, torsion = free_torsion_forces(alpha, theta, params, **opts)
    else:
        torsion = np.full(np.shape(alpha), _torsion(args))
        r = pulley_forces(torsion_rotvec(alpha, theta, torsion), params, theta_max=theta_max, **opts)
    require_finite("the residual torque", r.residual_torque_Nm)
    require_finite("the forces", r.forces)
    return r, torsion


def _common_payload(r: InverseResult, params: PlantParams, torsion: np.ndarray | None) -> dict[str, Any]:
    out = {
        "method": r.method, "solver": r.solver, "status": r.status, "converged": r.converged,
        "iterations": r.iterations, "tone_N": r.tone, "fmin_N": r.fmin,
        "fmax_N": r.fmax if math.isfinite(r.fmax) else None,
        "timings": {"build_time_s": r.build_time_s, "solve_time_s": r.solve_time_s},
        "muscles": labels(params.muscles),
    }
    if torsion is not None:
        out["torque_rows"] = 3
    return out


def _single(args: argparse.Namespace) -> int:
    params = _resolve(args)
    check("theta", args.theta, "--theta", rng=_theta_range(args))
    r, torsion = _solve(args, _qp_options(args), np.asarray(args.alpha), np.asarray(args.theta), params)
    payload = {"alpha_deg": args.alpha, "theta_deg": args.theta, "forces_N": r.forces,
               "residual_torque_Nm": float(r.residual_torque_Nm), "effort_N2": float(r.effort),
               **_common_payload(r, params, torsion)}
    where = ""
    if torsion is not None:
        payload["torsion_deg"] = math.degrees(float(torsion))
        payload["torsion_rule"] = args.torsion or ("head-tilt" if args.head_tilt is not None else
                                                   "given" if args.torsion_deg is not None else "listing")
        if args.head_tilt is not None:
            payload["head_tilt_deg"] = args.head_tilt
        where = f", torsion = {math.degrees(float(torsion)):.6g} deg ({payload['torsion_rule']})"
    table = format_table(["muscle", "force_N"], zip(labels(params.muscles), r.forces))
    table += (f"\nmethod {r.method} ({r.solver}), status {r.status}; alpha = {fmt(args.alpha)} deg, "
              f"theta = {fmt(args.theta)} deg{where}; effort {float(r.effort):.6g} N^2, "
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


def _solve_rows(args: argparse.Namespace, opts: dict[str, Any], alpha_deg: np.ndarray, theta_deg: np.ndarray,
                params: PlantParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str], list[tuple[int, Exception]]]:
    """Forces, residuals, torsions and statuses row by row, after a batch failed: each row gets its own status."""
    forces, residual = np.full((alpha_deg.size, params.n_muscles), np.nan), np.full(alpha_deg.size, np.nan)
    torsion = np.full(alpha_deg.size, np.nan)
    status, failures = [], []
    for i in range(alpha_deg.size):
        try:
            r, t = _solve(args, opts, alpha_deg[i], theta_deg[i], params)
        except (Infeasible, NotConverged, CliError) as exc:
            status.append(exc.status or "failed")
            failures.append((i, exc))
            continue
        forces[i], residual[i] = r.forces, float(r.residual_torque_Nm)
        if t is not None:
            torsion[i] = float(t)
        status.append(r.status)
    return forces, residual, torsion, status, failures


def _batch(args: argparse.Namespace) -> int:
    check_outputs({"--output": args.output}, {"--input": args.input})
    params = _resolve(args)
    opts = _qp_options(args)
    data, lines = read_csv(args.input, ANGLE_COLUMNS, with_lines=True)
    _check_rows(args, data, lines)
    alpha_deg, theta_deg = data[:, 0], data[:, 1]
    three = _three_rows(args, params)
    try:
        r, torsion = _solve(args, opts, alpha_deg, theta_deg, params)
        forces, residual, status, failures = r.forces, r.residual_torque_Nm, [r.status] * len(lines), []
    except (Infeasible, NotConverged, CliError) as exc:
        if isinstance(exc, CliError) and exc.exit_code != 3:
            raise
        forces, residual, torsion, status, failures = _solve_rows(args, opts, alpha_deg, theta_deg, params)
        if not failures:  # the batch failed as a whole, every row alone succeeds: report the batch's error
            raise
    columns = output_columns(params, three)
    torsion_deg = np.degrees(torsion) if three else None
    rows = [[a, t, *([] if torsion_deg is None else [torsion_deg[i]]), *f, res, st]
            for i, (a, t, f, res, st) in enumerate(zip(alpha_deg, theta_deg, forces, residual, status))]
    if args.output:
        write_csv(args.output, columns, rows)
    payload = {
        "input": args.input, "output": args.output, "n": int(len(alpha_deg)),
        "alpha_deg": alpha_deg, "theta_deg": theta_deg, "forces_N": forces,
        "residual_torque_Nm": residual, "status_per_row": status,
        "max_residual_torque_Nm": float(np.nanmax(residual)) if np.any(np.isfinite(residual)) else None,
    }
    if torsion_deg is not None:
        payload["torsion_deg"] = torsion_deg
    if failures:
        return fail_batch(args, failures[0][1], [int(lines[i]) for i, _ in failures], payload)
    payload.update({"effort_N2": r.effort, **_common_payload(r, params, torsion_deg)})
    if args.output:
        table = (f"wrote {len(alpha_deg)} rows to {args.output} (method {r.method}, {r.solver}); "
                 f"largest residual torque {r.residual:.3g} N m")
    else:
        table = format_table(columns, rows)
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
