"""``eyecontrol pursuit``: the drives that make the eye (or both eyes) follow a moving target."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..binocular.head import EYES, Head
from ..binocular.rules import L2_GAIN_DEFAULT, RULES
from ..limits import check
from ..muscles import MUSCLE_MODELS
from ..pursuit import (
    DEFAULT_RATE_HZ,
    circle_path,
    cyclopean_target_path,
    listing_path_from_samples,
    pursue,
    pursue_binocular,
    ramp_path,
    sine_path,
    target_path_from_samples,
)
from ..pursuit.binocular import PULLEYS
from ..saccade.holding import REST_TONE_N
from ._common import (
    CliError,
    add_common,
    add_number,
    check_outputs,
    emit,
    finite_float,
    format_table,
    log,
    plant_from_args,
    read_csv,
    write_csv,
)

PATHS = ("sine", "circle", "ramp")
DEFAULT_DURATION_S = {"sine": 4.0, "circle": 4.0, "ramp": 1.0}
LISTING_COLUMNS = ("t_s", "alpha_deg", "theta_deg")
TARGET_COLUMNS = ("t_s", "x_m", "y_m", "z_m")
ONLY_FOR = {"amplitude": ("sine", "circle"), "frequency": ("sine", "circle"), "velocity": ("ramp",)}


def add_muscle_options(p: argparse.ArgumentParser) -> None:
    """The muscle model and the per-instant problem's levels and bounds (shared with ``pursuit-bandwidth``)."""
    p.add_argument("--muscle", default="linear", choices=MUSCLE_MODELS, help="muscle model (default linear)")
    p.add_argument("--floor", type=finite_float, default=REST_TONE_N, metavar="N",
                   help=f"least active state of a muscle [N] (default {REST_TONE_N:g}, the resting tone)")
    p.add_argument("--tone", type=finite_float, default=0.0, metavar="N",
                   help="the level effort sum (F - tone)^2 is measured from [N] (default 0)")
    p.add_argument("--fmin", type=finite_float, default=0.0, metavar="N", help="lower tension bound [N] (default 0)")
    p.add_argument("--fmax", type=finite_float, default=None, metavar="N", help="upper tension bound [N] (default none)")


