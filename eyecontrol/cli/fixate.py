"""``eyecontrol fixate``: both eyes' orientations and muscle forces for a 3-D target.

With ``--palsy`` it is a clinical command: one eye fixates the target at least effort,
the other receives the yoked drives by Hering's law (exact with the obliques) and settles
where they hold it, and the command reports that eye's deviation, as one point of
``eyecontrol hess`` at the target's distance (:func:`eyecontrol.clinical.hess.fixation_deviation`).
Then, as the other clinical commands, it defaults to ``--preset upat`` and says so.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..binocular import (
    EYES,
    IPD_DEFAULT_M,
    L2_GAIN_DEFAULT,
    PULLEYS,
    RULES,
    BinocularFixation,
    Head,
    NotHoldable,
    PinholeCamera,
    fixate,
    fixation_orientations,
    target_from_pixels,
    target_from_version,
)
from ..clinical.hess import DEVIATION_AXES, STATUS_REASONS, deviation_role, fixation_deviation, prism_dioptres
from ..clinical.pathology import affected_eyes, normalise, parse_palsy, pathology_dict
from ..errors import InvalidInput
from ..inverse import THETA_MAX_DEG, validate_theta_max
from ..inverse.torsion import COUNTER_ROLL_GAIN
from ..names import RECTI, force_columns, labels
from ..limits import check
from ..results import to_jsonable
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
    plant_label,
    read_csv,
    write_csv,
)
from ._clinical import plant_note
from .inverse import METHODS, _qp_options

TARGET_COLUMNS = ("x_m", "y_m", "z_m")


def _eye_columns(eye: str, muscles: tuple[str, ...] = RECTI) -> list[str]:
    return [f"{eye}_{c}" for c in (
        "rotation_vector_x_deg", "rotation_vector_y_deg", "rotation_vector_z_deg", "gaze_x", "gaze_y", "gaze_z",
        "alpha_deg", "theta_deg", "torsion_deg", *force_columns(muscles), "residual_torque_Nm")]


def output_columns(muscles: tuple[str, ...] = RECTI) -> list[str]:
    """The batch CSV's columns; the force columns are named by the muscles (``lateral_N`` for the paper's)."""
    return [*TARGET_COLUMNS, "vergence_deg", "version_azimuth_deg", "version_elevation_deg",
            "cyclovergence_deg", *_eye_columns("left", muscles), *_eye_columns("right", muscles)]


OUTPUT_COLUMNS = output_columns()


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "fixate", help="both eyes' orientations and muscle forces for a 3-D target",
        description="Both eyes fixate a target point (head frame: h1 to the subject's left, h2 up, h3 forward; "
        "metres from the head origin, midway between the globe centres). Each eye's torsion follows "
        "--rule: listing (L1) or l2 (the primary direction turns temporally by --l2-gain x vergence). "
        "On --pulleys active (the default under l2) the pulleys and the orbit's rest turn with it and the "
        "eye holds L2 exactly; on fixed pulleys the torsion must be held through the 3-D pulley model "
        "(eq. 5), which the four recti cannot do with f >= 0 (exit 3, not holdable).")
    p.add_argument("--target", nargs=3, type=finite_float, metavar=("X", "Y", "Z"), help="target point in m")
    p.add_argument("--version-deg", nargs=2, type=finite_float, metavar=("AZ", "EL"),
                   help="target direction from the head origin: azimuth (towards +h1, the subject's left) and "
                   "elevation (up) in degrees; needs --distance")
    add_number(p, "--distance", limit="distance", metavar="M", help="target distance from the head origin, m")
    p.add_argument("--pixel-left", nargs=2, type=finite_float, metavar=("U", "V"),
                   help="the target's pixel in the left eye's image (with --from, and --depth or --pixel-right)")
    p.add_argument("--pixel-right", nargs=2, type=finite_float, metavar=("U", "V"),
                   help="the target's pixel in the right eye's image")
    add_number(p, "--depth", limit="distance", metavar="M",
                   help="with one pixel: the target's depth along that eye's optical axis, m")
    p.add_argument("--from", dest="from_point", nargs=3, type=finite_float, metavar=("X", "Y", "Z"),
                   help="the point fixated now (where the cameras look), m; needed by pixel targets")
    add_number(p, "--focal-px", limit="focal_px", metavar="F", help="pixel targets: focal length in px")
    add_number(p, "--image", limit="image_px", nargs=2, metavar=("W", "H"),
                   help="pixel targets: image width and height in px (principal point at the centre)")
    p.add_argument("--input", metavar="CSV", help="batch input with columns " + ",".join(TARGET_COLUMNS))
    p.add_argument("--output", metavar="CSV", help="batch output: the targets plus vergence_deg, version, "
                   "cyclovergence and per eye (left_, right_) orientation, forces and residual")
    p.add_argument("--rule", default="listing", choices=RULES, help="torsion rule (default listing)")
    add_number(p, "--l2-gain", limit="l2_gain", metavar="G",
                   help=f"l2: primary-position turn per unit vergence (default {L2_GAIN_DEFAULT:g})")
    p.add_argument("--pulleys", choices=PULLEYS, help="fixed or active (default: active under l2, fixed under "
                   "listing, where the two are the same)")
    add_number(p, "--ipd", limit="ipd", default=IPD_DEFAULT_M, metavar="M",
                   help=f"interocular distance in m (default {IPD_DEFAULT_M:g})")
    p.add_argument("--method", default=None, choices=METHODS,
                   help="default closed-form for the paper's four recti without head tilt, else qp")
    add_number(p, "--head-tilt", limit="head_tilt", metavar="DEG", default=None,
               help="head tilt in degrees, positive right ear down: both eyes counter-roll against it (the "
               "right eye intorts on a right tilt), held through the 3-D pulley model")
    add_number(p, "--counter-roll-gain", limit="counter_roll_gain", metavar="G", default=None,
               help=f"counter-roll per degree of head tilt (default {COUNTER_ROLL_GAIN:g}, Collewijn et al. 1985)")
    add_number(p, "--tone", limit="tone", metavar="N", help="qp: tonic level in N (default 0)")
    add_number(p, "--fmin", limit="fmin", metavar="N", help="qp: lower force bound in N (default 0)")
    add_number(p, "--fmax", limit="fmax", metavar="N", help="qp: upper force bound in N (default none)")
    p.add_argument("--solver", metavar="NAME", help="qp: a qpsolvers backend (default osqp) or 'exact'")
    add_number(p, "--theta-max", limit="theta_max", default=THETA_MAX_DEG, metavar="DEG",
                   help=f"largest supported rotation of either eye in degrees (default {THETA_MAX_DEG:g})")
    p.add_argument("--plot", metavar="PATH", help="write a top view of the head, the lines of sight and the target")
    p.add_argument("--palsy", action="append", default=[], metavar="EYE:MUSCLE:FACTOR",
                   help="a muscle's active force scaled by FACTOR in [0, 1], e.g. right:SO:0 (a fourth-nerve "
                   "palsy) or left:lateral:0.2; repeatable.  One eye (--fixing) then fixates the target at least "
                   "effort, the other takes its yoked drives (Hering's law) and the command reports that eye's "
                   "deviation, as 'eyecontrol hess' does; the plant defaults to --preset upat")
    p.add_argument("--fixing", choices=EYES, help="with --palsy: the fixing eye (default: the eye without a palsy, "
                   "so that the deviation is the primary one; left when both or neither have one)")
    add_common(p, default_preset=None, default_text="paper, or upat with --palsy")
    p.set_defaults(func=handler)


def _source(args: argparse.Namespace) -> str:
    given = [name for name, on in (("--target", args.target), ("--version-deg", args.version_deg),
                                   ("--pixel-left/--pixel-right", args.pixel_left or args.pixel_right),
                                   ("--input", args.input)) if on]
    if len(given) != 1:
        what = "none" if not given else " and ".join(given)
        raise CliError("give one target: --target X Y Z, --version-deg AZ EL --distance M, --pixel-left/"
                       f"--pixel-right U V (with --from and --depth), or --input CSV; got {what}")
    source = given[0]
    stray = {"--distance": (args.distance, "--version-deg"), "--depth": (args.depth, "a pixel target"),
             "--from": (args.from_point, "a pixel target"), "--focal-px": (args.focal_px, "a pixel target"),
             "--image": (args.image, "a pixel target"), "--output": (args.output, "--input CSV (batch mode)")}
    wanted = {"--version-deg": ("--distance",), "--pixel-left/--pixel-right": ("--depth", "--from", "--focal-px",
                                                                               "--image"),
              "--input": ("--output",)}.get(source, ())
    for flag, (value, owner) in stray.items():
        if value is not None and flag not in wanted:
            raise CliError(f"{flag} goes with {owner}, not with {source}")
    if source == "--version-deg" and args.distance is None:
        raise CliError("--version-deg needs --distance M (from the head origin)")
    if source.startswith("--pixel"):
        missing = [f for f, v in (("--from", args.from_point), ("--focal-px", args.focal_px),
                                  ("--image", args.image)) if v is None]
        if missing:
            raise CliError(f"a pixel target needs {', '.join(missing)}")
    if source == "--input" and args.plot:
        raise CliError("--plot draws the top view of one target; it does not go with --input")
    return source


def _options(args: argparse.Namespace, paper: bool = True) -> dict[str, Any]:
    """Every number and name checked before any solve: the keyword arguments of :func:`fixate`."""
    if args.l2_gain is not None and args.rule != "l2":
        raise CliError("--l2-gain applies only to --rule l2")
    if args.counter_roll_gain is not None and args.head_tilt is None:
        raise CliError("--counter-roll-gain applies to --head-tilt; add --head-tilt DEG")
    if args.method is None:
        args.method = "closed-form" if paper and args.head_tilt is None else "qp"
    opts: dict[str, Any] = {"rule": args.rule, "pulleys": args.pulleys, "method": args.method,
                            "theta_max": validate_theta_max(math.radians(args.theta_max))}
    if args.head_tilt is not None:
        opts["head_tilt"] = math.radians(args.head_tilt)
        opts["counter_roll_gain"] = COUNTER_ROLL_GAIN if args.counter_roll_gain is None else args.counter_roll_gain
    if args.rule == "l2":
        opts["l2_gain"] = check("l2_gain", L2_GAIN_DEFAULT if args.l2_gain is None else args.l2_gain, "--l2-gain")
    for name in ("tone", "fmin", "fmax"):
        if getattr(args, name) is not None:
            check(name, getattr(args, name), f"--{name}")
    return {**opts, **_qp_options(args)}


def _pixel_target(args: argparse.Namespace, head: Head, opts: dict[str, Any]) -> np.ndarray:
    width, height = (check("image_px", v, "--image") for v in args.image)
    camera = PinholeCamera(check("focal_px", args.focal_px, "--focal-px"), width, height)
    current = fixation_orientations(head, args.from_point, opts["rule"], l2_gain=opts.get("l2_gain", 0.0),
                                    theta_max=opts["theta_max"], head_tilt=opts.get("head_tilt", 0.0),
                                    counter_roll_gain=opts.get("counter_roll_gain", COUNTER_ROLL_GAIN))
    found = target_from_pixels(head, current, camera, pixel_left=args.pixel_left, pixel_right=args.pixel_right,
                               depth=args.depth)
    return found.point


def _table(r: BinocularFixation) -> str:
    o = r.orientation
    head = (f"target ({', '.join(f'{x:.6g}' for x in r.target)}) m: vergence {math.degrees(o.vergence):.6g} deg, "
            f"version ({', '.join(f'{math.degrees(x):.6g}' for x in o.version)}) deg, cyclovergence "
            f"{math.degrees(o.cyclovergence):.6g} deg; rule {r.rule}"
            + (f" (gain {r.l2_gain:g})" if r.rule == "l2" else "") + f", pulleys {r.pulleys}")
    rows = []
    for eye in EYES:
        s = r.eye(eye)
        e = s.orientation
        rows.append([eye, math.degrees(e.alpha), math.degrees(e.theta), math.degrees(e.torsion), *s.forces,
                     float(s.residual_torque_Nm)])
    table = format_table(["eye", "alpha_deg", "theta_deg", "torsion_deg", *(f"{m}_N" for m in labels(r.muscles)),
                          "residual_torque_Nm"], rows)
    return f"{head}\n{table}\nmethod {r.method} ({r.solver}), status {r.status}"


def _rows(r: BinocularFixation) -> np.ndarray:
    o = r.orientation
    cols = [r.target, np.degrees(o.vergence)[:, None], np.degrees(o.version), np.degrees(o.cyclovergence)[:, None]]
    for eye in EYES:
        s = r.eye(eye)
        e = s.orientation
        cols += [np.degrees(e.rotation_vector), e.gaze, *(np.degrees(a)[:, None] for a in (e.alpha, e.theta,
                                                                                             e.torsion)),
                 s.forces, s.residual_torque_Nm[:, None]]
    return np.column_stack(cols)


def _locate(path: str, targets: np.ndarray, lines: np.ndarray, solve: Callable[[np.ndarray], Any]) -> None:
    """Re-run the rows one by one to name the line of the first one that fails."""
    for target, line in zip(targets, lines):
        try:
            solve(target)
        except InvalidInput as exc:
            raise CliError(f"{path}: line {line}: {exc}") from None
        except NotHoldable as exc:
            raise NotHoldable(f"{path}: line {line}: {exc}", eye=exc.eye, residual_torque_Nm=exc.residual_torque_Nm,
                              residual_share=exc.residual_share, status=exc.status, result=exc.result) from None


def _batch(args: argparse.Namespace, head: Head, opts: dict[str, Any]) -> int:
    data, lines = read_csv(args.input, TARGET_COLUMNS, with_lines=True)
    try:
        r = fixate(data, head, **opts)
    except InvalidInput:
        _locate(args.input, data, lines, lambda t: fixation_orientations(
            head, t, opts["rule"], l2_gain=opts.get("l2_gain", 0.0), theta_max=opts["theta_max"],
            head_tilt=opts.get("head_tilt", 0.0),
            counter_roll_gain=opts.get("counter_roll_gain", COUNTER_ROLL_GAIN)))
        raise
    except NotHoldable:
        _locate(args.input, data, lines, lambda t: fixate(t, head, **opts))
        raise
    rows = _rows(r)
    columns = output_columns(r.muscles)
    if args.output:
        write_csv(args.output, columns, rows)
    payload = {"input": args.input, "output": args.output, "n": int(len(data)), **r.to_dict()}
    table = (f"wrote {len(data)} rows to {args.output} (rule {r.rule}, pulleys {r.pulleys}, method {r.method}, "
             f"{r.solver}); largest residual torque {r.residual:.3g} N m") if args.output \
        else format_table(columns, rows)
    emit(args, payload, table)
    return 0


def _not_holdable(args: argparse.Namespace, exc: NotHoldable) -> int:
    """Exit 3 naming the eye; with --json the status, the eye and the residual torque as JSON."""
    message = str(exc).strip().splitlines()[0]
    log(f"eyecontrol fixate: error: {message}")
    if args.json:
        print(json.dumps(to_jsonable({"error": message, "exit_code": 3, "status": exc.status, "converged": False,
                                      "eye": exc.eye, "residual_torque_Nm": exc.residual_torque_Nm,
                                      "residual_share": exc.residual_share})))
    return 3


def _palsy_options(args: argparse.Namespace, source: str) -> None:
    """Refuse, before any work, what the least-effort fixation of ``--palsy`` does not take."""
    if source not in ("--target", "--version-deg"):
        raise CliError(f"--palsy takes one target (--target or --version-deg with --distance), not {source}")
    if args.rule != "listing":
        raise CliError("--palsy fixates by Listing's law (the brain's rule for the fixing eye); --rule l2 does not "
                       "apply")
    stray = [flag for flag, value in (("--method", args.method), ("--tone", args.tone), ("--fmin", args.fmin),
                                      ("--fmax", args.fmax), ("--solver", args.solver), ("--pulleys", args.pulleys),
                                      ("--l2-gain", args.l2_gain), ("--plot", args.plot)) if value is not None]
    if args.theta_max != THETA_MAX_DEG:
        stray.append("--theta-max")
    if stray:
        raise CliError(f"{', '.join(stray)} do not go with --palsy: its drives are the least-effort ones within "
                       "the clinical drive bounds (as in 'eyecontrol hess')")
    if args.counter_roll_gain is not None and args.head_tilt is None:
        raise CliError("--counter-roll-gain applies to --head-tilt; add --head-tilt DEG")


def _palsy(args: argparse.Namespace, source: str, params: Any, ipd: float) -> int:
    """``fixate --palsy``: one eye fixating, the other deviating (module docstring)."""
    _palsy_options(args, source)
    pathology = normalise([parse_palsy(s) for s in args.palsy])
    paretic = affected_eyes(pathology)
    fixing = args.fixing or (next(e for e in EYES if e not in paretic) if len(paretic) == 1 else "left")
    if source == "--target":
        target = np.array(args.target)
    else:
        target = target_from_version(math.radians(args.version_deg[0]), math.radians(args.version_deg[1]),
                                     check("distance", args.distance, "--distance"))
    tilt = 0.0 if args.head_tilt is None else args.head_tilt
    gain = COUNTER_ROLL_GAIN if args.counter_roll_gain is None else args.counter_roll_gain
    head = Head.symmetric(params, ipd=ipd)
    field = fixation_deviation(pathology, target, head=head, fixing=fixing, head_tilt=math.radians(tilt),
                               counter_roll_gain=gain)
    dev, status = field.deviating, str(field.case_status[0])
    d = field.deviation[0]
    role = deviation_role(paretic, fixing)
    names = labels(params.muscles)
    eyes = {field.fixing: (field.rotation_vector_fixing[0], field.drives_fixing[0]),
            dev: (field.rotation_vector_deviating[0], field.drives_deviating[0])}
    payload: dict[str, Any] = {
        "plant": plant_label(args), "muscles": names, "pathology": pathology_dict(pathology),
        "paretic_eyes": list(paretic), "fixing_eye": fixing, "deviating_eye": dev, "deviation_role": role,
        "target_m": target, "head_tilt_deg": tilt, "counter_roll_gain": gain,
        "deviation_axes": list(DEVIATION_AXES), "deviation_deg": np.degrees(d), "deviation_pd": prism_dioptres(d[:2]),
        **{eye: {"rotation_vector_deg": np.degrees(u), "drives_N": n} for eye, (u, n) in eyes.items()},
        "reference_rotation_vector_deg": np.degrees(field.reference[0]),
        "saturated": bool(field.saturated[0]), "status": status, "converged": status == "ok",
        "residual_torque_Nm": float(field.residual[0]),
    }
    h, v, t = np.degrees(d)
    hp, vp = prism_dioptres(d[:2])
    rows = [[eye, *np.degrees(u), *n] for eye, (u, n) in eyes.items()]
    text = "\n".join([
        plant_note(args, params),
        f"{fixing} eye fixing" + (f" ({role} deviation)" if role else "") + f"; {dev} eye deviation: horizontal "
        f"{h:.3f} deg ({hp:.2f} PD, + eso), vertical {v:.3f} deg ({vp:.2f} PD, + hyper), torsion {t:.3f} deg "
        f"(+ incyclo); status {status}",
        format_table(["eye", "rotation_x_deg", "rotation_y_deg", "rotation_z_deg", *(f"drive_{m}_N" for m in names)],
                     rows)])
    emit(args, payload, text)
    if status != "ok":
        log(f"eyecontrol fixate: error: the deviation is not solved: {status}: {STATUS_REASONS[status]}")
        return 3
    return 0


def handler(args: argparse.Namespace) -> int:
    source = _source(args)
    if args.preset is None:
        args.preset = "upat" if args.palsy else "paper"
    if args.fixing is not None and not args.palsy:
        raise CliError("--fixing goes with --palsy")
    params = plant_from_args(args, any_plant=True)
    ipd = check("ipd", args.ipd, "--ipd")
    if args.palsy:
        return _palsy(args, source, params, ipd)
    opts = _options(args, params.is_paper_set)
    check_outputs({"--output": args.output, "--plot": args.plot}, {"--input": args.input})
    head = Head.symmetric(params, ipd=ipd)
    try:
        if source == "--input":
            return _batch(args, head, opts)
        if source == "--target":
            target = np.array(args.target)
        elif source == "--version-deg":
            distance = check("distance", args.distance, "--distance")
            target = target_from_version(math.radians(args.version_deg[0]), math.radians(args.version_deg[1]),
                                         distance)
        else:
            target = _pixel_target(args, head, opts)
        r = fixate(target, head, **opts)
    except NotHoldable as exc:
        return _not_holdable(args, exc)
    payload = r.to_dict()
    if source.startswith("--pixel"):
        payload["pixels"] = {"from_m": args.from_point, "pixel_left": args.pixel_left,
                             "pixel_right": args.pixel_right, "depth_m": args.depth, "focal_px": args.focal_px,
                             "image_px": args.image}
    if args.plot:
        import matplotlib.pyplot as plt

        from ..plots.binocular import plot_top_view

        plt.close(plot_top_view(r, head, path=args.plot))
        log(f"wrote {args.plot}")
    emit(args, payload, _table(r))
    return 0
