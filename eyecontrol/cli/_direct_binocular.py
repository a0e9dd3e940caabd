"""``eyecontrol direct --binocular``: both eyes' equilibria and where they meet, from their forces (any plant)."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..binocular import Head
from ..binocular.direct import PULLEYS, BinocularDirectResult, EyeEquilibrium, direct_binocular
from ..errors import Infeasible, NotConverged
from ..limits import check
from ..names import labels
from ._common import CliError, add_number, check_forces, emit, fail, format_table, plant_from_args

__all__ = ["add_binocular", "binocular_requested", "binocular_handler"]

_ONLY_BINOCULAR = ("forces_left", "forces_right", "pulleys", "l2_gain", "vergence_deg", "ipd")


def add_binocular(p: argparse.ArgumentParser) -> None:
    """The ``--binocular`` options of ``direct``."""
    g = p.add_argument_group("two eyes", "--binocular: both eyes on the 3-D pulley model (eq. 5), by Newton; "
                             "--tol, --max-iter, --theta-max and --preset apply to each eye")
    g.add_argument("--binocular", action="store_true",
                   help="both eyes from their forces (eight for the paper's four recti): the fixation point, vergence, version, vertical misalignment")
    for eye in ("left", "right"):
        add_number(g, f"--forces-{eye}", limit="force", nargs="+", metavar="F",
                       help=f"the {eye} eye's forces in N, one per muscle in the plant's order (the paper's: lateral "
                   "superior medial inferior)")
    g.add_argument("--pulleys", choices=PULLEYS, default=None,
                   help="fixed: head-fixed pulleys, the eyes decouple (default); active: pulleys and orbital "
                   "rest turn temporally by l2_gain x vergence, both eyes solved jointly (default with --vergence-deg)")
    add_number(g, "--l2-gain", limit="l2_gain", default=None, metavar="G",
                   help="turn of the active pulleys per unit vergence (default 0.23, Steffen et al. 2000)")
    add_number(g, "--vergence-deg", limit="vergence", default=None, metavar="V",
                   help="set the active pulleys for this vergence instead of the solution's own")
    add_number(g, "--ipd", limit="ipd", default=None, metavar="M",
                   help="distance between the globe centres in m (default 0.063)")


def binocular_requested(args: argparse.Namespace) -> bool:
    """True for ``--binocular``; an error for binocular options without it."""
    if args.binocular:
        return True
    given = [name for name in _ONLY_BINOCULAR if getattr(args, name) is not None]
    if given:
        raise CliError(f"--{given[0].replace('_', '-')} needs --binocular")
    return False


def _settings(args: argparse.Namespace) -> dict[str, Any]:
    if args.forces is not None or args.input is not None or args.output is not None:
        raise CliError("--binocular takes --forces-left and --forces-right, not --forces, --input or --output")
    if args.method != "newton":
        raise CliError("--binocular solves the 3-D pulley model by Newton; --method recursive does not apply")
    if args.forces_left is None or args.forces_right is None:
        raise CliError("--binocular needs --forces-left F F F F and --forces-right F F F F")
    pulleys = args.pulleys or ("active" if args.vergence_deg is not None else "fixed")
    if pulleys == "fixed" and (args.l2_gain is not None or args.vergence_deg is not None):
        raise CliError("--l2-gain and --vergence-deg set active pulleys; use --pulleys active")
    opts: dict[str, Any] = {"pulleys": pulleys, "tol": args.tol, "theta_max": math.radians(args.theta_max)}
    if args.max_iter is not None:
        opts["max_iter"] = args.max_iter
    if args.l2_gain is not None:
        opts["l2_gain"] = check("l2_gain", args.l2_gain, "--l2-gain")
    if args.vergence_deg is not None:
        opts["vergence"] = math.radians(check("vergence", args.vergence_deg, "--vergence-deg"))
    return opts


def _eye(e: EyeEquilibrium) -> dict[str, Any]:
    o, deg = e.orientation, np.degrees
    return {"rotation_vector_deg": deg(o.rotation_vector), "gaze": o.gaze, "theta_deg": deg(o.theta),
            "alpha_deg": deg(o.alpha), "torsion_deg": deg(o.torsion), "forces_N": e.forces,
            "converged": e.direct.converged, "iterations": e.direct.iterations,
            "residual_torque_Nm": e.direct.residual}


def _payload(r: BinocularDirectResult, head: Head) -> dict[str, Any]:
    deg = np.degrees
    return {
        "fixation_point_m": r.fixation_point, "fixation_status": r.fixation_status,
        "fixation_distance_m": r.fixation_distance, "fixation_gap_m": r.fixation_gap,
        "vergence_deg": deg(r.vergence), "vertical_misalignment_deg": deg(r.vertical_misalignment),
        "misalignment_deg": deg(r.misalignment), "version_deg": deg(r.version),
        "cyclovergence_deg": deg(r.cyclovergence), "primary_turn_deg": deg(r.primary_turn),
        "pulleys": r.pulleys, "l2_gain": r.l2_gain, "ipd_m": head.ipd, "converged": r.converged,
        "status": r.status, "solver": r.solver, "iterations": r.iterations, "residual_torque_Nm": r.residual,
        "muscles": labels(head.left.muscles), "left": _eye(r.left), "right": _eye(r.right),
    }


def _table(p: dict[str, Any]) -> str:
    def vec(v: Any) -> str:
        return " ".join("nan" if not math.isfinite(x) else f"{x:.6g}" for x in np.ravel(v))

    top = format_table(["quantity", "value"], [
        ["fixation_point_m", vec(p["fixation_point_m"])], ["fixation_status", p["fixation_status"]],
        ["vergence_deg", float(p["vergence_deg"])],
        ["vertical_misalignment_deg", float(p["vertical_misalignment_deg"])],
        ["version_deg", vec(p["version_deg"])], ["cyclovergence_deg", float(p["cyclovergence_deg"])],
        ["pulleys", p["pulleys"]], ["primary_turn_deg", float(p["primary_turn_deg"])],
        ["status", p["status"]], ["iterations", p["iterations"]],
        ["residual_torque_Nm", p["residual_torque_Nm"]]])
    eyes = format_table(["eye", "theta_deg", "alpha_deg", "torsion_deg", "rotation_vector_deg", "gaze"], [
        [eye, float(p[eye]["theta_deg"]), float(p[eye]["alpha_deg"]), float(p[eye]["torsion_deg"]),
         vec(p[eye]["rotation_vector_deg"]), vec(p[eye]["gaze"])] for eye in ("left", "right")])
    return f"{top}\n\n{eyes}"


def binocular_handler(args: argparse.Namespace) -> int:
    opts = _settings(args)
    params = plant_from_args(args, any_plant=True)
    forces = [check_forces(getattr(args, f"forces_{eye}"), f"--forces-{eye}", params) for eye in ("left", "right")]
    head = Head.symmetric(params, **({} if args.ipd is None else {"ipd": args.ipd}))
    try:
        r = direct_binocular(*forces, head, **opts)
    except (NotConverged, Infeasible) as exc:
        eye = getattr(exc, "eye", None)
        last = exc.result
        detail = (_payload(last, head) if isinstance(last, BinocularDirectResult)
                  else {"direct": last.to_dict()} if last is not None else {})
        return fail(str(exc), exc.exit_code, args, status=exc.status, result={"eye": eye, **detail})
    payload = _payload(r, head)
    emit(args, payload, _table(payload))
    return 0