def muscle_options(args: argparse.Namespace) -> dict[str, Any]:
    """The checked muscle options as keyword arguments of the pursuit API."""
    fmax = math.inf if args.fmax is None else check("fmax", args.fmax, "--fmax")
    out = {"muscle": args.muscle, "floor": check("tone", args.floor, "--floor"),
           "tone": check("tone", args.tone, "--tone"), "fmin": check("fmin", args.fmin, "--fmin"), "fmax": fmax}
    if out["fmin"] > fmax:
        raise CliError(f"--fmin {args.fmin:g} N is above --fmax {args.fmax:g} N")
    return out


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("pursuit", help="drives that make the eye(s) follow a moving target (smooth pursuit)",
                       description="The dynamic inverse problem: the tensions and neural drives that move the "
                       "plant (eq. 10, eq. 15) along a path under Listing's law, least effort in active states at "
                       "every instant, verified by forward simulation. One eye follows a Listing path (--path, or "
                       "--input with t_s,alpha_deg,theta_deg); with --binocular both eyes fixate a target (the "
                       "path seen from the head origin at --distance, or --input with t_s,x_m,y_m,z_m), under L1 "
                       "or, with --rule l2, under L2, whose pulleys turn with vergence during the movement "
                       "(--pulleys active, the default; on fixed pulleys L2 torsion is not holdable).")
    p.add_argument("--path", choices=PATHS, default=None,
                   help="sine (about a fixed Listing axis), circle (around primary position) or ramp (Rashbass's "
                   "step-ramp); default sine")
    p.add_argument("--amplitude", type=finite_float, metavar="DEG", help="sine amplitude or circle radius [deg] "
                   "(default 10)")
    p.add_argument("--frequency", type=finite_float, metavar="HZ", help="sine or circle frequency [Hz] (default 0.5)")
    p.add_argument("--direction", type=finite_float, default=90.0, metavar="DEG",
                   help="alpha of the Listing axis v = (cos a, sin a, 0) (eq. 41) [deg]; 90 (default) is "
                   "horizontal; for a circle, its starting alpha")
    p.add_argument("--velocity", type=finite_float, metavar="DEG_S", help="ramp velocity [deg/s] (default 20)")
    p.add_argument("--duration", type=finite_float, metavar="S", help="path duration [s] (default 4; ramp 1)")
    p.add_argument("--rate", type=finite_float, default=DEFAULT_RATE_HZ, metavar="HZ",
                   help=f"sampling rate of the drives [Hz] (default {DEFAULT_RATE_HZ:g})")
    p.add_argument("--input", metavar="CSV", help="a sampled path: t_s,alpha_deg,theta_deg (one eye) or "
                   "t_s,x_m,y_m,z_m (--binocular, head frame), interpolated by a quintic spline")
    p.add_argument("--binocular", action="store_true", help="both eyes fixate a 3-D target")
    p.add_argument("--distance", type=finite_float, metavar="M",
                   help="with --binocular and --path: the target's distance from the head origin [m] (default 1)")
    p.add_argument("--ipd", type=finite_float, default=None, metavar="M", help="interocular distance [m] (0.063)")
    p.add_argument("--rule", choices=RULES, default="listing",
                   help="torsion rule: listing (L1, default) or l2 (with --binocular)")
    add_number(p, "--l2-gain", limit="l2_gain", metavar="G",
               help=f"l2: the pulleys' turn per unit vergence (default {L2_GAIN_DEFAULT:g})")
    p.add_argument("--pulleys", choices=PULLEYS, default=None,
                   help="fixed or active (default: active under l2, fixed under listing, where the two are the same)")
    add_muscle_options(p)
    p.add_argument("--allow-saturation", action="store_true",
                   help="clip drives outside [0, N_max] and report, instead of exiting 3")
    p.add_argument("--plot", metavar="PATH", help="write tracking, tensions and drives against time")
    p.add_argument("--csv", metavar="PATH", help="write the time series, one row per sample")
    add_common(p)
    p.set_defaults(func=run)


def _listing_path(args: argparse.Namespace):
    """The single eye's (or the cyclopean) Listing path from the options."""
    name = args.path or "sine"
    for option, paths in ONLY_FOR.items():
        if getattr(args, option) is not None and name not in paths:
            raise CliError(f"--{option} applies to --path {' or '.join(paths)}, not {name}")
    duration = DEFAULT_DURATION_S[name] if args.duration is None else args.duration
    direction = math.radians(args.direction)
    if name == "ramp":
        return ramp_path(math.radians(20.0 if args.velocity is None else args.velocity), direction, duration)
    amplitude = math.radians(10.0 if args.amplitude is None else args.amplitude)
    frequency = 0.5 if args.frequency is None else args.frequency
    make = sine_path if name == "sine" else circle_path
    return make(amplitude, frequency, direction, duration)


def _sampled(args: argparse.Namespace):
    """The path of ``--input``: one eye's Listing samples, or the binocular target's."""
    given = [f"--{o}" for o in ("path", "amplitude", "frequency", "velocity", "duration", "distance")
             if getattr(args, o) is not None]
    if given:
        raise CliError(f"{', '.join(given)} cannot be combined with --input (the file gives the path)")
    columns = TARGET_COLUMNS if args.binocular else LISTING_COLUMNS
    data, lines = read_csv(args.input, columns, with_lines=True)
    if args.binocular:
        return target_path_from_samples(data[:, 0], data[:, 1:], lines=lines)
    return listing_path_from_samples(data[:, 0], np.radians(data[:, 1]), np.radians(data[:, 2]), lines=lines)


def _rows(summary: dict[str, Any], prefix: str = "") -> tuple[list[str], list[np.ndarray]]:
    muscles = summary["muscles"]
    cols = [f"{prefix}{c}_deg" for c in ("u1", "u2", "u3")] + [f"{prefix}{m}_N" for m in muscles] \
        + [f"{prefix}{m}_drive_N" for m in muscles]
    return cols, [np.asarray(summary["rotation_vector_deg"]), np.asarray(summary["forces_N"]),
                  np.asarray(summary["drive"])]


def _write_series(path: str, payload: dict[str, Any], binocular: bool) -> None:
    parts = [(f"{e}_", payload[e]) for e in EYES] if binocular else [("", payload)]
    header, blocks = ["t_s"], [np.asarray(payload["t"])[:, None]]
    for prefix, summary in parts:
        cols, arrays = _rows(summary, prefix)
        header += cols
        blocks += arrays
    write_csv(path, header, np.concatenate(blocks, axis=1).tolist())


def _table(payload: dict[str, Any], binocular: bool) -> str:
    keys = ("max_tracking_error_deg", "max_drive_N", "min_drive_N", "max_force_N", "max_torsion_deg",
            "max_out_of_plane_torque_Nm", "max_velocity_plane_angle_rad", "feasible", "status")
    eyes = [(e, payload[e]) for e in EYES] if binocular else [("eye", payload)]
    rows = [[k] + [s.get(k) for _, s in eyes] for k in keys]
    if "max_frame_torque_Nm" in eyes[0][1]:
        rows += [[k] + [s[k] for _, s in eyes] for k in ("max_frame_torque_Nm", "max_frame_torque_out_of_plane_Nm")]
    if "max_target_error_settled_deg" in payload:
        rows.append(["max_target_error_settled_deg", payload["max_target_error_settled_deg"]])
    return format_table(["quantity"] + [name for name, _ in eyes], rows)


def run(args: argparse.Namespace) -> int:
    check_outputs({"--plot": args.plot, "--csv": args.csv}, {"--input": args.input})
    check("rate", args.rate, "--rate")
    options = muscle_options(args)
    options.update(rate=args.rate, allow_saturation=args.allow_saturation)
    params = plant_from_args(args, any_plant=True)
    if not args.binocular:
        for option in ("distance", "ipd", "pulleys", "l2_gain"):
            if getattr(args, option) is not None:
                raise CliError(f"--{option.replace('_', '-')} needs --binocular")
        if args.rule != "listing":
            raise CliError("--rule l2 needs --binocular (L2 is a rule of two eyes; one eye follows Listing's law)")
        path = _sampled(args) if args.input else _listing_path(args)
        result = pursue(path, params, **options)
        payload = result.summary()
    else:
        head = Head.symmetric(params) if args.ipd is None else Head.symmetric(params, ipd=args.ipd)
        if args.input:
            target = _sampled(args)
        else:
            distance = 1.0 if args.distance is None else check("distance", args.distance, "--distance")
            target = cyclopean_target_path(_listing_path(args), distance)
        if args.l2_gain is not None and args.rule != "l2":
            raise CliError("--l2-gain applies only to --rule l2")
        gain = L2_GAIN_DEFAULT if args.l2_gain is None else args.l2_gain
        result = pursue_binocular(target, head, rule=args.rule, pulleys=args.pulleys, l2_gain=gain, **options)
        payload = result.summary()
    if not result.feasible:
        log(f"eyecontrol pursuit: warning: the drives leave their bounds and were clipped "
            f"(largest tracking error {payload['max_tracking_error_deg']:.3g} deg)")
    if args.csv:
        _write_series(args.csv, payload, args.binocular)
    if args.plot:
        from ..plots.pursuit import plot_pursuit

        plot_pursuit(result, path=args.plot)
    emit(args, payload, _table(payload, args.binocular))
    return 0
